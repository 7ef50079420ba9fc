"""`gearcosim import-ssp SYSTEM.ssp --out DIR`: an SSP system as an editable TOML scenario."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = """\
Write an SSP 1.0 system (an .ssp file, or an .ssd file with its FMUs beside it) as a scenario you can
edit: DIR/<name>.toml, which names the FMUs it unpacks into DIR/fmus/. The system is validated first
(as 'gearcosim validate SYSTEM.ssp' does); nothing is written when it is refused. 'gearcosim run
SYSTEM.ssp' runs the same system without writing the scenario. docs/ssp.md says what is read (FMI 2.0
co-simulation FMUs, nested systems, parameter bindings, units, the default experiment and the step
annotations) and what is refused, each by the file, the element and the reason.

examples:
  gearcosim import-ssp q.ssp --out imported
  gearcosim run imported/quickstart.toml --set time.stop=0.01
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``import-ssp`` subcommand."""
    p = sub.add_parser(
        "import-ssp",
        help="write an SSP system as an editable TOML scenario and its FMUs",
        description=HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("ssp", type=Path, help="the .ssp file (or .ssd file)")
    p.add_argument("--out", type=Path, required=True, help="the folder to write (new or empty)")
    p.add_argument("--overwrite", action="store_true", help="write into a folder that is not empty")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from gearcosim.scenario import ScenarioError
    from gearcosim.ssp import SSP_SUFFIXES, import_ssp

    if args.ssp.suffix.lower() not in SSP_SUFFIXES:
        print(f"gearcosim import-ssp: {args.ssp}: expected an .ssp or .ssd file", file=sys.stderr)
        return 2
    try:
        path = import_ssp(args.ssp, args.out, overwrite=args.overwrite)
    except ScenarioError as exc:
        if len(exc.issues) == 1:
            key, reason = exc.issues[0]
            print(f"{exc.path}: {key}: {reason}" if key else f"{exc.path}: {reason}", file=sys.stderr)
        else:
            print(exc, file=sys.stderr)
        return 2
    print(path)
    return 0
