"""`gearcosim surrogate`: placeholder until its issue lands (the owner replaces this module)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``surrogate`` subcommand."""
    p = sub.add_parser("surrogate", help="(not built yet)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    raise SystemExit("gearcosim surrogate: not built yet in this revision")
