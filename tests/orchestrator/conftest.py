"""Fixtures for the orchestrator tests (helpers in orch_toys.py and types_testkit.py, on the path:
``pythonpath`` in pyproject.toml)."""

from __future__ import annotations

from pathlib import Path

import pytest
from orch_toys import SOURCES, build_fmu
from types_testkit import build_types_fmu


@pytest.fixture(scope="session")
def toy_fmus(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("toy_fmus")
    return {name: build_fmu(name, out) for name in SOURCES}


@pytest.fixture(scope="session")
def types_fmu(tmp_path_factory) -> Path:
    """The GcsTypes C FMU (a variable of every FMI 2.0 type), built with gcc."""
    return build_types_fmu(tmp_path_factory.mktemp("gcs_types"))
