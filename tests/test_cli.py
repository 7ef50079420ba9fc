"""The command line is installed and lists every subcommand."""

import re
import subprocess
import sys
from pathlib import Path

from gearcosim.cli import COMMAND_MODULES, build_parser


def test_every_subcommand_is_registered():
    parser = build_parser()
    help_text = parser.format_help()
    for name in COMMAND_MODULES:  # module export_ssp -> command export-ssp, continue_ -> continue
        assert name.rstrip("_").replace("_", "-") in help_text


def test_console_script_runs():
    out = subprocess.run(
        [sys.executable, "-m", "gearcosim.cli", "--version"], capture_output=True, text=True, check=True
    )
    assert out.stdout.startswith("gearcosim ")


#: Packages no help text needs: the command modules import them in their handlers (docs/architecture.md).
HEAVY = ("numba", "fmpy", "xarray", "scipy", "matplotlib", "dask", "ersfd", "gearpair")


def test_the_parser_of_every_command_imports_no_heavy_package():
    probe = (
        "import sys\nfrom gearcosim.cli import build_parser\nbuild_parser()\n"
        f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"imported while building the parser: {out.stdout.strip()}"


def test_help_imports_no_heavy_package():
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "gearcosim.cli", "--help"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "usage: gearcosim" in out.stdout
    imported = {line.split("|")[-1].strip() for line in out.stderr.splitlines() if "|" in line}
    assert not {m for m in imported if m.split(".")[0] in HEAVY}


def test_compare_models_sets_the_studies_verdicts_side_by_side(tmp_path, capsys):
    from gearcosim.cli import main
    from gearcosim.report.topologies import read_report_claims

    repo = Path(__file__).resolve().parents[1]
    par, ser = repo / "docs/study/report.md", repo / "docs/study/series/report.md"
    out = tmp_path / "models.md"
    assert (
        main(["compare-models", f"kinematic, parallel={par}", f"kinematic, series={ser}", "--out", str(out)])
        == 0
    )
    text = out.read_text()
    rows = [line for line in text.splitlines() if line.startswith("| ") and not line.startswith("| #")]
    claims_p, claims_s = read_report_claims(par), read_report_claims(ser)
    assert len(rows) == len(claims_p) == len(claims_s)
    for row, p, s in zip(rows, claims_p, claims_s, strict=True):
        assert re.findall(r"\(\*\*([^*]+)\*\*\)", row) == [p.verdict, s.verdict]
    assert "\\|F\\|(0.9)" in text  # bars inside a cell are escaped
    # refusals: one line, exit 2
    assert main(["compare-models", f"only={par}", "--out", str(out)]) == 2
    assert "at least two" in capsys.readouterr().err
    assert main(["compare-models", "nolabel", f"x={ser}", "--out", str(out)]) == 2
    assert "LABEL=REPORT" in capsys.readouterr().err
    assert main(["compare-models", f"a={tmp_path / 'none.md'}", f"b={ser}", "--out", str(out)]) == 2
    assert "no such file" in capsys.readouterr().err
