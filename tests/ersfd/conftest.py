"""ersfd tests: the spsolve reference fixture (the helper module ``ersfd_testkit`` is on the path:
``pythonpath`` in pyproject.toml)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def reference():
    """The straightforward per-cavity spsolve reference of benchmarks/ersfd_reference.py."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "ersfd_reference.py"
    spec = importlib.util.spec_from_file_location("ersfd_reference_for_tests", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
