"""`gearcosim export-ssp SCENARIO --out FILE.ssp`: the scenario's system as an SSP 1.0 file."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gearcosim.commands._args import finite_float
from gearcosim.commands._scenario import load_for_command

HELP = """\
Write a scenario's system as an SSP 1.0 file (System Structure and Parameterization): the FMUs (built-in
ones built first), each unit's parameters and constant inputs as parameter bindings, the connections,
and a default experiment with the scenario's start, stop and step (the step as an Open Simulation
Platform annotation). libcosim (CosimExecution.from_ssp_file), Ecos, OMSimulator and fmpy's SSP reader
load it; every component's values are in one parameter set named "initialValues" (Ecos applies one
named set to the whole system: init(parameter_set="initialValues")).

--step H sets the communication step (as --set time.step=H, which replaces the scenario's
steps_per_mesh_period). The step is written as the decimal given; a step that is not a whole number of
nanoseconds (one from steps_per_mesh_period) is given to other hosts rounded to whole nanoseconds, with
a note (libcosim keeps time in whole nanoseconds and truncates); 'gearcosim run FILE.ssp' runs the exact
step (docs/ssp.md). The host runs the system with its own master algorithm (libcosim: fixed-step
Jacobi), not our block iteration; docs/fmu_hosts.md says what that changes.

examples:
  gearcosim export-ssp scenarios/quickstart.toml --out quickstart.ssp
  gearcosim export-ssp scenarios/quickstart.toml --set gear.speed_rpm=7600 --out q7600.ssp
  gearcosim export-ssp scenarios/quickstart.toml --step 8e-6 --out q8us.ssp
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``export-ssp`` subcommand."""
    p = sub.add_parser(
        "export-ssp",
        help="write a scenario's system as an SSP 1.0 file for other co-simulation hosts",
        description=HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    p.add_argument("--out", type=Path, required=True, help="the .ssp file to write")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a value, as for 'gearcosim run'",
    )
    p.add_argument(
        "--step",
        type=finite_float,
        default=None,
        metavar="H",
        help="communication step (s), as --set time.step=H (replaces the scenario's steps_per_mesh_period)",
    )
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from gearcosim.export import export_ssp

    if args.out.suffix != ".ssp":
        print(f"gearcosim export-ssp: --out {args.out}: expected a file name ending in .ssp", file=sys.stderr)
        return 2
    if not args.out.parent.is_dir():
        print(
            f"gearcosim export-ssp: --out {args.out}: folder {args.out.parent} does not exist",
            file=sys.stderr,
        )
        return 2
    if args.out.is_file() and not args.overwrite:
        print(
            f"gearcosim export-ssp: --out {args.out}: a file is there already; --overwrite replaces it",
            file=sys.stderr,
        )
        return 2
    if args.out.exists() and not args.out.is_file():
        print(f"gearcosim export-ssp: --out {args.out}: not a file; give another name", file=sys.stderr)
        return 2
    overrides = list(args.overrides)
    if args.step is not None:
        keys = ("time.step", "time.steps_per_mesh_period")
        given = [o for o in overrides if o.split("=", 1)[0].strip() in keys]
        if given:
            say = f"--step {args.step!r} and --set {given[0]} both set the step: give one"
            print(f"gearcosim export-ssp: {say}", file=sys.stderr)
            return 2
        overrides.append(f"time.step={args.step!r}")
    scenario = load_for_command(args.scenario, overrides, "fmu")
    if scenario is None:
        return 2
    if scenario.sweep is not None:
        print(
            "note: the scenario's [sweep] table is not part of the SSP (one operating point)", file=sys.stderr
        )
    for name in scenario.input_tables():
        print(
            f"note: the input table of unit {name!r} is not part of the SSP: a host (and "
            "'gearcosim run' of the file) gives those inputs their FMU start values",
            file=sys.stderr,
        )
    from gearcosim.export.ssp import host_step

    note = host_step(scenario.step)[1]
    if note is not None:
        print(f"note: {note}", file=sys.stderr)
    path = export_ssp(scenario, args.out)
    print(path)
    return 0
