"""The ``gearcosim`` command line: one entry point, one subcommand per job.

Each subcommand lives in its own module of :mod:`gearcosim.commands` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (called with the parsed
namespace, returns an exit code).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from gearcosim import __version__
from gearcosim.status import show_on_stderr

#: Subcommand modules, in the order ``--help`` lists them.
COMMAND_MODULES = (
    "examples",
    "run",
    "continue_",
    "validate",
    "params",
    "schema",
    "plot",
    "damper",
    "surrogate",
    "gear",
    "build",
    "export_ssp",
    "import_ssp",
    "compare",
)


def build_parser() -> argparse.ArgumentParser:
    """Build the full argument parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog="gearcosim",
        description=(
            "Nonlinear dynamics of a spiral bevel gear pair on elastic ring squeeze film dampers "
            "(ERSFD), as FMI 2.0 co-simulation. Units are SI unless a key says otherwise "
            "(speed_rpm, h_boss_mm)."
        ),
        epilog="Run 'gearcosim COMMAND --help' for the options of one command.",
    )
    parser.add_argument("--version", action="version", version=f"gearcosim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        module = importlib.import_module(f"gearcosim.commands.{name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the process exit code.

    A file the command cannot read or write (``OSError``: a path under a file, no permission, a full
    disk) and Ctrl-C outside a run are reported in one line (exit codes 1 and 130), not as a
    traceback, also during start-up; each command reports its own refusals (exit code 2). The
    package's status messages (:mod:`gearcosim.status`: building FMUs, compiling kernels, training)
    are printed on stderr.
    """
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("gearcosim: interrupted (during start-up)", file=sys.stderr)
        return 130
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    show_on_stderr()  # what a long step is doing (building FMUs, compiling, training): gearcosim.status
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print(f"gearcosim {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        print(f"gearcosim {args.command}: {_os_message(exc)}", file=sys.stderr)
        return 1


def _os_message(exc: OSError) -> str:
    """One line for a file the command could not read or write."""
    name = getattr(exc, "filename", None)
    if isinstance(exc, FileExistsError | NotADirectoryError) and name:
        return f"cannot write under {name}: a part of that path is a file, not a folder"
    return f"{exc.strerror or exc}" + (f": {name}" if name else "")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
