"""Checks the test tiers: ``pytest -p tier_check`` (``tests/support`` is on the path) reports, after the
run, every test that carries neither ``slow`` nor ``fmu`` (tests/conftest.py) but

- took over ``TIER_CHECK_SECONDS`` (default 5) seconds of CPU time: this process and the subprocesses
  it waited for, setup and teardown included. CPU time, not wall time, so the check holds on a loaded
  machine too (on an idle 2-core machine a test's wall time is about its CPU time, plus its waits);
- or read, wrote or loaded an FMU in this process: an ``.fmu`` file or an extracted
  ``modelDescription.xml`` opened, a library under a ``binaries`` folder loaded (Python audit events).
  FMUs that subprocesses load are not seen: such tests take an FMU fixture or carry the marker by hand.

It only reports; the exit status is pytest's. Run it over the fast tier after adding tests:
``.venv/bin/python -m pytest -q -m "not slow and not fmu" -p tier_check``.
"""

from __future__ import annotations

import os
import sys
import zipfile

import pytest

LIMIT = float(os.environ.get("TIER_CHECK_SECONDS", "5"))

_current: list[str] = []  # the node id of the test running, if any
_fmu_access: dict[str, set[str]] = {}
_cpu: dict[str, float] = {}  # CPU seconds of each unmarked test that ran


def _cpu_seconds() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _audit(event: str, args: tuple) -> None:
    if not _current or event not in ("open", "ctypes.dlopen") or not args:
        return
    path = args[0]
    if not isinstance(path, (str, bytes, os.PathLike)):
        return
    p = os.fsdecode(path)
    if (event == "open" and p.endswith((".fmu", "modelDescription.xml"))) or (
        event == "ctypes.dlopen" and f"{os.sep}binaries{os.sep}" in p
    ):
        _fmu_access.setdefault(_current[0], set()).add(p)


def _is_fmu(path: str) -> bool:
    """Whether a recorded path is an FMU's: not a file named ``.fmu`` that is no zip (a test's stand-in
    for a damaged or foreign file); a path that is gone counts."""
    return not (path.endswith(".fmu") and os.path.isfile(path) and not zipfile.is_zipfile(path))


def pytest_configure(config) -> None:
    sys.addaudithook(_audit)  # for the rest of this process: it only records while a test runs


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    if any(m.name in ("slow", "fmu") for m in item.iter_markers()):
        yield
        return
    _current[:] = [item.nodeid]
    start = _cpu_seconds()
    try:
        yield
    finally:
        _cpu[item.nodeid] = _cpu_seconds() - start
        _current.clear()


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    heavy = sorted(((s, n) for n, s in _cpu.items() if s > LIMIT), reverse=True)
    touching = sorted(n for n, paths in _fmu_access.items() if any(map(_is_fmu, paths)))
    tr = terminalreporter
    tr.section("tier check")
    tr.write_line(
        f"{len(_cpu)} unmarked tests ran: {sum(_cpu.values()):.1f} s of CPU time, setup and teardown included"
    )
    for seconds, n in heavy:
        tr.write_line(f"over {LIMIT:g} s of CPU, not marked slow: {n} ({seconds:.1f} s)")
    for n in touching:
        tr.write_line(f"reads or loads an FMU, not marked fmu: {n} ({sorted(_fmu_access[n])[0]})")
    if not heavy and not touching:
        tr.write_line(f"every unmarked test took at most {LIMIT:g} s of CPU and touched no FMU")
