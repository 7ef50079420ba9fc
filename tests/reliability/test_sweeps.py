"""Sweeps that fail, stop or share a folder: failed points counted and the exit code non-zero, workers
that die with their parent, resume after SIGKILL without loss or duplication, one sweep per folder,
damaged point and spec files (docs/reliability.md, "Sweeps")."""

from __future__ import annotations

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
from faultkit import QUICKSTART, cli, cli_process, digests, one_line, stop, wait_for
from gearcosim.study import SweepError, load_sweep, read_point, run_sweep, write_index
from gearcosim.study.storage import CorruptPoint

#: Short per-point analysis of the Duffing stand-in (tests/support/duffing_standin.py).
FAST = {
    "transient_periods": 50,
    "max_transient_periods": 50,
    "record_periods": 128,
    "lyapunov_periods": 0,
    "steps_per_period": 16,
    "record_every": 1,
    "settle_block": 16,
    "poincare_coords": [0, 1],
    "orbit_periods": 2,
}


def _block(**over) -> dict:
    b = {
        "parameter": "w",
        "values": [1.0, 1.1, 1.2],
        "point": "duffing_standin:duffing_point",
        "analysis": FAST,
    }
    return {**b, **over}


def _points(out: Path) -> dict[str, Path]:
    return {str(p.relative_to(out)): p for p in sorted((out / "points").rglob("*.npz")) if p.stem.isdigit()}


def _scenario(tmp_path: Path, **over) -> Path:
    """The quickstart with a [sweep] of the stand-in point function (TOML)."""
    block = _block(**over)
    lines = ["", "[sweep]"]
    for k, v in block.items():
        if k != "analysis":
            lines.append(f"{k} = {json.dumps(v)}")
    lines.append("[sweep.analysis]")
    lines += [f"{k} = {json.dumps(v)}" for k, v in block["analysis"].items()]
    p = tmp_path / "sweep.toml"
    p.write_text(QUICKSTART.read_text() + "\n".join(lines) + "\n")
    return p


def _run(scen: Path, out: Path, *extra) -> list:
    return ["run", scen, "--backend", "native", "--out", out, "--no-progress", *extra]


def test_a_sweep_whose_points_fail_exits_non_zero_and_says_how_many_and_why(tmp_path, capsys):
    scen = _scenario(tmp_path, point="fault_points:always_fails", directions=["up"], workers=1)
    out = tmp_path / "sw"
    code, stdout, err = cli(_run(scen, out), capsys)
    assert code == 1
    assert "sweep: 3 points computed, 0 resumed" in stdout
    line = one_line(err)
    assert "3 of 3 points failed (3 x RuntimeError: journal touches the ring" in line and "index.csv" in line
    summary = json.loads((out / "sweep.json").read_text())
    assert summary["failed"] == 3 and summary["stored"] == 3
    # resumed: nothing computed, and still non-zero while failed points are stored
    code, stdout, err = cli(_run(scen, out, "--resume"), capsys)
    assert code == 1 and "0 points computed, 3 resumed" in stdout and "3 of 3 points failed" in err


def test_a_sweep_folder_needs_resume_or_overwrite(tmp_path, capsys):
    scen = _scenario(tmp_path, directions=["up"], workers=1)
    out = tmp_path / "sw"
    assert cli(_run(scen, out), capsys)[0] == 0
    before = digests(out / "points")
    code, _, err = cli(_run(scen, out), capsys)
    assert code == 2 and "holds a sweep (3 points stored); give --resume" in one_line(err)
    code, stdout, _ = cli(_run(scen, out, "--resume"), capsys)
    assert code == 0 and "0 points computed, 3 resumed" in stdout and digests(out / "points") == before
    code, stdout, _ = cli(_run(scen, out, "--overwrite"), capsys)
    assert code == 0 and "3 points computed, 0 resumed" in stdout
    assert json.loads((out / "sweep.json").read_text())["runs"][0]["computed"] == 3  # a new history
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "data.txt").write_text("keep")
    code, _, err = cli(_run(scen, mine, "--overwrite"), capsys)
    assert code == 2 and "holds no sweep" in one_line(err) and (mine / "data.txt").read_text() == "keep"
    code, _, err = cli(_run(scen, out, "--resume", "--overwrite"), capsys)
    assert code == 2 and "exclude each other" in one_line(err)


@pytest.mark.slow
def test_a_second_sweep_on_the_same_folder_is_refused_at_once(tmp_path, capsys):
    values = [1.0 + 0.1 * i for i in range(20)]  # 0.5 s each: the first sweep is still running
    scen = _scenario(tmp_path, point="fault_points:sleepy", directions=["up"], workers=1, values=values)
    out = tmp_path / "sw"
    proc = cli_process(_run(scen, out))
    try:
        wait_for(lambda: len(_points(out)) >= 1 if (out / "points").exists() else False, proc=proc)
        t0 = time.perf_counter()
        code, _, err = cli(_run(scen, out, "--resume"), capsys)
        assert code == 2 and "in use by another process" in one_line(err)
        with pytest.raises(SweepError, match="in use by another process"):
            spec = load_sweep(_block(point="fault_points:sleepy", directions=["up"], values=values))
            run_sweep(spec, out, "serial", False)
        assert time.perf_counter() - t0 < 20  # at once: the first sweep lasts longer
        _, err = proc.communicate(timeout=120)
    finally:
        stop(proc)
    assert proc.returncode == 0, err
    assert len(_points(out)) == 20


def _children(pid: int) -> list[int]:
    with open(f"/proc/{pid}/task/{pid}/children") as fh:
        return [int(c) for c in fh.read().split()]


def _gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")  # a zombie is dead
    except (FileNotFoundError, ProcessLookupError):  # gone before or while /proc was read
        return True


@pytest.mark.slow
def test_workers_die_with_a_killed_parent_and_the_resume_loses_and_duplicates_nothing(tmp_path):
    block = _block(point="fault_points:sleepy", values=[1.0, 1.1, 1.2, 1.3, 1.4, 1.5], workers=2)
    out = tmp_path / "sw"
    script = textwrap.dedent(
        """
        import json, sys
        from gearcosim.study import load_sweep, run_sweep
        run_sweep(load_sweep(json.loads(sys.argv[1])), sys.argv[2], progress=False)  # 2 local workers
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script, json.dumps(block), str(out)])
    try:
        wait_for(lambda: (out / "points").exists() and len(_points(out)) >= 3, proc=proc)
        workers = _children(proc.pid)
        assert len(workers) >= 2
        os.kill(proc.pid, signal.SIGKILL)  # the parent alone, not its process group
        proc.wait(timeout=30)
        deadline = time.time() + 10
        while not all(_gone(w) for w in workers) and time.time() < deadline:
            time.sleep(0.1)
        assert all(_gone(w) for w in workers), "pool workers outlived their parent"
    finally:
        stop(proc)
    time.sleep(0.5)
    before = {k: (digests(p.parent)[p.name], p.stat().st_mtime_ns) for k, p in _points(out).items()}
    assert 3 <= len(before) < 12
    summary = run_sweep(load_sweep(block), out, executor="serial", progress=False)
    assert summary["skipped"] == len(before) and summary["computed"] == 12 - len(before)
    after = _points(out)
    assert len(after) == 12 and not list(out.rglob("*.tmp*"))
    for k, (dig, mtime) in before.items():  # nothing finished was written again
        assert digests(after[k].parent)[after[k].name] == dig and after[k].stat().st_mtime_ns == mtime
    logged = [json.loads(x) for f in (out / "chains").glob("*.jsonl") for x in f.read_text().splitlines()]
    assert len(logged) == len({(r["direction"], r["index"]) for r in logged}) == 12  # each point once


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_a_signal_stops_a_parallel_sweep_and_its_workers(tmp_path, capsys, sig):
    scen = _scenario(tmp_path, point="fault_points:sleepy", values=[1.0, 1.1, 1.2, 1.3], workers=2)
    out = tmp_path / "sw"
    proc = cli_process(_run(scen, out))
    try:
        wait_for(lambda: (out / "points").exists() and len(_points(out)) >= 2, proc=proc)
        workers = _children(proc.pid)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        stop(proc)
    line = one_line(err)
    assert proc.returncode == 130 and f"sweep interrupted (signal {sig.name})" in line, line
    assert "run again with --resume" in line
    assert all(_gone(w) for w in workers)
    stored = len(_points(out))
    assert 2 <= stored < 8
    code, stdout, _ = cli(_run(scen, out, "--resume"), capsys)
    assert code == 0 and f"{8 - stored} points computed, {stored} resumed" in stdout
    assert len(_points(out)) == 8


def test_a_damaged_point_file_is_named_moved_aside_and_computed_again(tmp_path, capsys):
    block = _block(directions=["up"])
    out = tmp_path / "sw"
    run_sweep(load_sweep(block), out, executor="serial", progress=False)
    victim = out / "points" / "000_up" / "00001.npz"
    original = read_point(victim)
    victim.write_bytes(victim.read_bytes()[:200])  # cut short
    with pytest.raises(CorruptPoint, match=r"00001\.npz: damaged point file"):
        read_point(victim)
    with pytest.raises(CorruptPoint, match=r"00001\.npz: damaged point file .*resume the sweep"):
        write_index(load_sweep(block), out)
    capsys.readouterr()
    summary = run_sweep(load_sweep(block), out, executor="serial", progress=False)
    err = capsys.readouterr().err
    assert "warning:" in err and "00001.npz: damaged point file" in err and "computing the point again" in err
    assert summary["computed"] == 1 and summary["skipped"] == 2
    assert summary["moved_aside"] == [str(victim) + ".corrupt"] and Path(summary["moved_aside"][0]).exists()
    again = read_point(victim)
    for k in ("y_final", "poincare", "orbit"):  # the same point (deterministic)
        np.testing.assert_array_equal(again[k], original[k])


def test_a_damaged_spec_file_is_refused_with_its_name(tmp_path, capsys):
    scen = _scenario(tmp_path, directions=["up"], workers=1)
    out = tmp_path / "sw"
    assert cli(_run(scen, out), capsys)[0] == 0
    (out / "sweep_spec.json").write_text('{"parameter": "w", "val')
    code, _, err = cli(_run(scen, out, "--resume"), capsys)
    line = one_line(err)
    assert code == 2 and "sweep_spec.json: unreadable (JSONDecodeError" in line and "--overwrite" in line
    (out / "sweep_spec.json").unlink()
    (out / "sweep.json").write_text("[1, 2")  # the summary: kept aside, the history starts again
    code, stdout, _ = cli(_run(scen, out, "--resume"), capsys)
    assert code == 0 and "0 points computed, 3 resumed" in stdout
    assert (out / "sweep.json.corrupt").read_text() == "[1, 2"


def test_pool_workers_are_known_by_the_pids_they_report_and_killed_by_them():
    """The local executor's workers, tracked without the pool's private process table: each reports
    its pid from the initializer; ``kill`` ends exactly the live reported children."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, wait

    from gearcosim.study.executors import WorkerPids, start_worker

    context = mp.get_context("fork")
    workers = WorkerPids(context)
    pool = ProcessPoolExecutor(
        2, mp_context=context, initializer=start_worker, initargs=(os.getpid(), workers.queue)
    )
    try:
        seen = {f.result() for f in [pool.submit(os.getpid) for _ in range(6)]}
        running = [pool.submit(time.sleep, 60) for _ in range(2)]
        deadline = time.time() + 30  # the second worker may still be starting
        while len(workers.reported()) < 2 and time.time() < deadline:
            time.sleep(0.05)
        assert workers.reported() >= seen and len(workers.reported()) == 2
        assert sorted(workers.kill()) == sorted(workers.reported())
        done, _ = wait(running, timeout=30)
        assert len(done) == 2  # the sleeps ended by the kill, not after 60 s
        deadline = time.time() + 10  # SIGKILL is delivered asynchronously
        while not all(_gone(pid) for pid in workers.reported()) and time.time() < deadline:
            time.sleep(0.05)
        assert all(_gone(pid) for pid in workers.reported())
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    assert workers.kill() == []  # nothing live is left to signal
    workers.close()
