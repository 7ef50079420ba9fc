"""ersfd tests: puts the helper module ``ersfd_testkit`` on the path; the spsolve reference fixture."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))


@pytest.fixture(scope="session")
def reference():
    """The straightforward per-cavity spsolve reference of benchmarks/ersfd_reference.py."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "ersfd_reference.py"
    spec = importlib.util.spec_from_file_location("ersfd_reference_for_tests", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
