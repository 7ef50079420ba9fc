"""Helpers of the fault-injection suite (tests/reliability): command-line runs, manifests, waiting."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"
#: A short quickstart (3 mesh periods, 16 steps per period: 48 steps).
SHORT = ["time.n_mesh_periods=3", "time.steps_per_mesh_period=16"]
#: The issue's native run that reaches the damper's contact limit after 25 steps.
CONTACT = ["time.n_mesh_periods=20", "gear.e_p=0.05", "gear.speed_rpm=9000"]


def sets(items: list[str]) -> list[str]:
    """``--set`` arguments."""
    return [a for s in items for a in ("--set", s)]


def cli(args: list[str], capsys) -> tuple[int, str, str]:
    """Run the command line in this process: (exit code, stdout, stderr). An uncaught exception
    fails the test, so a traceback can never pass for a refusal."""
    from gearcosim.cli import main

    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def cli_process(args: list[str], **kw) -> subprocess.Popen:
    """Start the command line in a new process (stdout and stderr piped, text)."""
    env = {**os.environ, "MPLBACKEND": "Agg", **kw.pop("env", {})}
    cmd = [sys.executable, "-m", "gearcosim.cli", *map(str, args)]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def manifest(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


def wait_for(predicate, timeout: float = 90.0, proc: subprocess.Popen | None = None, poll: float = 0.1):
    """Wait until ``predicate()`` is true (fails if ``proc`` ends first or the time runs out)."""
    deadline = time.time() + timeout
    while not predicate():
        if proc is not None and proc.poll() is not None:
            _, err = proc.communicate()
            pytest.fail(f"the process ended first (rc {proc.returncode}): {err[-2000:]}")
        if time.time() > deadline:
            pytest.fail("timed out")
        time.sleep(poll)


def checkpointed(folder: Path, steps: int = 1):
    """A predicate: the run folder's manifest has a checkpoint of at least ``steps`` steps."""

    def ok() -> bool:
        with contextlib.suppress(OSError, ValueError):
            return manifest(folder).get("checkpoint", {}).get("steps", 0) >= steps
        return False

    return ok


def digests(folder: Path) -> dict[str, str]:
    """sha256 of every file in a folder (relative names)."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


#: A progress line of ``gearcosim.status.step``: ``gearcosim: WHAT ...`` or ``gearcosim: WHAT: done in T s``.
PROGRESS = re.compile(r"^gearcosim: .*( \.\.\.|: done in [0-9.]+ s)$")


#: A unit's log message as ``gearcosim run`` prints it (``gearcosim.cosim.unit_log``): ``gearcosim run:
#: gear [warning, t = 0 s] TEXT``; the quickstart at :data:`SHORT` has the gear's sub-step advice.
UNIT_MESSAGE = re.compile(
    r"^gearcosim (run|validate): \S+ \[(ok|warning|discard|error|fatal|pending), t = \S+ s\] "
)


def one_line(err: str) -> str:
    """The stderr of a refusal or failure: exactly one line, no traceback (besides the progress lines
    of ``gearcosim.status``, :data:`PROGRESS`, which say what a slow step is doing, and the units' own
    messages, :data:`UNIT_MESSAGE`)."""
    lines = [
        line
        for line in err.splitlines()
        if line.strip() and not PROGRESS.match(line) and not UNIT_MESSAGE.match(line)
    ]
    assert "Traceback" not in err, err
    assert len(lines) == 1, err
    return lines[0]


def stop(proc: subprocess.Popen, sig: int = signal.SIGKILL) -> None:
    """End a process started by a test (if it still runs) and reap it."""
    if proc.poll() is None:
        proc.send_signal(sig)
    proc.communicate(timeout=120)
