"""Fixtures of the C rigid-rotor tests: RigidRotor.fmu built once per session from its source
(scenarios/user_fmus/rigid_rotor.c, by the example's own build script) and extracted once."""

from __future__ import annotations

from pathlib import Path

import pytest
from rr_helpers import build_script  # on the path: pythonpath in pyproject.toml


@pytest.fixture(scope="session")
def rotor_fmu(tmp_path_factory) -> Path:
    """RigidRotor.fmu, compiled in the test from the shipped C source."""
    return build_script().build(tmp_path_factory.mktemp("rigid_rotor"))


@pytest.fixture(scope="session")
def rotor_dir(rotor_fmu, tmp_path_factory) -> Path:
    """The FMU extracted once."""
    from fmpy import extract

    return Path(extract(str(rotor_fmu), str(tmp_path_factory.mktemp("rigid_rotor_unzipped"))))
