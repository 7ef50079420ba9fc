"""Parameter sweeps with state continuation, on local processes or a Dask cluster, resumable.

A sweep (DESIGN.md sections 7 and 8) walks a *continuation axis* (usually the speed) up and/or down for
every *case* (a point of the product grid over the other swept parameters). Each (case, direction) is
a **chain**: an independent task whose points run in order, each starting from the final state of the
previous one, so jumps and coexisting attractors show as differences between the up and down chains.

Storage and resume (model decisions; also in ``docs/analysis.md``):

- every finished point is written at once to ``points/<chain>/<index>.npz`` (written to a temporary
  name, then atomically renamed: a kill never leaves a half-written point); each chain also appends one
  JSON line per finished point to ``chains/<chain>.jsonl`` (a log only; the ``.npz`` files are the
  truth);
- on (re)start a chain skips the points whose file exists, takes the continuation state from the last
  finished point and computes the rest: an interrupted sweep loses nothing and recomputes nothing, and
  because every point function is deterministic the resumed result equals the uninterrupted one;
- at the end ``index.csv`` (one row per point) and ``sweep.nc`` (xarray/NetCDF, dims
  ``case, direction, value``) are rebuilt from the point files, and ``sweep.json`` records the spec,
  timings, computed/skipped counts and (if asked) the FMU cross-check.

Executors: ``"local"`` (default): a process pool of ``workers`` processes (2 by default);
``"serial"``: in this process (debugging); ``"dask"``: a ``dask.distributed.Client`` on the
``scheduler`` address; or any object with ``submit(fn, *args)`` returning futures with ``result()``
(a ``concurrent.futures.Executor`` or a ``distributed.Client``). The output folder must be visible to
every worker (a shared file system on a cluster).

Point functions have the signature ``point(spec: SweepSpec, case: dict, value: float, state, ) ->
dict`` where ``state`` is the continuation state (None for the first point of a chain) and the returned
dict holds ``y_final`` (the next point's state), array entries and scalar entries (stored as the
``scalars`` JSON of the ``.npz``). Built in: ``"native"`` (the coupled gear-damper system through
:mod:`gearcosim.native`) and ``"duffing"`` (a forced hardening Duffing oscillator, a cheap stand-in with
a known jump, used by tests and benchmarks). ``"module:function"`` names any other.
"""

from __future__ import annotations

import csv
import importlib
import itertools
import json
import math
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .measures import (
    LyapunovResult,
    classify,
    largest_lyapunov,
    period_k_test,
    rk4_orbit,
    zero_one_test,
)
from .spectra import order_spectrum, peak_to_peak, settling_check

__all__ = [
    "AnalysisSettings",
    "ReportSettings",
    "SweepError",
    "SweepSpec",
    "load_sweep",
    "run_sweep",
    "steady_point",
]


class SweepError(ValueError):
    """A sweep specification or a sweep folder that cannot be used; the message names the key."""


# ----------------------------------------------------------------------------------------------------
# specification
# ----------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AnalysisSettings:
    """Per-point analysis settings (``[sweep.analysis]``); periods are forcing (mesh) periods.

    Attributes
    ----------
    transient_periods : int
        Periods discarded before recording (>= 500 for the study, DESIGN.md section 8).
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

    def __post_init__(self) -> None:
        ints = {
            "transient_periods": 0,
            "max_transient_periods": 0,
            "record_periods": 2 * self.settle_block,
            "lyapunov_periods": 0,
            "steps_per_period": 4,
            "record_every": 1,
            "settle_block": 8,
            "k_max": 1,
            "orbit_periods": 1,
        }
        for key, lo in ints.items():
            v = getattr(self, key)
            if not isinstance(v, int) or v < lo:
                raise SweepError(f"sweep.analysis.{key} must be an integer >= {lo}, got {v!r}")
        if self.max_transient_periods < self.transient_periods:
            raise SweepError(
                "sweep.analysis.max_transient_periods must be >= transient_periods "
                f"({self.max_transient_periods} < {self.transient_periods})"
            )
        if self.steps_per_period % self.record_every:
            raise SweepError(
                f"sweep.analysis.record_every ({self.record_every}) must divide steps_per_period "
                f"({self.steps_per_period})"
            )
        if self.record_periods <= 2 * self.k_max:
            raise SweepError(f"sweep.analysis.record_periods must be > 2*k_max = {2 * self.k_max}")
        if not 0 < self.period_rel_tol < 1:
            raise SweepError(f"sweep.analysis.period_rel_tol must be in (0, 1), got {self.period_rel_tol}")
        if not self.max_order > 0:
            raise SweepError(f"sweep.analysis.max_order must be > 0, got {self.max_order}")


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
        return ",".join(f"{k}={_fmt(v)}" for k, v in case.items())

    @staticmethod
    def case_parameters(case: Mapping[str, Any]) -> dict[str, Any]:
        """The parameters a case sets (its ``label`` removed)."""
        return {k: v for k, v in case.items() if k != "label"}

    def chain_name(self, c: int, direction: str) -> str:
        """Folder name of a chain."""
        return f"{c:03d}_{direction}"


def _fmt(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


_SWEEP_KEYS = {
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
    block: Mapping[str, Any], base: Mapping[str, Any] | None = None, where: str = "sweep"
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
    """
    unknown = set(block) - _SWEEP_KEYS
    if unknown:
        raise SweepError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(_SWEEP_KEYS)}")
    if "parameter" not in block or not isinstance(block["parameter"], str) or not block["parameter"]:
        raise SweepError(f"{where}.parameter: required, a dotted parameter key such as 'gear.speed_rpm'")
    values = _values(block.get("values"), f"{where}.values")
    dirs = block.get("directions", ["up", "down"])
    if (
        not isinstance(dirs, list | tuple)
        or not dirs
        or any(d not in ("up", "down") for d in dirs)
        or len(set(dirs)) != len(dirs)
    ):
        raise SweepError(f"{where}.directions: a non-empty list of distinct 'up'/'down', got {dirs!r}")
    cases = _cases(block.get("cases", {}), block["parameter"], f"{where}.cases")
    point = block.get("point", "native")
    if not isinstance(point, str) or not (point in _BUILTIN_POINTS or ":" in point):
        raise SweepError(f"{where}.point: {point!r}; allowed: {sorted(_BUILTIN_POINTS)} or 'module:function'")
    an = block.get("analysis", {})
    if not isinstance(an, Mapping):
        raise SweepError(f"{where}.analysis: a table, got {type(an).__name__}")
    allowed = set(AnalysisSettings.__dataclass_fields__)
    bad = set(an) - allowed
    if bad:
        raise SweepError(f"{where}.analysis: unknown key(s) {sorted(bad)}; allowed: {sorted(allowed)}")
    an = dict(an)
    if "poincare_coords" in an:
        an["poincare_coords"] = tuple(an["poincare_coords"])
    try:
        analysis = AnalysisSettings(**an)
    except SweepError as exc:
        raise SweepError(f"{where}: {exc}") from None
    workers = block.get("workers", 2)
    if not isinstance(workers, int) or workers < 1:
        raise SweepError(f"{where}.workers: an integer >= 1, got {workers!r}")
    scheduler = block.get("scheduler", "")
    if not isinstance(scheduler, str):
        raise SweepError(f"{where}.scheduler: a string such as 'tcp://host:8786', got {scheduler!r}")
    fcp = block.get("fmu_check_points", 0)
    if not isinstance(fcp, int) or fcp < 0:
        raise SweepError(f"{where}.fmu_check_points: an integer >= 0, got {fcp!r}")
    report = _report(block.get("report"), len(cases), f"{where}.report")
    fcm = block.get("fmu_check_mesh_periods", 100)
    if not isinstance(fcm, int) or fcm < 2:
        raise SweepError(f"{where}.fmu_check_mesh_periods: an integer >= 2, got {fcm!r}")
    return SweepSpec(
        fmu_check_mesh_periods=fcm,
        report=report,
        parameter=block["parameter"],
        values=values,
        directions=tuple(dirs),
        cases=cases,
        point=point,
        analysis=analysis,
        workers=workers,
        scheduler=scheduler,
        fmu_check_points=fcp,
        base=dict(base or {}),
    )


def _report(r: Any, n_cases: int, where: str) -> ReportSettings | None:
    if r is None:
        return None
    if not isinstance(r, Mapping):
        raise SweepError(f"{where}: a table, got {type(r).__name__}")
    allowed = set(ReportSettings.__dataclass_fields__)
    bad = set(r) - allowed
    if bad:
        raise SweepError(f"{where}: unknown key(s) {sorted(bad)}; allowed: {sorted(allowed)}")
    kw: dict[str, Any] = {}
    for k in ("speeds", "sensitivity_values"):
        if k in r:
            v = r[k]
            if not isinstance(v, list | tuple) or not v or not all(isinstance(x, int | float) for x in v):
                raise SweepError(f"{where}.{k}: a non-empty list of numbers, got {v!r}")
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
        start, stop, step = (float(v[k]) for k in ("start", "stop", "step"))
        if not step > 0 or stop < start:
            raise SweepError(f"{where}: need step > 0 and stop >= start, got {start}, {stop}, {step}")
        n = math.floor((stop - start) / step + 1e-9) + 1
        vals = start + step * np.arange(n)
    elif isinstance(v, list | tuple) and v and all(isinstance(x, int | float) for x in v):
        vals = np.asarray(v, float)
    else:
        raise SweepError(f"{where}: required, a list of numbers or {{start, stop, step}}, got {v!r}")
    if vals.size > 1 and not np.all(np.diff(vals) > 0):
        raise SweepError(f"{where}: values must be strictly increasing")
    return tuple(float(x) for x in vals)


# ----------------------------------------------------------------------------------------------------
# the steady-response analysis of one point (shared by every point function)
# ----------------------------------------------------------------------------------------------------
class PointEngine:
    """What :func:`steady_point` needs from a model: advance by whole forcing periods, and Lyapunov.

    Subclasses set ``period`` (s) and implement :meth:`advance` and :meth:`lyapunov`.
    """

    period: float

    def advance(
        self, y0: np.ndarray, n_periods: int, steps_per_period: int, record_every: int, t0: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Integrate ``n_periods`` from ``y0`` at time ``t0`` (s; a whole number of periods, so at
        phase 0 of the section); returns (t, y every record_every steps including y0, Poincaré states
        once per period including y0).

        ``t0`` matters whenever the forcing has components that are not periodic in ``period`` (the
        gear pair's shaft-order unbalance beside the mesh period): restarting at 0 would jump their
        phase and start a new transient."""
        raise NotImplementedError

    def lyapunov(
        self, y0: np.ndarray, n_periods: int, steps_per_period: int, t0: float = 0.0
    ) -> LyapunovResult:
        """Largest exponent over ``n_periods`` from ``y0`` at time ``t0`` (1/s)."""
        raise NotImplementedError


def steady_point(engine: PointEngine, y0: np.ndarray, a: AnalysisSettings) -> dict[str, Any]:
    """Transient with settling check, recording, measures and classification of one operating point.

    Returns a dict with ``y_final`` (state after the recording, phase 0), arrays (``poincare``,
    ``orbit_t``, ``orbit``, ``orders``, ``spectrum``, ``lyap_running``) and ``scalars`` (JSON-able:
    label, period, lam_T, lam_err_T, K, ptp per Poincaré coordinate, settled, drifts, transient used,
    timings).
    """
    t_start = time.perf_counter()
    T, spp = engine.period, a.steps_per_period
    obs = a.observable
    # transient: at least transient_periods, then blocks until the Poincaré cloud settles. One
    # continuous trajectory: every call starts where (and when) the previous one ended.
    y = np.asarray(y0, float)
    if a.transient_periods:
        _, _, P = engine.advance(y, a.transient_periods, spp, spp, 0.0)
        y = P[-1]
    used = a.transient_periods
    t, Y, P = engine.advance(y, a.record_periods, spp, a.record_every, used * T)
    P = P[1:]  # the state after each recorded period
    per = spp // a.record_every  # time-series samples per period
    while True:
        scale = np.ptp(Y, axis=0)
        st = settling_check(P[:, obs], scale[obs], n_block=a.settle_block)
        if st.settled or used + a.settle_block > a.max_transient_periods:
            break
        # not settled: slide the window one block on (the transient grows by one block)
        _, Yb, Pb = engine.advance(P[-1], a.settle_block, spp, a.record_every, (used + a.record_periods) * T)
        Y = np.concatenate([Y[a.settle_block * per :], Yb[1:]])
        P = np.concatenate([P[a.settle_block :], Pb[1:]])
        used += a.settle_block
    t_sim = time.perf_counter() - t_start
    y_final = P[-1].copy()
    pk = period_k_test(P[:, obs], scale[obs], k_max=a.k_max, rel_tol=a.period_rel_tol)
    K = zero_one_test(P[:, obs], scale=scale[obs]).K
    if a.lyapunov_periods:
        ly = engine.lyapunov(y_final, a.lyapunov_periods, spp, (used + a.record_periods) * T)
        lam_T, err_T, running = ly.lam * T, ly.err * T, ly.running * T
    else:
        lam_T, err_T, running = float("nan"), float("nan"), np.zeros(0)
    cls = classify(pk, lam_T, err_T, K)
    orders, amp = order_spectrum(t, Y[:, obs], T)
    keep = orders <= a.max_order
    n_orb = a.orbit_periods * spp // a.record_every + 1
    coords = list(a.poincare_coords)
    scalars = {
        "label": cls.label,
        "family": cls.family,
        "period": cls.period,
        "lam_T": _f(lam_T),
        "lam_err_T": _f(err_T),
        "K": _f(K),
        "reason": cls.reason,
        "period_residual_min": _f(pk.residuals.min()),
        "ptp": [_f(peak_to_peak(Y[:, i])) for i in coords],
        "settled": st.settled,
        "drift_mean": st.drift_mean,
        "drift_spread": st.drift_spread,
        "transient_periods": used,
        "mesh_period": T,
        "seconds_simulation": time.perf_counter() - t_start if not a.lyapunov_periods else t_sim,
        "seconds_total": time.perf_counter() - t_start,
    }
    return {
        "y_final": y_final,
        "poincare": P[:, coords].astype(np.float64),
        "orbit_t": (t[-n_orb:] - t[-n_orb]).astype(np.float32),
        "orbit": Y[-n_orb:][:, coords].astype(np.float32),
        "orders": orders[keep].astype(np.float32),
        "spectrum": amp[keep].astype(np.float32),
        "lyap_running": np.asarray(running, np.float32),
        "scalars": scalars,
    }


def _f(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


# ----------------------------------------------------------------------------------------------------
# built-in point functions
# ----------------------------------------------------------------------------------------------------
def _duffing_rhs(t, y, p):  # x'' + d x' + a x + b x^3 = g cos(w t); p = (d, a, b, g, w, delay)
    return np.array([y[1], -p[0] * y[1] - p[1] * y[0] - p[2] * y[0] ** 3 + p[3] * np.cos(p[4] * t)])


def _duffing_jac(t, y, p):
    return np.array([[0.0, 1.0], [-p[1] - 3.0 * p[2] * y[0] ** 2, -p[0]]])


_duffing_jit: tuple[Callable, Callable] | None = None


def _duffing_kernels() -> tuple[Callable, Callable]:
    global _duffing_jit
    if _duffing_jit is None:
        import numba

        _duffing_jit = (numba.njit(_duffing_rhs), numba.njit(_duffing_jac))
    return _duffing_jit


class DuffingEngine(PointEngine):
    """Forced hardening Duffing oscillator ``x'' + d x' + a x + b x^3 = g cos(w t)``, the stand-in model.

    Defaults d = 0.1, a = 1, b = 0.3, g = 0.4 give a hysteresis band of the primary resonance for
    w in about (1.25, 1.6) rad/s: the up sweep stays on the large branch, the down sweep on the small
    one (a jump both ways).
    """

    def __init__(self, w: float, d: float = 0.1, a: float = 1.0, b: float = 0.3, g: float = 0.4):
        if not w > 0:
            raise SweepError(f"duffing: forcing frequency w must be > 0 rad/s, got {w}")
        self.p = np.array([d, a, b, g, w])
        self.period = 2 * np.pi / w
        self.rhs, self.jac = _duffing_kernels()

    def advance(self, y0, n_periods, steps_per_period, record_every, t0=0.0):
        dt = self.period / steps_per_period
        t, Y = rk4_orbit(self.rhs, y0, t0, dt, n_periods * steps_per_period, record_every, self.p)
        return t, Y, Y[:: steps_per_period // record_every]

    def lyapunov(self, y0, n_periods, steps_per_period, t0=0.0):
        dt = self.period / steps_per_period
        return largest_lyapunov(
            self.rhs, self.jac, y0, t0, dt, n_periods * steps_per_period, steps_per_period, self.p
        )


def duffing_point(spec: SweepSpec, case: Mapping[str, Any], value: float, state: np.ndarray | None):
    """Stand-in point function: the continuation parameter is the forcing frequency w (rad/s).

    Case keys ``d, a, b, g`` override the oscillator's coefficients; ``delay_s`` adds a sleep per point
    (tests of kill/resume and of parallel throughput use it to make points cost wall time).
    """
    kw = {k: float(case[k]) for k in ("d", "a", "b", "g") if k in case}
    eng = DuffingEngine(float(value), **kw)
    y0 = np.array([0.0, 0.0]) if state is None else np.asarray(state, float)
    out = steady_point(eng, y0, spec.analysis)
    if case.get("delay_s"):
        time.sleep(float(case["delay_s"]))
    return out


def native_point(spec: SweepSpec, case: Mapping[str, Any], value: float, state: np.ndarray | None):
    """The coupled gear-damper system through :mod:`gearcosim.native` (the default point function).

    The scenario (``spec.base``) is re-validated with the case's parameters and ``parameter = value``
    (``NativeEngine.for_sweep_point``); the first point of a chain starts from the static
    equilibrium, the others from the previous point's final state. The Lyapunov exponent is computed
    by :func:`gearcosim.native.coupled_lyapunov` (compiled when the dampers offer numba evaluators;
    the rigid rotation projected out).
    """
    from .native import NativeEngine

    eng = NativeEngine.for_sweep_point(spec.base, spec.parameter, SweepSpec.case_parameters(case), value)
    y0 = eng.system.equilibrium() if state is None else np.asarray(state, float)
    return steady_point(eng, y0, spec.analysis)


_BUILTIN_POINTS: dict[str, Callable] = {"native": native_point, "duffing": duffing_point}


def _resolve_point(name: str) -> Callable:
    if name in _BUILTIN_POINTS:
        return _BUILTIN_POINTS[name]
    mod, _, fn = name.partition(":")
    try:
        return getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError) as exc:
        raise SweepError(f"sweep.point: cannot import {name!r}: {exc}") from None


# ----------------------------------------------------------------------------------------------------
# storage
# ----------------------------------------------------------------------------------------------------
def _point_path(out: Path, chain: str, i: int) -> Path:
    return out / "points" / chain / f"{i:05d}.npz"


def _write_point(path: Path, res: Mapping[str, Any], meta: Mapping[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + f".tmp{os.getpid()}.npz")
    arrays = {k: np.asarray(v) for k, v in res.items() if k != "scalars"}
    scalars = dict(res.get("scalars", {}))
    scalars.update(meta)
    with open(tmp, "wb") as fh:
        np.savez(fh, scalars=np.array(json.dumps(scalars)), **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def read_point(path: Path) -> dict[str, Any]:
    """Load one stored point: arrays plus ``scalars`` (dict)."""
    with np.load(path) as z:
        out = {k: z[k] for k in z.files if k != "scalars"}
        out["scalars"] = json.loads(str(z["scalars"]))
    return out


# ----------------------------------------------------------------------------------------------------
# chains and executors
# ----------------------------------------------------------------------------------------------------
def run_chain(spec: SweepSpec, c: int, direction: str, out_dir: str) -> dict[str, Any]:
    """Run (or resume) one chain; returns counts and timings. Module-level so workers can import it."""
    out = Path(out_dir)
    chain = spec.chain_name(c, direction)
    case = spec.cases[c]
    point = _resolve_point(spec.point)
    for stale in (out / "points" / chain).glob("*.tmp*"):
        stale.unlink(missing_ok=True)
    log = out / "chains" / f"{chain}.jsonl"
    log.parent.mkdir(parents=True, exist_ok=True)
    state: np.ndarray | None = None
    computed = skipped = 0
    t0 = time.perf_counter()
    for i, value in spec.chain_values(direction):
        path = _point_path(out, chain, i)
        if path.exists():
            with np.load(path) as z:
                state = z["y_final"].copy()
            state = state if state.size else None  # after a failed point: restart from equilibrium
            skipped += 1
            continue
        tp = time.perf_counter()
        try:
            res = point(spec, case, value, state)
        except (SweepError, ImportError):
            raise  # a configuration problem: every point would fail the same way
        except Exception as exc:  # a physical failure (contact, divergence): stored, never silent
            res = _failed_point(exc)
        meta = {
            "case": c,
            "case_label": SweepSpec.case_label(case),
            "direction": direction,
            "index": i,
            "value": value,
            "seconds_point": time.perf_counter() - tp,
            "pid": os.getpid(),
        }
        _write_point(path, res, meta)
        state = np.asarray(res["y_final"], float)
        state = state if state.size else None
        computed += 1
        with open(log, "a") as fh:
            fh.write(json.dumps({**meta, "label": res["scalars"].get("label")}) + "\n")
    return {"chain": chain, "computed": computed, "skipped": skipped, "seconds": time.perf_counter() - t0}


def _failed_point(exc: BaseException) -> dict[str, Any]:
    """Record of a point whose simulation raised: label ``failed``, the message, no continuation state.

    The chain goes on from the static equilibrium at the next value (a contact or a divergence at one
    speed must not end the sweep); the report lists failed points.
    """
    return {
        "y_final": np.zeros(0),
        "scalars": {
            "label": "failed",
            "family": "failed",
            "period": None,
            "lam_T": None,
            "lam_err_T": None,
            "K": None,
            "reason": f"{type(exc).__name__}: {exc}",
            "ptp": None,
            "settled": False,
            "drift_mean": None,
            "drift_spread": None,
            "transient_periods": 0,
        },
    }


def _make_executor(spec: SweepSpec, executor: Any):
    """Return (submit-capable object, shutdown callable, kind)."""
    if executor is None:
        executor = "dask" if spec.scheduler else "local"
    if isinstance(executor, str):
        if executor == "serial":
            return None, lambda: None, "serial"
        if executor == "local":
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            pool = ProcessPoolExecutor(max_workers=spec.workers, mp_context=mp.get_context("fork"))
            return pool, lambda: pool.shutdown(wait=True), "local"
        if executor == "dask":
            if not spec.scheduler:
                raise SweepError("sweep.scheduler: the dask executor needs a scheduler address")
            from distributed import Client

            client = Client(spec.scheduler)
            return client, client.close, "dask"
        raise SweepError(f"executor: {executor!r}; allowed: 'local', 'serial', 'dask' or an executor object")
    if not hasattr(executor, "submit"):
        raise SweepError(f"executor: {type(executor).__name__} has no submit()")
    return executor, lambda: None, type(executor).__name__


def run_sweep(
    scenario: Any,
    out_dir: str | os.PathLike,
    executor: Any = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Run (or resume) a sweep; every finished point is on disk at once.

    Parameters
    ----------
    scenario : SweepSpec, mapping or scenario object
        A :class:`SweepSpec`; a mapping with a ``"sweep"`` table (the parsed TOML); or an object with a
        ``sweep`` attribute (a :class:`SweepSpec` or such a table) and a ``data``/``raw`` mapping.
    out_dir : path
        Sweep folder (created; reused on resume).
    executor : None, str or executor object
        None: ``"dask"`` if the spec has a scheduler address, else ``"local"`` (process pool of
        ``workers``). ``"serial"`` runs in-process. A ``concurrent.futures.Executor`` or
        ``distributed.Client`` is used as given (not closed).
    progress : bool
        Show a progress bar over chains (tqdm) on stderr.

    Returns
    -------
    dict
        The ``sweep.json`` summary: spec, chains with computed/skipped counts, wall time.
    """
    spec = _as_spec(scenario)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _check_folder(spec, out)
    from .results import environment, now

    started, env = now(), environment()  # the revision that runs the points: taken before they run
    t0 = time.perf_counter()
    ex, shutdown, kind = _make_executor(spec, executor)
    try:
        results = _execute(spec, out, ex, kind, progress)
        wall = time.perf_counter() - t0
        summary = _summary(spec, results, kind, wall)
        _add_provenance(summary, scenario, out, env, started)
        write_index(spec, out)
        rows = collect(spec, out)
        summary["point_seconds_total"] = float(sum(r.get("seconds_point") or 0.0 for r in rows))
        if spec.fmu_check_points and spec.point == "native":
            summary["fmu_check"] = _fmu_check(spec, out, spec.fmu_check_mesh_periods)
        (out / "sweep.json").write_text(json.dumps(summary, indent=2))
        if spec.report is not None:
            summary["report"] = str(_write_study_report(spec, out, ex, kind, progress, summary))
            summary["wall_seconds_with_report"] = time.perf_counter() - t0
            (out / "sweep.json").write_text(json.dumps(summary, indent=2))
    finally:
        shutdown()
    return summary


def _execute(spec: SweepSpec, out: Path, ex: Any, kind: str, progress: bool) -> list[dict[str, Any]]:
    """Run every chain (serially, or one task each on ``ex``); progress counts the stored points.

    Workers write each point file as it finishes, so the parent shows progress point by point by
    counting the point files (any executor: the folder is shared by design), not chain by chain.
    """
    chains = spec.chains()
    results: list[dict[str, Any]] = []
    total = len(chains) * len(spec.values)
    bar = _Progress(total, progress, _stored_points(out))
    try:
        if ex is None:
            for c, d in chains:
                results.append(run_chain(spec, c, d, str(out)))
                bar.set(_stored_points(out))
        else:
            pending = [ex.submit(run_chain, spec, c, d, str(out)) for c, d in chains]
            while pending:
                waiting = []
                for f in pending:
                    if f.done():
                        results.append(f.result())  # a chain's exception surfaces here
                    else:
                        waiting.append(f)
                pending = waiting
                bar.set(_stored_points(out))
                if pending:
                    time.sleep(PROGRESS_POLL_S)
    finally:
        bar.close()
    results.sort(key=lambda r: r["chain"])
    return results


#: Seconds between two looks at the point files while chains run (progress only).
PROGRESS_POLL_S = 0.5


def _stored_points(out: Path) -> int:
    """Finished point files in a sweep folder (temporary files of points being written excluded)."""
    return sum(1 for p in (out / "points").glob("*/*.npz") if p.stem.isdigit())


def _summary(spec: SweepSpec, results: list[dict[str, Any]], kind: str, wall: float) -> dict[str, Any]:
    return {
        "parameter": spec.parameter,
        "n_values": len(spec.values),
        "values": [spec.values[0], spec.values[-1]],
        "directions": list(spec.directions),
        "cases": [dict(cs) for cs in spec.cases],
        "point": spec.point,
        "analysis": asdict(spec.analysis),
        "executor": kind,
        "workers": spec.workers,
        "chains": results,
        "computed": sum(r["computed"] for r in results),
        "skipped": sum(r["skipped"] for r in results),
        "wall_seconds": wall,
    }


def _add_provenance(
    summary: dict[str, Any], scenario: Any, out: Path, env: dict[str, Any], started: str
) -> None:
    """Add the scenario copy, versions, git revision and the history of runs of this folder.

    A resumed sweep keeps the records of the earlier runs that computed its points, so the
    summary says which revisions produced the stored data and how long each run took. ``env``
    (:func:`gearcosim.results.environment`) and ``started`` are taken when the run starts: the code
    that computes the points is the code of that moment, whatever the work tree holds at the end.
    """
    from .results import now

    previous: list[dict[str, Any]] = []
    old = out / "sweep.json"
    if old.exists():
        try:
            previous = list(json.loads(old.read_text()).get("runs", []))
        except (ValueError, OSError):
            previous = []
    summary["environment"] = env
    text = getattr(scenario, "text", None)
    if isinstance(text, str):
        summary["scenario"] = {"path": str(getattr(scenario, "path", "")), "text": text}
    summary["runs"] = [
        *previous,
        {
            "started": started,
            "finished": now(),
            "computed": summary["computed"],
            "skipped": summary["skipped"],
            "wall_seconds": summary["wall_seconds"],
            "git": env.get("git"),
        },
    ]


FMU_CHECK_MESH_PERIODS = 100


def _fmu_check(spec: SweepSpec, out: Path, n_mesh_periods: int = FMU_CHECK_MESH_PERIODS) -> dict[str, Any]:
    """Re-run ``fmu_check_points`` points through the FMU co-simulation and record the agreement.

    Points are spread evenly over the first case's first chain. Each is run from the static
    equilibrium for ``n_mesh_periods`` by both the native engine (the sweep's settings) and the
    scenario's FMU co-simulation (backend ``fmu``, the scenario's master and ``[time]`` step), and
    pinion x is compared over the second half: peak-to-peak of each and the largest difference
    relative to the native peak-to-peak; and the largest difference over the first tenth of the run
    (relative to the same peak-to-peak), the co-simulation error before a chaotic motion could
    separate the two orbits. Co-simulation run folders go to ``fmu_check/<i>/``.
    """
    from .native import NativeEngine, simulate
    from .runner import run_scenario
    from .scenario import scenario_from_data

    t0 = time.perf_counter()
    idx = np.unique(np.linspace(0, len(spec.values) - 1, spec.fmu_check_points + 2).round().astype(int)[1:-1])
    case = SweepSpec.case_parameters(spec.cases[0])
    rows = []
    for j, i in enumerate(idx):
        value = spec.values[i]
        eng = NativeEngine.for_sweep_point(spec.base, spec.parameter, case, value)
        spp = spec.analysis.steps_per_period
        nat = simulate(eng.system, n_mesh_periods, spp, record_every=1)
        overrides = [f"{k}={v!r}" for k, v in case.items()] + [
            f"{spec.parameter}={float(value)!r}",
            f"time.n_mesh_periods={float(n_mesh_periods)!r}",
        ]
        sc = scenario_from_data(spec.base, overrides, backend="fmu")
        if "gear.x_p" not in sc.outputs:
            return {"status": "not run", "reason": "the scenario's outputs.variables must include gear.x_p"}
        res = run_scenario(sc, out / "fmu_check" / f"{j}", progress=False, figures=False)
        tf = res.arrays["t"]
        xf = res.arrays["values"][:, res.names.index("gear.x_p")]
        half = tf >= tf[-1] / 2
        xn = np.interp(tf[half], nat.t, nat.y[:, 0])
        ptp_n, ptp_f = float(np.ptp(xn)), float(np.ptp(xf[half]))
        early = tf <= tf[-1] / 10  # before a chaotic motion could separate the two orbits
        d_early = float(np.max(np.abs(xf[early] - np.interp(tf[early], nat.t, nat.y[:, 0]))))
        rows.append(
            {
                "case": SweepSpec.case_label(spec.cases[0]),
                "value": value,
                "status": res.status,
                "n_mesh_periods": n_mesh_periods,
                "ptp_native": ptp_n,
                "ptp_fmu": ptp_f,
                "ptp_rel_diff": abs(ptp_f - ptp_n) / ptp_n if ptp_n > 0 else None,
                "max_diff_rel_ptp": float(np.max(np.abs(xf[half] - xn)) / ptp_n) if ptp_n > 0 else None,
                "max_diff_rel_ptp_first_tenth": d_early / ptp_n if ptp_n > 0 else None,
            }
        )
    return {"status": "done", "points": rows, "seconds": time.perf_counter() - t0}


def sensitivity_spec(spec: SweepSpec) -> SweepSpec:
    """The sensitivity sweep of a study: each variation alone on the baseline case, one up chain."""
    r = spec.report or ReportSettings()
    base_case = SweepSpec.case_parameters(spec.cases[r.sensitivity_case])
    cases = [{"label": f"baseline ({SweepSpec.case_label(spec.cases[r.sensitivity_case])})", **base_case}]
    for k, vals in r.sensitivity_variations.items():
        for val in vals:
            cases.append({"label": f"{k} = {_fmt(val)}", **base_case, k: val})
    return SweepSpec(
        parameter=spec.parameter,
        values=tuple(sorted(r.sensitivity_values)),
        directions=("up",),
        cases=tuple(cases),
        point=spec.point,
        analysis=spec.analysis,
        workers=spec.workers,
        scheduler=spec.scheduler,
        base=spec.base,
    )


def _write_study_report(spec, out: Path, ex, kind, progress, summary) -> Path:
    from .report import write_report

    r = spec.report
    sens_dir = out / "sensitivity"
    if r.sensitivity and r.sensitivity_variations:
        sspec = sensitivity_spec(spec)
        sens_dir.mkdir(exist_ok=True)
        _check_folder(sspec, sens_dir)
        t0 = time.perf_counter()
        res = _execute(sspec, sens_dir, ex, kind, progress)
        write_index(sspec, sens_dir)
        (sens_dir / "sweep.json").write_text(
            json.dumps(_summary(sspec, res, kind, time.perf_counter() - t0), indent=2)
        )
    figs = None
    if r.figures:
        from .study_plots import study_figures

        figs = study_figures(out, out / "figures", values=r.speeds)
    return write_report(out, figures=figs, sensitivity_dir=sens_dir, wall_seconds=summary["wall_seconds"])


class _Progress:
    """A progress bar over points (tqdm on stderr) that is set to a count, or nothing."""

    def __init__(self, total: int, on: bool, initial: int = 0) -> None:
        self._bar = None
        if on:
            from tqdm import tqdm

            self._bar = tqdm(total=total, initial=initial, desc="sweep points", unit="pt")

    def set(self, n: int) -> None:
        if self._bar is not None and n != self._bar.n:
            self._bar.update(min(n, self._bar.total) - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _as_spec(scenario: Any) -> SweepSpec:
    if isinstance(scenario, SweepSpec):
        return scenario
    if isinstance(scenario, Mapping):
        if "sweep" not in scenario:
            raise SweepError("scenario has no [sweep] table")
        return load_sweep(scenario["sweep"], base=scenario)
    sw = getattr(scenario, "sweep", None)
    if isinstance(sw, SweepSpec):
        return sw
    base = getattr(scenario, "data", None) or getattr(scenario, "raw", None) or {}
    if isinstance(sw, Mapping):
        return load_sweep(sw, base=base)
    raise SweepError(f"run_sweep: cannot find a [sweep] in {type(scenario).__name__}")


#: ``[sweep]`` keys that say how a sweep runs or is reported, not what its points are: a stored folder
#: resumes under any value of them (a point's result does not depend on them).
_EXECUTION_KEYS = ("workers", "scheduler", "report", "fmu_check_points", "fmu_check_mesh_periods")


def _fingerprint(spec: SweepSpec) -> dict[str, Any]:
    """What decides the stored points: axis, values, cases, point function, analysis and the scenario
    without the sweep's execution and report settings (:data:`_EXECUTION_KEYS`)."""
    base = dict(spec.base)
    if isinstance(base.get("sweep"), Mapping):
        base["sweep"] = {k: v for k, v in base["sweep"].items() if k not in _EXECUTION_KEYS}
    return json.loads(
        json.dumps(
            {
                "parameter": spec.parameter,
                "values": list(spec.values),
                "cases": [dict(c) for c in spec.cases],
                "point": spec.point,
                "analysis": asdict(spec.analysis),
                "base": base,
            },
            default=str,
        )
    )


def _check_folder(spec: SweepSpec, out: Path) -> None:
    """Refuse to resume into a folder written by a different sweep (the stored points would mix)."""
    fp_path = out / "sweep_spec.json"
    fp = _fingerprint(spec)
    if fp_path.exists():
        old = json.loads(fp_path.read_text())
        sw = old.get("base", {}).get("sweep") if isinstance(old.get("base"), dict) else None
        if isinstance(sw, dict):  # folders written before the execution keys were left out
            old["base"]["sweep"] = {k: v for k, v in sw.items() if k not in _EXECUTION_KEYS}
        if old != fp:
            diff = sorted(k for k in fp if fp.get(k) != old.get(k))
            raise SweepError(
                f"{out}: holds a different sweep (differs in {diff}); use a new folder or delete it"
            )
    else:
        fp_path.write_text(json.dumps(fp, indent=2))


# ----------------------------------------------------------------------------------------------------
# index and combined dataset
# ----------------------------------------------------------------------------------------------------
def reclassify(s: dict[str, Any], a: AnalysisSettings) -> dict[str, Any]:
    """Class of a stored point recomputed from its stored measures with the current rules.

    The index, dataset and report always apply :func:`gearcosim.measures.classify` as it is now, so
    a rule refined after points were computed (thresholds, the forced-torus case) needs no
    recomputation; the stored ``label`` is kept as ``label_at_run``.
    """
    if s.get("label") == "failed" or s.get("period_residual_min") is None:
        return s
    from .measures import PeriodResult

    pk = PeriodResult(
        k=s.get("period"),
        residuals=np.full(a.k_max, float(s["period_residual_min"])),
        rel_tol=a.period_rel_tol,
    )
    nan = float("nan")
    lam = nan if s.get("lam_T") is None else s["lam_T"]
    err = nan if s.get("lam_err_T") is None else s["lam_err_T"]
    cls = classify(pk, lam, err, nan if s.get("K") is None else s["K"])
    return {**s, "label_at_run": s["label"], "label": cls.label, "family": cls.family, "reason": cls.reason}


def collect(spec: SweepSpec, out: Path) -> list[dict[str, Any]]:
    """Scalars of every stored point (sorted by case, direction, value)."""
    rows = []
    for c, d in spec.chains():
        for i, _v in enumerate(spec.values):
            p = _point_path(out, spec.chain_name(c, d), i)
            if p.exists():
                with np.load(p) as z:
                    s = reclassify(json.loads(str(z["scalars"])), spec.analysis)
                s["file"] = str(p.relative_to(out))
                rows.append(s)
    return rows


def write_index(spec: SweepSpec, out: Path) -> Path:
    """Rebuild ``index.csv`` and ``sweep.nc`` from the point files; returns the NetCDF path."""
    rows = collect(spec, out)
    cols = [
        "case",
        "case_label",
        "direction",
        "index",
        "value",
        "label",
        "family",
        "period",
        "lam_T",
        "lam_err_T",
        "K",
        "settled",
        "transient_periods",
        "ptp0",
        "seconds_point",
        "file",
        "reason",
    ]
    with open(out / "index.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({**r, "ptp0": r["ptp"][0] if r.get("ptp") else None})
    return write_dataset(spec, out)


def write_dataset(spec: SweepSpec, out: Path) -> Path:
    """Combined xarray dataset of the sweep (``sweep.nc``): scalars and Poincaré points of the observable."""
    import xarray as xr

    nc, nd, nv = len(spec.cases), len(spec.directions), len(spec.values)
    npc = spec.analysis.record_periods
    ncoord = len(spec.analysis.poincare_coords)
    shape = (nc, nd, nv)
    lam = np.full(shape, np.nan)
    err = np.full(shape, np.nan)
    K = np.full(shape, np.nan)
    ptp = np.full((*shape, ncoord), np.nan)
    settled = np.zeros(shape, bool)
    done = np.zeros(shape, bool)
    label = np.full(shape, "", dtype=object)
    pc = np.full((*shape, npc), np.nan, dtype=np.float32)
    obs_col = (
        spec.analysis.poincare_coords.index(spec.analysis.observable)
        if spec.analysis.observable in spec.analysis.poincare_coords
        else 0
    )
    for c in range(nc):
        for di, d in enumerate(spec.directions):
            for i in range(nv):
                p = _point_path(out, spec.chain_name(c, d), i)
                if not p.exists():
                    continue
                z = read_point(p)
                s = reclassify(z["scalars"], spec.analysis)
                done[c, di, i] = True
                label[c, di, i] = s["label"]
                lam[c, di, i] = np.nan if s["lam_T"] is None else s["lam_T"]
                err[c, di, i] = np.nan if s["lam_err_T"] is None else s["lam_err_T"]
                K[c, di, i] = np.nan if s["K"] is None else s["K"]
                settled[c, di, i] = s["settled"]
                if s.get("ptp") is None:  # a failed point
                    continue
                ptp[c, di, i] = s["ptp"]
                pts = z["poincare"][:, obs_col]
                pc[c, di, i, : min(npc, pts.size)] = pts[:npc]
    ds = xr.Dataset(
        {
            "label": (("case", "direction", "value"), label.astype(str)),
            "lam_T": (("case", "direction", "value"), lam, {"long_name": "largest Lyapunov exponent x T"}),
            "lam_err_T": (("case", "direction", "value"), err),
            "K": (("case", "direction", "value"), K, {"long_name": "0-1 test K"}),
            "ptp": (("case", "direction", "value", "coord"), ptp, {"long_name": "peak-to-peak"}),
            "settled": (("case", "direction", "value"), settled),
            "done": (("case", "direction", "value"), done),
            "poincare": (("case", "direction", "value", "n"), pc, {"long_name": "Poincaré observable"}),
        },
        coords={
            "case": [SweepSpec.case_label(cs) for cs in spec.cases],
            "direction": list(spec.directions),
            "value": np.asarray(spec.values),
            "coord": list(spec.analysis.poincare_coords),
        },
        attrs={"parameter": spec.parameter, "observable": spec.analysis.observable},
    )
    path = out / "sweep.nc"
    tmp = out / "sweep.nc.tmp"
    ds.to_netcdf(tmp, engine="h5netcdf")
    os.replace(tmp, path)
    return path
