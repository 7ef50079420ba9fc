"""gearcosim: co-simulation of a spiral bevel gear drive on elastic ring squeeze film dampers.

The package is layered (docs/design.md section 2):

- ``ersfd`` and ``gearpair``: physics kernels (SI units, no I/O, no FMI), bundled into the FMUs;
- ``fmus/*/``: thin pythonfmu slaves over those kernels;
- ``gearcosim`` (this package, the ``orchestrator/`` folder), itself in layers whose imports point
  down: ``cli``/``commands`` -> ``report`` -> ``study`` -> ``run`` -> ``plots`` -> ``scenario`` ->
  ``native`` -> ``cosim`` -> ``analysis`` -> ``builtin`` (docs/architecture.md).
"""

__version__ = "0.1.0"

#: The physics packages whose numba kernels are checked against their sources at import.
KERNEL_PACKAGES = ("ersfd", "gearpair")


def _drop_stale_kernels() -> None:
    """Remove numba's cached kernels of :data:`KERNEL_PACKAGES` compiled from other sources than
    today's, before anything imports them: numba checks a cached kernel against its own file only, so
    a kernel that calls a function of another file kept that function's old code after an edit
    (``drop_stale_kernels`` in ``gcs_fmu_env.py``, the FMUs' host module, which keys their compile
    cache by the same hash). Standard library only, a few ms; the packages are found, not imported."""
    import importlib.util
    from pathlib import Path

    here = Path(__file__).resolve().parent
    common = ("fmus", "common", "gcs_fmu_env.py")  # installed package first, then a checkout
    env = next(
        (f for f in (here.joinpath("builtin", *common), here.parent.joinpath(*common)) if f.is_file()), None
    )
    if env is None:
        return
    spec = importlib.util.spec_from_file_location("gearcosim._gcs_fmu_env", env)
    assert spec is not None and spec.loader is not None  # a .py file: the source loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for name in KERNEL_PACKAGES:
        try:
            found = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            continue
        if found is not None and found.submodule_search_locations:
            module.drop_stale_kernels(next(iter(found.submodule_search_locations)))


_drop_stale_kernels()

#: The public functions of the top level, resolved on first use (PEP 562) from the layer that owns
#: them, so that ``import gearcosim`` stays light (no numba, no fmpy) and the package root imports
#: nothing above it (docs/architecture.md).
_API = {
    "parameters": "gearcosim.scenario.parameters",
    "load_scenario": "gearcosim.api",
    "run": "gearcosim.api",
    "RunResult": "gearcosim.api",
    "SweepResult": "gearcosim.api",
}


def __getattr__(name: str):
    """``gearcosim.run``, ``gearcosim.load_scenario``, ``gearcosim.parameters`` and the other names of
    :data:`_API` (docs/api.md), imported on first use."""
    if name in _API:
        import importlib

        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'gearcosim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API])
