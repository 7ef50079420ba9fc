"""`gearcosim compare-support SERIES_SWEEP`: the boss-thickness study in both support topologies."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gearcosim.builtin.examples import EXAMPLES_DIR
from gearcosim.commands._scenario import load_for_command

HELP = """\
Set the source's claims against both support topologies side by side, with the modal damping of each
case (the dampers linearised about the static journal positions), and say what the series support
changes: the parallel study's verdicts are read from its report.md, the series study is judged from its
sweep folder. Writes topologies.md (default: in the series sweep folder). Exit code 0, or 2 with one
line naming the file or option at fault.

  gearcosim run scenarios/paper_boss_thickness_series.toml --out results/series
  gearcosim compare-support results/series --parallel-report docs/study/report.md
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``compare-support`` subcommand."""
    p = sub.add_parser(
        "compare-support",
        help="the boss-thickness study in the parallel and series support topologies, side by side",
        description=HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("series_sweep", type=Path, help="sweep folder of the series study (sweep.nc)")
    p.add_argument(
        "--parallel-report",
        type=Path,
        required=True,
        help="report.md of the parallel study (its verdict table), e.g. docs/study/report.md",
    )
    p.add_argument(
        "--series-scenario",
        type=Path,
        default=EXAMPLES_DIR / "paper_boss_thickness_series.toml",
        help="the series study's scenario (default: the example paper_boss_thickness_series.toml)",
    )
    p.add_argument(
        "--parallel-scenario",
        type=Path,
        default=EXAMPLES_DIR / "paper_boss_thickness.toml",
        help="the parallel study's scenario (default: the example paper_boss_thickness.toml)",
    )
    p.add_argument("--out", type=Path, default=None, help="output file (default SERIES_SWEEP/topologies.md)")
    p.set_defaults(func=_compare)
    m = sub.add_parser(
        "compare-models",
        help="several boss-thickness studies' verdicts on the source's claims, side by side",
        description=MODELS_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    m.add_argument(
        "reports",
        nargs="+",
        metavar="LABEL=REPORT",
        help="a column heading and a study's report.md, e.g. 'elastic=results/elastic/report.md'",
    )
    m.add_argument("--out", type=Path, required=True, help="the markdown file to write")
    m.set_defaults(func=_compare_models)


MODELS_HELP = """\
Set several boss-thickness studies' verdicts on the source's claims side by side (the same study with
another damper model or support topology): each study's verdict table is read from its report.md.
Writes the markdown table to --out. Exit code 0, or 2 with one line naming the argument at fault.

  gearcosim compare-models "kinematic, parallel=docs/study/report.md" \\
      "elastic, parallel=docs/study/elastic/report.md" --out docs/study/models.md
"""


def _compare_models(args: argparse.Namespace) -> int:
    from gearcosim.report.models import write_model_report

    def fail(message: str) -> int:
        return _refusal("compare-models", message)

    reports = []
    for item in args.reports:
        label, sep, path = item.rpartition("=")
        if not sep or not label.strip() or not path.strip():
            return fail(f"{item!r}: give LABEL=REPORT (a column heading, '=', a study's report.md)")
        if not Path(path).is_file():
            return fail(f"{item!r}: no such file {path!r}")
        reports.append((label.strip(), Path(path)))
    try:
        out = write_model_report(reports, args.out)
    except ValueError as exc:
        return fail(str(exc))
    print(out)
    return 0


def _compare(args: argparse.Namespace) -> int:
    from gearcosim.report.topologies import write_topology_report

    def fail(message: str) -> int:
        return _refusal("compare-support", message)

    if not (args.series_sweep / "sweep.nc").is_file():
        return fail(f"{args.series_sweep}: no sweep.nc (run the series study into this folder first)")
    if not args.parallel_report.is_file():
        return fail(f"--parallel-report {args.parallel_report}: no such file")
    scenarios = []
    for path in (args.series_scenario, args.parallel_scenario):
        s = load_for_command(path, (), "native")
        if s is None:
            return 2
        if s.sweep is None:
            return fail(f"{path}: has no [sweep] table (a study scenario is needed)")
        scenarios.append(s)
    series, parallel = scenarios
    supports = [next(u for u in s.units.values() if u.builtin == "gear_8dof") for s in scenarios]
    if supports[0].fmi_parameters.get("support") != "series":
        return fail(f'--series-scenario {args.series_scenario}: its gear has no support = "series"')
    if supports[1].fmi_parameters.get("support", "parallel") != "parallel":
        return fail(f'--parallel-scenario {args.parallel_scenario}: its gear is not support = "parallel"')
    try:
        out = write_topology_report(args.series_sweep, series, args.parallel_report, parallel, args.out)
    except ValueError as exc:
        return fail(str(exc))
    print(out)
    return 0


def _refusal(command: str, message: str) -> int:
    """Print a refusal of ``gearcosim COMMAND`` in one line on stderr; the exit code 2."""
    print(f"gearcosim {command}: {message}", file=sys.stderr)
    return 2
