"""Helpers for the orchestrator tests: toy slaves in-process and built as FMUs (imported by conftest)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

HERE = Path(__file__).parent
REPO = HERE.parents[1]
SOURCES = {
    "GcsToyMass": HERE / "fmu_sources" / "gcs_toy_mass.py",
    "GcsToyCoupledMass": HERE / "fmu_sources" / "gcs_toy_coupled_mass.py",
    "GcsToyTypes": HERE / "fmu_sources" / "gcs_toy_types.py",
    "LinearBearing": REPO / "scenarios" / "user_fmus" / "linear_bearing.py",
}


def load_slave_class(name: str) -> type:
    """Import a slave class from its source file (module name = file stem, as in its FMU)."""
    path = SOURCES[name]
    module = sys.modules.get(path.stem)
    if module is None:
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[path.stem] = module
        spec.loader.exec_module(module)
    return getattr(module, name)


def build_fmu(name: str, out_dir: Path) -> Path:
    """Build one toy FMU with pythonfmu into ``out_dir``."""
    from pythonfmu import FmuBuilder

    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{name}.fmu"
    if not target.exists():
        # The bearing and the types toy are memoryless (their scenarios say so); the toy masses carry state.
        state = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}
        if name in ("LinearBearing", "GcsToyTypes"):
            state = {}
        FmuBuilder.build_FMU(SOURCES[name], dest=out_dir, **state)
    return target
