"""``gearcosim continue``: the folder lock of runs and sweeps (a second continuation on a folder is
refused at once), a folder holding a run or anything but a continuation is refused, ``--over-case``
needs ``--over`` (docs/reliability.md, "Other commands")."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from duffing_standin import OscillatorOrbitModel
from faultkit import QUICKSTART, REPO, SHORT, cli, digests, one_line, sets, stop, wait_for
from gearcosim.study.continuation import ContinuationError, continue_orbits, load_continuation
from gearcosim.study.continuation.storage import segment_path

H020 = REPO / "scenarios" / "continuation_h020.toml"
#: A short continuation of H020 (so that a command that is not refused ends soon).
BRIEF = sets(
    [
        "continuation.range=[4000.0, 4100.0]",
        "continuation.start=4000.0",
        "continuation.step=50.0",
        "continuation.max_step=100.0",
        "continuation.transient_periods=100",
        'continuation.directions=["up"]',
    ]
)
DUFFING = {
    "parameter": "x.w",
    "range": [0.8, 1.4],
    "start": 0.8,
    "directions": ["up"],
    "step": 0.01,
    "max_step": 0.02,
    "transient_periods": 300,
    "max_period": 1,
}
HOLDER = textwrap.dedent(
    """
    import sys, time
    from duffing_standin import OscillatorOrbitModel
    from gearcosim.study.continuation import continue_orbits, load_continuation
    model = OscillatorOrbitModel("w", d=0.01, a=1.0, b=0.1, g=0.02)
    slow = lambda seg, pt: time.sleep(0.5)
    continue_orbits(model, load_continuation({table!r}), sys.argv[1], progress=False, on_point=slow)
    """
)


def test_over_case_without_over_is_refused_with_the_reason(tmp_path, capsys):
    out = tmp_path / "cont"
    code, _, err = cli(["continue", H020, "--out", out, "--over-case", "1", "--no-progress", *BRIEF], capsys)
    line = one_line(err)
    assert code == 2 and "--over-case 1" in line and "--over SWEEP_DIR" in line, line
    assert not out.exists()


@pytest.mark.slow
def test_a_folder_holding_a_run_a_sweep_or_other_files_is_refused(tmp_path, capsys):
    run = tmp_path / "run"
    assert (
        cli(
            ["run", QUICKSTART, "--backend", "inprocess", *sets(SHORT), "--no-progress", "--out", run], capsys
        )[0]
        == 0
    )
    run_files = digests(run)
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "sweep_spec.json").write_text("{}")
    notes = tmp_path / "notes"
    notes.mkdir()
    (notes / "notes.txt").write_text("mine")
    cases = [
        (run, "holds a run (manifest.json of 'gearcosim run', status complete)"),
        (sweep, "holds a sweep"),
    ]
    cases.append((notes, "is not empty and holds no continuation (no continuation_spec.json)"))
    for folder, fragment in cases:
        before = digests(folder)
        code, _, err = cli(["continue", H020, "--out", folder, "--no-progress", *BRIEF], capsys)
        line = one_line(err)
        assert code == 2 and f"continuation folder {folder} {fragment}" in line, line
        assert digests(folder) == before and not (folder / "branch.json").exists()
    model = OscillatorOrbitModel("w", d=0.01, a=1.0, b=0.1, g=0.02)
    with pytest.raises(ContinuationError, match="holds a run"):  # the library refuses it the same way
        continue_orbits(model, load_continuation(DUFFING), run, progress=False)
    assert digests(run) == run_files


@pytest.mark.slow
def test_a_second_continuation_on_a_folder_is_refused_at_once_naming_the_pid(tmp_path, capsys):
    out = tmp_path / "cont"
    script = tmp_path / "holder.py"
    script.write_text(HOLDER.format(table=DUFFING))
    proc = subprocess.Popen([sys.executable, str(script), str(out)], stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: segment_path(out, "p1_up").exists(), proc=proc)
        t0 = time.perf_counter()
        code, stdout, err = cli(["continue", H020, "--out", out, "--no-progress", *BRIEF], capsys)
        assert time.perf_counter() - t0 < 30.0  # at once: no model built, nothing computed
        line = one_line(err)
        assert code == 2 and line.startswith("gearcosim continue: refused: "), line
        assert "in use by another process" in line and f"pid {proc.pid}" in line, line
        assert stdout == ""
        model = OscillatorOrbitModel("w", d=0.01, a=1.0, b=0.1, g=0.02)
        with pytest.raises(ContinuationError, match=f"in use by another process \\(pid {proc.pid}"):
            continue_orbits(model, load_continuation(DUFFING), out, progress=False)
        assert proc.poll() is None  # the first one is unaffected
        assert not (out / "branch.json").exists()
    finally:
        stop(proc, signal.SIGKILL)
    # the kernel dropped the killed holder's lock: the folder resumes
    model = OscillatorOrbitModel("w", d=0.01, a=1.0, b=0.1, g=0.02)
    short = {**DUFFING, "range": [0.8, 0.9]}
    with pytest.raises(ContinuationError, match="holds a different continuation"):
        continue_orbits(model, load_continuation(short), out, progress=False)
    branch = continue_orbits(model, load_continuation(DUFFING), out, progress=False)
    assert branch["coverage"] > 0 and json.loads((out / "branch.json").read_text())["runs"]
