"""Run one validated scenario into a run folder (the job behind ``gearcosim run``), for every backend.

Backends (:mod:`gearcosim.run.backends`): ``fmu`` (every unit an FMU driven through fmpy),
``inprocess`` (built-in units as their slave classes in this process; user FMUs still through
fmpy), ``native`` (the monolithic compiled engine). One lifecycle for all three:

1. the folder is claimed (:func:`gearcosim.run.outdir.claim_run_folder`): locked, an earlier run
   there refused unless ``overwrite``; the run writes into the sibling ``OUT.partial``;
2. the manifest is written at the start (status ``running``, scenario copy, provenance);
3. the backend is set up (a first checkpoint: the initial state) and advanced; after every step
   (or chunk of steps) the progress bar moves, a SIGINT/SIGTERM/SIGHUP is honoured, and every
   ``checkpoint_seconds`` the data so far is written;
4. at the end, whatever happened, the data up to the last accepted step is written, then the
   figures (unless interrupted), then the manifest with status ``complete``, ``failed`` (any
   exception: the backend's failures by their message, anything else with its type; a file that
   cannot be written, e.g. a full disk) or ``interrupted``; a unit that ends the simulation itself
   (FMI: ``fmi2Discard`` with ``fmi2Terminated``, :class:`~gearcosim.cosim.UnitTerminated`) makes a
   ``complete`` run that ends there, with ``ended_by`` in the manifest and a note;
5. ``OUT.partial`` is moved into place as ``OUT``; the lock is released.

A SIGKILL ends the process at once: ``OUT.partial`` keeps the last checkpoint (manifest
``running``) and ``OUT`` is unchanged. docs/reliability.md lists every failure and what the user
sees.
"""

from __future__ import annotations

import contextlib
import os
import time as _time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.cosim.interface import UnitTerminated, physical_unit
from gearcosim.cosim.unit_log import DEFAULT_LEVEL, UnitMessage, check_level
from gearcosim.plots.run import plot_run
from gearcosim.run.backends import Backend, make_backend
from gearcosim.run.data import RunData
from gearcosim.run.folder import RunFolder
from gearcosim.run.outdir import (
    RunFolderError,
    RunTarget,
    claim_run_folder,
    describe_os_error,
    interrupted_resumable,
)
from gearcosim.run.provenance import environment, now
from gearcosim.run.resume import (
    RESUME_FILE,
    ResumeError,
    claim_resume_folder,
    fingerprint,
    fingerprint_differences,
    read_resume_state,
    resume_problem,
    resume_state_writer,
    scenario_of_run,
)
from gearcosim.run.scratch import scratch_dir
from gearcosim.run.signals import RunInterrupted, StopFlag, interruptible
from gearcosim.scenario import Scenario

__all__ = ["RunOutcome", "resume_run", "run_scenario"]


@dataclass
class RunOutcome:
    """What a run produced.

    Attributes
    ----------
    folder : Path
    status : str
        ``complete``, ``failed`` or ``interrupted``.
    message : str or None
        Why it failed or stopped.
    notes : list of str
        Warnings for the user (e.g. steps clamped at a damper's contact limit), one line each.
    data : RunData
        What the run recorded (``arrays`` and ``names`` are views of it).
    resumable : bool
        An interrupted run that ``gearcosim run --resume`` (:func:`resume_run`) continues from the step
        it was interrupted at (its resume file is kept).
    unit_messages : list of UnitMessage
        The units' log messages shown at the run's log level, once each with a count
        (:mod:`gearcosim.cosim.unit_log`); each is also one of ``notes``.
    """

    folder: Path
    status: str
    message: str | None
    data: RunData
    notes: list[str] = field(default_factory=list)
    resumable: bool = False
    unit_messages: list[UnitMessage] = field(default_factory=list)

    @property
    def arrays(self) -> dict[str, np.ndarray]:
        """``t`` (s) and ``values`` (recorded variables, SI), and the master's per-step arrays
        (:meth:`RunData.as_arrays`)."""
        return self.data.as_arrays()

    @property
    def names(self) -> list[str]:
        """The recorded variables, ``"unit.variable"``."""
        return self.data.names


def _variable_info(scenario: Scenario) -> dict[str, tuple[str, str]]:
    """``"unit.variable" -> (physical unit, description)`` of the recorded variables."""
    info = {}
    for n in scenario.outputs:
        u, v = n.split(".", 1)
        iface = scenario.units[u].interface
        assert iface is not None  # the validator checked each recorded variable against it
        var = iface.variables[v]
        info[n] = (physical_unit(var.description), var.description)
    return info


def _resume_entry(scenario: Scenario, figures: bool | None) -> dict[str, Any]:
    """The manifest's ``resume``: whether a killed run can resume, why not, what it depends on, and
    the run's own options a resume keeps (``figures``: the caller's override, None: the scenario's)."""
    problem = resume_problem(scenario)
    return {
        "resumable": problem is None,
        "reason": problem,
        "file": RESUME_FILE if problem is None else None,
        "scenario_file": str(Path(scenario.path).absolute()),
        "fingerprint": fingerprint(scenario) if problem is None else None,
        "figures": figures,
    }


def _start_manifest(folder: RunFolder, scenario: Scenario, final: Path, figures: bool | None) -> None:
    folder.write_manifest(
        gearcosim_manifest=1,
        status="running",
        folder=str(final),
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
        **environment(),
        surrogates={u: spec.surrogate.manifest() for u, spec in scenario.units.items() if spec.surrogate},
        seeds=None,
        note="deterministic: no random numbers are drawn in a run",
        resume=_resume_entry(scenario, figures),
    )


def run_scenario(
    scenario: Scenario,
    out_dir: str | Path,
    progress: bool = True,
    checkpoint_seconds: float = 10.0,
    figures: bool | None = None,
    overwrite: bool = False,
    log_level: str = DEFAULT_LEVEL,
) -> RunOutcome:
    """Run a scenario and write its run folder.

    Parameters
    ----------
    scenario : Scenario
        Validated (:func:`gearcosim.scenario.load_scenario`).
    out_dir : path-like
        The run folder: missing or empty, or holding an earlier run when ``overwrite``.
    progress : bool
        Show a tqdm progress bar (steps; iterations per step).
    checkpoint_seconds : float
        Wall-clock interval between checkpoints of the data computed so far (s).
    figures : bool, optional
        Override ``outputs.figures``.
    overwrite : bool
        Replace an earlier run in ``out_dir`` (it stays intact until this run ends). The default
        refuses it, as the command line does without ``--overwrite``.
    log_level : str
        The units' log messages kept in the outcome and the manifest: ``debug``, ``info``, ``warning``
        (the default) or ``error`` (:mod:`gearcosim.cosim.unit_log`).

    Returns
    -------
    RunOutcome
        ``status`` is ``complete``, ``failed`` or ``interrupted``; the command line turns it into
        the exit code (0, 1, 130).

    Raises
    ------
    RunFolderError
        Before anything runs: the folder is in use, holds an earlier run (without ``overwrite``) or
        something else, or cannot be created or written (the message is one line).
    """
    if not (checkpoint_seconds > 0):
        raise ValueError(f"checkpoint_seconds must be > 0 s, got {checkpoint_seconds!r}")
    check_level(log_level)
    target = claim_run_folder(out_dir, overwrite)
    try:
        folder = RunFolder(target.partial)
        try:
            _start_manifest(folder, scenario, target.final, figures)
        except OSError as exc:
            target.discard()
            raise RunFolderError(describe_os_error(exc, f"cannot write the run folder {out_dir}")) from None
        with scratch_dir():
            outcome = _execute(
                folder,
                scenario,
                progress=progress,
                checkpoint_seconds=checkpoint_seconds,
                figures=figures,
                log_level=log_level,
            )
        return _commit(target, outcome, Path(out_dir))
    finally:
        target.release()


def resume_run(
    out_dir: str | Path,
    progress: bool = True,
    checkpoint_seconds: float = 10.0,
    figures: bool | None = None,
    scenario: Scenario | None = None,
    log_level: str = DEFAULT_LEVEL,
) -> RunOutcome:
    """Continue a run killed before it ended from its last checkpoint (``gearcosim run --resume``).

    The run in ``OUT.partial`` (manifest ``running``, left by a SIGKILL or a power loss) is taken
    over: its scenario is validated again from the text and overrides its manifest kept, the code,
    packages, units and scenario are checked against those it started with, its engine state and
    data are restored from the resume file, and it runs to the end and finishes as any run
    (:func:`run_scenario`): the results equal those of the run had it not been killed. The manifest
    gets ``resumed`` (one entry per resume: from which step and time, when).

    Parameters
    ----------
    out_dir : path-like
        The run folder the killed run was given (``OUT``, not ``OUT.partial``).
    progress, checkpoint_seconds
        As for :func:`run_scenario`.
    figures : bool, optional
        Override ``outputs.figures``; by default the killed run's own choice (kept in its manifest).
    scenario : Scenario, optional
        The scenario the caller means (``gearcosim run SCENARIO --out OUT --resume``): refused unless
        it is the run's own (text, overrides, backend); by default the run's own is used.
    log_level : str
        As for :func:`run_scenario` (the messages of the units from the checkpoint on: those before
        it were in the killed process).

    Returns
    -------
    RunOutcome

    Raises
    ------
    RunFolderError
        Nothing runs: the folder is in use; :class:`~gearcosim.run.resume.ResumeError` (a subclass)
        when there is nothing to resume (no run, a run that ended, no checkpoint), the run is not
        resumable, its resume file is damaged, or the code or scenario differ (the message says what).
    """
    if not (checkpoint_seconds > 0):
        raise ValueError(f"checkpoint_seconds must be > 0 s, got {checkpoint_seconds!r}")
    check_level(log_level)
    target, manifest = claim_resume_folder(out_dir)
    interrupted = manifest.get("status") == "interrupted"  # taken up from OUT: put back if refused
    original = dict(manifest)
    folder = RunFolder(target.partial)
    folder.manifest = manifest
    try:
        scenario, state = _resumable_state(target.partial, manifest, scenario)
        _mark_resumed(folder, state[0], interrupted=interrupted, out_dir=out_dir)
        if figures is None:
            figures = (manifest.get("resume") or {}).get("figures")
        outcome = _execute_resumed(
            folder,
            scenario,
            state[1],
            progress=progress,
            checkpoint_seconds=checkpoint_seconds,
            figures=figures,
            log_level=log_level,
        )
        return _commit(target, outcome, Path(out_dir))
    except (ResumeError, RunFolderError):
        _put_back(folder, original, target, interrupted=interrupted)
        raise
    finally:
        target.release()


def _execute_resumed(
    folder: RunFolder,
    scenario: Scenario,
    resume: dict[str, np.ndarray],
    *,
    progress: bool,
    checkpoint_seconds: float,
    figures: bool | None,
    log_level: str,
) -> RunOutcome:
    """:func:`_execute` from the engine state ``resume``: :class:`ResumeError` when the engine
    refuses it (nothing ran: the folder is left as the kill left it)."""
    try:
        with scratch_dir():
            return _execute(
                folder,
                scenario,
                progress=progress,
                checkpoint_seconds=checkpoint_seconds,
                figures=figures,
                resume=resume,
                log_level=log_level,
            )
    except _NotRestored as exc:  # nothing ran: the folder is left as the kill left it
        raise ResumeError(str(exc), taken=True) from None


def _mark_resumed(folder: RunFolder, header: dict, *, interrupted: bool, out_dir: str | Path) -> None:
    """Add this resume (from the checkpoint of the resume file's ``header``) to the manifest's
    ``resumed``; an ``interrupted`` run is ``running`` again. :class:`RunFolderError` if it cannot
    be written."""
    resumed = {"from_step": header["steps"], "from_t": header["t"], "at": now(), "pid": os.getpid()}
    running = {"status": "running", "interrupted": False, "error": None} if interrupted else {}
    try:
        folder.write_manifest(resumed=[*(folder.manifest.get("resumed") or []), resumed], **running)
    except OSError as exc:
        raise RunFolderError(describe_os_error(exc, f"cannot write the run folder {out_dir}")) from None


def _put_back(folder: RunFolder, original: dict[str, Any], target: RunTarget, *, interrupted: bool) -> None:
    """A refused resume leaves the run as it was: its ``original`` manifest, and an ``interrupted``
    run back in ``OUT`` (each as far as it can be written)."""
    folder.manifest = original
    with contextlib.suppress(OSError):
        folder.write_manifest()
    if interrupted:  # the interrupted run goes back where it was
        with contextlib.suppress(OSError):
            os.rename(target.partial, target.final)


def _resumable_state(
    partial: Path, manifest: dict[str, Any], given: Scenario | None
) -> tuple[Scenario, tuple[dict, dict]]:
    """The scenario and the checked resume state of a killed run (:class:`ResumeError` otherwise);
    ``given``: the scenario the caller named, which must be the run's."""
    entry = manifest.get("resume") or {}
    if not entry.get("resumable"):
        why = entry.get("reason") or "its manifest has no resume entry (written by an older gearcosim)"
        raise ResumeError(
            f"the run in {partial} cannot be resumed: {why}; run it again with --overwrite", taken=True
        )
    scenario = scenario_of_run(manifest, partial)
    header, arrays = read_resume_state(partial / RESUME_FILE)
    now_fp = fingerprint(scenario)
    if given is not None:
        diff = fingerprint_differences(now_fp, fingerprint(given))
        if diff:
            raise ResumeError(
                f"the scenario given is not the one the run in {partial} started with ({'; '.join(diff)}): "
                "give no scenario (gearcosim run --resume OUT) to continue the run with its own",
                taken=True,
            )
    checks = (("the run started", entry.get("fingerprint") or {}), ("its checkpoint", header["fingerprint"]))
    for what, old in checks:
        diff = fingerprint_differences(old, now_fp)
        if diff:
            raise ResumeError(
                f"the run in {partial} cannot be resumed: the code, packages or scenario differ from those "
                f"{what} with ({'; '.join(diff)}); resume it with those, or run it again with --overwrite",
                taken=True,
            )
    if header["backend"] != scenario.backend:
        raise ResumeError(
            f"{partial / RESUME_FILE}: written by the {header['backend']} backend, the run is "
            f"{scenario.backend}",
            taken=True,
        )
    return scenario, (header, arrays)


def _commit(target: RunTarget, outcome: RunOutcome, shown: Path) -> RunOutcome:
    """Move the run into place (``outcome.folder``: the folder as the caller named it); a failed move
    leaves it in the partial folder and says so."""
    try:
        target.commit()
        outcome.folder = shown
    except RunFolderError as exc:
        outcome.status = "failed"
        outcome.message = f"{outcome.message}; {exc}" if outcome.message else str(exc)
        outcome.folder = target.partial
    return outcome


def _execute(
    folder: RunFolder,
    scenario: Scenario,
    *,
    progress: bool,
    checkpoint_seconds: float,
    figures: bool | None,
    resume: dict[str, np.ndarray] | None = None,
    log_level: str = DEFAULT_LEVEL,
) -> RunOutcome:
    """Steps 3 and 4 of the lifecycle, in the claimed folder; ``resume``: the engine state to continue
    from (:func:`resume_run`); ``log_level``: the units' messages kept."""
    run = _Checkpoints(folder, scenario)
    status, message, detail = "complete", None, None
    ended: dict[str, Any] | None = None
    bar = None
    try:
        with interruptible() as stop:
            try:
                run.backend = make_backend(scenario)
                _set_up(run, resume)
                if progress:
                    bar = _progress_bar(scenario, run.backend)
                run.backend.run(_step_callback(run, bar, stop, checkpoint_seconds))
            except _NotRestored:
                raise
            except _CheckpointError as exc:  # a checkpoint that cannot be written (full disk...)
                status, message = "failed", _at(run.backend, str(exc))
            except UnitTerminated as exc:  # a unit ended the simulation (FMI): complete, shorter
                t_end = exc.last_time if exc.last_time is not None else exc.time
                ended = {"unit": exc.unit, "t": t_end, "reason": str(exc)}
            except Exception as exc:
                backend = run.backend
                status = "failed"
                message = backend.failure_message(exc) if backend else f"{type(exc).__name__}: {exc}"
                if backend is None or not isinstance(exc, backend.failures):
                    detail = traceback.format_exc()
    except KeyboardInterrupt as exc:
        status, message = "interrupted", f"interrupted ({exc or 'Ctrl-C'}) at t = {_t(run.backend):.9g} s"
    finally:
        if bar is not None:
            bar.close()
        if run.backend is not None:
            try:
                run.backend.close()
            except Exception as exc:  # a unit that fails to terminate does not hide the run's outcome
                message = (message + "; " if message else "") + f"closing the units: {exc}"
    with interruptible():  # the data is written whole even if a signal arrives now (a second one stops)
        ending = _Ending(status, message, detail, ended, log_level)
        return _finish(folder, scenario, run.backend, ending, run.write, figures)


class _Checkpoints:
    """A run's data writes and checkpoints in its folder (:func:`_execute`).

    Attributes
    ----------
    backend : Backend or None
        Set once built; the writes need it.
    entry : dict
        The manifest's ``resume`` (:func:`_resume_entry`), updated when saving the state fails.
    last : float
        When the last checkpoint was written (``time.perf_counter``, s).
    """

    def __init__(self, folder: RunFolder, scenario: Scenario) -> None:
        self.folder = folder
        self.scenario = scenario
        self.info = _variable_info(scenario)
        self.backend: Backend | None = None
        self.last = _time.perf_counter()
        self.entry: dict[str, Any] = folder.manifest.get("resume") or {}

    def write(self, extra: list[tuple[str, Any]] | None = None) -> list[str]:
        """Write the data so far (and ``extra`` files in the same group); the files written."""
        assert self.backend is not None  # called once the backend is built
        return self.folder.write_timeseries(
            self.backend.data(), self.info, self.backend.attrs(), csv=self.scenario.csv, extra=extra or []
        )

    def resume_state(self, t: float, steps_done: int) -> list[tuple[str, Any]]:
        """The resume file of a checkpoint at ``t`` (s) (none when the run is not resumable)."""
        entry = self.entry
        if not entry.get("resumable"):
            return []
        assert self.backend is not None  # called once the backend is built
        try:
            arrays = self.backend.get_run_state()
        except Exception as exc:  # a unit that says it can serialize its state and cannot: go on
            entry.update(resumable=False, reason=f"saving the state at t = {t:.9g} s failed: {exc}")
            self.folder.write_manifest(resume=entry)
            with contextlib.suppress(OSError):
                (self.folder.path / RESUME_FILE).unlink()
            return []
        writer = resume_state_writer(arrays, self.scenario.backend, steps_done, t, entry["fingerprint"])
        return [(RESUME_FILE, writer)]

    def checkpoint(self, t: float, steps_done: int) -> None:
        """Write a checkpoint at ``t`` (s): :class:`_CheckpointError` when a file cannot be written."""
        try:
            self.write(self.resume_state(t, steps_done))  # the engine state in the same group as the data
            self.folder.write_manifest(checkpoint={"t": t, "steps": steps_done, "at": now()})
        except OSError as exc:
            raise _CheckpointError(describe_os_error(exc, "cannot write the run folder")) from exc
        self.last = _time.perf_counter()


def _set_up(run: _Checkpoints, resume: dict[str, np.ndarray] | None) -> None:
    """Set the backend up: from the start (a first checkpoint) or from the state ``resume``
    (:class:`_NotRestored` when the engine refuses it)."""
    backend, folder, scenario = run.backend, run.folder, run.scenario
    assert backend is not None  # built by the caller
    backend.setup()
    if resume is None:
        run.checkpoint(scenario.start, 0)  # a readable folder from the first moment on
    else:  # the folder holds the checkpoint this state was read from
        try:
            backend.set_run_state(resume)
        except Exception as exc:
            raise _NotRestored(
                f"{folder.path / RESUME_FILE}: the saved state cannot be restored "
                f"({type(exc).__name__}: {exc}); the run cannot be resumed from it: run it "
                "again with --overwrite"
            ) from exc
        run.last = _time.perf_counter()


def _progress_bar(scenario: Scenario, backend: Backend) -> Any:
    """The tqdm progress bar of a run (steps), from the steps already done."""
    from tqdm import tqdm

    desc = scenario.name + (" (native)" if scenario.backend == "native" else "")
    return tqdm(total=scenario.n_steps, initial=backend.steps_done, unit="step", desc=desc, mininterval=0.5)


def _step_callback(
    run: _Checkpoints, bar: Any, stop: StopFlag, checkpoint_seconds: float
) -> Callable[[float, int, str], None]:
    """The backend's ``on_step``: move the progress bar, honour a signal (``stop``, of
    :func:`interruptible`), write a checkpoint every ``checkpoint_seconds`` (s)."""

    def on_step(t: float, steps_done: int, note: str) -> None:
        if bar is not None:
            bar.update(steps_done - bar.n)
            bar.set_postfix_str(f"t = {t:.5g} s, {note}", refresh=False)
        if stop:  # at a step: a resumable run stores its state here (--resume goes on)
            if run.entry.get("resumable"):
                with contextlib.suppress(_CheckpointError):  # else the last checkpoint's
                    run.checkpoint(t, steps_done)
            raise RunInterrupted(f"signal {stop.signal}")
        if _time.perf_counter() - run.last > checkpoint_seconds:
            run.checkpoint(t, steps_done)

    return on_step


class _NotRestored(Exception):
    """A resume file's state that the engine refuses (the message names the file and why)."""


class _CheckpointError(Exception):
    """A checkpoint could not be written (the message says which file and why)."""


def _t(backend: Backend | None) -> float:
    return backend.t if backend is not None else float("nan")


def _at(backend: Backend | None, text: str) -> str:
    return f"t = {_t(backend):.9g} s: {text}"


@dataclass
class _Ending:
    """How a run's stepping ended, before its files are written (:func:`_finish`).

    Attributes
    ----------
    status : str
        ``complete``, ``failed`` or ``interrupted``.
    message : str or None
        Why it failed or stopped.
    detail : str or None
        The traceback of a program error.
    ended : dict or None
        A unit ended the simulation before ``time.stop`` (unit, time, reason): recorded as
        ``ended_by`` in the manifest and said in the notes.
    log_level : str
        The units' log messages kept in the notes (:mod:`gearcosim.cosim.unit_log`).
    """

    status: str
    message: str | None = None
    detail: str | None = None
    ended: dict[str, Any] | None = None
    log_level: str = DEFAULT_LEVEL


def _finish(
    folder: RunFolder,
    scenario: Scenario,
    backend: Backend | None,
    ending: _Ending,
    write: Callable[[], list[str]],
    figures: bool | None,
) -> RunOutcome:
    """Write the data (``write``), the figures and the final manifest; a failure here makes the run
    ``failed``."""
    status, message, detail, ended = ending.status, ending.message, ending.detail, ending.ended
    tic = _time.perf_counter()
    files: list[str] = []
    problems: list[str] = []
    resumable = interrupted_resumable({**folder.manifest, "status": status}, folder.path)
    if not resumable:  # a run that ended otherwise cannot resume: its resume file goes
        with contextlib.suppress(OSError):
            (folder.path / RESUME_FILE).unlink()
    data = RunData(list(scenario.outputs), np.zeros(0), np.zeros((0, len(scenario.outputs))))
    if backend is not None:
        try:
            files = write()
            data = backend.data()
        except OSError as exc:
            problems.append(describe_os_error(exc, "cannot write the data"))
        except Exception as exc:
            problems.append(f"cannot write the data: {type(exc).__name__}: {exc}")
            detail = detail or traceback.format_exc()
    want_figures = scenario.figures if figures is None else figures
    if want_figures and status != "interrupted" and len(data.t) > 2 and not problems:
        try:
            files += plot_run(folder.path)
        except OSError as exc:
            problems.append(describe_os_error(exc, "cannot write the figures"))
        except Exception as exc:
            problems.append(f"figures: {type(exc).__name__}: {exc} (the data files are complete)")
            detail = detail or traceback.format_exc()
    if problems:
        status = "failed" if status == "complete" else status
        cp = folder.manifest.get("checkpoint") or {}
        if not files and cp:
            problems.append(
                f"the files of the last checkpoint (t = {cp['t']:.9g} s, {cp['steps']} steps) are kept"
            )
            files = sorted(p.name for p in folder.path.iterdir() if not p.name.startswith("."))
        message = "; ".join([*([message] if message else []), *problems])
    extra: dict[str, Any] = {}
    if backend is not None:
        try:
            extra = backend.manifest()
        except Exception as exc:  # a backend that never got going has no statistics
            extra = {"manifest_error": f"{type(exc).__name__}: {exc}"}
    extra.setdefault("timings", {})["write_s"] = _time.perf_counter() - tic
    notes = [n for n in [backend.watch.summary() if backend and backend.watch else None] if n]
    if ended is not None:
        notes.append(f"{ended['reason']}; the results end there, before time.stop = {scenario.stop:.9g} s")
        extra["ended_by"] = ended
    messages, dropped = backend.unit_messages(ending.log_level) if backend is not None else ([], [])
    notes += [m.note() for m in messages] + dropped
    extra["unit_messages"] = {"log_level": ending.log_level, "messages": [m.as_dict() for m in messages]}
    try:
        folder.write_manifest(
            status=status,
            interrupted=status == "interrupted",
            error=message,
            traceback=detail,
            finished=now(),
            files=files,
            notes=notes,
            **extra,
        )
    except OSError as exc:
        status = "failed"
        extra_msg = describe_os_error(exc, "cannot write manifest.json (it still says 'running')")
        message = f"{message}; {extra_msg}" if message else extra_msg
    return RunOutcome(folder.path, status, message, data, notes, resumable=resumable, unit_messages=messages)
