"""Build the FMUs: ``python build_fmus.py [--out build/fmus] [--force] [--surrogate FILE ...]``.

ErsfdDamper.fmu, Gear8Dof.fmu (pythonfmu) and the standalone C damper FMUs ErsfdDamperStandalone.fmu
(FMI 2.0), ErsfdDamperStandalone3.fmu (FMI 3.0). Thin entry point over :func:`gearcosim.builtin.build_all`
(the options of ``gearcosim build-fmus``, whose default folder is the per-user cache instead). Works from a
clean clone once the dependencies are installed, even when the project itself is not (``gearcosim`` is then
loaded from its folder, ``orchestrator/``).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path


def _load_gearcosim() -> None:
    """Make ``gearcosim`` importable from ``orchestrator/`` when it is not installed."""
    try:
        import gearcosim  # noqa: F401
    except ModuleNotFoundError:
        folder = Path(__file__).resolve().parent / "orchestrator"
        spec = importlib.util.spec_from_file_location(
            "gearcosim", folder / "__init__.py", submodule_search_locations=[str(folder)]
        )
        module = importlib.util.module_from_spec(spec)
        sys.modules["gearcosim"] = module
        spec.loader.exec_module(module)


if __name__ == "__main__":
    _load_gearcosim()
    from gearcosim.commands.build import main

    sys.exit(main(sys.argv[1:]))
