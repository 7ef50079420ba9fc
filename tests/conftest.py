"""Test-wide set-up: ``tests/support`` (stand-in models such as the Duffing point function) on the
import path of the processes the tests start (the tests' own path: ``pythonpath`` in pyproject.toml),
compiled kernels checked against their sources before any test imports them, and a per-session
gearcosim cache."""

from __future__ import annotations

import os
from pathlib import Path

import gearcosim  # noqa: F401  (first: removes numba's cached kernels of changed sources)
import pytest

SUPPORT = Path(__file__).resolve().parent / "support"
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(SUPPORT), os.environ.get("PYTHONPATH")) if p)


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
