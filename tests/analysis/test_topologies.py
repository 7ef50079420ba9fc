"""The two support topologies side by side: a coarse series study, the parallel report, compare-support."""

from __future__ import annotations

from pathlib import Path

import pytest
from gearcosim.cli import main
from gearcosim.report import case_modes, read_report_claims
from gearcosim.scenario import load_scenario
from gearcosim.study import run_sweep, sweep_problems

REPO = Path(__file__).resolve().parents[2]
SERIES = REPO / "scenarios" / "paper_boss_thickness_series.toml"
PARALLEL = REPO / "scenarios" / "paper_boss_thickness.toml"
REPORT = REPO / "docs" / "study" / "report.md"
COARSE = [
    "sweep.values.start=5000.0",
    "sweep.values.stop=7600.0",
    "sweep.values.step=2600.0",
    'sweep.directions=["up"]',
    "sweep.analysis.transient_periods=60",
    "sweep.analysis.max_transient_periods=120",
    "sweep.analysis.settle_block=32",
    "sweep.report.sensitivity=false",
    "sweep.analysis.record_periods=128",
    "sweep.analysis.lyapunov_periods=8",
    "sweep.analysis.steps_per_period=64",
    "sweep.fmu_check_points=0",
]


def _load(path: Path, overrides=()):
    return load_scenario(path, overrides, backend="native", table_checks={"sweep": sweep_problems})


@pytest.fixture(scope="module")
def series_sweep(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("series_study") / "sweep"
    run_sweep(_load(SERIES, COARSE), out, executor="serial", progress=False)
    return out


def test_modal_damping_of_each_case_orders_by_boss_thickness() -> None:
    par, ser = case_modes(_load(PARALLEL)), case_modes(_load(SERIES))
    assert [r["support"] for r in par] == ["parallel"] * 3 and [r["support"] for r in ser] == ["series"] * 3
    for rows in (par, ser):
        c = [r["damping"] for r in rows]
        assert c[0] > c[1] > c[2] > 0  # thinner boss, more film damping
    zeta_par = [r["lowest_lateral"][1] for r in par]
    zeta_ser = [r["lowest_lateral"][1] for r in ser]
    # the lowest lateral mode is damped by the film on top of the assumed 2 % in parallel, ordered
    # by boss thickness in both topologies, and far more in series (the films carry the support)
    assert 0.02 < zeta_par[2] < zeta_par[1] < zeta_par[0] < 0.06
    assert zeta_ser[0] > zeta_ser[1] > zeta_ser[2] and zeta_ser[0] > 4 * zeta_ser[2]
    assert all(s > 2 * p for s, p in zip(zeta_ser, zeta_par, strict=True))
    assert max(r["lowest_lateral"][0] for r in ser) < 0.15 * min(r["lowest_lateral"][0] for r in par)


def test_the_parallel_reports_verdict_table_is_read() -> None:
    claims = read_report_claims(REPORT)
    assert len(claims) == 13 and all(c.verdict for c in claims)


@pytest.mark.slow
def test_compare_support_writes_both_topologies_side_by_side(series_sweep, tmp_path, capsys) -> None:
    out = tmp_path / "topologies.md"
    argv = ["compare-support", str(series_sweep), "--parallel-report", str(REPORT), "--out", str(out)]
    assert main(argv) == 0
    text = out.read_text()
    assert "| # | source claim | parallel: ours | verdict | series: ours | verdict |" in text
    assert text.count("| **") >= 13 and "cannot tell" in text  # the coarse series sweep says so
    assert "## Modal damping of each case" in text and "h_boss = 0.15 mm" in text
    assert "What the series support changes, and why" in text


@pytest.mark.slow
@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["--parallel-report", "nope.md"], "no such file"),
        (["--parallel-report", str(REPO / "README.md")], "no verdict table"),
        (["--parallel-report", str(REPORT), "--series-scenario", str(PARALLEL)], 'no support = "series"'),
        (
            ["--parallel-report", str(REPORT), "--series-scenario", str(REPO / "scenarios/quickstart.toml")],
            "[sweep]",
        ),
    ],
)
def test_compare_support_refusals_name_the_option(series_sweep, extra, fragment, capsys) -> None:
    assert main(["compare-support", str(series_sweep), *extra]) == 2
    assert fragment in capsys.readouterr().err


def test_compare_support_needs_a_sweep_folder(tmp_path, capsys) -> None:
    assert main(["compare-support", str(tmp_path), "--parallel-report", str(REPORT)]) == 2
    assert "no sweep.nc" in capsys.readouterr().err
