"""`gearcosim examples [--out DIR]`: copy the example scenarios (see :mod:`gearcosim.builtin.examples`)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from gearcosim.builtin import EXAMPLES_DIR, copy_examples

HELP = """\
Copy the example scenarios shipped with gearcosim into a folder of yours: quickstart.toml (one
operating point through the two FMUs), flsfd_swap.toml (plain SFDs instead of ERSFDs),
user_bearing.toml with user_fmus/linear_bearing.py (your own bearing FMU in place of the dampers),
and the study files (study_h0*.toml, paper_boss_thickness*.toml). Files already there with the same
content are left alone; files with other content are kept unless --force is given.

examples:
  gearcosim examples --out ex
  gearcosim run ex/quickstart.toml --out results/quickstart
  gearcosim run ex/quickstart.toml --backend native --set time.n_mesh_periods=50
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``examples`` subcommand."""
    p = sub.add_parser(
        "examples",
        help="copy the example scenarios into a folder",
        description=HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("gearcosim-examples"),
        help="target folder, created if needed (default: gearcosim-examples)",
    )
    p.add_argument("--force", action="store_true", help="overwrite files whose content differs")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    try:
        done = copy_examples(args.out, force=args.force)
    except OSError as exc:
        print(f"gearcosim examples: {exc}", file=sys.stderr)
        return 2
    for path, action in done:
        print(f"{action:>11}  {path}")
    out = args.out
    bearing = out / "user_fmus" / "linear_bearing.py"
    print(f"{len(done)} example files from {EXAMPLES_DIR}. Next:")
    print(f"  gearcosim run {out / 'quickstart.toml'}")
    if bearing.is_file():
        build_dir = os.path.normpath(out / ".." / "build" / "user_fmus")  # as user_bearing.toml names it
        print(f"  pythonfmu build -f {bearing} -d {build_dir}   # the FMU of {out / 'user_bearing.toml'}")
    return 0
