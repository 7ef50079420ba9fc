"""A user's copy of the damper FMU beside the built-in damper in one process: the built-in still finds
its shipped surrogates (the slave module registered first was the copy's, from an extraction folder
deleted when that unit ended)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

QUICKSTART = Path(__file__).resolve().parents[2] / "scenarios" / "quickstart.toml"


@pytest.mark.fmu
def test_a_user_copy_of_the_damper_fmu_beside_the_built_in(fmus, tmp_path):
    copy = tmp_path / "my_damper.fmu"
    shutil.copyfile(fmus["ErsfdDamper"], copy)
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "gearcosim.cli",
            "validate",
            str(QUICKSTART),
            "--set",
            f"units.damper_p.fmu='{copy}'",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    assert "no trained surrogate" not in r.stderr
