"""Fixtures for the orchestrator tests (helpers in orch_toys.py, put on sys.path here)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from orch_toys import SOURCES, build_fmu


@pytest.fixture(scope="session")
def toy_fmus(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("toy_fmus")
    return {name: build_fmu(name, out) for name in SOURCES}
