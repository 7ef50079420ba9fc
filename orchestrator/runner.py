"""Run one validated scenario into a run folder (the job behind ``gearcosim run``).

Backends: ``fmu`` (every unit an FMU driven through fmpy), ``inprocess`` (built-in units as their
slave classes in this process; user FMUs still through fmpy), ``native`` (the monolithic compiled
engine, :mod:`gearcosim.native`). The first two run the same master (:mod:`gearcosim.master`).

The run folder is written as described in :mod:`gearcosim.results`: a manifest at the start (status
``running``), checkpoints while running, and final files. A non-converged step under policy
``error`` ends the run with status ``failed``, the data up to the last accepted step written, and the
message (time, residual) in the manifest and on stderr.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.master import Master, NonConvergenceError, StepStats
from gearcosim.results import (
    RunFolder,
    RunInterrupted,
    environment,
    interruptible,
    now,
    units_from_description,
)
from gearcosim.scenario import Scenario, load_slave_class
from gearcosim.units import FmuUnit, InProcessUnit, Unit, UnitError

__all__ = ["RunOutcome", "build_units", "run_scenario"]


@dataclass
class RunOutcome:
    """What a run produced."""

    folder: Path
    status: str
    message: str | None
    arrays: dict[str, np.ndarray]
    names: list[str]


def build_units(scenario: Scenario, backend: str | None = None) -> list[Unit]:
    """Instantiate the units of a scenario in master order for the ``fmu`` or ``inprocess`` backend."""
    backend = backend or scenario.backend
    units: list[Unit] = []
    for name in scenario.order:
        spec = scenario.units[name]
        if spec.builtin is not None and backend == "inprocess":
            units.append(InProcessUnit(name, load_slave_class(spec.builtin), memoryless=spec.memoryless))
        else:
            path = spec.path
            if path is None:  # validated for another backend: build the built-in FMU now
                from gearcosim.scenario import builtin_fmu_path

                path = builtin_fmu_path(spec.builtin)
            units.append(FmuUnit(name, path, memoryless=spec.memoryless))
    return units


def _var_info(scenario: Scenario) -> dict[str, tuple[str, str]]:
    info = {}
    for n in scenario.outputs:
        u, v = n.split(".", 1)
        var = scenario.units[u].interface.variables[v]
        info[n] = (units_from_description(var.description), var.description)
    return info


def run_scenario(
    scenario: Scenario,
    out_dir: str | Path,
    progress: bool = True,
    checkpoint_seconds: float = 10.0,
    figures: bool | None = None,
) -> RunOutcome:
    """Run a scenario and write its run folder.

    Parameters
    ----------
    scenario : Scenario
        Validated (:func:`gearcosim.scenario.load_scenario`).
    out_dir : path-like
        The run folder.
    progress : bool
        Show a tqdm progress bar (simulated time; iterations per step).
    checkpoint_seconds : float
        Wall-clock interval between checkpoints of the data computed so far.
    figures : bool, optional
        Override ``outputs.figures``.

    Returns
    -------
    RunOutcome
        ``status`` is ``complete``, ``failed`` (non-convergence or a unit error) or ``interrupted``.
        An interruption is re-raised after the files are written only by the CLI (exit code 130).
    """
    folder = RunFolder(out_dir)
    env = environment()
    folder.write_manifest(
        gearcosim_manifest=1,
        status="running",
        interrupted=False,
        error=None,
        started=now(),
        scenario={
            "file": str(scenario.path),
            "name": scenario.name,
            "description": scenario.description,
            "backend": scenario.backend,
            "overrides": scenario.overrides,
            "text": scenario.text,
            "resolved": scenario.data,
        },
        time={
            "start": scenario.start,
            "stop": scenario.stop,
            "step": scenario.step,
            "n_steps": scenario.n_steps,
            "mesh_period": scenario.mesh_period,
        },
        **env,
        seeds=None,
        note="deterministic: no random numbers are drawn in a run",
    )
    if scenario.backend == "native":
        from gearcosim.native import run_native_scenario

        return run_native_scenario(scenario, folder, progress=progress, figures=figures)
    tic = _time.perf_counter()
    units = build_units(scenario)
    master = Master(
        units, scenario.connections, scenario.master, scenario.fixed_inputs(), record=scenario.outputs
    )
    status, message = "complete", None
    info = _var_info(scenario)
    attrs = {
        "scenario": scenario.name,
        "backend": scenario.backend,
        "mesh_period": scenario.mesh_period,
        "master_mode": scenario.master.mode,
        "step": scenario.step,
    }
    t_setup = t_sim = 0.0
    bar = None
    last_checkpoint = _time.perf_counter()

    def write(final: bool) -> list[str]:
        arr = master.recording.as_arrays()
        files = folder.write_timeseries(
            master.recording.names, arr["t"], arr["values"], arr, info, attrs, csv=scenario.csv
        )
        return files

    try:
        with interruptible() as stop:
            try:
                master.initialize(
                    scenario.start, scenario.stop, {n: s.fmi_parameters for n, s in scenario.units.items()}
                )
                t_setup = _time.perf_counter() - tic
                if progress:
                    from tqdm import tqdm

                    bar = tqdm(total=scenario.n_steps, unit="step", desc=scenario.name, mininterval=0.5)

                def callback(t: float, stats: StepStats) -> None:
                    nonlocal last_checkpoint
                    if stop:
                        raise RunInterrupted(f"signal {stop.signal}")
                    if bar is not None:
                        bar.update(1)
                        bar.set_postfix_str(f"t = {t:.5g} s, {stats.iterations} it/step", refresh=False)
                    if _time.perf_counter() - last_checkpoint > checkpoint_seconds:
                        write(final=False)
                        folder.write_manifest(checkpoint={"t": t, "steps": len(master.recording.step_t)})
                        last_checkpoint = _time.perf_counter()

                t0 = _time.perf_counter()
                try:
                    master.run(scenario.stop, scenario.step, scenario.record_every, callback)
                finally:
                    t_sim = _time.perf_counter() - t0
            except NonConvergenceError as exc:
                status, message = "failed", str(exc)
            except UnitError as exc:
                status, message = "failed", f"t = {master.t:.9g} s: {exc}"
    except KeyboardInterrupt as exc:
        status, message = "interrupted", f"interrupted ({exc or 'Ctrl-C'}) at t = {master.t:.9g} s"
    finally:
        if bar is not None:
            bar.close()
        master.terminate()
    return _finish(folder, scenario, master, status, message, write, t_setup, t_sim, figures)


def _finish(
    folder: RunFolder,
    scenario: Scenario,
    master: Master,
    status: str,
    message: str | None,
    write: Any,
    t_setup: float,
    t_sim: float,
    figures: bool | None,
) -> RunOutcome:
    tic = _time.perf_counter()
    files = write(final=True)
    stats = master.recording.statistics()
    n = max(stats.get("steps", 0), 1)
    want_figures = scenario.figures if figures is None else figures
    if want_figures and status != "interrupted" and len(master.recording.t) > 2:
        from gearcosim.plots import plot_run

        files += plot_run(folder.path)
    folder.write_manifest(
        status=status,
        interrupted=status == "interrupted",
        error=message,
        finished=now(),
        completed={"steps": stats.get("steps", 0), "t_reached": master.t},
        convergence=stats,
        files=files,
        timings={
            "setup_s": t_setup,
            "simulate_s": t_sim,
            "per_step_ms": 1e3 * t_sim / n,
            "write_s": _time.perf_counter() - tic,
            "in_units_s": dict(master.time_in_units),
        },
    )
    return RunOutcome(folder.path, status, message, master.recording.as_arrays(), master.recording.names)
