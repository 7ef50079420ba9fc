"""Test-wide set-up: ``tests/support`` (stand-in models such as the Duffing point function) on the
import path of the processes the tests start (the tests' own path: ``pythonpath`` in pyproject.toml),
compiled kernels checked against their sources before any test imports them, the ``fmu`` marker on
every test that takes an FMU fixture or runs the ``fmu`` backend, and a per-session gearcosim cache.

Tiers (``make test-fast`` runs ``-m "not slow and not fmu"``): ``slow`` marks a test over ~5 s on the
2-core machine, ``fmu`` one that builds or loads an FMU. The fixtures and parameters below mark
themselves; a test that builds or loads one otherwise (a scenario validated through the built-in FMUs,
a build command) carries ``@pytest.mark.fmu``. ``pytest -m "not slow and not fmu" -p tier_check``
(tests/support/tier_check.py) names the unmarked tests over 5 s of CPU time or that touched an FMU.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path

import gearcosim  # noqa: F401  (first: removes numba's cached kernels of changed sources)
import pytest

SUPPORT = Path(__file__).resolve().parent / "support"
#: Fixtures that build or load an FMU (tests/fmu, tests/orchestrator, tests/rigid_rotor, tests/standalone).
FMU_FIXTURES = frozenset(
    {"fmus", "unzipped", "make_fmu", "numba_cache", "toy_fmus", "types_fmu", "sa_fmus", "sa_unzipped"}
    | {"rotor_fmu", "rotor_dir"}
)
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(SUPPORT), os.environ.get("PYTHONPATH")) if p)
# The signal tests send SIGINT and SIGHUP as a terminal does (Ctrl-C, the terminal closed). A suite
# started as a background job of a script (`cmd &`) inherits SIGINT ignored, one started by nohup
# SIGHUP, and so would every process it starts (an ignored signal stays ignored across exec, and
# gearcosim rightly leaves it so): give the processes the tests start a terminal's dispositions.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)  # a Python handler is reset at exec
if signal.getsignal(signal.SIGHUP) == signal.SIG_IGN:
    signal.signal(signal.SIGHUP, signal.SIG_DFL)


@pytest.fixture(scope="session", autouse=True)
def _session_cache(tmp_path_factory):
    """gearcosim's per-user cache (built-in FMUs, trained surrogates) in a folder of the session, so
    that tests neither read nor fill the user's ``~/.cache/gearcosim``; processes started by tests
    inherit it. A test may still point ``GEARCOSIM_CACHE`` elsewhere with ``monkeypatch``."""
    old = os.environ.get("GEARCOSIM_CACHE")
    os.environ["GEARCOSIM_CACHE"] = str(tmp_path_factory.mktemp("gearcosim_cache"))
    yield
    if old is None:
        os.environ.pop("GEARCOSIM_CACHE", None)
    else:
        os.environ["GEARCOSIM_CACHE"] = old


def pytest_collection_modifyitems(items) -> None:
    """``fmu`` on every test that takes an FMU fixture or the parameter ``backend = "fmu"``."""
    for item in items:
        params = getattr(getattr(item, "callspec", None), "params", {})
        if FMU_FIXTURES.intersection(getattr(item, "fixturenames", ())) or params.get("backend") == "fmu":
            item.add_marker(pytest.mark.fmu)
