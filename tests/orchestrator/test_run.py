"""End-to-end runs: run folders, re-run identity, FMU = in-process, interruption, failure, CLI, user FMU."""

from __future__ import annotations

import csv as csv_module
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from gearcosim.cli import main as cli_main
from gearcosim.run import read_manifest, run_scenario
from gearcosim.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"
SHORT = ["time.n_mesh_periods=3", "time.steps_per_mesh_period=16"]


def open_nc(folder: Path) -> xr.Dataset:
    with xr.open_dataset(folder / "timeseries.nc", engine="h5netcdf") as ds:
        return ds.load()


def test_run_folder_contents_and_manifest(tmp_path):
    s = load_scenario(QUICKSTART, SHORT, backend="inprocess")
    out = run_scenario(s, tmp_path / "run", progress=False)
    assert out.status == "complete"
    m = read_manifest(out.folder)
    assert m["status"] == "complete" and m["interrupted"] is False and m["error"] is None
    assert m["scenario"]["text"] == QUICKSTART.read_text()
    assert m["scenario"]["overrides"] == SHORT and m["scenario"]["backend"] == "inprocess"
    assert m["versions"]["numpy"] == np.__version__ and "revision" in m["git"]
    assert m["convergence"]["steps"] == 48 and m["convergence"]["nonconverged_steps"] == 0
    assert m["timings"]["simulate_s"] > 0
    for f in (
        "timeseries.nc",
        "timeseries.csv",
        "convergence.csv",
        "time_histories.png",
        "orbits.png",
        "spectrum.png",
        "convergence.png",
    ):
        assert (out.folder / f).is_file(), f
    ds = open_nc(out.folder)
    assert ds.sizes["time"] == 49 and ds.sizes["step"] == 48
    assert ds["gear.x_p"].attrs["units"] == "m" and ds["damper_p.Fx"].attrs["units"] == "N"
    csv = np.loadtxt(out.folder / "timeseries.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(csv[:, 1], ds["gear.x_p"].values)  # %.17g round-trips exactly
    assert not list(out.folder.glob("*.tmp"))
    # the units sidecar: one row per column of timeseries.csv, in its order, with the NetCDF's units
    with open(out.folder / "timeseries.units.csv", newline="") as fh:
        rows = list(csv_module.DictReader(fh))
    header = (out.folder / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert [r["column"] for r in rows] == header
    assert rows[0] == {"column": "time", "unit": "s", "type": "Real", "description": "time"}
    units = {r["column"]: r["unit"] for r in rows}
    assert all(units[n] == ds[n].attrs["units"] for n in header[1:])
    assert units["gear.x_p"] == "m" and units["damper_p.Fx"] == "N"


def test_rerun_gives_identical_numbers(tmp_path):
    s = load_scenario(QUICKSTART, SHORT, backend="inprocess")
    a = open_nc(run_scenario(s, tmp_path / "a", progress=False, figures=False).folder)
    b = open_nc(
        run_scenario(
            load_scenario(QUICKSTART, SHORT, backend="inprocess"),
            tmp_path / "b",
            progress=False,
            figures=False,
        ).folder
    )
    for v in a.data_vars:
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)


@pytest.mark.fmu
def test_fmu_and_inprocess_backends_agree_exactly(tmp_path):
    fmu = run_scenario(load_scenario(QUICKSTART, SHORT), tmp_path / "fmu", progress=False, figures=False)
    inp = run_scenario(
        load_scenario(QUICKSTART, SHORT, backend="inprocess"), tmp_path / "inp", progress=False, figures=False
    )
    np.testing.assert_array_equal(fmu.arrays["values"], inp.arrays["values"])
    np.testing.assert_array_equal(fmu.arrays["iterations"], inp.arrays["iterations"])


def test_damper_unit_is_memoryless():
    """Skipping the kinematic ring's state rollback is valid: its outputs depend on the current inputs
    only (the elastic ring, the default, has state: tests/orchestrator/test_elastic_runs.py)."""
    from gearcosim.builtin import load_slave_class
    from gearcosim.cosim import InProcessUnit

    u = InProcessUnit("d", load_slave_class("ersfd_damper"))
    u.initialize(0.0, None, {"ring": "kinematic", "film": "pi", "backend": "surrogate"})
    cin, cout = u.channel(["x", "y", "vx", "vy"]), u.channel(["Fx", "Fy", "eps", "p_max_inner"])
    a = np.array([2e-5, -1e-5, 1e-3, 2e-3])
    u.set_real(cin, a)
    u.do_step(0.0, 1e-5)
    first = u.get_real(cout)
    for other in ([5e-5, 3e-5, -4e-3, 1e-3], [-1e-5, 7e-5, 2e-3, -3e-3]):
        u.set_real(cin, np.array(other))
        u.do_step(1e-5, 1e-5)
    u.set_real(cin, a)
    u.do_step(3e-5, 2e-5)
    np.testing.assert_array_equal(u.get_real(cout), first)
    assert np.all(np.abs(first[:2]) > 0)
    u.terminate()


def test_nonconvergence_error_stops_keeps_data_and_says_where(tmp_path):
    s = load_scenario(
        QUICKSTART,
        [
            *SHORT,
            "master.max_iterations=2",
            "master.rtol=1e-15",
            "master.atol_force=0.0",
            "master.atol_displacement=0.0",
        ],
        backend="inprocess",
    )
    out = run_scenario(s, tmp_path / "fail", progress=False)
    assert out.status == "failed"
    m = read_manifest(out.folder)
    assert m["status"] == "failed" and "did not converge" in m["error"] and "force residual" in m["error"]
    assert "step [0," in m["error"]
    ds = open_nc(out.folder)
    assert ds.sizes["time"] == 1  # what was accepted: the initial point


def test_warn_policy_completes_and_counts(tmp_path):
    s = load_scenario(
        QUICKSTART,
        [
            *SHORT,
            "master.max_iterations=2",
            "master.rtol=1e-15",
            "master.atol_force=0.0",
            "master.on_nonconvergence='warn'",
        ],
        backend="inprocess",
    )
    with pytest.warns(RuntimeWarning):
        out = run_scenario(s, tmp_path / "warn", progress=False, figures=False)
    assert out.status == "complete"
    assert read_manifest(out.folder)["convergence"]["nonconverged_steps"] == 48


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_interrupted_run_leaves_complete_files_and_says_so(tmp_path, sig):
    out = tmp_path / "run"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    cmd = [
        sys.executable,
        "-m",
        "gearcosim.cli",
        "run",
        str(QUICKSTART),
        "--backend",
        "inprocess",
        "--out",
        str(out),
        "--no-progress",
        "--set",
        "time.n_mesh_periods=5000",
    ]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline:  # wait until it is stepping (manifest written, some time spent)
        if (out.with_name("run.partial") / "manifest.json").exists():  # written there, moved at the end
            break
        time.sleep(0.2)
    time.sleep(3.0)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    m = read_manifest(out)
    assert m["status"] == "interrupted" and m["interrupted"] is True
    assert "interrupted" in m["error"]
    ds = open_nc(out)
    n = ds.sizes["time"]
    assert 1 < n < 5000 * 32
    assert m["completed"]["steps"] == ds.sizes["step"] == n - 1
    assert np.all(np.isfinite(ds["gear.x_p"].values))
    assert str(out) in stdout


@pytest.mark.slow
def test_cli_run_validate_plot(tmp_path, capsys):
    out = tmp_path / "cli"
    code = cli_main(
        [
            "run",
            str(QUICKSTART),
            "--out",
            str(out),
            "--backend",
            "inprocess",
            "--no-progress",
            *[a for s in SHORT for a in ("--set", s)],
        ]
    )
    assert code == 0
    assert str(out) in capsys.readouterr().out
    (out / "orbits.png").unlink()
    assert cli_main(["plot", str(out)]) == 0
    assert (out / "orbits.png").is_file()
    assert cli_main(["validate", str(QUICKSTART)]) == 0
    assert "OK" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"
    bad.write_text(QUICKSTART.read_text().replace("rtol = 1e-6", "rtol = -1"))
    assert cli_main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: master.rtol: -1 out of range" in err


def test_user_bearing_fmu_replaces_the_dampers(tmp_path, toy_fmus):
    bearing = toy_fmus["LinearBearing"]
    s = load_scenario(
        REPO / "scenarios" / "user_bearing.toml",
        [*SHORT, f"units.damper_p.fmu='{bearing}'", f"units.damper_g.fmu='{bearing}'"],
    )
    out = run_scenario(s, tmp_path / "user", progress=False, figures=False)
    assert out.status == "complete"
    ds = open_nc(out.folder)
    k, c = 2.0e7, 2.0e3  # the scenario's bearing parameters
    for body, unit in (("p", "damper_p"), ("g", "damper_g")):
        expected = -k * ds[f"gear.x_{body}"].values - c * ds[f"gear.vx_{body}"].values
        np.testing.assert_allclose(ds[f"{unit}.Fx"].values[1:], expected[1:], rtol=1e-9, atol=1e-9)
    m = read_manifest(out.folder)
    assert m["convergence"]["nonconverged_steps"] == 0
    assert json.dumps(m)  # serialisable


@pytest.mark.slow
def test_killed_run_keeps_complete_checkpoint_files(tmp_path):
    """SIGKILL cannot be caught: the last checkpoint is what survives, complete and readable, in the
    run's temporary sibling OUT.partial (OUT itself is only ever written whole)."""
    target = tmp_path / "killed"
    out = tmp_path / "killed.partial"
    cmd = [
        sys.executable,
        "-m",
        "gearcosim.cli",
        "run",
        str(QUICKSTART),
        "--backend",
        "inprocess",
        "--out",
        str(target),
        "--no-progress",
        "--checkpoint-seconds",
        "0.5",
        "--set",
        "time.n_mesh_periods=5000",
    ]
    proc = subprocess.Popen(
        cmd, env={**os.environ, "MPLBACKEND": "Agg"}, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.time() + 60
    while time.time() < deadline and "checkpoint" not in (
        read_manifest(out) if (out / "manifest.json").exists() else {}
    ):
        time.sleep(0.2)
    time.sleep(1.2)
    proc.kill()
    proc.wait(timeout=30)
    m = read_manifest(out)
    assert m["status"] == "running" and m["checkpoint"]["steps"] > 0
    ds = open_nc(out)  # complete file (atomic replace), whatever instant the kill hit
    assert ds.sizes["step"] >= m["checkpoint"]["steps"] > 0
    assert np.all(np.isfinite(ds["gear.x_p"].values))
    assert not target.exists()


@pytest.mark.fmu
def test_cli_dispatches_sweep_blocks_to_the_sweep_module(tmp_path, capsys):
    text = QUICKSTART.read_text() + (
        '\n[sweep]\nparameter = "w"\nvalues = [1.0, 1.1]\ndirections = ["up"]\n'
        'point = "duffing_standin:duffing_point"\n'
        "workers = 1\n[sweep.analysis]\ntransient_periods = 4\nmax_transient_periods = 4\n"
        "record_periods = 128\nsettle_block = 8\nk_max = 4\nlyapunov_periods = 0\nsteps_per_period = 16\n"
        "record_every = 1\norbit_periods = 2\npoincare_coords = [0, 1]\n"
    )
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    out = tmp_path / "sw"
    assert cli_main(["run", str(path), "--out", str(out), "--no-progress"]) == 0
    assert str(out) in capsys.readouterr().out
    summary = json.loads((out / "sweep.json").read_text())
    assert summary["computed"] == 2 and summary["point"] == "duffing_standin:duffing_point"
