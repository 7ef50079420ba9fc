"""Sweeps: validation, continuation, store/resume after a kill, local processes and Dask."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from analysis_testkit import FAST
from gearcosim.study import SweepError, load_sweep, read_point, run_sweep


def _block(**over):
    b = {
        "parameter": "w",
        "values": {"start": 1.0, "stop": 2.0, "step": 0.1},
        "point": "duffing_standin:duffing_point",
        "analysis": dict(FAST),
    }
    b.update(over)
    return b


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _points(out: Path) -> dict[str, Path]:
    """Finished point files (not the temporary file of a point being written, ``00003.tmp<pid>.npz``)."""
    return {str(p.relative_to(out)): p for p in sorted((out / "points").rglob("*.npz")) if p.stem.isdigit()}


# --- validation --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("over", "match"),
    [
        ({"speed": 1}, "unknown key"),
        ({"values": [3.0, 2.0]}, "strictly increasing"),
        ({"values": {"start": 1, "stop": 2}}, "start, stop, step"),
        ({"directions": ["sideways"]}, "directions"),
        ({"cases": {"w": [1, 2]}}, "continuation parameter"),
        ({"point": "nonsense"}, "sweep.point"),
        ({"analysis": {"steps_per_period": 30, "record_every": 4}}, "record_every"),
        ({"analysis": {"record_periods": 10}}, "record_periods"),
        ({"analysis": {"transient": 5}}, "unknown key"),
        ({"workers": 0}, "workers"),
    ],
)
def test_sweep_block_is_validated_with_key_path(over, match):
    with pytest.raises(SweepError, match=match):
        load_sweep(_block(**over), where="x.toml: sweep")


def test_values_table_includes_stop_and_cases_form_a_product_grid():
    spec = load_sweep(
        _block(values={"start": 1000, "stop": 10000, "step": 50}, cases={"a": [1, 2], "b": [3, 4, 5]})
    )
    assert spec.values[0] == 1000 and spec.values[-1] == 10000 and len(spec.values) == 181
    assert len(spec.cases) == 6 and len(spec.chains()) == 12


# --- continuation -------------------------------------------------------------------------------------


def test_up_and_down_sweeps_show_the_duffing_jump(tmp_path):
    spec = load_sweep(_block())
    summary = run_sweep(spec, tmp_path, executor="serial", progress=False)
    assert summary["computed"] == 22
    ptp = {}
    for d in ("up", "down"):
        ptp[d] = np.array(
            [read_point(tmp_path / f"points/000_{d}/{i:05d}.npz")["scalars"]["ptp"][0] for i in range(11)]
        )
    w = np.array(spec.values)
    band = (w > 1.25) & (w < 1.55)
    outside = (w < 1.15) | (w > 1.65)
    # the up sweep stays on the large branch in the hysteresis band, the down sweep on the small one
    assert np.all(ptp["up"][band] > 2.0 * ptp["down"][band])
    np.testing.assert_allclose(ptp["up"][outside], ptp["down"][outside], rtol=1e-6)
    labels = {read_point(p)["scalars"]["label"] for p in _points(tmp_path).values()}
    assert labels == {"period-1"}
    import xarray as xr

    ds = xr.open_dataset(tmp_path / "sweep.nc", engine="h5netcdf")
    assert ds["done"].all() and ds["poincare"].shape == (1, 2, 11, 256)


def test_folder_of_another_sweep_is_refused(tmp_path):
    run_sweep(load_sweep(_block(values=[1.0, 1.1])), tmp_path, executor="serial", progress=False)
    with pytest.raises(SweepError, match="different sweep"):
        run_sweep(load_sweep(_block(values=[1.0, 1.2])), tmp_path, executor="serial", progress=False)


def test_execution_and_report_settings_do_not_block_a_resume(tmp_path):
    """Workers, scheduler, FMU cross-check and report settings do not change a point: the stored
    points are reused under other values of them, while a scenario parameter change is refused."""
    base = {"units": {"gear": {"T_p": 500.0}}}
    block = _block(values=[1.0, 1.1])
    run_sweep(load_sweep(block, base={**base, "sweep": block}), tmp_path, executor="serial", progress=False)
    other = {**block, "workers": 1, "fmu_check_points": 0, "report": {"speeds": [1.1]}}
    again = run_sweep(
        load_sweep(_block(values=[1.0, 1.1], workers=1), base={**base, "sweep": other}),
        tmp_path,
        executor="serial",
        progress=False,
    )
    assert again["computed"] == 0 and again["skipped"] == 4
    changed = {"units": {"gear": {"T_p": 20.0}}, "sweep": block}
    with pytest.raises(SweepError, match=r"different sweep \(differs in \['base'\]\)"):
        run_sweep(load_sweep(block, base=changed), tmp_path, executor="serial", progress=False)


# --- kill and resume -----------------------------------------------------------------------------------


@pytest.mark.slow
def test_killed_sweep_resumes_losing_nothing_and_recomputing_nothing(tmp_path):
    block = _block(cases={"delay_s": [0.25]})
    out = tmp_path / "killed"
    script = textwrap.dedent(
        """
        import json, sys
        from gearcosim.study import load_sweep, run_sweep
        run_sweep(load_sweep(json.loads(sys.argv[1])), sys.argv[2], executor="serial", progress=False)
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script, json.dumps(block), str(out)], start_new_session=True
    )
    try:
        deadline = time.time() + 120
        while len(_points(out)) < 5 if (out / "points").exists() else True:
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.time() < deadline
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    before = {k: (_digest(p), p.stat().st_mtime_ns) for k, p in _points(out).items()}
    assert 5 <= len(before) < 22
    summary = run_sweep(load_sweep(block), out, executor="serial", progress=False)
    assert summary["skipped"] == len(before)
    assert summary["computed"] == 22 - len(before)
    after = _points(out)
    assert len(after) == 22
    for k, (dig, mtime) in before.items():  # nothing finished was rewritten
        assert _digest(after[k]) == dig and after[k].stat().st_mtime_ns == mtime
    assert not list(out.rglob("*.tmp*"))
    # and the resumed sweep equals an uninterrupted one
    ref = tmp_path / "ref"
    run_sweep(load_sweep(block), ref, executor="serial", progress=False)
    for k, p in _points(ref).items():
        a, b = read_point(p), read_point(after[k])
        np.testing.assert_array_equal(a["y_final"], b["y_final"])
        np.testing.assert_array_equal(a["poincare"], b["poincare"])
        assert a["scalars"]["label"] == b["scalars"]["label"]


# --- executors -----------------------------------------------------------------------------------------


def _results(out: Path) -> dict[str, np.ndarray]:
    return {k: read_point(p)["poincare"] for k, p in _points(out).items()}


def test_local_processes_and_dask_localcluster_give_the_serial_result(tmp_path):
    block = _block(values=[1.2, 1.4, 1.6], cases={"g": [0.3, 0.4]})
    ref = tmp_path / "serial"
    run_sweep(load_sweep(block), ref, executor="serial", progress=False)
    loc = tmp_path / "local"
    s = run_sweep(load_sweep(block), loc, progress=False)  # default: 2 local processes
    assert s["executor"] == "local" and s["computed"] == 12
    assert len({r["pid"] for r in _chain_logs(loc)}) == 2
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cl:
        with Client(cl) as client:
            das = tmp_path / "dask"
            s = run_sweep(load_sweep(block), das, executor=client, progress=False)
            assert s["computed"] == 12
            # and through the scheduler address, as a scenario would give it (resume: nothing to do)
            s2 = run_sweep(load_sweep({**block, "scheduler": cl.scheduler_address}), das, progress=False)
            assert s2["executor"] == "dask" and s2["skipped"] == 12 and s2["computed"] == 0
    r0 = _results(ref)
    for other in (loc, das):
        r = _results(other)
        assert r.keys() == r0.keys()
        for k in r0:
            np.testing.assert_array_equal(r[k], r0[k])


def _chain_logs(out: Path) -> list[dict]:
    rows = []
    for f in (out / "chains").glob("*.jsonl"):
        rows += [json.loads(line) for line in f.read_text().splitlines()]
    return rows


def test_explicit_case_list_sets_keys_together_and_is_labelled():
    spec = load_sweep(
        _block(
            cases=[
                {"label": "thin", "damper_p.h_boss_mm": 0.15, "damper_g.h_boss_mm": 0.15},
                {"label": "thick", "damper_p.h_boss_mm": 0.25, "damper_g.h_boss_mm": 0.25},
            ]
        )
    )
    assert [spec.case_label(c) for c in spec.cases] == ["thin", "thick"]
    assert spec.case_parameters(spec.cases[1]) == {"damper_p.h_boss_mm": 0.25, "damper_g.h_boss_mm": 0.25}
    with pytest.raises(SweepError, match="identical"):
        load_sweep(_block(cases=[{"a.b": 1.0}, {"a.b": 1.0}]))
    with pytest.raises(SweepError, match=r"cases\[0\]\.w"):
        load_sweep(_block(cases=[{"w": 1.0}]))


def test_study_figures_are_written_from_a_sweep_folder(tmp_path):
    from gearcosim.study.figures import study_figures

    run_sweep(load_sweep(_block(values=[1.2, 1.4], cases={"g": [0.3, 0.4]})), tmp_path, "serial", False)
    paths = study_figures(tmp_path, values=(1.2, 1.4))
    assert set(paths) == {"bifurcation_case0", "bifurcation_case1", "amplitude", "points_at_speeds"}
    for p in paths.values():
        assert p.stat().st_size > 10_000


@pytest.mark.slow
@pytest.mark.fmu
def test_fmu_cross_check_of_native_sweep_points_agrees(tmp_path):
    import tomllib

    from gearcosim.study.fmu_check import fmu_check as _fmu_check

    root = Path(__file__).resolve().parents[2]
    data = tomllib.loads((root / "scenarios" / "paper_boss_thickness.toml").read_text())
    data["sweep"].update(values=[3000.0, 5000.0, 7000.0], fmu_check_points=1, fmu_check_mesh_periods=4)
    spec = load_sweep(data["sweep"], base=data)
    res = _fmu_check(spec, tmp_path, spec.fmu_check_mesh_periods)
    assert res["status"] == "done" and len(res["points"]) == 1
    row = res["points"][0]
    assert row["value"] == 5000.0 and row["status"] == "complete"
    # the co-simulation (block iteration, rtol 1e-6) reproduces the monolithic engine
    assert row["max_diff_rel_ptp"] < 1e-3
    assert 0 <= row["max_diff_rel_ptp_first_tenth"] < 1e-3
    assert (tmp_path / "fmu_check" / "0" / "manifest.json").exists()


@pytest.mark.slow
@pytest.mark.fmu
def test_the_fmu_check_runs_keep_their_units_messages_and_the_command_line_prints_them(tmp_path):
    """A check run at a communication step longer than the gear's recommended RK4 sub-step (1/100 of
    the mesh period, one sub-step): the gear FMU's warning is in the check row, with unit and status,
    and ``gearcosim run`` prints it for the sweep."""
    import tomllib

    from gearcosim.commands.run import fmu_check_messages
    from gearcosim.study.fmu_check import fmu_check as _fmu_check

    root = Path(__file__).resolve().parents[2]
    data = tomllib.loads((root / "scenarios" / "paper_boss_thickness.toml").read_text())
    data["sweep"].update(values=[3000.0, 5000.0, 7000.0], fmu_check_points=1, fmu_check_mesh_periods=2)
    data["time"]["steps_per_mesh_period"] = 100
    data["units"]["gear"]["parameters"]["n_substeps"] = 1
    spec = load_sweep(data["sweep"], base=data)
    row = _fmu_check(spec, tmp_path, spec.fmu_check_mesh_periods)["points"][0]
    assert row["status"] == "complete", row
    notes = row["unit_messages"]
    assert any(n.startswith("gear [warning") and "raise n_substeps" in n for n in notes), notes
    lines = fmu_check_messages({"parameter": spec.parameter, "fmu_check": {"points": [row]}})
    assert lines == [f"fmu check (h_boss = 0.15 mm, gear.speed_rpm = 5000): {n}" for n in notes]


def failing_point(spec, case, value, state):
    """A point function that fails at one value (a contact, say) and counts how it was started."""
    from duffing_standin import duffing_point

    if abs(value - 1.2) < 1e-9:
        raise RuntimeError("eps >= eps_limit: journal touches the ring")
    out = duffing_point(spec, case, value, state)
    out["scalars"]["started_from_rest"] = state is None
    return out


def test_a_failing_point_is_stored_and_the_chain_goes_on_from_rest(tmp_path):
    block = _block(values=[1.0, 1.2, 1.4], directions=["up"], point=f"{__name__}:failing_point")
    # (serial executor: the point function is resolved from this already imported test module)
    s = run_sweep(load_sweep(block), tmp_path, executor="serial", progress=False)
    assert s["computed"] == 3
    pts = [read_point(tmp_path / f"points/000_up/{i:05d}.npz")["scalars"] for i in range(3)]
    assert pts[1]["label"] == "failed" and "journal touches" in pts[1]["reason"]
    assert pts[0]["started_from_rest"] and pts[2]["started_from_rest"]
    import xarray as xr

    ds = xr.open_dataset(tmp_path / "sweep.nc", engine="h5netcdf")
    assert str(ds["label"].values[0, 0, 1]) == "failed" and np.isnan(ds["ptp"].values[0, 0, 1, 0])


def test_sweep_summary_carries_provenance_and_the_history_of_runs(tmp_path):
    block = _block(values=[1.0, 1.1])
    run_sweep(load_sweep(block), tmp_path, executor="serial", progress=False)
    first = json.loads((tmp_path / "sweep.json").read_text())
    assert first["environment"]["versions"]["numpy"] == np.__version__
    assert "revision" in first["environment"]["git"]
    assert [r["computed"] for r in first["runs"]] == [first["computed"]] and first["computed"] > 0
    run_sweep(load_sweep(block), tmp_path, executor="serial", progress=False)  # resume: nothing to do
    second = json.loads((tmp_path / "sweep.json").read_text())
    assert [r["computed"] for r in second["runs"]] == [first["computed"], 0]
    assert second["runs"][1]["skipped"] == first["computed"]


def test_the_run_record_carries_the_revision_of_its_start(tmp_path, monkeypatch):
    """The work tree may change while a long sweep runs (the points run the code loaded at the
    start): the record keeps the revision read before the points, not after."""
    import duffing_standin
    import gearcosim.study.sweep as sweep

    tree = {"revision": "before"}
    duffing = duffing_standin.duffing_point

    def point(*args):  # a commit lands while the points run
        tree["revision"] = "after"
        return duffing(*args)

    monkeypatch.setattr(duffing_standin, "duffing_point", point)
    monkeypatch.setattr(sweep, "environment", lambda: {"git": dict(tree)})
    run_sweep(load_sweep(_block(values=[1.0, 1.1])), tmp_path, executor="serial", progress=False)
    assert tree["revision"] == "after"
    rec = json.loads((tmp_path / "sweep.json").read_text())["runs"][0]
    assert rec["git"] == {"revision": "before"} and rec["started"] <= rec["finished"]


def test_progress_counts_points_as_workers_store_them(tmp_path, capsys):
    """Long sweeps show progress point by point (not chain by chain), and a resume starts at the
    stored count."""
    import re

    block = _block(values=[1.2, 1.4, 1.6], cases={"g": [0.3], "delay_s": [0.3]}, workers=2)
    run_sweep(load_sweep(block), tmp_path, progress=True)
    err = capsys.readouterr().err
    counts = {int(m) for m in re.findall(r"(\d+)/6 ", err)}
    assert "sweep points" in err and 6 in counts
    assert counts & {1, 2, 3, 4, 5}, err  # intermediate counts were shown while the chains ran
    run_sweep(load_sweep(block), tmp_path, progress=True)  # resume: nothing left to do
    assert {int(m) for m in re.findall(r"(\d+)/6 ", capsys.readouterr().err)} == {6}
