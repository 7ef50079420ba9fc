"""`gearcosim run SCENARIO`: validate a scenario and run it into a results folder."""

from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import json
import math
import sys
import warnings
from pathlib import Path
from typing import Any

from gearcosim.commands._args import add_log_level, finite_float
from gearcosim.commands._scenario import load_for_command

HELP = """\
Run a scenario file (TOML): the gear pair and its dampers co-simulated through the FMUs (backend
"fmu"), the same slave classes in this process ("inprocess"), or the monolithic engine
("native", RK4 with the damper at every stage). The scenario is validated first; nothing runs
if it is refused. An SSP 1.0 system (SYSTEM.ssp, or an .ssd file with its FMUs beside it) runs the
same way, as the scenario 'gearcosim import-ssp' would write (docs/ssp.md).

Writes one folder: manifest.json (scenario copy, versions, git revision, timings, convergence
statistics), timeseries.nc (NetCDF, xarray) + timeseries.csv + convergence.csv, and figures. The run
writes into OUT.partial and moves it to OUT when it ends, so OUT never mixes two runs. A folder that
holds an earlier run is refused unless --overwrite; a second run on the same folder at the same time
is refused. Ctrl-C (SIGINT, SIGTERM, SIGHUP) stops cleanly: what finished is written, with the state
at that step, and the manifest says "interrupted". A run that fails keeps its data up to the last
accepted step (manifest "failed"). A run killed outright (SIGKILL, power loss) leaves its last
checkpoint in OUT.partial; --resume OUT continues it from there, or an interrupted run from where it
stopped (the engine and unit states are stored with every checkpoint), to the same results as a run
that was not stopped.

A scenario with a [sweep] table runs the sweep instead (gearcosim.study), and its report when
the table asks for one (gearcosim.report); a folder holding a sweep needs --resume (continue it) or
--overwrite (start again).

Every log message of every unit (an FMU's logger, an in-process slave's log) is printed once at the
end, with its unit, status, first time and a count ("gear [warning, t = 0 s] TEXT (x 640)"), and kept in
the manifest (notes, unit_messages); --log-level chooses from which level (default warning).

exit codes: 0 complete; 1 failed (or any sweep point failed); 2 refused before running (scenario,
folder); 130 interrupted.

examples:
  gearcosim run scenarios/quickstart.toml --out results/quickstart
  gearcosim run scenarios/quickstart.toml --set gear.speed_rpm=7600 --set ersfd_damper.h_boss_mm=0.15
  gearcosim run scenarios/quickstart.toml --backend inprocess --set master.relaxation=iqn-ils
  gearcosim run --resume results/quickstart
  gearcosim run system.ssp --set time.stop=2 --set master.mode=explicit
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``run`` subcommand."""
    p = sub.add_parser(
        "run",
        help="run a scenario file (co-simulation or native engine)",
        description=HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "scenario",
        type=Path,
        nargs="?",
        default=None,
        help="scenario TOML file, or an SSP file (.ssp, .ssd) (not with --resume OUT)",
    )
    p.add_argument(
        "--out", type=Path, default=None, help="results folder (default: results/<name>-<UTC time stamp>)"
    )
    p.add_argument(
        "--backend", choices=("fmu", "inprocess", "native"), default=None, help="override scenario.backend"
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario value: a dotted key (master.rtol=1e-8) or UNIT.PARAMETER "
        "(gear.speed_rpm=6000) or BUILTIN.PARAMETER for every unit of a built-in type "
        "(ersfd_damper.h_boss_mm=0.15); repeatable",
    )
    p.add_argument(
        "--no-sweep",
        action="store_true",
        help="ignore the scenario's [sweep] table and run the single operating point",
    )
    p.add_argument(
        "--checkpoint-seconds",
        type=finite_float,
        default=10.0,
        metavar="S",
        help="write the data computed so far every S seconds of wall time (default 10)",
    )
    add_log_level(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run (or sweep) in --out; the earlier run is kept until the new one ends",
    )
    p.add_argument(
        "--resume",
        nargs="?",
        const=True,
        default=False,
        metavar="OUT",
        help="continue a run killed or interrupted before it ended (--resume OUT: the run folder it was "
        "given; its scenario is the one it started with) from its last checkpoint, to the results it "
        "would have had; or, with a scenario and --out, the sweep (stored points are kept) or the run "
        "stored there",
    )
    p.set_defaults(func=_run)


def _say(text: str) -> None:
    print(f"gearcosim run: {text}", file=sys.stderr)


@contextlib.contextmanager
def _warnings_in_one_line() -> Any:
    """Show the warnings of a run (non-convergence accepted, contact clamped) as one line each."""

    def show(
        message: Any, category: Any, filename: str, lineno: int, file: Any = None, line: Any = None
    ) -> None:
        _say(f"warning: {message}")

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield


def _run(args: argparse.Namespace) -> int:
    from gearcosim.run import RunFolderError, default_run_folder, run_scenario

    if not (math.isfinite(args.checkpoint_seconds) and args.checkpoint_seconds > 0):
        _say(f"--checkpoint-seconds must be a finite number > 0, got {args.checkpoint_seconds}")
        return 2
    if args.overwrite and args.resume:
        _say("--overwrite and --resume exclude each other: start again, or continue")
        return 2
    if args.resume is not True and args.resume:  # --resume OUT: the run's own scenario
        return _resume(args, Path(args.resume), None)
    if args.scenario is None:
        _say("give a scenario file, or --resume OUT to continue a run killed or interrupted before it ended")
        return 2
    if args.resume and args.out is None:  # before the scenario is validated (FMU builds): a new
        # folder of its own has nothing to resume, a run's or a sweep's
        _say("--resume needs the run folder: gearcosim run --resume OUT (or give --out OUT)")
        return 2
    scenario = load_for_command(args.scenario, args.overrides, args.backend)
    if scenario is None:
        return 2
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    out = args.out if args.out is not None else default_run_folder(scenario.name, stamp=stamp)
    if scenario.sweep is not None and not args.no_sweep:
        return _sweep(args, scenario, out)
    if args.resume:
        return _resume(args, out, scenario)
    for attempt in range(2, 100):
        try:
            with _warnings_in_one_line():
                outcome = run_scenario(
                    scenario,
                    out,
                    progress=not args.no_progress,
                    figures=False if args.no_figures else None,
                    checkpoint_seconds=args.checkpoint_seconds,
                    overwrite=args.overwrite,
                    log_level=args.log_level,
                )
            break
        except RunFolderError as exc:
            if args.out is None and exc.taken:  # two runs of one name in the same second: the next name
                out = default_run_folder(scenario.name, stamp=stamp, attempt=attempt)
                continue
            _say(f"refused: {exc}")
            return 2
    else:
        _say(f"refused: no free run folder name like {out}; give --out")
        return 2
    return _report(outcome)


def _resume(args: argparse.Namespace, out: Path, scenario: Any) -> int:
    """``--resume``: continue the run killed in ``out`` (``scenario``, when given, must be its own)."""
    from gearcosim.run import RunFolderError, resume_run

    if scenario is None and out.is_file():
        _say(
            f"--resume OUT takes a run folder, and {out} is a file; to continue a sweep (or a run) of a "
            "scenario, give the scenario first: gearcosim run SCENARIO --out OUT --resume"
        )
        return 2
    if scenario is None and args.out is not None and args.out != out:
        _say(f"--resume {out} and --out {args.out} name two folders: give the run folder once")
        return 2
    if scenario is None and (args.scenario is not None or args.overrides or args.backend):
        _say(
            "--resume OUT continues the run with the scenario, overrides and backend it started with: "
            "give no scenario file, --set or --backend (or give the same scenario with --out OUT --resume)"
        )
        return 2
    try:
        with _warnings_in_one_line():
            outcome = resume_run(
                out,
                progress=not args.no_progress,
                figures=False if args.no_figures else None,
                checkpoint_seconds=args.checkpoint_seconds,
                scenario=scenario,
                log_level=args.log_level,
            )
    except RunFolderError as exc:
        _say(f"refused: {exc}")
        return 2
    return _report(outcome)


def _report(outcome: Any) -> int:
    """The end of a run on the command line: notes, the failure or interruption, the folder, the code."""
    from_units = {m.note() for m in outcome.unit_messages}
    for note in outcome.notes:
        if note not in from_units:
            _say(f"warning: {note}")
    for message in outcome.unit_messages:  # once each, with a count: "gear [warning, t = 0 s] ... (x 9)"
        if message.message not in (outcome.message or ""):  # a failure's own message says it already
            _say(message.line())
    if outcome.status == "failed":
        _say(f"failed: {outcome.message} (data and manifest in {outcome.folder})")
    elif outcome.status == "interrupted":
        more = f"; continue it with gearcosim run --resume {outcome.folder}" if outcome.resumable else ""
        _say(f"{outcome.message}; the data up to it is in {outcome.folder}{more}")
    print(outcome.folder)
    return {"complete": 0, "failed": 1, "interrupted": 130}[outcome.status]


def _sweep(args: argparse.Namespace, scenario: Any, out: Path) -> int:
    """A scenario with a [sweep]: the folder policy, the study, and a summary of failed points."""
    from gearcosim.report import run_study
    from gearcosim.run import RunFolderError, folder_lock
    from gearcosim.study import SweepError
    from gearcosim.study.storage import prepare_sweep_folder

    try:
        with folder_lock(out, "sweep folder"):
            prepare_sweep_folder(out, resume=args.resume, overwrite=args.overwrite)
            with _warnings_in_one_line():
                summary = run_study(scenario, out, progress=not args.no_progress)
    except (RunFolderError, SweepError) as exc:
        _say(f"refused: {exc}")
        return 2
    except KeyboardInterrupt as exc:
        _say(
            f"sweep interrupted ({exc or 'Ctrl-C'}): the points stored so far are kept in {out}; "
            "run again with --resume to compute the rest"
        )
        return 130
    print(f"sweep: {summary.get('computed', '?')} points computed, {summary.get('skipped', 0)} resumed")
    failed, reasons = _failures(summary, out)
    for moved in summary.get("moved_aside", []):
        _say(f"warning: a damaged point file was moved aside and computed again: {moved}")
    for line in fmu_check_messages(summary):
        _say(line)
    contact = summary.get("contact") or {}
    if contact.get("points"):
        _say(
            f"warning: {contact['points']} of {summary.get('stored', '?')} points reached a damper's "
            f"contact limit ({contact.get('in_record', '?')} in the recorded motion, the others in the "
            f"transient), where the native engine clamps the surrogate (the forces there are the clamped "
            f"model's): {', '.join(contact['first'])}"
            f"{' ...' if contact['points'] > len(contact['first']) else ''} (contact_samples and "
            f"contact_samples_transient in index.csv)"
        )
    print(out)
    if failed:
        top = "; ".join(f"{n} x {r}" for r, n in list(reasons.items())[:3])
        more = f"; {len(reasons) - 3} other reasons" if len(reasons) > 3 else ""
        _say(
            f"{failed} of {summary.get('stored', '?')} points failed ({top}{more}); they are stored as "
            f"'failed' with their reason (index.csv in {out})"
        )
        return 1
    return 0


def fmu_check_messages(summary: dict[str, Any]) -> list[str]:
    """The units' log messages of a sweep's FMU check runs (``sweep.json``'s ``fmu_check``), a line each
    with the point they came from."""
    return [
        f"fmu check ({check['case']}, {summary['parameter']} = {check['value']:g}): {note}"
        for check in (summary.get("fmu_check") or {}).get("points", [])
        for note in check.get("unit_messages", [])
    ]


def _failures(summary: dict[str, Any], out: Path) -> tuple[int, dict[str, int]]:
    """Failed points of the sweep and of its sensitivity sweep, with their reasons."""
    failed, reasons = int(summary.get("failed", 0)), dict(summary.get("failures", {}))
    sens = out / "sensitivity" / "sweep.json"
    if summary.get("report") and sens.is_file():
        try:
            s = json.loads(sens.read_text())
        except (OSError, ValueError):
            s = {}
        failed += int(s.get("failed", 0))
        for r, n in s.get("failures", {}).items():
            reasons[r] = reasons.get(r, 0) + n
    return failed, dict(sorted(reasons.items(), key=lambda kv: -kv[1]))
