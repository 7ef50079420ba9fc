"""`gearcosim plot RESULTS`: (re)draw the figures of a run folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = """\
Draw the figures of a run folder written by 'gearcosim run' from its timeseries.nc: time histories,
journal orbits, spectrum (in orders of the mesh frequency) and master convergence per step.
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``plot`` subcommand."""
    p = sub.add_parser(
        "plot",
        help="draw the figures of a run folder",
        description=HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("results", type=Path, help="run folder (contains timeseries.nc)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from gearcosim.plots.run import plot_run

    if not (args.results / "timeseries.nc").is_file():
        print(f"{args.results}: no timeseries.nc (not a run folder from 'gearcosim run')", file=sys.stderr)
        return 2
    try:
        names = plot_run(args.results)
    except (OSError, ValueError, KeyError) as exc:  # a damaged file, or one of another program
        print(
            f"{args.results / 'timeseries.nc'}: cannot be plotted ({type(exc).__name__}: {exc})",
            file=sys.stderr,
        )
        return 2
    for name in names:
        print(args.results / name)
    return 0
