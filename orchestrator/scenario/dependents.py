"""Root cause once: a unit that cannot be built or loaded gives one problem, not one per consequence.

Used by :class:`gearcosim.scenario.validator.Validator` on the collected problems before it raises. A
unit that cannot be built or loaded (missing or unreadable FMU file, a built-in whose sources are
missing or whose build or import fails, a unit table without ``fmu``) is left out of the validated
units, and every check that refers to it then fails too: 35 problems for a quickstart whose gear
cannot be built, of which 32 said only "unknown unit 'gear'". Those are counted on the unit's own
problem ("; and N dependent problems not listed (coupling.connections, ...)") instead of listed.
The rules are in :func:`root_causes_once`; a problem that has another cause as well (a misspelt unit
in ``master.order`` beside the broken one, a user FMU in a ``native`` scenario) stays listed.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from gearcosim.builtin import BUILTIN_UNITS
from gearcosim.scenario.model import UnitSpec

__all__ = ["root_causes_once", "root_message"]


def root_causes_once(
    issues: list[tuple[str, str]], data: Mapping[str, Any], units: Mapping[str, UnitSpec]
) -> list[tuple[str, str]]:
    """Root cause once: the problems that only follow from a unit that could not be built or loaded.

    A unit of the file that is not in ``units`` (missing or unreadable FMU, failed build or import)
    keeps its own problem; what follows from its absence alone is counted on that problem instead of
    listed ("and N dependent problems"): references to it (connections, outputs, sweep keys: "unknown
    unit 'NAME'"), inputs left unconnected because their connection comes from it, ``master.order``
    naming it, and the mesh-period time forms or the native backend's topology when it is the
    ``gear_8dof`` unit they need. Units failing with the same reason (two dampers of one FMU that
    cannot be built) give one problem.
    """
    raw = data.get("units")
    broken = [u for u in raw if u not in units] if isinstance(raw, dict) else []
    if not broken:
        return issues
    assert isinstance(raw, dict)  # broken units come from a table of units
    root: dict[str, int] = {}  # broken unit -> index of its own problem
    for i, (key, _) in enumerate(issues):
        for u in broken:
            if key in (f"units.{u}", f"units.{u}.fmu"):
                root.setdefault(u, i)
    owner = _Owners.of(broken, raw, data, units).owner
    at = {i: u for u, i in root.items()}  # index of a unit's own problem -> that unit
    first = {u: next(v for v, j in root.items() if issues[j][1] == issues[i][1]) for u, i in root.items()}
    dependent: dict[str, list[str]] = {}  # unit -> key paths of the problems counted on it
    kept = []
    for i, (key, reason) in enumerate(issues):
        if i in at:
            if first[at[i]] == at[i]:
                kept.append(i)  # else the same problem as an earlier unit's, named there
            continue
        u = owner(key, reason)
        if u in root:
            dependent.setdefault(first[u], []).append(key.split("[")[0])
        else:
            kept.append(i)
    out = []
    for i in kept:
        key, reason = issues[i]
        if i in at:
            also = [f"units.{v}" for v in root if v != at[i] and first[v] == at[i]]
            if also:
                reason += f" (the same for {', '.join(also)})"
            deps = dependent.get(at[i], [])
            if deps:
                n = len(deps)
                where = ", ".join(dict.fromkeys(deps))
                reason += f"; and {n} dependent problem{'s' if n > 1 else ''} not listed ({where})"
        out.append((key, reason))
    return out


@dataclass(frozen=True)
class _Owners:
    """What decides which broken unit a problem follows from (:func:`root_causes_once`)."""

    broken: list[str]
    units: Mapping[str, UnitSpec]
    fed_by: dict[str, str]  # target "unit.input" -> broken source unit
    kinds: dict[str, Any]  # unit -> its ``fmu`` entry
    gear: str | None  # the broken gear_8dof unit, if one is
    has_gear: bool  # a gear_8dof unit was built
    order: Any  # master.order as given

    @classmethod
    def of(
        cls, broken: list[str], raw: Mapping[str, Any], data: Mapping[str, Any], units: Mapping[str, UnitSpec]
    ) -> _Owners:
        coupling, master = data.get("coupling"), data.get("master")
        conns = coupling.get("connections") if isinstance(coupling, dict) else None
        fed_by = {}
        for item in conns if isinstance(conns, list) else ():
            if isinstance(item, str) and item.count("->") == 1:
                src, dst = (e.strip() for e in item.split("->"))
                if src.split(".", 1)[0] in broken:
                    fed_by[dst] = src.split(".", 1)[0]
        kinds = {u: spec.get("fmu") if isinstance(spec, dict) else None for u, spec in raw.items()}
        return cls(
            broken=broken,
            units=units,
            fed_by=fed_by,
            kinds=kinds,
            gear=next((u for u in broken if kinds[u] == "gear_8dof"), None),
            has_gear=any(spec.builtin == "gear_8dof" for spec in units.values()),
            order=master.get("order") if isinstance(master, dict) else None,
        )

    def owner(self, key: str, reason: str) -> str | None:
        """The broken unit the problem ``(key, reason)`` follows from alone, or None."""
        named = [u for u in self.broken if f"unknown unit {u!r}" in reason]
        if named:
            return named[0]
        if key == "coupling.connections":
            return next(
                (u for dst, u in self.fed_by.items() if reason.startswith(f"input {dst!r} is not")), None
            )
        if key == "master.order" and isinstance(self.order, list):
            order = self.order
            extra = [o for o in order if o not in self.units]
            if not [u for u in self.units if u not in order] and extra and set(extra) <= set(self.broken):
                return extra[0] if len(set(order)) == len(order) else None
        if key.startswith("time.") and reason.startswith("needs a gear_8dof unit") and not self.has_gear:
            return self.gear
        if key == "scenario.backend" and reason.startswith("native needs exactly one gear_8dof"):
            builtin_only = all(k in BUILTIN_UNITS for k in self.kinds.values())
            return self.gear if builtin_only and list(self.kinds.values()).count("gear_8dof") == 1 else None
        return None


def root_message(exc: BaseException) -> str:
    """The message of the first exception of a chain (``raise ... from``): what a unit refused, not
    the wrapper's restatement."""
    while exc.__cause__ is not None:
        exc = exc.__cause__
    return str(exc)
