"""The native kernels are cached on disk, keyed by the sources they compile in; other evaluators never
reach the disk cache."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import numpy as np
import pytest
from gearcosim.native import CoupledSystem, integrate_system, kernel_cache
from gearcosim.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"


def test_source_digest_follows_every_file_of_a_package(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "a.py").write_text("X = 1\n")
    (pkg / "sub" / "b.py").write_text("Y = 2\n")
    first = kernel_cache.source_digest([pkg])
    assert kernel_cache.source_digest([pkg]) == first
    (pkg / "sub" / "b.py").write_text("Y = 3\n")
    assert kernel_cache.source_digest([pkg]) != first
    (pkg / "sub" / "b.py").write_text("Y = 2\n")
    assert kernel_cache.source_digest([pkg]) == first
    (pkg / "__pycache__").mkdir()
    (pkg / "__pycache__" / "c.py").write_text("stale")
    assert kernel_cache.source_digest([pkg]) == first


_KERNEL = """
import sys
sys.path.insert(0, {folder!r})
import numba
from gearcosim.native.kernel_cache import watch_sources
import dep
watch_sources(__file__, [dep.__file__])

@numba.njit(cache=True)
def kernel(x):
    return dep.value(x)
"""

_RUN = """
import sys
sys.path.insert(0, {folder!r})
import kern
print(kern.kernel(2.0), sum(kern.kernel.stats.cache_hits.values()))
"""


def _run(folder: Path) -> tuple[float, int]:
    out = subprocess.run(
        [sys.executable, "-c", _RUN.format(folder=str(folder))], capture_output=True, text=True, check=True
    )
    value, hits = out.stdout.split()
    return float(value), int(hits)


@pytest.mark.slow  # four fresh Pythons that import numba and compile: ~4.8 s of CPU on the 2-core machine
def test_a_cached_kernel_is_compiled_again_when_a_file_it_calls_changes(tmp_path):
    """numba alone would keep serving the old code of ``dep`` (it checks only the kernel's own file)."""
    dep = "import numba\n\n@numba.njit(cache=True)\ndef value(x):\n    return {} * x\n"
    (tmp_path / "dep.py").write_text(dep.format("3.0"))
    (tmp_path / "kern.py").write_text(textwrap.dedent(_KERNEL.format(folder=str(tmp_path))))
    assert _run(tmp_path) == (6.0, 0)  # compiled and stored
    assert _run(tmp_path) == (6.0, 1)  # from the disk cache
    (tmp_path / "dep.py").write_text(dep.format("5.0"))
    assert _run(tmp_path) == (10.0, 0)  # the dependency changed: compiled again
    assert _run(tmp_path) == (10.0, 1)


def test_the_kernels_use_numbas_own_cache_folder_with_the_extended_stamp():
    from gearcosim.native import kernels

    for k in (kernels.state_loop, kernels.benettin_loop, kernels.monodromy_loop):
        locator = k._cache._impl.locator
        assert isinstance(locator, kernel_cache.SourceTreeStamp)
        own, digest = locator.get_source_stamp()
        assert own and len(digest) == 64
        assert Path(locator.get_cache_path()) == Path(kernels.__file__).parent / "__pycache__"
    for k in (kernels.STATE_LOOP_ANY, kernels.BENETTIN_LOOP_ANY, kernels.MONODROMY_LOOP_ANY):
        assert type(k._cache).__name__ == "NullCache"


@numba.njit(cache=False)
def _spring(x, y, vx, vy, d):
    return -d[0] * x, -d[0] * y


class _Spring:
    def __init__(self) -> None:
        self.data = np.array([1e7])

    def forces(self, x, y, vx, vy):
        return -self.data[0] * x, -self.data[0] * y

    def numba_forces(self):
        return _spring, self.data


@pytest.fixture(scope="module")
def system() -> CoupledSystem:
    s = load_scenario(QUICKSTART, ["time.n_mesh_periods=2"], backend="native")
    return CoupledSystem.from_scenario(s)[0]


@pytest.mark.slow  # compiles the uncached copies of the loops (~13 s)
def test_the_surrogate_runs_the_cached_kernels_and_other_evaluators_the_uncached_copies(system):
    from gearcosim.native import kernels
    from gearcosim.native.loops import kernel_arguments

    _, fp, fg, cached = kernel_arguments(system, system.compiled_dampers())
    assert (fp, fg, cached) == (None, None, True)
    y0 = system.equilibrium()
    dt = system.mesh_period / 32
    integrate_system(system, 0.0, y0, dt, 4)
    other = CoupledSystem(system.pair, _Spring(), _Spring())
    _, fp, fg, cached = kernel_arguments(other, other.compiled_dampers())
    assert fp is _spring and fg is _spring and not cached
    _, y, path = integrate_system(other, 0.0, y0, dt, 4)
    assert path == "compiled" and np.all(np.isfinite(y))
    # nothing compiled for a function type ever reaches a cached kernel (it would be stored, never found)
    for k in (kernels.state_loop, kernels.benettin_loop, kernels.monodromy_loop):
        for sig in k.signatures:
            assert not any(isinstance(a, numba.core.types.Dispatcher) for a in sig), (k, sig)
    assert any(
        isinstance(a, numba.core.types.Dispatcher) for sig in kernels.STATE_LOOP_ANY.signatures for a in sig
    )


def test_tangent_flow_refuses_the_series_support():
    from gearcosim.native.loops import tangent_flow

    s = load_scenario(
        REPO / "scenarios" / "quickstart_series_kinematic.toml", ["time.n_mesh_periods=2"], backend="native"
    )
    series = CoupledSystem.from_scenario(s)[0]
    with pytest.raises(ValueError, match="parallel support only"):
        tangent_flow(series, 0.0, series.equilibrium(), np.zeros((0, 24)), 1e-6, 1)


def test_numbas_locator_list_is_reached_through_one_adapter_per_side():
    """numba's private ``_locator_classes`` (and ``_CacheImpl``) are read in exactly two functions, both
    named ``numba_locator_classes``: gearcosim's (``native/kernel_cache.py``) and the FMU runtime's
    (``fmus/common/gcs_fmu_env.py``, which cannot import gearcosim); both give numba's own list."""
    import ast
    import importlib.util

    from gearcosim.builtin.catalog import REPO_ROOT

    private = {"_locator_classes", "_CacheImpl"}
    found = []
    for root in ("orchestrator", "fmus"):
        for path in sorted((REPO_ROOT / root).rglob("*.py")):
            text = path.read_text(encoding="utf-8")
            if not any(name in text for name in private):
                continue
            tree = ast.parse(text)
            for fn in [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)]:
                for node in ast.walk(fn):
                    if isinstance(node, ast.Attribute) and node.attr in private:
                        found.append((path.relative_to(REPO_ROOT).as_posix(), fn.name))
            reads = [n for n in ast.walk(tree) if isinstance(n, ast.Attribute) and n.attr in private]
            inside = sum(1 for f, _ in found if f == path.relative_to(REPO_ROOT).as_posix())
            assert len(reads) == inside, f"{path}: numba's locator list read outside a function"
    assert set(found) == {
        ("orchestrator/native/kernel_cache.py", "numba_locator_classes"),
        ("fmus/common/gcs_fmu_env.py", "numba_locator_classes"),
    }
    spec = importlib.util.spec_from_file_location("gcs_env_probe", REPO_ROOT / "fmus/common/gcs_fmu_env.py")
    env = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(env)
    assert env.numba_locator_classes() is kernel_cache.numba_locator_classes()
