"""A single run killed before it ended resumes from its last checkpoint to the results of a run that
was not killed (``gearcosim run --resume OUT``, docs/reliability.md "Resuming a killed run").

The SIGKILL tests kill a command-line run in a subprocess after a checkpoint; the others stop a run in
this process at a checkpoint with an exception no handler catches (what a kill leaves: ``OUT.partial``
with the manifest ``running``, the checkpoint's files, and no end), which is faster and lets a test
choose the step. Results are compared with ``np.array_equal``: the resumed run does the same
arithmetic on the same numbers.
"""

from __future__ import annotations

import shutil
import signal
import subprocess
import zipfile

import numpy as np
import pytest
import xarray as xr
from faultkit import (
    QUICKSTART,
    REPO,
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
from gearcosim.run import ResumeError, RunFolder, resume_run, run_scenario
from gearcosim.run.resume import RESUME_FILE
from gearcosim.scenario import load_scenario

ELASTIC = REPO / "scenarios" / "quickstart_series.toml"


class _Killed(BaseException):
    """Stands for SIGKILL: no handler of the run catches it, so the run never reaches its end."""


def _kill_at_checkpoint(monkeypatch: pytest.MonkeyPatch, steps: int) -> None:
    """The next run in this process ends right after writing a checkpoint of at least ``steps`` steps."""
    write = RunFolder.write_manifest

    def write_then_die(self, **updates):
        path = write(self, **updates)
        cp = updates.get("checkpoint")
        if cp is not None and cp["steps"] >= steps:
            raise _Killed
        return path

    monkeypatch.setattr(RunFolder, "write_manifest", write_then_die)


def _killed_run(monkeypatch, scenario, out, steps: int):
    """Run ``scenario`` into ``out`` with a checkpoint at every step and stop it at ``steps``."""
    _kill_at_checkpoint(monkeypatch, steps)
    with pytest.raises(_Killed):
        run_scenario(scenario, out, progress=False, checkpoint_seconds=1e-9, figures=False)
    monkeypatch.undo()
    partial = out.with_name(out.name + ".partial")
    assert manifest(partial)["status"] == "running" and (partial / RESUME_FILE).is_file()
    return partial


def _same_results(a, b) -> None:
    """Two run folders hold the same data, bit for bit, and the same statistics."""
    with (
        xr.open_dataset(a / "timeseries.nc", engine="h5netcdf") as x,
        xr.open_dataset(b / "timeseries.nc", engine="h5netcdf") as y,
    ):
        assert dict(x.sizes) == dict(y.sizes)
        assert np.array_equal(x["time"].values, y["time"].values)
        for v in x.data_vars:
            assert np.array_equal(x[v].values, y[v].values), v
    if (a / "timeseries.csv").exists():
        assert (a / "timeseries.csv").read_bytes() == (b / "timeseries.csv").read_bytes()
    ma, mb = manifest(a), manifest(b)
    for key in ("status", "completed", "convergence", "contact"):
        assert ma.get(key) == mb.get(key), key


@pytest.mark.slow
@pytest.mark.parametrize(
    "path, sets_, at",
    [
        # every master state that persists across steps: IQN-ILS columns reused, the quadratic
        # predictor's two earlier steps
        (
            QUICKSTART,
            [*SHORT, "master.relaxation=iqn-ils", "master.iqn_reuse=2", "master.predictor=quadratic"],
            20,
        ),
        # the elastic ring: a damper with its own state (not memoryless), restored from its FMU state
        (ELASTIC, ["time.n_mesh_periods=1", "time.steps_per_mesh_period=16"], 6),
    ],
    ids=["iqn-ils-quadratic", "elastic-ring"],
)
def test_an_inprocess_run_stopped_at_a_checkpoint_resumes_to_the_same_results(
    tmp_path, monkeypatch, path, sets_, at
):
    scenario = load_scenario(path, sets_, backend="inprocess")
    whole = run_scenario(scenario, tmp_path / "whole", progress=False, figures=False)
    assert whole.status == "complete"
    partial = _killed_run(monkeypatch, scenario, tmp_path / "cut", at)
    outcome = resume_run(tmp_path / "cut", progress=False)
    assert outcome.status == "complete" and not partial.exists()
    for key, value in whole.arrays.items():
        assert np.array_equal(value, outcome.arrays[key]), key
    _same_results(tmp_path / "whole", tmp_path / "cut")
    m = manifest(tmp_path / "cut")
    assert [(r["from_step"]) for r in m["resumed"]] == [at]
    assert not (tmp_path / "cut" / RESUME_FILE).exists()  # a run that ended cannot resume


def _whole_and_killed(tmp_path, capsys, args: list, after_steps: int):
    """The quickstart run whole into ``whole/``, then again into ``cut/`` with checkpoints every 0.05 s,
    SIGKILLed once a checkpoint holds ``after_steps`` steps; returns the cut folder and its process."""
    code, _, _ = cli(["run", QUICKSTART, "--out", tmp_path / "whole", *args], capsys)
    assert code == 0
    out = tmp_path / "cut"
    proc = cli_process(["run", QUICKSTART, "--out", out, "--checkpoint-seconds", "0.05", *args])
    try:
        wait_for(checkpointed(tmp_path / "cut.partial", after_steps), proc=proc, timeout=300)
    finally:
        stop(proc, signal.SIGKILL)
    return out, proc


@pytest.mark.slow
def test_a_sigkilled_native_run_resumes_to_the_results_of_an_uninterrupted_one(tmp_path, capsys):
    """The issue's case on the native backend: SIGKILL after a checkpoint, ``--resume OUT``."""
    args = ["--backend", "native", "--no-progress", "--no-figures", *sets(["time.n_mesh_periods=600"])]
    out, proc = _whole_and_killed(tmp_path, capsys, args, 3000)
    cp = manifest(tmp_path / "cut.partial")["checkpoint"]
    assert proc.returncode == -signal.SIGKILL and 3000 <= cp["steps"] < 19200
    code, _, err = cli(["run", QUICKSTART, "--out", out, *args], capsys)  # a new run says how to resume
    assert code == 2 and f"continue it with gearcosim run --resume {out}, or" in one_line(err)
    code, stdout, err = cli(["run", "--resume", out, "--no-progress"], capsys)
    assert code == 0 and stdout.strip() == str(out), err
    _same_results(tmp_path / "whole", out)
    resumed = manifest(out)["resumed"]
    assert len(resumed) == 1 and resumed[0]["from_step"] >= cp["steps"]
    assert not (tmp_path / "cut.partial").exists()
    assert not list(out.glob("*.png"))  # the killed run's --no-figures is kept


@pytest.mark.slow
@pytest.mark.fmu
def test_a_sigkilled_fmu_run_resumes_to_the_results_of_an_uninterrupted_one(tmp_path, capsys):
    """The co-simulation through the FMUs: every unit's state serialized (fmi2SerializeFMUstate)."""
    args = ["--backend", "fmu", "--no-progress", "--no-figures", *sets(["time.n_mesh_periods=12"])]
    out, proc = _whole_and_killed(tmp_path, capsys, args, 100)
    assert (
        proc.returncode == -signal.SIGKILL and manifest(tmp_path / "cut.partial")["checkpoint"]["steps"] < 384
    )
    code, _, err = cli(["run", "--resume", out, "--no-progress"], capsys)
    assert code == 0, err
    _same_results(tmp_path / "whole", out)
    assert manifest(out)["resumed"][0]["from_step"] >= 100


# --- refusals -------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    """A run stopped at its checkpoint of step 10 (inprocess, 48 steps), to copy for each refusal."""
    root = tmp_path_factory.mktemp("killed")
    mp = pytest.MonkeyPatch()
    try:
        _killed_run(mp, load_scenario(QUICKSTART, SHORT, backend="inprocess"), root / "run", 10)
    finally:
        mp.undo()
    return root / "run.partial"


def _copy(killed, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(killed, tmp_path / "run.partial")
    return out


def _refused(args, capsys) -> str:
    code, _, err = cli(["run", "--resume", *args, "--no-progress"], capsys)
    assert code == 2, err
    line = one_line(err)
    assert line.startswith("gearcosim run: refused: ") or line.startswith("gearcosim run: --resume"), line
    return line


def test_resuming_a_folder_without_a_checkpoint_is_refused(killed, tmp_path, capsys):
    out = _copy(killed, tmp_path)
    (tmp_path / "run.partial" / RESUME_FILE).unlink()
    line = _refused([out], capsys)
    assert f"has no checkpoint to resume from (no {RESUME_FILE}" in line and "--overwrite" in line


@pytest.mark.parametrize("damage", ["cut", "flipped"])
def test_a_damaged_resume_file_is_refused_by_name(killed, tmp_path, capsys, damage):
    out = _copy(killed, tmp_path)
    f = tmp_path / "run.partial" / RESUME_FILE
    data = bytearray(f.read_bytes())
    if damage == "cut":
        data = data[: len(data) // 2]
    else:  # a byte in the middle of the gear's state: numpy would not notice, the zip's CRC does
        with zipfile.ZipFile(f) as z:
            info = z.getinfo("master/unit/gear.npy")
        off = info.header_offset
        start = off + 30 + int.from_bytes(data[off + 26 : off + 28], "little")
        start += int.from_bytes(data[off + 28 : off + 30], "little")
        data[start + info.file_size // 2] ^= 0xFF
    f.write_bytes(bytes(data))
    line = _refused([out], capsys)
    assert f"{f}: damaged resume file (" in line, line
    assert damage == "cut" or "(CRC mismatch)" in line
    assert manifest(tmp_path / "run.partial")["status"] == "running"  # left as it was


def test_a_run_that_ended_is_not_resumed(tmp_path, capsys):
    out = tmp_path / "done"
    o = run_scenario(load_scenario(QUICKSTART, SHORT, backend="native"), out, progress=False, figures=False)
    assert o.status == "complete"
    line = _refused([out], capsys)
    assert "holds a run that ended (status complete): there is nothing to resume" in line


def test_a_folder_that_is_not_a_run_or_nothing_at_all_is_refused(tmp_path, capsys):
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    assert "is not a run folder (no gearcosim manifest.json)" in _refused([tmp_path / "other"], capsys)
    assert "no run to resume at" in _refused([tmp_path / "missing"], capsys)
    (tmp_path / "junk.partial").mkdir()
    assert "holds no run (no readable gearcosim manifest.json)" in _refused([tmp_path / "junk"], capsys)
    assert (tmp_path / "other" / "notes.txt").read_text() == "mine"


def test_other_code_or_packages_are_refused_naming_what_differs(killed, tmp_path, capsys, monkeypatch):
    out = _copy(killed, tmp_path)
    monkeypatch.setattr("gearcosim.run.resume.code_digest", lambda: "0123456789abcdef")
    line = _refused([out], capsys)
    assert "the code, packages or scenario differ from those the run started with (code: " in line
    assert "-> 0123456789abcdef" in line


def test_a_scenario_given_must_be_the_runs_own(killed, tmp_path, capsys):
    out = _copy(killed, tmp_path)
    code, _, err = cli(
        [
            "run",
            QUICKSTART,
            "--out",
            out,
            "--resume",
            "--backend",
            "inprocess",
            *sets([*SHORT, "gear.T_p=600"]),
        ],
        capsys,
    )
    assert code == 2 and "the scenario given is not the one the run in" in one_line(err)
    assert "scenario: " in err
    line = _refused([out, "--set", "gear.T_p=600"], capsys)
    assert "--resume OUT continues the run with the scenario, overrides and backend it started with" in line


def test_a_run_still_going_on_is_not_resumed(killed, tmp_path, capsys):
    out = _copy(killed, tmp_path)
    holder = subprocess.Popen(["flock", str(tmp_path / ".run.lock"), "sleep", "60"])
    try:
        wait_for(lambda: (tmp_path / ".run.lock").exists(), timeout=10)
        line = _refused([out], capsys)
    finally:
        holder.kill()
        holder.wait()
    assert "is in use by another process" in line


def test_resume_from_the_library_raises_resume_error(tmp_path):
    with pytest.raises(ResumeError, match="no run to resume"):
        resume_run(tmp_path / "none", progress=False)


@pytest.mark.slow
@pytest.mark.fmu
def test_a_unit_that_cannot_serialize_its_state_makes_the_run_not_resumable(tmp_path, monkeypatch, capsys):
    """The user bearing built with pythonfmu's defaults (canSerializeFMUstate false): said at the start,
    and --resume refused with that reason."""
    from orch_toys import build_fmu

    (tmp_path / "scenarios").mkdir()
    shutil.copy(REPO / "scenarios" / "user_bearing.toml", tmp_path / "scenarios" / "user_bearing.toml")
    build_fmu("LinearBearing", tmp_path / "build" / "user_fmus")
    scenario = load_scenario(tmp_path / "scenarios" / "user_bearing.toml", SHORT)
    _kill_at_checkpoint(monkeypatch, 5)
    with pytest.raises(_Killed):
        run_scenario(scenario, tmp_path / "run", progress=False, checkpoint_seconds=1e-9, figures=False)
    monkeypatch.undo()
    m = manifest(tmp_path / "run.partial")
    assert m["resume"]["resumable"] is False and "damper_p" in m["resume"]["reason"]
    assert not (tmp_path / "run.partial" / RESUME_FILE).exists()
    line = _refused([tmp_path / "run"], capsys)
    assert "cannot be resumed: unit(s) damper_p" in line and "canSerializeFMUstate is false" in line


def test_a_unit_state_the_unit_refuses_is_refused_and_the_folder_left_as_it_was(killed, tmp_path, capsys):
    """Bytes that pass the file's checks but are no state of the gear (another FMU, a bad edit)."""
    out = _copy(killed, tmp_path)
    f = tmp_path / "run.partial" / RESUME_FILE
    with np.load(f, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["master/unit/gear"] = np.frombuffer(b"not a state of the gear", dtype=np.uint8)
    with open(f, "wb") as fh:
        np.savez(fh, **arrays)
    before = (tmp_path / "run.partial" / "manifest.json").read_bytes()
    line = _refused([out], capsys)
    assert (
        f"{f}: the saved state cannot be restored (UnitError: unit 'gear'" in line and "state refused" in line
    )
    assert (tmp_path / "run.partial" / "manifest.json").read_bytes() == before and f.exists()


@pytest.mark.slow  # a run through the FMUs with checkpoints (~8 s)
def test_a_unit_that_fails_to_serialize_its_state_does_not_fail_the_run(tmp_path, monkeypatch):
    """The run goes on, not resumable from then on, and its manifest says why."""
    from gearcosim.cosim.inprocess_unit import InProcessUnit
    from gearcosim.cosim.units import UnitError

    def refuse(self):
        raise UnitError(f"unit {self.name!r}: serializeFMUstate failed")

    monkeypatch.setattr(InProcessUnit, "serialize_state", refuse)
    scenario = load_scenario(QUICKSTART, SHORT, backend="inprocess")
    o = run_scenario(scenario, tmp_path / "run", progress=False, checkpoint_seconds=1e-9, figures=False)
    assert o.status == "complete"
    entry = manifest(tmp_path / "run")["resume"]
    assert entry["resumable"] is False
    assert entry["reason"] == "saving the state at t = 0 s failed: unit 'gear': serializeFMUstate failed"


def test_resume_options_that_contradict_each_other_are_refused(tmp_path, capsys):
    line = _refused([QUICKSTART], capsys)
    assert f"--resume OUT takes a run folder, and {QUICKSTART} is a file" in line
    assert "gearcosim run SCENARIO --out OUT --resume" in line
    line = _refused([tmp_path / "a", "--out", tmp_path / "b"], capsys)
    assert f"--resume {tmp_path / 'a'} and --out {tmp_path / 'b'} name two folders" in line
    code, _, err = cli(["run", QUICKSTART, "--resume", "--no-progress"], capsys)
    assert code == 2 and "--resume needs the run folder: gearcosim run --resume OUT" in one_line(err)


def test_a_resume_removes_the_temporaries_the_kill_left_and_completes_bit_for_bit(killed, tmp_path, capsys):
    out = _copy(killed, tmp_path)
    half = tmp_path / "run.partial" / ".timeseries.nc.k1ll3d.tmp"  # a write the kill cut short
    half.write_bytes(b"\x89HDF")
    code, stdout, err = cli(["run", "--resume", out, "--no-progress"], capsys)
    assert code == 0 and stdout.strip() == str(out), err
    assert not list(out.glob(".*")) and manifest(out)["status"] == "complete"
    assert manifest(out)["resumed"][0]["from_step"] == 10 and manifest(out)["completed"]["steps"] == 48
    whole = run_scenario(
        load_scenario(QUICKSTART, SHORT, backend="inprocess"), tmp_path / "whole", progress=False
    )
    assert whole.status == "complete"
    _same_results(tmp_path / "whole", out)


# --- a run stopped by a signal (Ctrl-C, SIGTERM, SIGHUP) ------------------------------------------
def _signal_at_checkpoint(monkeypatch: pytest.MonkeyPatch, steps: int, sig=signal.SIGINT) -> None:
    """Send ``sig`` to this process once a checkpoint of at least ``steps`` steps is written."""
    import os

    write = RunFolder.write_manifest
    sent = []

    def write_then_signal(self, **updates):
        path = write(self, **updates)
        cp = updates.get("checkpoint")
        if cp is not None and cp["steps"] >= steps and not sent:
            sent.append(cp["steps"])
            os.kill(os.getpid(), sig)
        return path

    monkeypatch.setattr(RunFolder, "write_manifest", write_then_signal)


def _interrupted_run(monkeypatch, scenario, out, steps: int, sig=signal.SIGINT):
    _signal_at_checkpoint(monkeypatch, steps, sig)
    o = run_scenario(scenario, out, progress=False, checkpoint_seconds=1e-9, figures=False)
    monkeypatch.undo()
    return o


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_run_keeps_its_state_and_resumes_to_the_same_results(tmp_path, monkeypatch, sig):
    """Stopped by a signal at a step, the run stores its state there (the folder is moved into place,
    status interrupted): ``--resume`` takes it up from that step, not from an earlier checkpoint."""
    scenario = load_scenario(QUICKSTART, SHORT, backend="inprocess")
    whole = run_scenario(scenario, tmp_path / "whole", progress=False, figures=False)
    o = _interrupted_run(monkeypatch, scenario, tmp_path / "cut", 10, sig)
    m = manifest(tmp_path / "cut")
    assert o.status == "interrupted" and o.resumable and m["status"] == "interrupted"
    assert (tmp_path / "cut" / RESUME_FILE).is_file() and m["checkpoint"]["steps"] == 11
    outcome = resume_run(tmp_path / "cut", progress=False)
    assert outcome.status == "complete" and not (tmp_path / "cut.partial").exists()
    for key, value in whole.arrays.items():
        assert np.array_equal(value, outcome.arrays[key]), key
    _same_results(tmp_path / "whole", tmp_path / "cut")
    m = manifest(tmp_path / "cut")
    assert [r["from_step"] for r in m["resumed"]] == [11] and m["status"] == "complete"
    assert m["interrupted"] is False and m["error"] is None
    assert not (tmp_path / "cut" / RESUME_FILE).exists()


def test_the_command_line_says_how_to_continue_an_interrupted_run(tmp_path, monkeypatch, capsys):
    scenario = load_scenario(QUICKSTART, SHORT, backend="inprocess")
    o = _interrupted_run(monkeypatch, scenario, tmp_path / "cut", 10)
    from gearcosim.commands.run import _report

    assert _report(o) == 130
    err = capsys.readouterr().err
    assert f"continue it with gearcosim run --resume {tmp_path / 'cut'}" in one_line(err)
    code, _, err = cli(
        ["run", QUICKSTART, "--out", tmp_path / "cut", "--backend", "inprocess", *sets(SHORT)], capsys
    )  # a new run on the folder says how to resume it
    assert code == 2 and f"continue it with gearcosim run --resume {tmp_path / 'cut'}, give" in one_line(err)


def test_a_refused_resume_of_an_interrupted_run_leaves_it_where_it_was(tmp_path, monkeypatch, capsys):
    scenario = load_scenario(QUICKSTART, SHORT, backend="inprocess")
    _interrupted_run(monkeypatch, scenario, tmp_path / "cut", 10)
    before = (tmp_path / "cut" / "manifest.json").read_bytes()
    monkeypatch.setattr("gearcosim.run.resume.code_digest", lambda: "0123456789abcdef")
    line = _refused([tmp_path / "cut"], capsys)
    assert "the code, packages or scenario differ" in line
    assert not (tmp_path / "cut.partial").exists()
    assert (tmp_path / "cut" / "manifest.json").read_bytes() == before


def test_an_interrupted_run_without_its_state_is_not_resumed(tmp_path, monkeypatch, capsys):
    scenario = load_scenario(QUICKSTART, SHORT, backend="inprocess")
    _interrupted_run(monkeypatch, scenario, tmp_path / "cut", 10)
    (tmp_path / "cut" / RESUME_FILE).unlink()
    line = _refused([tmp_path / "cut"], capsys)
    assert "holds a run that ended (status interrupted): there is nothing to resume" in line


@pytest.mark.slow
def test_a_native_run_stopped_with_ctrl_c_resumes_from_the_command_line(tmp_path, capsys):
    """SIGINT to a command-line run on the native backend: exit 130, the line says how to go on,
    ``--resume`` ends with the results of an uninterrupted run."""
    args = ["--backend", "native", "--no-progress", "--no-figures", *sets(["time.n_mesh_periods=600"])]
    code, _, _ = cli(["run", QUICKSTART, "--out", tmp_path / "whole", *args], capsys)
    assert code == 0
    out = tmp_path / "cut"
    proc = cli_process(["run", QUICKSTART, "--out", out, "--checkpoint-seconds", "0.05", *args])
    try:
        wait_for(checkpointed(tmp_path / "cut.partial", 3000), proc=proc, timeout=300)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            stop(proc, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert f"continue it with gearcosim run --resume {out}" in " ".join(err.split())
    steps = manifest(out)["checkpoint"]["steps"]
    code, stdout, err = cli(["run", "--resume", out, "--no-progress"], capsys)
    assert code == 0 and stdout.strip() == str(out), err
    _same_results(tmp_path / "whole", out)
    assert manifest(out)["resumed"][0]["from_step"] == steps
