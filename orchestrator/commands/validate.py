"""`gearcosim validate SCENARIO`: check a scenario file without running it."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gearcosim.commands._args import add_log_level
from gearcosim.commands._scenario import load_for_command

HELP = """\
Validate a scenario file: unknown keys, wrong types, out-of-range values, missing or incompatible FMUs,
unknown variables, unconnected or doubly connected inputs, and parameters the units refuse (each unit
is initialised once, alone, with its parameters). Every problem is listed with the file, the key path
and the reason. An SSP file (.ssp, or .ssd with its FMUs beside it) is validated as the scenario it
runs as (docs/ssp.md). What the units log while initialised is printed on stderr once per message,
with a count, from --log-level (default warning). Exit code 0 if valid, 2 if refused.
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``validate`` subcommand."""
    p = sub.add_parser(
        "validate",
        help="check a scenario file without running it",
        description=HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", type=Path, help="scenario TOML file, or an SSP file (.ssp, .ssd)")
    p.add_argument(
        "--backend",
        choices=("fmu", "inprocess", "native"),
        default=None,
        help="validate for this backend instead of scenario.backend",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a value, as for 'gearcosim run'",
    )
    add_log_level(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from gearcosim.cosim.unit_log import merge
    from gearcosim.scenario import scenario_summary

    scenario = load_for_command(args.scenario, args.overrides, args.backend)
    if scenario is None:
        return 2
    messages, dropped = merge(scenario.unit_logs, args.log_level)
    for line in [m.line() for m in messages] + dropped:
        print(f"gearcosim validate: {line}", file=sys.stderr)
    print(scenario_summary(scenario))
    return 0
