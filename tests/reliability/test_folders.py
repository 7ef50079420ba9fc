"""The output-folder policy: an earlier run is refused unless --overwrite, two runs never mix, a second
concurrent run is refused at once, names cannot escape, unusable folders are one line each
(docs/reliability.md, "Output folders")."""

from __future__ import annotations

import json
import os
import signal
import time

import pytest
from faultkit import (
    QUICKSTART,
    SHORT,
    checkpointed,
    cli,
    cli_process,
    digests,
    manifest,
    one_line,
    sets,
    stop,
    wait_for,
)
from gearcosim.run import RunFolderError, claim_run_folder, run_scenario, safe_name
from gearcosim.scenario import load_scenario

RUN = ["run", QUICKSTART, "--backend", "inprocess", *sets(SHORT), "--no-progress"]
LONG = ["time.n_mesh_periods=5000", "outputs.figures=false"]


@pytest.mark.slow
def test_a_second_run_is_refused_and_the_first_run_is_unchanged(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli([*RUN, "--out", out], capsys)[0] == 0
    before = digests(out)
    code, _, err = cli([*RUN, "--out", out, "--set", "gear.speed_rpm=6000"], capsys)
    assert code == 2
    line = one_line(err)
    assert "holds an earlier run (status complete" in line and "--overwrite" in line
    assert digests(out) == before
    assert not (tmp_path / "run.partial").exists()


@pytest.mark.slow
def test_overwrite_replaces_the_whole_folder(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli([*RUN, "--out", out], capsys)[0] == 0
    first = manifest(out)
    assert (out / "orbits.png").is_file() and (out / "timeseries.csv").is_file()
    # a rerun without figures and without CSV: none of the earlier run's files may survive beside it
    code, _, _ = cli(
        [*RUN, "--out", out, "--overwrite", "--no-figures", "--set", "outputs.csv=false"], capsys
    )
    assert code == 0
    second = manifest(out)
    assert (
        second["started"] >= first["started"]
        and second["scenario"]["overrides"] != first["scenario"]["overrides"]
    )
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "timeseries.nc"]
    assert [p.name for p in tmp_path.iterdir() if p.name != "run"] == []  # no partial, no lock, no old copy


@pytest.mark.slow
def test_a_folder_that_holds_no_run_is_never_replaced(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    for extra in ([], ["--overwrite"]):
        code, _, err = cli([*RUN, "--out", out, *extra], capsys)
        assert code == 2 and "holds no run" in one_line(err)
    assert (out / "notes.txt").read_text() == "my notes" and len(list(out.iterdir())) == 1
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli([*RUN, "--out", empty], capsys)[0] == 0  # an empty folder is used


@pytest.mark.slow
def test_an_interrupted_rerun_leaves_the_earlier_run_intact_until_it_ends(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli([*RUN, "--out", out], capsys)[0] == 0
    before = digests(out)
    proc = cli_process([*RUN, "--out", out, "--overwrite", *sets(LONG), "--checkpoint-seconds", "0.3"])
    try:
        wait_for(checkpointed(tmp_path / "run.partial", 1), proc=proc)
        assert digests(out) == before  # while the rerun runs, OUT is the earlier run, whole
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        stop(proc)
    assert proc.returncode == 130 and "interrupted" in one_line(err)
    m = manifest(out)
    assert m["status"] == "interrupted"
    assert not (out / "orbits.png").exists()  # the rerun replaced the folder whole: no old figures
    assert not (tmp_path / "run.partial").exists()


@pytest.mark.slow
def test_two_runs_on_one_folder_at_once_the_second_is_refused_at_once(tmp_path, capsys):
    out = tmp_path / "run"
    proc = cli_process([*RUN, "--out", out, *sets(LONG), "--checkpoint-seconds", "0.3"])
    try:
        wait_for(checkpointed(tmp_path / "run.partial", 1), proc=proc)
        t0 = time.perf_counter()
        code, _, err = cli([*RUN, "--out", out], capsys)
        assert time.perf_counter() - t0 < 20.0  # at once: the first run would last minutes
        line = one_line(err)
        assert code == 2 and "in use by another process" in line and f"pid {proc.pid}" in line
        # the library refuses it the same way
        with pytest.raises(RunFolderError, match="in use by another process"):
            run_scenario(load_scenario(QUICKSTART, SHORT, backend="inprocess"), out, progress=False)
        assert proc.poll() is None  # the first run is unaffected
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=120)
    finally:
        stop(proc)
    assert proc.returncode == 130 and manifest(out)["status"] == "interrupted"


@pytest.mark.slow
def test_a_killed_run_leaves_its_checkpoint_in_the_partial_folder_and_blocks_the_next_run(tmp_path, capsys):
    out = tmp_path / "run"
    proc = cli_process([*RUN, "--out", out, *sets(LONG), "--checkpoint-seconds", "0.3"])
    try:
        wait_for(checkpointed(tmp_path / "run.partial", 100), proc=proc)
    finally:
        stop(proc, signal.SIGKILL)
    partial = tmp_path / "run.partial"
    m = manifest(partial)
    assert m["status"] == "running" and m["checkpoint"]["steps"] >= 100 and not out.exists()
    import xarray as xr

    with xr.open_dataset(partial / "timeseries.nc", engine="h5netcdf") as ds:  # complete, readable
        assert ds.sizes["time"] == m["checkpoint"]["steps"] + 1
    code, _, err = cli([*RUN, "--out", out], capsys)
    line = one_line(err)
    assert code == 2 and "killed before it ended" in line and "last checkpoint at t = " in line
    assert cli([*RUN, "--out", out, "--overwrite"], capsys)[0] == 0
    assert manifest(out)["status"] == "complete" and not partial.exists()


def test_a_scenario_name_cannot_leave_the_results_folder(tmp_path, capsys, monkeypatch):
    text = QUICKSTART.read_text().replace('name = "quickstart"', 'name = "../../escape"')
    scen = tmp_path / "s.toml"
    scen.write_text(text)
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    code, stdout, _ = cli(["run", scen, "--backend", "inprocess", *sets(SHORT), "--no-progress"], capsys)
    assert code == 0
    folder = (work / stdout.strip()).resolve()
    assert folder.parent == work / "results" and folder.name.startswith("escape-")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "s.toml"]
    assert safe_name("../../escape") == "escape" and safe_name("a b/c\\d") == "a_b_c_d"
    assert safe_name("..") == "run" and safe_name(".hidden") == "hidden"


def test_out_at_a_file_under_a_file_or_in_a_read_only_folder_is_one_line(tmp_path, capsys, read_only_dir):
    f = tmp_path / "file"
    f.write_text("x")
    for out, fragment in (
        (f, "is a file, not a folder"),
        (f / "sub", "is a file, not a folder"),
        (read_only_dir / "run", "Read-only file system" if os.geteuid() == 0 else "Permission denied"),
    ):
        code, _, err = cli([*RUN, "--out", out], capsys)
        line = one_line(err)
        assert code == 2 and line.startswith("gearcosim run: refused: ") and fragment in line, line
    assert f.read_text() == "x"


def test_the_lock_is_released_by_a_killed_holder_and_nests_in_one_process(tmp_path):
    import subprocess
    import sys

    from gearcosim.run.outdir import folder_lock

    out = tmp_path / "run"
    code = (
        "import sys, time; from gearcosim.run import claim_run_folder; "
        f"t = claim_run_folder({str(out)!r}); print('held', flush=True); time.sleep(60)"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "held"
        with pytest.raises(RunFolderError, match="in use by another process"):
            claim_run_folder(out)
    finally:
        stop(proc, signal.SIGKILL)
    assert (tmp_path / ".run.lock").exists()  # left by the killed holder, and no obstacle:
    (tmp_path / "run.partial").rmdir()
    target = claim_run_folder(out)
    assert json.loads((tmp_path / ".run.lock").read_text())["pid"] > 0
    with folder_lock(out, "study folder"):  # taken again in this process (a study, then its sweep)
        assert json.loads((tmp_path / ".run.lock").read_text())["pid"] == os.getpid()
    probe = "from gearcosim.run.outdir import folder_lock\nwith folder_lock({!r}, 'x'): pass"
    other = subprocess.run([sys.executable, "-c", probe.format(str(out))], capture_output=True, text=True)
    assert other.returncode != 0 and "in use by another process" in other.stderr  # still held
    target.release()
    assert not (tmp_path / ".run.lock").exists()


@pytest.mark.slow
def test_two_runs_of_one_name_in_the_same_second_get_two_folders(tmp_path, capsys, monkeypatch):
    import datetime as dt

    import gearcosim.commands.run as run_command

    class FrozenClock:
        UTC = dt.UTC

        class datetime:
            @staticmethod
            def now(tz=None):
                return dt.datetime(2026, 1, 2, 3, 4, 5, tzinfo=dt.UTC)

    monkeypatch.setattr(run_command, "_dt", FrozenClock)
    monkeypatch.chdir(tmp_path)
    folders = []
    for _ in range(2):
        code, stdout, _ = cli(RUN, capsys)
        assert code == 0
        folders.append(stdout.strip())
    assert folders == ["results/quickstart-20260102T030405Z", "results/quickstart-20260102T030405Z-2"]
