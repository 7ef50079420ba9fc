"""The sweep specification: ``[sweep]`` tables -> a validated :class:`SweepSpec`.

A sweep (docs/design.md sections 7 and 8) walks a *continuation axis* (usually the speed) up and/or
down for every *case* (a point of the product grid over the other swept parameters, or an explicit
list). Each (case, direction) is a **chain**: its points run in order, each starting from the final
state of the previous one. Keys, defaults and the storage layout: docs/analysis.md.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from gearcosim.cosim.interface import Variable
from gearcosim.scenario import UnitSpec, UnknownParameter, fmi_parameter_name, parameter_value
from gearcosim.scenario.ranges import parameter_problem
from gearcosim.scenario.surrogate_file import sweep_problem

__all__ = [
    "BUILTIN_POINTS",
    "SWEEP_KEYS",
    "AnalysisSettings",
    "NativeSetup",
    "ReportSettings",
    "SweepError",
    "SweepSpec",
    "load_sweep",
    "sweep_problems",
]

#: Point functions known by name (``"module:function"`` names any other; see gearcosim.study.points).
BUILTIN_POINTS = ("native",)


class SweepError(ValueError):
    """A sweep specification or a sweep folder that cannot be used; the message names the key."""


@dataclass(frozen=True)
class AnalysisSettings:
    """Per-point analysis settings (``[sweep.analysis]``); periods are forcing (mesh) periods.

    Attributes
    ----------
    transient_periods : int
        Periods discarded before recording (>= 500 for the study, docs/design.md section 8).
    max_transient_periods : int
        The transient is extended in blocks of ``settle_block`` until the Poincaré drift settles, up to
        this; an unsettled point is flagged ``settled = False``.
    record_periods : int
        Recorded periods (Poincaré points) used for classification (>= 1024 for the study).
    lyapunov_periods : int
        Periods of the Benettin run (0: no exponent; the class then rests on two measures).
    steps_per_period : int
        RK4 steps per forcing period.
    record_every : int
        Time series kept every this many steps (for peak-to-peak, spectrum, orbit).
    settle_block : int
        Poincaré points per block of the settling check.
    k_max : int
        Largest period of the period-k test.
    period_rel_tol : float
        Period-k tolerance relative to the attractor size (-).
    observable : int
        State index of the classified observable (gear system: 0 = pinion x).
    poincare_coords : tuple of int
        State indices stored as Poincaré points.
    orbit_periods : int
        Periods of time series stored for orbit plots.
    max_order : float
        Highest mesh order of the stored spectrum.
    """

    transient_periods: int = 500
    max_transient_periods: int = 2000
    record_periods: int = 1024
    lyapunov_periods: int = 256
    steps_per_period: int = 128
    record_every: int = 2
    settle_block: int = 128
    k_max: int = 16
    period_rel_tol: float = 1e-3
    observable: int = 0
    poincare_coords: tuple[int, ...] = (0, 1, 8, 9)
    orbit_periods: int = 32
    max_order: float = 4.0

    #: Fewest recorded periods the measures accept: the 0-1 test needs 100 samples
    #: (:func:`gearcosim.analysis.measures.zero_one_test`); the settling check two blocks; the
    #: period-k test more than 2 k_max.
    MIN_ZERO_ONE_SAMPLES = 100
    #: Largest recorded samples per point (record_periods x steps_per_period / record_every): the
    #: point keeps them in memory (16 states each, 8 bytes: 1.3 GB).
    MAX_SAMPLES = 10_000_000

    def __post_init__(self) -> None:
        ints = {
            "transient_periods": 0,
            "max_transient_periods": 0,
            "record_periods": max(2 * self.settle_block, self.MIN_ZERO_ONE_SAMPLES),
            "lyapunov_periods": 0,
            "steps_per_period": 4,
            "record_every": 1,
            "settle_block": 8,
            "k_max": 1,
            "orbit_periods": 1,
        }
        for key, lo in ints.items():
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= 10_000_000:
                need = (
                    f" (the 0-1 test needs {self.MIN_ZERO_ONE_SAMPLES} samples, the settling check "
                    "two blocks of settle_block)"
                    if key == "record_periods"
                    else ""
                )
                raise SweepError(
                    f"sweep.analysis.{key}: must be an integer in {lo}..10000000, got {v!r}{need}"
                )
        if self.lyapunov_periods == 1:
            raise SweepError(
                "sweep.analysis.lyapunov_periods: must be 0 (no exponent) or >= 2 (two blocks), got 1"
            )
        if self.max_transient_periods < self.transient_periods:
            raise SweepError(
                "sweep.analysis.max_transient_periods: must be >= transient_periods "
                f"({self.max_transient_periods} < {self.transient_periods})"
            )
        if self.steps_per_period % self.record_every:
            raise SweepError(
                f"sweep.analysis.record_every: {self.record_every} must divide steps_per_period "
                f"({self.steps_per_period})"
            )
        if self.record_periods <= 2 * self.k_max:
            raise SweepError(f"sweep.analysis.record_periods: must be > 2*k_max = {2 * self.k_max}")
        if self.orbit_periods > self.record_periods:
            raise SweepError(
                f"sweep.analysis.orbit_periods: {self.orbit_periods} must be <= record_periods "
                f"({self.record_periods}): the orbit is cut from the record"
            )
        samples = self.record_periods * self.steps_per_period // self.record_every
        if samples > self.MAX_SAMPLES:
            raise SweepError(
                f"sweep.analysis.record_periods: {self.record_periods} x steps_per_period / record_every = "
                f"{samples} samples per "
                f"point: allowed <= {self.MAX_SAMPLES} (memory); raise record_every or shorten the record"
            )
        for key in ("period_rel_tol", "max_order"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise SweepError(f"sweep.analysis.{key}: must be a finite number, got {v!r}")
        if not 0 < self.period_rel_tol < 1:
            raise SweepError(f"sweep.analysis.period_rel_tol: must be in (0, 1), got {self.period_rel_tol}")
        if not self.max_order > 0:
            raise SweepError(f"sweep.analysis.max_order: must be > 0, got {self.max_order}")
        coords = self.poincare_coords
        if (
            not isinstance(self.observable, int)
            or isinstance(self.observable, bool)
            or self.observable < 0
            or not coords
            or not all(isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in coords)
        ):
            raise SweepError(
                "sweep.analysis.poincare_coords: observable and poincare_coords must be state indices "
                f"(integers >= 0), got {self.observable!r} and {list(coords)!r}"
            )


@dataclass(frozen=True)
class ReportSettings:
    """``[sweep.report]``: figures, sensitivity sweep and report written after the sweep.

    Attributes
    ----------
    speeds : tuple of float
        Parameter values of the orbit / Poincaré / spectrum panels.
    figures : bool
        Write the study figures.
    sensitivity : bool
        Run the sensitivity sweep (``sensitivity/`` in the sweep folder) before the report.
    sensitivity_case : int
        Index of the case whose parameters are the sensitivity baseline.
    sensitivity_values : tuple of float
        Continuation values of the sensitivity sweep (one up chain per variation).
    sensitivity_variations : dict
        Dotted key -> list of values, each set alone on top of the baseline case.
    """

    speeds: tuple[float, ...] = (2200.0, 5800.0, 7600.0)
    figures: bool = True
    sensitivity: bool = False
    sensitivity_case: int = 0
    sensitivity_values: tuple[float, ...] = (2200.0, 5800.0, 7600.0)
    sensitivity_variations: dict[str, tuple[Any, ...]] = field(default_factory=dict)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep.

    Attributes
    ----------
    parameter : str
        Continuation axis: a dotted key of the scenario's parameters (e.g. ``"gear.speed_rpm"``).
    values : tuple of float
        Its values, strictly increasing (the ``down`` chain runs them in reverse).
    directions : tuple of str
        ``"up"`` and/or ``"down"``.
    cases : tuple of dict
        Product grid over the other swept parameters (dotted key -> value); ``({},)`` if none.
    point : str
        ``"native"``, ``"duffing"`` or ``"module:function"``.
    analysis : AnalysisSettings
    workers : int
        Local processes (executor ``"local"``).
    scheduler : str
        Dask scheduler address; non-empty selects the Dask executor by default.
    fmu_check_points : int
        Points re-run through the FMU co-simulation and compared (native point function only).
    fmu_check_mesh_periods : int
        Span of each of those comparisons (mesh periods from the static equilibrium).
    base : dict
        The scenario (plain data), handed to the point function.
    """

    parameter: str
    values: tuple[float, ...]
    directions: tuple[str, ...] = ("up", "down")
    cases: tuple[dict[str, Any], ...] = ({},)
    point: str = "native"
    analysis: AnalysisSettings = field(default_factory=AnalysisSettings)
    workers: int = 2
    scheduler: str = ""
    fmu_check_points: int = 0
    fmu_check_mesh_periods: int = 100
    report: ReportSettings | None = None
    base: dict[str, Any] = field(default_factory=dict)
    native: NativeSetup | None = None

    def chains(self) -> list[tuple[int, str]]:
        """(case index, direction) of every chain, in submission order."""
        return [(c, d) for c in range(len(self.cases)) for d in self.directions]

    def chain_values(self, direction: str) -> list[tuple[int, float]]:
        """(value index, value) in the order the chain visits them."""
        pairs = list(enumerate(self.values))
        return pairs if direction == "up" else pairs[::-1]

    @staticmethod
    def case_label(case: Mapping[str, Any]) -> str:
        """Name of a case: its ``label`` if given, else ``key=value,...`` (``base`` if empty)."""
        if not case:
            return "base"
        if "label" in case:
            return str(case["label"])
        return ",".join(f"{k}={format_value(v)}" for k, v in case.items())

    @staticmethod
    def case_parameters(case: Mapping[str, Any]) -> dict[str, Any]:
        """The parameters a case sets (its ``label`` removed)."""
        return {k: v for k, v in case.items() if k != "label"}

    def chain_name(self, c: int, direction: str) -> str:
        """Folder name of a chain."""
        return f"{c:03d}_{direction}"


@dataclass(frozen=True)
class NativeSetup:
    """The validated units of a native sweep, so each point sets its parameters without re-validating.

    Attributes
    ----------
    wiring : dict
        ``{"gear": ..., "p": ..., "g": ...}``: the gear unit and the dampers on its two journals.
    parameters : dict
        Unit name -> validated FMI parameters (SI) of the base scenario.
    variables : dict
        Unit name -> its parameter variables (name -> :class:`~gearcosim.cosim.interface.Variable`),
        to resolve and check the swept keys.
    builtins : dict
        Unit name -> its built-in type (``gear_8dof``, ``ersfd_damper``): a key ``TYPE.PARAMETER``
        sets the parameter of every unit of that type, as ``--set`` does.
    """

    wiring: dict[str, str]
    parameters: dict[str, dict[str, Any]]
    variables: dict[str, dict[str, Variable]]
    builtins: dict[str, str] = field(default_factory=dict)

    @classmethod
    def from_units(cls, units: Mapping[str, UnitSpec], wiring: Mapping[str, str]) -> NativeSetup:
        """From a validated scenario's units and :meth:`gearcosim.native.CoupledSystem.wiring`."""
        names = [wiring["gear"], wiring["p"], wiring["g"]]
        return cls(
            wiring=dict(wiring),
            parameters={u: dict(units[u].fmi_parameters) for u in names},
            variables={u: _parameter_variables(units[u]) for u in names},
            builtins={u: builtin for u in names if (builtin := units[u].builtin)},
        )

    def point_parameters(self, settings: Mapping[str, Any]) -> tuple[dict, dict, dict]:
        """Gear, pinion-damper and gear-damper parameters with ``settings`` applied.

        Parameters
        ----------
        settings : mapping
            Dotted key (``gear.speed_rpm``, ``damper_p.h_boss_mm``) -> value, scenario spelling.

        Raises
        ------
        SweepError
            A key names no unit or parameter of the native system, or its value is refused.
        """
        params = {u: dict(p) for u, p in self.parameters.items()}
        for key, value in settings.items():
            head, _, name = key.partition(".")
            targets = [head] if head in params else [u for u, b in self.builtins.items() if b == head]
            if not targets:
                raise SweepError(f"{key}: unit {head!r} is not part of the native system ({sorted(params)})")
            for unit in targets:
                try:
                    target, si = parameter_value(self.variables[unit], name, value)
                except UnknownParameter:
                    raise SweepError(f"{key}: unit {unit!r} has no parameter {name!r}") from None
                except ValueError as exc:
                    raise SweepError(f"{key}: {exc}") from None
                problem = parameter_problem(self.builtins.get(unit), target, si)
                if problem:
                    raise SweepError(f"{key}: {problem}")
                params[unit][target] = si
        w = self.wiring
        return params[w["gear"]], params[w["p"]], params[w["g"]]


def format_value(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


#: The keys of a ``[sweep]`` table (docs/analysis.md).
SWEEP_KEYS = {
    "report",
    "parameter",
    "values",
    "directions",
    "cases",
    "point",
    "analysis",
    "workers",
    "scheduler",
    "fmu_check_points",
    "fmu_check_mesh_periods",
}


def load_sweep(
    block: Mapping[str, Any],
    *,
    base: Mapping[str, Any] | None = None,
    where: str = "sweep",
    native: NativeSetup | None = None,
) -> SweepSpec:
    """Validate a ``[sweep]`` block (TOML data) into a :class:`SweepSpec`.

    Parameters
    ----------
    block : mapping
        The ``[sweep]`` table. Keys: ``parameter`` (str), ``values`` (list of numbers, or a table
        ``{start, stop, step}`` with stop included), ``directions`` (subset of ["up", "down"]),
        ``cases`` (table: dotted key -> list of values, product grid; or an array of tables, one per
        case, setting several keys together, optional ``label``), ``point`` (str),
        ``analysis`` (table, see :class:`AnalysisSettings`), ``workers`` (int >= 1), ``scheduler``
        (str), ``fmu_check_points`` (int >= 0).
    base : mapping, optional
        The whole scenario, passed to the point function.
    where : str
        Key path prefix used in error messages (e.g. ``"scenarios/x.toml: sweep"``).
    native : NativeSetup, optional
        The validated units of the base scenario (native point function); without it the first
        point of each chain validates ``base`` once.
    """
    unknown = set(block) - SWEEP_KEYS
    if unknown:
        raise SweepError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(SWEEP_KEYS)}")
    if "parameter" not in block or not isinstance(block["parameter"], str) or not block["parameter"]:
        raise SweepError(f"{where}.parameter: required, a dotted parameter key such as 'gear.speed_rpm'")
    values = _values(block.get("values"), f"{where}.values")
    dirs = _directions(block.get("directions", ["up", "down"]), f"{where}.directions")
    cases = _cases(block.get("cases", {}), block["parameter"], f"{where}.cases")
    point = block.get("point", "native")
    if not isinstance(point, str) or not (point in BUILTIN_POINTS or ":" in point):
        raise SweepError(f"{where}.point: {point!r}; allowed: {list(BUILTIN_POINTS)} or 'module:function'")
    analysis = _analysis(block.get("analysis", {}), f"{where}.analysis")
    workers = _integer(block, "workers", where, default=2, minimum=1)
    scheduler = block.get("scheduler", "")
    if not isinstance(scheduler, str):
        raise SweepError(f"{where}.scheduler: a string such as 'tcp://host:8786', got {scheduler!r}")
    check_points = _integer(block, "fmu_check_points", where, default=0, minimum=0)
    report = _report(block.get("report"), len(cases), f"{where}.report")
    check_periods = _integer(block, "fmu_check_mesh_periods", where, default=100, minimum=2)
    return SweepSpec(
        fmu_check_mesh_periods=check_periods,
        report=report,
        parameter=block["parameter"],
        values=values,
        directions=dirs,
        cases=cases,
        point=point,
        analysis=analysis,
        workers=workers,
        scheduler=scheduler,
        fmu_check_points=check_points,
        base=dict(base or {}),
        native=native if point == "native" else None,
    )


def _directions(dirs: Any, where: str) -> tuple[str, ...]:
    """A sweep's ``directions``: a non-empty list of distinct ``up``/``down`` (``where``: its key)."""
    if (
        not isinstance(dirs, list | tuple)
        or not dirs
        or any(d not in ("up", "down") for d in dirs)
        or len(set(dirs)) != len(dirs)
    ):
        raise SweepError(f"{where}: a non-empty list of distinct 'up'/'down', got {dirs!r}")
    return tuple(dirs)


def _analysis(an: Any, where: str) -> AnalysisSettings:
    """A sweep's ``analysis`` table (``where``: its key) as :class:`AnalysisSettings`."""
    an = _table(an, where, AnalysisSettings)
    if "poincare_coords" in an:
        pc = an["poincare_coords"]
        if not isinstance(pc, list | tuple):
            raise SweepError(f"{where}.poincare_coords: a list of state indices, got {pc!r}")
        an["poincare_coords"] = tuple(pc)
    try:
        return AnalysisSettings(**an)
    except SweepError as exc:
        raise SweepError(str(exc).replace("sweep.analysis", where, 1)) from None


def _table(value: Any, where: str, settings: Any) -> dict[str, Any]:
    """``value`` as a dict of the dataclass ``settings``' keys; a :class:`SweepError` naming ``where``
    when it is not a table or has another key."""
    if not isinstance(value, Mapping):
        raise SweepError(f"{where}: a table, got {type(value).__name__}")
    allowed = {f.name for f in fields(settings)}
    bad = set(value) - allowed
    if bad:
        raise SweepError(f"{where}: unknown key(s) {sorted(bad)}; allowed: {sorted(allowed)}")
    return dict(value)


def _integer(block: Mapping[str, Any], key: str, where: str, *, default: int, minimum: int) -> int:
    """The integer ``block[key]`` (``default`` when absent), at least ``minimum`` (``where``: the
    table's key path)."""
    value = block.get(key, default)
    if not isinstance(value, int) or value < minimum:
        raise SweepError(f"{where}.{key}: an integer >= {minimum}, got {value!r}")
    return value


def _report(r: Any, n_cases: int, where: str) -> ReportSettings | None:
    if r is None:
        return None
    r = _table(r, where, ReportSettings)
    kw: dict[str, Any] = {}
    for k in ("speeds", "sensitivity_values"):
        if k in r:
            v = r[k]
            if (
                not isinstance(v, list | tuple)
                or not v
                or not all(isinstance(x, int | float) and math.isfinite(x) for x in v)
            ):
                raise SweepError(f"{where}.{k}: a non-empty list of finite numbers, got {v!r}")
            kw[k] = tuple(float(x) for x in v)
    for k in ("figures", "sensitivity"):
        if k in r:
            if not isinstance(r[k], bool):
                raise SweepError(f"{where}.{k}: true or false, got {r[k]!r}")
            kw[k] = r[k]
    if "sensitivity_case" in r:
        c = r["sensitivity_case"]
        if not isinstance(c, int) or not 0 <= c < n_cases:
            raise SweepError(f"{where}.sensitivity_case: a case index in [0, {n_cases - 1}], got {c!r}")
        kw["sensitivity_case"] = c
    if "sensitivity_variations" in r:
        sv = r["sensitivity_variations"]
        if not isinstance(sv, Mapping) or not all(isinstance(v, list | tuple) and v for v in sv.values()):
            raise SweepError(f"{where}.sensitivity_variations: a table of key = [values], got {sv!r}")
        kw["sensitivity_variations"] = {k: tuple(v) for k, v in sv.items()}
    return ReportSettings(**kw)


def _cases(cb: Any, parameter: str, where: str) -> tuple[dict[str, Any], ...]:
    """Cases from a table (product grid over key = [values]) or an array of tables (explicit list).

    The explicit form sets several parameters together in one case (e.g. the boss thickness of both
    dampers); an optional ``label`` key names the case in figures and the report.
    """
    if isinstance(cb, list | tuple):
        if not cb or not all(isinstance(c, Mapping) and c for c in cb):
            raise SweepError(f"{where}: an array of non-empty tables, e.g. [[sweep.cases]] a.b = 1.0")
        out = []
        for i, c in enumerate(cb):
            if parameter in c:
                raise SweepError(f"{where}[{i}].{parameter}: is the continuation parameter already")
            for k, v in c.items():
                if k == "label":
                    if not isinstance(v, str):
                        raise SweepError(f"{where}[{i}].label: a string, got {v!r}")
                elif not isinstance(v, int | float | str | bool):
                    raise SweepError(f"{where}[{i}].{k}: a number, string or boolean, got {v!r}")
            out.append(dict(c))
        if len({SweepSpec.case_label(c) for c in out}) != len(out):
            raise SweepError(f"{where}: two cases are identical (or share a label)")
        return tuple(out)
    if not isinstance(cb, Mapping):
        raise SweepError(f"{where}: a table of key = [values] or an array of tables, got {type(cb).__name__}")
    keys, lists = [], []
    for k, v in cb.items():
        if k == parameter:
            raise SweepError(f"{where}.{k}: is the continuation parameter already")
        if not isinstance(v, list | tuple) or not v:
            raise SweepError(f"{where}.{k}: a non-empty list of values, got {v!r}")
        keys.append(k)
        lists.append(list(v))
    return tuple(dict(zip(keys, combo, strict=True)) for combo in itertools.product(*lists)) or ({},)


def _values(v: Any, where: str) -> tuple[float, ...]:
    if isinstance(v, Mapping):
        missing = {"start", "stop", "step"} - set(v)
        if missing or set(v) - {"start", "stop", "step"}:
            raise SweepError(f"{where}: a table needs exactly start, stop, step; got {sorted(v)}")
        if not all(isinstance(v[k], int | float) and not isinstance(v[k], bool) for k in v):
            raise SweepError(f"{where}: start, stop and step must be numbers, got {dict(v)!r}")
        start, stop, step = (float(v[k]) for k in ("start", "stop", "step"))
        if not all(math.isfinite(x) for x in (start, stop, step)):
            raise SweepError(f"{where}: start, stop and step must be finite, got {start}, {stop}, {step}")
        if not step > 0 or stop < start:
            raise SweepError(f"{where}: need step > 0 and stop >= start, got {start}, {stop}, {step}")
        n = math.floor((stop - start) / step + 1e-9) + 1
        if n > 100_000:
            raise SweepError(f"{where}: {n} values: allowed <= 100000 (a larger step?)")
        vals = start + step * np.arange(n)
    elif isinstance(v, list | tuple) and v and all(isinstance(x, int | float) for x in v):
        vals = np.asarray(v, float)
    else:
        raise SweepError(f"{where}: required, a list of numbers or {{start, stop, step}}, got {v!r}")
    if not np.all(np.isfinite(vals)):
        raise SweepError(f"{where}: values must be finite numbers, got {[float(x) for x in vals]}")
    if vals.size > 1 and not np.all(np.diff(vals) > 0):
        raise SweepError(f"{where}: values must be strictly increasing")
    return tuple(float(x) for x in vals)


def _series_support(data: Mapping[str, Any]) -> bool:
    """True when a unit of the scenario data sets ``support = "series"`` (the gear)."""
    units = data.get("units") if isinstance(data, Mapping) else None
    if not isinstance(units, Mapping):
        return False
    return any(
        isinstance(u, Mapping)
        and isinstance(u.get("parameters"), Mapping)
        and u["parameters"].get("support") == "series"
        for u in units.values()
    )


def sweep_problems(
    table: Any, data: Mapping[str, Any], units: Mapping[str, UnitSpec]
) -> list[tuple[str, str]]:
    """The ``[sweep]`` check of scenario validation (a ``TableCheck`` of :mod:`gearcosim.scenario`).

    Validates the table (:func:`load_sweep`), that the swept keys name parameters of the units, and,
    for the native point function, every swept value against the unit's parameter (type, range),
    so that what ``validate`` accepts also runs point by point.

    Returns
    -------
    list of (key path, reason)
    """
    try:
        spec = load_sweep(table, base=data, where="sweep")
    except SweepError as exc:
        msg = str(exc)
        key, _, reason = msg.partition(": ")
        return [(key if key.startswith("sweep") else "sweep", reason or msg)]
    problems: list[tuple[str, str]] = []
    massless = [n for n, u in units.items() if u.elastic_ring and u.value("ring_inertia") is False]
    if massless and spec.point == "native":
        problems.append(
            (
                "sweep",
                f"ring_inertia = false ({', '.join(sorted(massless))}): the massless elastic ring is stiff "
                "by nature and the native engine integrates it by explicit RK4 steps; a sweep takes the ring "
                "with its mass (ring_inertia = true, the default)",
            )
        )
    if spec.point == "native":  # the coupled system has 16 states (24 with the series support)
        a = spec.analysis
        n = 24 if _series_support(data) else 16
        bad = [c for c in (a.observable, *a.poincare_coords) if c >= n]
        if bad:
            problems.append(
                ("sweep.analysis", f"state indices {bad}: the native system has {n} states (0..{n - 1})")
            )
    swept = [("sweep.parameter", spec.parameter, [float(v) for v in spec.values])]
    for k in {k for case in spec.cases for k in case if k != "label"}:
        swept.append((f"sweep.cases.{k}", k, [case[k] for case in spec.cases if k in case]))
    if spec.report is not None and spec.report.sensitivity:
        for k, vals in spec.report.sensitivity_variations.items():
            swept.append((f"sweep.report.sensitivity_variations.{k}", k, list(vals)))
    for key, dotted, values in swept:
        if "." not in dotted:
            continue  # a point-function parameter (stand-in models), not a unit parameter
        uname, pname = dotted.split(".", 1)
        targets = [units[uname]] if uname in units else [u for u in units.values() if u.builtin == uname]
        if not targets:
            if spec.point == "native":
                problems.append((key, f"unknown unit {uname!r} (units: {', '.join(units)})"))
            continue
        for unit in targets:
            problem = _value_problem(unit, pname, values, check_values=spec.point == "native")
            if problem:
                problems.append((key, problem))
                break
    return problems


def _value_problem(unit: UnitSpec, name: str, values: list[Any], check_values: bool) -> str | None:
    """Why a swept parameter key or one of its values is refused by a unit, or None."""
    if unit.interface is None:
        return None
    params = {v.name: v for v in unit.interface.variables.values() if v.causality == "parameter"}
    resolved = fmi_parameter_name(name, params)
    if resolved is None:
        return _unknown(name, list(params))
    if problem := sweep_problem(unit, resolved[0]):  # a unit's trained surrogate fits one value only
        return problem
    for value in values if check_values else ():
        try:
            target, si = parameter_value(params, name, value)
        except ValueError as exc:
            return f"value {value!r}: {exc}"
        problem = parameter_problem(unit.builtin, target, si)
        if problem:
            return f"value {value!r}: {problem}"
    return None


def _unknown(name: str, allowed: list[str]) -> str:
    import difflib

    close = difflib.get_close_matches(name, allowed, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return f"unknown key {name!r}{hint} (allowed: {', '.join(sorted(allowed))})"


def _parameter_variables(spec: UnitSpec) -> dict[str, Variable]:
    """A unit's parameter variables by name."""
    assert spec.interface is not None  # a validated scenario's units are described
    return {v.name: v for v in spec.interface.variables.values() if v.causality == "parameter"}
