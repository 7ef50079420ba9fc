"""Fixtures of the FMU tests: both FMUs built once per session from the current sources, extracted once.

Extracting once matters: the kernels are numba-compiled with ``cache=True`` and a fresh extraction would
recompile them (docs/fmus.md).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from fmu_helpers import FmpySlave  # the slave modules and these helpers: pythonpath in pyproject.toml
from gearcosim.builtin import build_all


@pytest.fixture(scope="session")
def fmus(tmp_path_factory) -> dict[str, Path]:
    """Both FMUs, built into a session folder (``build_all``, the one build implementation)."""
    return build_all(tmp_path_factory.mktemp("fmus"))


@pytest.fixture(scope="session")
def numba_cache(tmp_path_factory) -> Path:
    """The compile cache of every fresh Python host the tests start (``GEARCOSIM_NUMBA_CACHE``): the
    first host compiles the kernels, the later ones load them (docs/fmus.md, start-up)."""
    return tmp_path_factory.mktemp("numba_cache")


@pytest.fixture(scope="session")
def unzipped(fmus, tmp_path_factory) -> dict[str, Path]:
    """Each FMU extracted once per session."""
    from fmpy import extract

    root = tmp_path_factory.mktemp("unzipped")
    return {name: Path(extract(str(path), str(root / name))) for name, path in fmus.items()}


@pytest.fixture
def make_fmu(unzipped):
    """Factory of fmpy-driven instances: ``make_fmu("ErsfdDamper", "p", **start_values)``."""
    made: list[FmpySlave] = []

    def make(name: str, instance: str = "inst", initialize: bool = True, **start) -> FmpySlave:
        slave = FmpySlave(unzipped[name], instance)
        made.append(slave)
        if initialize:
            slave.initialize(**start)
        return slave

    yield make
    for slave in made:
        slave.free()
