"""`gearcosim examples [--out DIR]`: copy the example scenarios (see :mod:`gearcosim.builtin.examples`)."""

from __future__ import annotations

import argparse
import os
import sys
import textwrap
from collections.abc import Sequence
from pathlib import Path

from gearcosim.builtin import EXAMPLES_DIR, copy_examples
from gearcosim.builtin.examples import example_files

INTRO = """\
Copy the example scenarios shipped with gearcosim into a folder of yours: quickstart.toml (one
operating point through the two FMUs), flsfd_swap.toml (plain SFDs instead of ERSFDs),
user_bearing.toml with user_fmus/linear_bearing.py (your own bearing FMU in place of the dampers),
the study files (study_h0*.toml, paper_boss_thickness*.toml) and the others listed below. Files
already there with the same content are left alone; files with other content are kept unless
--force is given.
"""

EXAMPLES = """\
examples:
  gearcosim examples --out ex
  gearcosim run ex/quickstart.toml --out results/quickstart
  gearcosim run ex/quickstart.toml --backend native --set time.n_mesh_periods=50
"""


def files_help(files: Sequence[Path]) -> str:
    """The help's list of the files ``gearcosim examples`` copies, grouped by kind.

    Parameters
    ----------
    files : sequence of Path
        The example files relative to the examples folder: :func:`gearcosim.builtin.examples.example_files`,
        the list :func:`gearcosim.builtin.examples.copy_examples` copies, so the help names exactly
        the files copied.

    Returns
    -------
    str
        ``"files copied (N):"`` and one wrapped, indented line group per kind.
    """
    kinds: dict[str, list[str]] = {"scenarios": [], "input tables": [], "user FMU sources": []}
    for rel in files:
        kind = (
            "user FMU sources"
            if rel.parent != Path(".")
            else ("input tables" if rel.suffix == ".csv" else "scenarios")
        )
        kinds[kind].append(rel.as_posix())
    lines = [f"files copied ({len(files)}):"]
    for kind, names in kinds.items():
        if names:
            lines += textwrap.wrap(
                f"{kind}: " + ", ".join(names),
                width=100,
                initial_indent="  ",
                subsequent_indent="    ",
                break_long_words=False,
                break_on_hyphens=False,
            )
    return "\n".join(lines) + "\n"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``examples`` subcommand."""
    p = sub.add_parser(
        "examples",
        help="copy the example scenarios into a folder",
        description=f"{INTRO}\n{files_help(example_files(EXAMPLES_DIR))}\n{EXAMPLES}",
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
