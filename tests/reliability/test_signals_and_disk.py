"""Signals and full disks: SIGKILL of a native run keeps its last checkpoint, SIGHUP stops cleanly,
the FMUs a killed run unpacked are removed by the next run, and a full disk (a tiny tmpfs where we may
mount one, a size-limited file everywhere) is one line with the manifest ``failed``
(docs/reliability.md, "Signals" and "Files")."""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import tempfile
import time

import pytest
import xarray as xr
from faultkit import (
    QUICKSTART,
    SHORT,
    checkpointed,
    cli,
    cli_process,
    manifest,
    one_line,
    sets,
    stop,
    wait_for,
)
from gearcosim.run import run_scenario
from gearcosim.run.scratch import remove_stale_scratch
from gearcosim.scenario import load_scenario


@pytest.mark.slow
def test_a_sigkilled_native_run_keeps_its_last_checkpoint(tmp_path):
    """The native backend writes checkpoints as the co-simulation does (the issue: it left nothing)."""
    out = tmp_path / "nat"
    args = [
        "run",
        QUICKSTART,
        "--backend",
        "native",
        "--out",
        out,
        "--no-progress",
        "--checkpoint-seconds",
        "0.2",
    ]
    proc = cli_process([*args, *sets(["time.n_mesh_periods=20000", "outputs.figures=false"])])
    partial = tmp_path / "nat.partial"
    try:
        wait_for(checkpointed(partial, 1000), proc=proc, timeout=120)
    finally:
        stop(proc, signal.SIGKILL)
    m = manifest(partial)
    assert m["status"] == "running" and m["checkpoint"]["steps"] >= 1000
    with xr.open_dataset(partial / "timeseries.nc", engine="h5netcdf") as ds:
        assert ds.sizes["time"] == m["checkpoint"]["steps"] + 1
        assert float(ds["time"][-1]) == pytest.approx(m["checkpoint"]["t"], rel=1e-12)


@pytest.mark.slow
def test_sighup_stops_a_run_cleanly(tmp_path):
    out = tmp_path / "hup"
    args = [
        "run",
        QUICKSTART,
        "--backend",
        "inprocess",
        "--out",
        out,
        "--no-progress",
        "--checkpoint-seconds",
        "0.3",
    ]
    proc = cli_process([*args, *sets(["time.n_mesh_periods=5000"])])
    try:
        wait_for(checkpointed(tmp_path / "hup.partial", 1), proc=proc)
        proc.send_signal(signal.SIGHUP)
        _, err = proc.communicate(timeout=120)
    finally:
        stop(proc)
    assert proc.returncode == 130 and "interrupted (signal SIGHUP)" in one_line(err)
    m = manifest(out)
    assert m["status"] == "interrupted" and m["completed"]["steps"] > 0


@pytest.mark.slow
@pytest.mark.fmu
def test_the_next_run_removes_what_a_killed_run_unpacked(tmp_path, monkeypatch):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    out = tmp_path / "fmu"
    args = [
        "run",
        QUICKSTART,
        "--backend",
        "fmu",
        "--out",
        out,
        "--no-progress",
        "--checkpoint-seconds",
        "0.3",
    ]
    proc = cli_process([*args, *sets(["time.n_mesh_periods=5000"])], env={"TMPDIR": str(tmp)})
    try:
        wait_for(checkpointed(tmp_path / "fmu.partial", 1), proc=proc, timeout=120)
        left = [p for p in tmp.iterdir() if p.name.startswith(f"gcs-run-{proc.pid}-")]
        assert len(left) == 1 and len([p for p in left[0].iterdir() if p.is_dir()]) == 3  # 3 units' FMUs
    finally:
        stop(proc, signal.SIGKILL)
    assert left[0].exists()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    o = run_scenario(load_scenario(QUICKSTART, SHORT), tmp_path / "next", progress=False, figures=False)
    assert o.status == "complete"
    assert not left[0].exists() and not [p for p in tmp.iterdir() if p.name.startswith("gcs")]
    assert remove_stale_scratch(tmp) == []


@pytest.mark.slow
def test_a_full_disk_fails_the_run_in_one_line_and_keeps_the_last_checkpoint(tiny_disk, capsys):
    out = tiny_disk / "run"
    args = ["run", QUICKSTART, "--backend", "inprocess", "--out", out, "--no-progress"]
    code, _, err = cli([*args, *sets(["time.n_mesh_periods=100"])], capsys)
    line = one_line(err)
    assert code == 1 and "No space left on device" in line and "the last checkpoint" in line
    m = manifest(out)
    assert m["status"] == "failed" and "No space left on device" in m["error"]
    with xr.open_dataset(out / "timeseries.nc", engine="h5netcdf") as ds:  # the checkpoint at the start
        assert ds.sizes["time"] == m["checkpoint"]["steps"] + 1
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def _limit_file_size() -> None:  # in the child: files larger than 300 kB cannot be written
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # write() then fails with EFBIG instead of a kill
    resource.setrlimit(resource.RLIMIT_FSIZE, (300_000, 300_000))


@pytest.mark.slow
def test_a_size_limited_file_fails_the_run_in_one_line(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "gearcosim.cli", "run", str(QUICKSTART), "--backend", "inprocess"]
    cmd += ["--out", str(out), "--no-progress", *sets(["time.n_mesh_periods=100"])]
    r = subprocess.run(
        cmd,
        capture_output=True,
        text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
        preexec_fn=_limit_file_size,
        timeout=300,
    )
    line = one_line(r.stderr)
    assert r.returncode == 1 and "File too large" in line and "timeseries.nc" in line
    m = manifest(out)
    assert m["status"] == "failed" and "File too large" in m["error"]


def test_the_data_files_of_a_checkpoint_are_written_all_or_none(tmp_path):
    import errno

    from gearcosim.files import write_atomic_group

    a, b = tmp_path / "a.nc", tmp_path / "b.csv"
    write_atomic_group([(a, lambda p: p.write_text("old a")), (b, lambda p: p.write_text("old b"))])

    def full(p):
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError, match="No space left on device") as exc:
        write_atomic_group([(a, lambda p: p.write_text("new a")), (b, full)])
    assert exc.value.filename == str(b)  # named, not its temporary file
    assert a.read_text() == "old a" and b.read_text() == "old b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.nc", "b.csv"]  # no temporary left


def _has_checkpoint(folder) -> bool:
    """The first checkpoint (written right after set-up, before the native engine compiles)."""
    try:
        return "checkpoint" in manifest(folder)
    except (OSError, ValueError):
        return False


def _native_during_compilation(tmp_path, name: str, **kw):
    """A native run stopped in its compilation (seconds, no step taken yet): the stop flag is not
    checked there, so only a second signal can stop it before the first step. The native kernels are
    cached on disk: an empty numba cache of its own makes the run compile them (cold start)."""
    out = tmp_path / name
    args = ["run", QUICKSTART, "--backend", "native", "--out", out, "--no-progress", "--no-figures"]
    env = {"NUMBA_CACHE_DIR": str(tmp_path / f"numba-cold-{name}"), **kw.pop("env", {})}
    proc = cli_process([*args, *sets(["time.n_mesh_periods=20"])], env=env, **kw)
    return out, proc


@pytest.mark.slow
def test_a_second_signal_stops_at_once(tmp_path):
    out, proc = _native_during_compilation(tmp_path, "twice")
    try:
        wait_for(lambda: _has_checkpoint(tmp_path / "twice.partial"), proc=proc, poll=0.02)  # compiling
        proc.send_signal(signal.SIGTERM)
        time.sleep(0.3)
        assert proc.poll() is None  # the first signal is a flag: the compilation goes on
        second = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        waited = time.perf_counter() - second
    finally:
        stop(proc)
    assert proc.returncode == 130, err
    assert "interrupted (signal SIGINT (second)) at t = 0 s" in one_line(err)
    assert waited < 5, f"{waited:.1f} s after the second signal"
    m = manifest(out)
    assert m["status"] == "interrupted" and m["completed"]["steps"] == 0


@pytest.mark.slow  # a run in a subprocess until its second checkpoint: ~4.6 s of CPU and the waits
def test_a_signal_the_process_ignores_stays_ignored(tmp_path):
    """``nohup gearcosim run ...``: SIGHUP ignored before the run starts stays ignored (the run
    completes); SIGTERM still stops it."""
    out = tmp_path / "nohup"
    args = ["run", QUICKSTART, "--backend", "inprocess", "--out", out, "--no-progress"]
    args += ["--checkpoint-seconds", "0.3", *sets(["time.n_mesh_periods=5000"])]
    proc = cli_process(args, preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_IGN))
    try:
        wait_for(checkpointed(tmp_path / "nohup.partial", 1), proc=proc)
        proc.send_signal(signal.SIGHUP)
        steps = manifest(tmp_path / "nohup.partial")["checkpoint"]["steps"]
        wait_for(checkpointed(tmp_path / "nohup.partial", steps + 1), proc=proc)  # still running
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        stop(proc)
    assert proc.returncode == 130 and "interrupted (signal SIGTERM)" in one_line(err), err
    assert manifest(out)["status"] == "interrupted"


@pytest.mark.fmu
@pytest.mark.parametrize("backend", ["fmu", "inprocess"])
def test_a_sigkilled_cosimulation_keeps_its_last_checkpoint(tmp_path, backend):
    """'SIGKILL, any backend': the co-simulation backends' folders, as the native one's above."""
    out = tmp_path / backend
    args = ["run", QUICKSTART, "--backend", backend, "--out", out, "--no-progress"]
    args += ["--checkpoint-seconds", "0.3", *sets(["time.n_mesh_periods=5000", "outputs.figures=false"])]
    proc = cli_process(args)
    partial = tmp_path / f"{backend}.partial"
    try:
        wait_for(checkpointed(partial, 50), proc=proc, timeout=180)
    finally:
        stop(proc, signal.SIGKILL)
    m = manifest(partial)
    assert m["status"] == "running" and m["checkpoint"]["steps"] >= 50
    with xr.open_dataset(partial / "timeseries.nc", engine="h5netcdf") as ds:
        assert ds.sizes["time"] == m["checkpoint"]["steps"] + 1
        assert float(ds["time"][-1]) == pytest.approx(m["checkpoint"]["t"], rel=1e-12)
    assert not out.exists()
