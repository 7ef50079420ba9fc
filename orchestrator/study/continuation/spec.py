"""The ``[continuation]`` table -> a validated :class:`ContinuationSpec`, and its check in validation.

Keys, defaults and meaning: docs/analysis.md ("Continuation"). :func:`continuation_problems` is the
``TableCheck`` the commands hand to the scenario validator (``table_checks={"continuation": ...}``), as
:func:`gearcosim.study.sweep_problems` is for ``[sweep]``: the table's own keys, that the parameter
names a parameter of the native system and that the range's values are accepted by its unit, that the
scenario has the native wiring (gear + one damper per journal), and that the gear has no mass
eccentricity (no orbit of a few mesh periods exists with it; docs/analysis.md gives the decision).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from gearcosim.builtin import load_slave_class
from gearcosim.cosim.inprocess_unit import InProcessUnit
from gearcosim.cosim.units import UnitError
from gearcosim.scenario import UnitSpec, UnknownParameter, fmi_parameter_name, parameter_value
from gearcosim.scenario.schema import key_unit
from gearcosim.status import short
from gearcosim.study.continuation.model import RING_REFUSALS, unbalance_problem

__all__ = [
    "CONTINUATION_KEYS",
    "ContinuationError",
    "ContinuationSpec",
    "continuation_problems",
    "load_continuation",
]


class ContinuationError(ValueError):
    """A ``[continuation]`` table or a continuation folder that cannot be used; the message names the key."""


@dataclass(frozen=True)
class ContinuationSpec:
    """A validated ``[continuation]`` table (parameter units are the key's, e.g. rpm for ``speed_rpm``).

    Attributes
    ----------
    parameter : str
        Dotted unit parameter key, scenario spelling (``gear.speed_rpm``).
    range : tuple of float
        ``(lower, upper)`` bounds of the continuation.
    start : float
        Where the first orbit is found (a transient from the static equilibrium, then Newton).
    directions : tuple of str
        ``"up"`` and/or ``"down"`` from ``start``.
    step, max_step, min_step : float
        Initial, largest and smallest arclength step, in parameter units (the state part of a step is
        measured in state scales, one ``max_step`` of parameter = one state scale).
    period : int
        Period multiple k of the first orbit (mesh periods).
    max_period : int
        Branch switching at period-doublings up to this period multiple (``= period``: none).
    tolerance : float
        Newton: the last correction and the residual within this many state scales.
    max_iterations : int
        Newton updates per corrector.
    max_angle_deg : float
        Largest turn of the branch tangent in one step (deg).
    max_points : int
        Points per branch segment at most.
    steps_per_period : int
        RK4 steps per mesh period.
    transient_periods : int
        Mesh periods integrated from the static equilibrium before the first Newton solve.
    observable : int
        State index reported (0 = pinion x).
    state_scale_um : float
        State scale (um) of positions; rotations over their radius, velocities times the mesh frequency.
    switch_offset : float
        First offset (state scales) along the flip eigenvector when switching to a period-2k branch.
    """

    parameter: str
    range: tuple[float, float]
    start: float
    directions: tuple[str, ...] = ("up", "down")
    step: float = 0.0
    max_step: float = 0.0
    min_step: float = 0.0
    period: int = 1
    max_period: int = 4
    tolerance: float = 1e-8
    max_iterations: int = 12
    max_angle_deg: float = 17.0
    max_points: int = 2000
    steps_per_period: int = 128
    transient_periods: int = 500
    observable: int = 0
    state_scale_um: float = 1.0
    switch_offset: float = 0.01

    @property
    def unit(self) -> str:
        """The unit of the parameter's values, from its key (``rpm`` for ``gear.speed_rpm``; ``""``
        for an SI key without a suffix: :func:`gearcosim.scenario.schema.key_unit`)."""
        return key_unit(self.parameter)

    def quantity(self, value: float) -> str:
        """A value of the parameter as a message writes it: ``"1975.48 rpm"``
        (:func:`gearcosim.status.short`)."""
        return f"{short(value)} {self.unit}".rstrip()

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["range"] = list(self.range)
        d["directions"] = list(self.directions)
        return d


_INT = {
    "period": 1,
    "max_period": 1,
    "max_iterations": 2,
    "max_points": 1,
    "steps_per_period": 16,
    "transient_periods": 0,
    "observable": 0,
}
_POSITIVE = ("step", "max_step", "min_step", "tolerance", "max_angle_deg", "state_scale_um", "switch_offset")
#: The keys of a ``[continuation]`` table (docs/analysis.md, "Continuation").
CONTINUATION_KEYS = {"parameter", "range", "start", "directions", *_INT, *_POSITIVE}


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(float(v))


def load_continuation(block: Any, where: str = "continuation") -> ContinuationSpec:
    """Validate a ``[continuation]`` table (TOML data) into a :class:`ContinuationSpec`.

    Raises
    ------
    ContinuationError
        Naming the key, the value and what is allowed.
    """
    if not isinstance(block, Mapping):
        raise ContinuationError(f"{where}: a table, got {type(block).__name__}")
    unknown = set(block) - CONTINUATION_KEYS
    if unknown:
        raise ContinuationError(
            f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(CONTINUATION_KEYS)}"
        )
    par = block.get("parameter")
    if not isinstance(par, str) or "." not in par:
        raise ContinuationError(
            f"{where}.parameter: required, a dotted unit parameter key such as 'gear.speed_rpm', got {par!r}"
        )
    rng = block.get("range")
    if not (isinstance(rng, list | tuple) and len(rng) == 2 and all(_number(x) for x in rng)):
        raise ContinuationError(f"{where}.range: required, [lower, upper] (two numbers), got {rng!r}")
    lo, hi = float(rng[0]), float(rng[1])
    if not lo < hi:
        raise ContinuationError(f"{where}.range: lower < upper needed, got [{lo:g}, {hi:g}]")
    start = block.get("start", lo)
    if not _number(start) or not lo <= float(start) <= hi:
        raise ContinuationError(f"{where}.start: a number within range [{lo:g}, {hi:g}], got {start!r}")
    dirs = block.get("directions", ["up", "down"])
    if (
        not isinstance(dirs, list | tuple)
        or not dirs
        or any(d not in ("up", "down") for d in dirs)
        or len(set(dirs)) != len(dirs)
    ):
        raise ContinuationError(f"{where}.directions: a non-empty list of distinct 'up'/'down', got {dirs!r}")
    kw: dict[str, Any] = {}
    for key, lo_int in _INT.items():
        if key in block:
            v = block[key]
            if not isinstance(v, int) or isinstance(v, bool) or v < lo_int:
                raise ContinuationError(f"{where}.{key}: an integer >= {lo_int}, got {v!r}")
            kw[key] = v
    for key in _POSITIVE:
        if key in block:
            v = block[key]
            if not _number(v) or not float(v) > 0:
                raise ContinuationError(f"{where}.{key}: a number > 0, got {v!r}")
            kw[key] = float(v)
    width = hi - lo
    kw.setdefault("max_step", width / 50.0)
    kw.setdefault("step", min(kw["max_step"], width / 100.0))
    kw.setdefault("min_step", kw["max_step"] * 1e-4)
    if kw["step"] > kw["max_step"]:
        raise ContinuationError(f"{where}.step: at most max_step = {kw['max_step']:g}, got {kw['step']:g}")
    if kw["min_step"] > kw["step"]:
        raise ContinuationError(f"{where}.min_step: at most step = {kw['step']:g}, got {kw['min_step']:g}")
    if kw["max_step"] > width:
        raise ContinuationError(
            f"{where}.max_step: at most the range's width {width:g}, got {kw['max_step']:g}"
        )
    period = kw.get("period", 1)
    kw.setdefault("max_period", 4 * period)
    if kw["max_period"] < period:
        raise ContinuationError(f"{where}.max_period: at least period = {period}, got {kw['max_period']}")
    if kw.get("tolerance", 1e-8) > 1e-3:
        raise ContinuationError(f"{where}.tolerance: at most 1e-3 (state scales), got {kw['tolerance']:g}")
    if kw.get("max_angle_deg", 17.0) >= 90.0:
        raise ContinuationError(f"{where}.max_angle_deg: below 90, got {kw['max_angle_deg']:g}")
    if kw.get("observable", 0) > 15:
        raise ContinuationError(f"{where}.observable: a state index 0..15, got {kw['observable']}")
    return ContinuationSpec(parameter=par, range=(lo, hi), start=float(start), directions=tuple(dirs), **kw)


def _value_problem(unit: UnitSpec, params: Mapping[str, Any], name: str, value: float) -> str | None:
    """Why a unit refuses ``name = value``: the declared range, then the unit itself (initialised once
    with it, as validation does with the scenario's values)."""
    try:
        target, si = parameter_value(params, name, value)
    except (UnknownParameter, ValueError) as exc:
        return str(exc)
    if target == "speed_rpm" and not si > 0:
        return "the speed must be > 0 rpm (the mesh period is the period of the orbits)"
    if unit.builtin is None:
        return None
    try:
        probe = InProcessUnit("check", load_slave_class(unit.builtin))
        probe.initialize(0.0, None, {**unit.fmi_parameters, target: si})
    except UnitError as exc:
        return f"refused by the unit: {exc}"
    return None


def continuation_problems(
    table: Any, data: Mapping[str, Any], units: Mapping[str, UnitSpec]
) -> list[tuple[str, str]]:
    """The ``[continuation]`` check of scenario validation (a ``TableCheck``); returns (key path, reason)."""
    try:
        spec = load_continuation(table, where="continuation")
    except ContinuationError as exc:
        key, _, reason = str(exc).partition(": ")
        return [(key, reason)]
    problems: list[tuple[str, str]] = []
    gears = [n for n, u in units.items() if u.builtin == "gear_8dof"]
    if len(gears) != 1 or sum(u.builtin == "ersfd_damper" for u in units.values()) < 2:
        problems.append(
            (
                "continuation",
                "needs the native system: one gear_8dof unit and an ersfd_damper on each journal",
            )
        )
        return problems
    uname, pname = spec.parameter.split(".", 1)
    targets = [units[uname]] if uname in units else [u for u in units.values() if u.builtin == uname]
    if not targets:
        problems.append(("continuation.parameter", f"unknown unit {uname!r} (units: {', '.join(units)})"))
    for unit in targets:
        if unit.interface is None:
            continue
        params = {v.name: v for v in unit.interface.variables.values() if v.causality == "parameter"}
        if fmi_parameter_name(pname, params) is None:
            problems.append(
                (
                    "continuation.parameter",
                    f"unit {unit.name!r} has no parameter {pname!r} (allowed: {', '.join(sorted(params))})",
                )
            )
            break
        for label, value in (("range", spec.range[0]), ("range", spec.range[1]), ("start", spec.start)):
            problem = _value_problem(unit, params, pname, value)
            if problem:
                problems.append((f"continuation.{label}", f"value {value!r}: {problem}"))
                break
    gear = units[gears[0]]
    problem = unbalance_problem(gear.fmi_parameters)
    if problem:
        problems.append((f"units.{gear.name}.parameters", problem))
    problems += _ring_problems([u for u in units.values() if u.builtin == "ersfd_damper"])
    return problems


def _ring_problems(dampers: list[UnitSpec]) -> list[tuple[str, str]]:
    """The dampers' rings the continuation refuses, from their parameters (the model refuses the same
    systems when built: :func:`gearcosim.study.continuation.model.ring_problem`)."""
    elastic = [u for u in dampers if str(u.fmi_parameters.get("ring", "kinematic")) == "elastic"]
    massless = [u for u in elastic if u.fmi_parameters.get("ring_inertia", True) is False]
    if massless:
        return [(f"units.{massless[0].name}.parameters", RING_REFUSALS["massless"])]
    if elastic and len(elastic) != len(dampers):
        return [(f"units.{elastic[0].name}.parameters", RING_REFUSALS["one-sided"])]
    return []
