"""Running a continuation into a folder: the start orbit, the segments, branch switching, resume.

:func:`run_continuation` takes a validated scenario with a ``[continuation]`` table;
:func:`continue_orbits` runs any :class:`~gearcosim.study.continuation.model.OrbitModel` (the tests
run the Duffing stand-in through it). Order of work (deterministic, so a resumed run rebuilds the
same queue): the start orbit; the period-k segments ``p<k>_up`` / ``p<k>_down`` from it; then, in
the order found, one segment per period-doubling whose doubled period is at most ``max_period``
(``p<2k>_from_bif<i>``, ``i`` the bifurcation's number in that order).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.native import CoupledSystem
from gearcosim.run.outdir import RunFolderError, folder_lock
from gearcosim.run.provenance import environment, now
from gearcosim.status import short
from gearcosim.study.continuation.arclength import BranchPoint, Continuation, StepSettings
from gearcosim.study.continuation.bifurcations import Bifurcation, detect, refine, switch_at_period_doubling
from gearcosim.study.continuation.model import GearOrbitModel, OrbitModel
from gearcosim.study.continuation.shooting import ConvergenceError, Evaluation, Shooting
from gearcosim.study.continuation.spec import ContinuationError, ContinuationSpec, load_continuation
from gearcosim.study.continuation.storage import (
    append_record,
    check_folder,
    check_folder_kind,
    fingerprint,
    load_segments,
    read_json,
    segment_path,
    write_branch,
    write_json,
)
from gearcosim.study.spec import NativeSetup, SweepError

__all__ = ["UNBALANCE_DECISION", "continue_orbits", "gear_model", "run_continuation"]

#: Recorded in ``branch.json``: how the shaft-order unbalance is treated (docs/analysis.md).
UNBALANCE_DECISION = (
    "mesh-periodic backbone: the orbits are continued with the mass eccentricity off (e_p = e_g = 0), "
    "so the forcing is periodic in the mesh period; with it on, the exact period is lcm(z_p, z_g) mesh "
    "periods (2491 for 47/53) and the unbalance's effect is measured against brute-force points "
    "(docs/analysis.md, 'Continuation')"
)


def gear_model(scenario: Any, spec: ContinuationSpec) -> GearOrbitModel:
    """The :class:`GearOrbitModel` of a validated scenario for its ``[continuation]`` spec."""
    try:
        wiring = CoupledSystem.wiring(scenario)
    except (ValueError, StopIteration) as exc:
        raise ContinuationError(f"continuation: needs the native wiring ({exc})") from None
    setup = NativeSetup.from_units(scenario.units, wiring)
    lo, hi = spec.range
    ref = 0.5 * (lo + hi) if spec.parameter.endswith("speed_rpm") else None
    try:
        return GearOrbitModel(
            setup,
            spec.parameter,
            steps_per_period=spec.steps_per_period,
            observable=spec.observable,
            state_scale=spec.state_scale_um * 1e-6,
            reference_value=ref,
            parameter_range=spec.range,
        )
    except SweepError as exc:
        raise ContinuationError(str(exc)) from None


def run_continuation(scenario: Any, out_dir: str | Path, progress: bool = True) -> dict[str, Any]:
    """Run (or resume) the ``[continuation]`` of a validated scenario into ``out_dir``.

    Returns
    -------
    dict
        The ``branch.json`` content.
    """
    table = scenario.data.get("continuation")
    if table is None:
        raise ContinuationError(
            f"{scenario.path}: no [continuation] table (docs/analysis.md, 'Continuation')"
        )
    spec = load_continuation(table)
    model = gear_model(scenario, spec)
    info = {"name": scenario.name, "path": str(scenario.path), "text": scenario.text}
    return continue_orbits(model, spec, out_dir, base=scenario.data, scenario_info=info, progress=progress)


class _Progress:
    """One line per segment on stderr (tqdm), bifurcations printed as they are found."""

    def __init__(self, enabled: bool, lo: float, hi: float, quantity: Callable[[float], str] = short) -> None:
        self.enabled, self.lo, self.hi, self.quantity = enabled, lo, hi, quantity
        self.bar: Any = None

    def open(self, name: str) -> None:
        if not self.enabled:
            return
        from tqdm import tqdm

        self.bar = tqdm(desc=name, unit=" points", file=sys.stderr, leave=True, dynamic_ncols=True)

    def point(self, pt: BranchPoint) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(
                f"value {self.quantity(pt.mu)}, {'stable' if pt.stable else 'unstable'}, max|mu| "
                f"{np.max(np.abs(pt.multipliers)):.4f}",
                refresh=False,
            )
            self.bar.update(1)

    def note(self, text: str) -> None:
        if self.enabled:
            from tqdm import tqdm

            tqdm.write(text, file=sys.stderr)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def continue_orbits(
    model: OrbitModel,
    spec: ContinuationSpec,
    out_dir: str | Path,
    *,
    base: Mapping[str, Any] | None = None,
    scenario_info: Mapping[str, Any] | None = None,
    progress: bool = True,
    on_point: Callable[[str, BranchPoint], None] | None = None,
) -> dict[str, Any]:
    """Continue the period-k orbits of ``model`` over ``spec.range`` into ``out_dir`` (resumable).

    Parameters
    ----------
    model : OrbitModel
    spec : ContinuationSpec
    out_dir : path
        The continuation folder (created; reused on resume). It is locked while the continuation
        runs (the folder lock of runs and sweeps, ``PARENT/.NAME.lock``): a second continuation on it
        is refused at once (:class:`ContinuationError` naming the holder's pid), as is a folder
        that holds a run, a sweep or anything else but a continuation.
    base : mapping, optional
        The scenario data (fingerprint).
    scenario_info : mapping, optional
        Name, path and text of the scenario (recorded in ``branch.json``).
    progress : bool
        Progress on stderr.
    on_point : callable, optional
        ``on_point(segment, point)`` after each stored point (tests interrupt a run through it).

    Returns
    -------
    dict
        The ``branch.json`` content.
    """
    out = Path(out_dir)
    lock = folder_lock(out, "continuation folder")
    try:
        lock.__enter__()
    except RunFolderError as exc:
        raise ContinuationError(str(exc)) from None
    try:
        return _continue_orbits(
            model, spec, out, base=base, scenario_info=scenario_info, progress=progress, on_point=on_point
        )
    finally:
        lock.__exit__(None, None, None)


def _continue_orbits(
    model: OrbitModel,
    spec: ContinuationSpec,
    out: Path,
    *,
    base: Mapping[str, Any] | None,
    scenario_info: Mapping[str, Any] | None,
    progress: bool,
    on_point: Callable[[str, BranchPoint], None] | None,
) -> dict[str, Any]:
    """:func:`continue_orbits` holding the folder's lock."""
    check_folder_kind(out)
    out.mkdir(parents=True, exist_ok=True)
    check_folder(out, fingerprint(spec, base, model.describe()))
    started, env, t0 = now(), environment(), time.perf_counter()
    lo, hi = spec.range
    settings = _step_settings(spec)
    h_mu = 1e-6 * spec.max_step
    bar = _Progress(progress, lo, hi, spec.quantity)
    start = read_json(out / "start.json")
    if start is None:
        start = _start_orbit(model, spec, out, settings, bar, h_mu)
    z_ref = np.asarray(start["z_ref"], float)
    first = BranchPoint.from_json(start["point"])
    shooting = Shooting(model, spec.period, z_ref, h_mu)
    stored = load_segments(out)
    job = _Job(spec, out, bar, first, [], on_point)
    computed = _run_queue(job, shooting, settings, stored)
    wall = time.perf_counter() - t0
    summary = _summary(
        out, spec, model, scenario_info=scenario_info, started=started, env=env, wall=wall, computed=computed
    )
    write_branch(out, summary, job.segments)
    return read_json(out / "branch.json") or {}


def _step_settings(spec: ContinuationSpec) -> StepSettings:
    """The arclength steps of ``spec`` (in units of ``max_step``)."""
    return StepSettings(
        tol=spec.tolerance,
        max_iterations=spec.max_iterations,
        ds0=spec.step / spec.max_step,
        ds_min=spec.min_step / spec.max_step,
        ds_max=1.0,
        max_angle=math.radians(spec.max_angle_deg),
        mu_scale=spec.max_step,
    )


def _start_orbit(
    model: OrbitModel, spec: ContinuationSpec, out: Path, settings: StepSettings, bar: _Progress, h_mu: float
) -> dict[str, Any]:
    """Find the start orbit (a transient, then Newton; ``h_mu``: the shooting's parameter step) and
    write it to ``start.json``: its content."""
    at = spec.quantity(spec.start)
    bar.note(f"start: {spec.transient_periods} periods of transient at {at}, then Newton")
    y = model.advance(model.start_state(spec.start), spec.start, spec.transient_periods)
    z_ref = y / np.asarray(model.scales)
    cont = Continuation(Shooting(model, spec.period, z_ref, h_mu), settings)
    try:
        first, _ = cont.start(z_ref, spec.start, +1.0)
    except (ConvergenceError, np.linalg.LinAlgError) as exc:
        raise ContinuationError(
            f"continuation.start = {at}: {exc}. The motion there may not be "
            f"period-{spec.period} (see a brute-force point); choose another start or period, or raise "
            "transient_periods"
        ) from None
    start = {"z_ref": [float(x) for x in z_ref], "point": first.to_json()}
    write_json(out / "start.json", start)
    return start


@dataclass
class _Job:
    """What the segments of one continuation share (:func:`_run_segment`).

    Attributes
    ----------
    spec : ContinuationSpec
    out : Path
        The continuation folder.
    bar : _Progress
    first : BranchPoint
        The start orbit.
    segments : list of dict
        The segments so far, in the order of the queue.
    on_point : callable or None
        As for :func:`continue_orbits`.
    """

    spec: ContinuationSpec
    out: Path
    bar: _Progress
    first: BranchPoint
    segments: list[dict[str, Any]]
    on_point: Callable[[str, BranchPoint], None] | None


def _run_queue(
    job: _Job, shooting: Shooting, settings: StepSettings, stored: Mapping[str, dict[str, Any]]
) -> int:
    """Run the segments (those ``stored`` in the folder as they are, resumed if not done) in their
    order, each period-doubling found queueing its doubled period's; returns the points computed."""
    spec = job.spec
    queue: list[dict[str, Any]] = [
        {"name": f"p{spec.period}_{d}", "period": spec.period, "origin": "start", "direction": d}
        for d in spec.directions
    ]
    n_bif = computed = 0
    i = 0
    while i < len(queue):
        q = queue[i]
        i += 1
        seg = stored.get(q["name"]) or {**q, "status": "running", "points": [], "bifurcations": []}
        cont = Continuation(shooting.with_period(seg["period"]), settings)
        if seg["status"] != "done":
            job.bar.open(seg["name"])
            try:
                computed += _run_segment(job, cont, seg, q)
            finally:
                job.bar.close()
        job.segments.append(seg)
        for j, b in enumerate(seg["bifurcations"]):
            if b["type"] == "period-doubling" and 2 * seg["period"] <= spec.max_period:
                queue.append(
                    {
                        "name": f"p{2 * seg['period']}_from_bif{n_bif + j}",
                        "period": 2 * seg["period"],
                        "origin": {"segment": seg["name"], "bifurcation": j},
                        "direction": None,
                    }
                )
        n_bif += len(seg["bifurcations"])
    return computed


def _summary(
    out: Path,
    spec: ContinuationSpec,
    model: OrbitModel,
    *,
    scenario_info: Mapping[str, Any] | None,
    started: str,
    env: dict[str, Any],
    wall: float,
    computed: int,
) -> dict[str, Any]:
    """The summary of ``branch.json``: this run (``wall`` s, ``computed`` points) after the earlier
    ones recorded there."""
    lo, hi = spec.range
    old = read_json(out / "branch.json") or {}
    summary: dict[str, Any] = {
        "scenario": dict(scenario_info or {}),
        "parameter": spec.parameter,
        "range": [lo, hi],
        "period": spec.period,
        "observable": spec.observable,
        "spec": spec.to_json(),
        "model": model.describe(),
        "unbalance": UNBALANCE_DECISION,
        "wall_seconds": wall,
        "environment": env,
        "runs": [
            *old.get("runs", []),
            {
                "started": started,
                "finished": now(),
                "points_computed": computed,
                "wall_seconds": wall,
                "git": env.get("git"),
            },
        ],
    }
    summary["compute_seconds"] = float(
        sum(r.get("wall_seconds") or 0.0 for r in summary["runs"] if r.get("points_computed"))
    )
    return summary


def _parent_bifurcation(segments: list[dict[str, Any]], origin: Mapping[str, Any]) -> Bifurcation:
    parent = next(s for s in segments if s["name"] == origin["segment"])
    return Bifurcation.from_json(parent["bifurcations"][origin["bifurcation"]])


def _visited(
    segments: list[dict[str, Any]], period: int, bif: Bifurcation, spec: ContinuationSpec
) -> str | None:
    """The segment of this period that already ended at (or passed) the period-doubling ``bif``: a
    period-2k branch often joins two period-doublings of the period-k branch."""
    z, mu = bif.point.z, bif.point.mu
    for s in segments:
        if s["period"] != period:
            continue
        for p in s["points"]:
            near = abs(p["value"] - mu) <= 0.05 * spec.max_step
            if near and float(np.max(np.abs(np.asarray(p["z"]) - z))) <= 2.0 * spec.switch_offset:
                return s["name"]
    return None


def _run_segment(job: _Job, cont: Continuation, seg: dict[str, Any], q: Mapping[str, Any]) -> int:
    """Run (or resume) one segment ``seg`` (queued as ``q``), a log line per accepted point; returns
    the points computed."""
    spec = job.spec
    path = segment_path(job.out, seg["name"])
    computed = 0
    if not seg["points"]:
        path.unlink(missing_ok=True)
        append_record(path, {"header": {k: q[k] for k in ("name", "period", "origin", "direction")}})
        pt = _first_point(job, cont, seg, q)
        if isinstance(pt, str):
            return _done(seg, path, pt, computed)
        seg["points"].append(pt.to_json())
        seg["next_ds"] = cont.s.ds0
        append_record(path, {"point": seg["points"][-1], "next_ds": seg["next_ds"]})
    pts = seg["points"]
    while True:
        a = BranchPoint.from_json(pts[-1])
        stepped = _next_point(cont, a, seg, spec)
        if isinstance(stepped, str):
            return _done(seg, path, stepped, computed)
        b, ev, next_ds = stepped
        found = _bifurcations(cont, a, b, seg, len(pts) - 1, job)
        pts.append(b.to_json())
        seg["bifurcations"].extend(found)
        seg["next_ds"] = next_ds
        computed += 1
        append_record(path, {"point": pts[-1], "next_ds": next_ds, "bifurcations": found})
        job.bar.point(b)
        if job.on_point is not None:
            job.on_point(seg["name"], b)
        if q["origin"] != "start":
            dist = cont.shooting.period_distance(ev, seg["period"] // 2)
            if dist < 0.25 * spec.switch_offset or dist < 1e3 * spec.tolerance:
                reason = f"rejoined the period-{seg['period'] // 2} branch at {spec.quantity(b.mu)}"
                return _done(seg, path, reason, computed)


def _done(seg: dict[str, Any], path: Path, reason: str, computed: int) -> int:
    """End the segment ``seg`` (stored in ``path``) for ``reason``; returns ``computed``."""
    seg.update(status="done", stop_reason=reason)
    append_record(path, {"done": reason})
    return computed


def _first_point(
    job: _Job, cont: Continuation, seg: dict[str, Any], q: Mapping[str, Any]
) -> BranchPoint | str:
    """The first point of a new segment: the start orbit, or the switch at the period-doubling it comes
    from; the reason the segment ends at once (a string) when there is none to follow."""
    spec = job.spec
    if q["origin"] == "start":
        pt = BranchPoint.from_json(job.first.to_json())
        if q["direction"] == "down":
            pt.tau = -pt.tau
        return pt
    bif = _parent_bifurcation(job.segments, q["origin"])
    twin = _visited(job.segments, seg["period"], bif, spec)
    if twin is not None:
        return f"the period-{seg['period']} branch from this period-doubling was followed by {twin}"
    parent = cont.with_shooting(cont.shooting.with_period(seg["period"] // 2))
    switched = switch_at_period_doubling(parent, bif, spec.switch_offset)
    if switched is None:
        return (
            f"no period-{seg['period']} orbit found next to the period-doubling at "
            f"{spec.quantity(bif.point.mu)}"
        )
    job.bar.note(
        f"{seg['name']}: period-{seg['period']} branch from the period-doubling at "
        f"{spec.quantity(bif.point.mu)}"
    )
    return switched[1]


def _next_point(
    cont: Continuation, a: BranchPoint, seg: dict[str, Any], spec: ContinuationSpec
) -> tuple[BranchPoint, Evaluation, float] | str:
    """The point after ``a`` (the last of ``seg``) at most its ``next_ds`` along the branch (or at
    the range end, where the step would pass it), its evaluation and the next step; the reason the
    segment ends (a string) instead when it does."""
    lo, hi = spec.range
    mu_scale = cont.s.mu_scale
    if len(seg["points"]) >= spec.max_points:
        return f"max_points = {spec.max_points} reached"
    if (a.mu >= hi and a.tau[-1] > 0) or (a.mu <= lo and a.tau[-1] < 0) or not lo <= a.mu <= hi:
        return f"reached the range end {spec.quantity(a.mu)}"
    ds = float(seg["next_ds"])
    mu_pred = a.mu + ds * a.tau[-1] * mu_scale
    if mu_pred > hi or mu_pred < lo:
        bound = hi if mu_pred > hi else lo
        s_b = (bound - a.mu) / (a.tau[-1] * mu_scale)
        X0 = a.X(mu_scale)
        res = cont.at_value(X0 + s_b * a.tau, bound, a.tau)
        if res is None:
            return f"no orbit found at the range end {spec.quantity(bound)}"
        b, ev = res
        b.ds = float(a.tau @ (b.X(mu_scale) - X0))
        return b, ev, ds
    stepped = cont.step(a, ds)
    if stepped is None:
        return (
            f"step below min_step = {spec.quantity(spec.min_step)} at {spec.quantity(a.mu)} (the "
            "corrector fails or the branch turns too sharply)"
        )
    return stepped


def _bifurcations(
    cont: Continuation, a: BranchPoint, b: BranchPoint, seg: dict[str, Any], index: int, job: _Job
) -> list[dict[str, Any]]:
    """The bifurcations between the points ``a`` (number ``index`` of ``seg``) and ``b``, refined,
    in their order along the branch (each noted on the progress line)."""
    spec = job.spec
    found = []
    for kind in detect(a, b):
        refined = refine(cont, a, b, kind, index)
        if refined is not None:
            found.append(
                {
                    **refined.to_json(seg["name"], seg["period"]),
                    "stable_before": a.stable,
                    "stable_after": b.stable,
                }
            )
            mu_c = refined.crossing
            job.bar.note(
                f"{seg['name']}: {kind} at {spec.quantity(refined.point.mu)} "
                f"(multiplier {mu_c.real:+.4f}{mu_c.imag:+.4f}i"
                f"{'' if refined.smooth else ', jumps across the unit circle'})"
            )
    found.sort(key=lambda d: d["point"]["ds"])
    return found
