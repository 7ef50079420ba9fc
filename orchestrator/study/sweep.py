"""Parameter sweeps with state continuation, on local processes or a Dask cluster, resumable.

:func:`run_sweep` runs (or resumes) every chain of a :class:`~gearcosim.study.spec.SweepSpec` into a
sweep folder (:mod:`gearcosim.study.storage`), then rebuilds the index and dataset and writes the
summary with its provenance; :func:`run_sensitivity` runs the sensitivity sweep of a study. Model
decisions: docs/analysis.md.

Each sweep folder is locked while a sweep runs in it (:func:`gearcosim.run.outdir.folder_lock`): a
second sweep on the same folder is refused at once instead of computing every point again. The
summary counts the failed points and their reasons (``failed``, ``failures``), so the command line
can say how many failed and why (docs/reliability.md).
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from collections.abc import Iterator, Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

from gearcosim.files import write_atomic
from gearcosim.native import CoupledSystem
from gearcosim.run.outdir import RunFolderError, describe_os_error, folder_lock
from gearcosim.run.provenance import environment, now
from gearcosim.study.executors import execute, make_executor
from gearcosim.study.fmu_check import fmu_check
from gearcosim.study.spec import NativeSetup, ReportSettings, SweepError, SweepSpec, format_value, load_sweep
from gearcosim.study.storage import check_folder, collect, contact_summary, failure_summary, write_index

__all__ = ["run_sensitivity", "run_sweep", "sensitivity_spec", "sweep_spec", "write_summary"]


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
        Show a progress bar over points (tqdm) on stderr.

    Returns
    -------
    dict
        The ``sweep.json`` summary: spec, chains with computed/skipped counts, wall time.
    """
    spec = _as_spec(scenario)
    out = Path(out_dir)
    with _locked(out, "sweep folder"):
        check_folder(spec, out)
        started, env = now(), environment()  # the revision that runs the points: taken before they run
        t0 = time.perf_counter()
        ex, shutdown, kind = make_executor(spec, executor)
        interrupted = True
        try:
            results = execute(spec, out, ex, kind, progress)
            interrupted = False
        finally:
            if interrupted:
                shutdown(True)
        try:
            wall = time.perf_counter() - t0
            summary = _summary(spec, results, kind, wall)
            _add_provenance(summary, scenario, out, env, started)
            write_index(spec, out)
            rows = collect(spec, out)
            summary["point_seconds_total"] = float(sum(r.get("seconds_point") or 0.0 for r in rows))
            summary["stored"] = len(rows)
            summary["failed"], summary["failures"] = failure_summary(rows)
            summary["contact"] = contact_summary(rows)
            if spec.fmu_check_points and spec.point == "native":
                summary["fmu_check"] = fmu_check(spec, out, spec.fmu_check_mesh_periods)
            write_summary(out, summary)
        finally:
            shutdown(False)
    return summary


@contextlib.contextmanager
def _locked(out: Path, what: str) -> Iterator[None]:
    """Hold the folder's lock (created with the folder); a :class:`SweepError` when another process
    holds it or the folder cannot be made."""
    lock = folder_lock(out, what)
    try:
        lock.__enter__()
        out.mkdir(parents=True, exist_ok=True)
    except RunFolderError as exc:
        raise SweepError(str(exc)) from None
    except OSError as exc:
        lock.__exit__(None, None, None)
        raise SweepError(describe_os_error(exc, f"cannot create the {what} {out}")) from None
    try:
        yield
    finally:
        lock.__exit__(None, None, None)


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
        "moved_aside": [m for r in results for m in r.get("moved_aside", [])],
        "wall_seconds": wall,
    }


def _add_provenance(
    summary: dict[str, Any], scenario: Any, out: Path, env: dict[str, Any], started: str
) -> None:
    """Add the scenario copy, versions, git revision, the damper units' surrogate files (when they name
    one) and the history of runs of this folder.

    A resumed sweep keeps the records of the earlier runs that computed its points, so the
    summary says which revisions produced the stored data and how long each run took. ``env``
    (:func:`gearcosim.run.provenance.environment`) and ``started`` are taken when the run starts: the code
    that computes the points is the code of that moment, whatever the work tree holds at the end.
    """
    previous: list[dict[str, Any]] = []
    old = out / "sweep.json"
    if old.exists():
        try:
            previous = list(json.loads(old.read_text()).get("runs", []))
        except (ValueError, OSError, AttributeError):  # damaged: kept aside, the history starts again
            previous = []
            os.replace(old, old.with_name("sweep.json.corrupt"))
    summary["environment"] = env
    units = getattr(scenario, "units", {})
    surrogates = {u: s.surrogate.manifest() for u, s in units.items() if getattr(s, "surrogate", None)}
    if surrogates:  # the trained surrogate files the damper units name (docs/surrogate.md)
        summary["surrogates"] = surrogates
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


def sensitivity_spec(spec: SweepSpec) -> SweepSpec:
    """The sensitivity sweep of a study: each variation alone on the baseline case, one up chain."""
    r = spec.report or ReportSettings()
    base_case = SweepSpec.case_parameters(spec.cases[r.sensitivity_case])
    cases = [{"label": f"baseline ({SweepSpec.case_label(spec.cases[r.sensitivity_case])})", **base_case}]
    for k, vals in r.sensitivity_variations.items():
        for val in vals:
            cases.append({"label": f"{k} = {format_value(val)}", **base_case, k: val})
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
    if isinstance(sw, Mapping) and hasattr(scenario, "units"):
        return sweep_spec(scenario)
    base = getattr(scenario, "data", None) or {}
    if isinstance(sw, Mapping):
        return load_sweep(sw, base=base)
    raise SweepError(f"run_sweep: cannot find a [sweep] in {type(scenario).__name__}")


def sweep_spec(scenario: Any) -> SweepSpec:
    """The :class:`SweepSpec` of a validated scenario with a ``[sweep]`` table.

    For the native point function the spec carries the scenario's validated units
    (:class:`~gearcosim.study.spec.NativeSetup`), so no point validates the scenario again.
    """
    native = None
    block = scenario.sweep
    if block.get("point", "native") == "native":
        try:
            wiring = CoupledSystem.wiring(scenario)
        except (ValueError, StopIteration) as exc:
            raise SweepError(
                f"sweep.point: the native point function needs the standard wiring ({exc})"
            ) from None
        native = NativeSetup.from_units(scenario.units, wiring)
    return load_sweep(block, base=scenario.data, native=native)


def write_summary(out: Path, summary: Mapping[str, Any]) -> Path:
    """Write ``sweep.json`` (the summary) into a sweep folder, atomically."""
    text = json.dumps(summary, indent=2)
    return write_atomic(out / "sweep.json", lambda p: p.write_text(text))


def run_sensitivity(
    spec: SweepSpec, out: str | os.PathLike, executor: Any = None, progress: bool = True
) -> Path | None:
    """Run (or resume) the sensitivity sweep of a study into ``out/sensitivity``.

    Returns the folder, or None when the study's ``[sweep.report]`` asks for no sensitivity.
    """
    r = spec.report
    if r is None or not (r.sensitivity and r.sensitivity_variations):
        return None
    sens_dir = Path(out) / "sensitivity"
    sspec = sensitivity_spec(spec)
    with _locked(sens_dir, "sweep folder"):
        check_folder(sspec, sens_dir)
        t0 = time.perf_counter()
        ex, shutdown, kind = make_executor(sspec, executor)
        interrupted = True
        try:
            res = execute(sspec, sens_dir, ex, kind, progress)
            interrupted = False
        finally:
            shutdown(interrupted)
        write_index(sspec, sens_dir)
        summary = _summary(sspec, res, kind, time.perf_counter() - t0)
        summary["failed"], summary["failures"] = failure_summary(collect(sspec, sens_dir))
        write_summary(sens_dir, summary)
    return sens_dir
