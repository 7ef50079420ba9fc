"""The support topology of a scenario's gear unit: what ``support = "series"`` asks of the wiring.

With ``support = "series"`` (docs/gearpair.md, "Support topology") the dampers sit on the journals
(the bearings' outer races), so:

- a damper must see the journal's motion: its inputs come from the gear's journal outputs
  ``xj_p, yj_p, vxj_p, vyj_p`` (``..._g``), not from the body outputs ``x_p ...``;
- a built-in ERSFD is in the load path: its journal force must be ``journal_force = "total"`` (ring
  elastic force and outer film as well as the inner film; the inner film alone would leave the journal
  on its centring spring, without the ring).

Both are refused with the key and the fix. With ``"parallel"`` the journal outputs equal the body
outputs, so either wiring is accepted.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from gearcosim.cosim.master import Connection
from gearcosim.scenario.model import UnitSpec

__all__ = ["gear_support", "journal_sources", "support_problems"]

_MOTION = ("x", "y", "vx", "vy")


def gear_support(spec: UnitSpec) -> str:
    """The ``support`` parameter of a gear unit (``"parallel"`` unless set)."""
    return str(spec.fmi_parameters.get("support", "parallel"))


def journal_sources(gear: str, body: str, support: str) -> dict[str, tuple[str, ...]]:
    """Gear outputs that may feed a damper's ``x, y, vx, vy`` for journal ``body`` (``"p"``/``"g"``)."""
    journal = {"x": f"{gear}.xj_{body}", "y": f"{gear}.yj_{body}"}
    journal.update({"vx": f"{gear}.vxj_{body}", "vy": f"{gear}.vyj_{body}"})
    if support == "series":
        return {v: (journal[v],) for v in _MOTION}
    return {v: (f"{gear}.{v}_{body}", journal[v]) for v in _MOTION}


def support_problems(
    units: Mapping[str, UnitSpec], connections: Sequence[Connection]
) -> list[tuple[str, str]]:
    """Problems ``(key path, reason)`` of a series-supported gear's wiring and dampers (none in parallel)."""
    problems: list[tuple[str, str]] = []
    feeds = {c.target: c.source for c in connections}
    for gear, spec in units.items():
        if spec.builtin != "gear_8dof" or gear_support(spec) != "series":
            continue
        key = f"units.{gear}.parameters.{spec.param_keys.get('support', 'support')}"
        for body in ("p", "g"):
            src = feeds.get(f"{gear}.F{body}x")
            if src is None:
                continue
            damper = src.split(".", 1)[0]
            allowed = journal_sources(gear, body, "series")
            wrong = [
                f"{damper}.{v} <- {feeds.get(f'{damper}.{v}')}"
                for v in _MOTION
                if f"{damper}.{v}" in feeds and feeds[f"{damper}.{v}"] not in allowed[v]
            ]
            if wrong:
                problems.append(
                    (
                        "coupling.connections",
                        f'{key} = "series": the damper {damper} must see the journal, not the body: '
                        f"{', '.join(wrong)}; connect {', '.join(a[0] for a in allowed.values())} "
                        f"-> {damper}.x, y, vx, vy",
                    )
                )
            dspec = units.get(damper)
            if dspec is not None and dspec.builtin == "ersfd_damper":
                model = dspec.fmi_parameters.get("model", "ersfd")
                force = dspec.fmi_parameters.get("journal_force", "inner")
                if model == "ersfd" and force != "total":
                    where = dspec.param_keys.get("journal_force", "journal_force")
                    problems.append(
                        (
                            f"units.{damper}.parameters.{where}",
                            f'{force!r} with {key} = "series": the ERSFD is in the load path, its '
                            'journal force must be "total" (ring and outer film as well as the inner film)',
                        )
                    )
    return problems
