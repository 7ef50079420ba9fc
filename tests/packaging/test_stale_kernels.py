"""No stale compiled kernels: numba's cache beside the sources checks a kernel against its own file
only, so after an edit of ``ersfd/ring.py`` the cached film thickness of ``ersfd/geometry.py`` still
used the old ring; ``drop_stale_kernels`` (``fmus/common/gcs_fmu_env.py``), run by ``import gearcosim``,
removes the package's cached kernels when the hash of its sources changed."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from gearcosim import KERNEL_PACKAGES
from gearcosim.builtin.catalog import REPO_ROOT

ENV_MODULE = REPO_ROOT / "fmus" / "common" / "gcs_fmu_env.py"
#: One film thickness of ``geometry._films_kernel``, which compiles in ``ring.ring_point_cos``;
#: ``sys.argv[1]`` is the copy's folder, ``sys.argv[2]`` says whether to check the cache first.
FILM = """
    import sys
    import numpy as np
    sys.path[:0] = [sys.argv[1], {common!r}]
    import gcs_fmu_env
    if sys.argv[2] == "check":
        gcs_fmu_env.drop_stale_kernels(sys.argv[1] + "/ersfd")
    import ersfd
    from ersfd.geometry import _films_kernel
    assert ersfd.__file__.startswith(sys.argv[1]), ersfd.__file__
    one, zero = np.ones(1), np.zeros(1)
    h, _, _ = _films_kernel(2e-5, 0.0, 0.0, 0.0, 2e-4, 2e-4, 0.05, np.cos(np.pi / 8), one, zero,
                            np.zeros(1, np.int64), np.array([0.95]), one, zero, 1)
    print(repr(float(h[0])))
"""


def _env_module():
    spec = importlib.util.spec_from_file_location("gcs_fmu_env_for_tests", ENV_MODULE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _film(copy: Path, check: bool) -> float:
    script = textwrap.dedent(FILM.format(common=str(ENV_MODULE.parent)))
    args = [sys.executable, "-c", script, str(copy), "check" if check else "no-check"]
    r = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return float(r.stdout.split()[-1])


@pytest.mark.slow
def test_an_edit_of_a_called_file_recompiles_its_callers(tmp_path):
    """On a copy of ersfd: the film thickness compiled and cached, ``ring.py`` edited (the ring's
    deflection doubled), then numba's cache alone gives the old film thickness and the checked cache
    the new one, which it then keeps."""
    copy = tmp_path / "copy"
    shutil.copytree(
        REPO_ROOT / "fmus" / "ersfd_damper" / "ersfd",
        copy / "ersfd",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    before = _film(copy, check=True)  # compiled and cached
    ring = copy / "ersfd" / "ring.py"
    text = ring.read_text()
    assert text.count("    r = num / den\n") == 1
    ring.write_text(text.replace("    r = num / den\n", "    r = 2.0 * num / den\n"))
    stale = _film(copy, check=False)
    assert stale == before  # the problem: geometry.py's cached kernel still holds the old ring
    fresh = _film(copy, check=True)
    assert fresh > before * (1 + 1e-3), (before, fresh)  # c1 - x + 2 r instead of c1 - x + r
    cached = sorted(p.name for p in (copy / "ersfd" / "__pycache__").glob("geometry.*.nbi"))
    assert cached and _film(copy, check=True) == fresh  # compiled once again, then reused


def test_the_check_removes_kernels_only_when_the_sources_changed(tmp_path):
    env = _env_module()
    pkg = tmp_path / "pkg"
    (pkg / "__pycache__").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    kernel = pkg / "__pycache__" / "a.f-1.py311.nbi"
    kernel.write_bytes(b"index")
    assert env.drop_stale_kernels(pkg) is True and not kernel.exists()  # no stamp yet: removed
    stamp = (pkg / "__pycache__" / env.KERNEL_STAMP).read_text().strip()
    assert stamp == env.package_hash(pkg)
    kernel.write_bytes(b"index")
    assert env.drop_stale_kernels(pkg) is False and kernel.exists()  # same sources: kept
    (pkg / "a.py").write_text("x = 2\n")
    assert env.drop_stale_kernels(pkg) is True and not kernel.exists()


def test_importing_gearcosim_checked_the_kernels_of_its_physics_packages():
    """``import gearcosim`` (this session's) stored the current hash of ersfd's and gearpair's sources."""
    env = _env_module()
    assert KERNEL_PACKAGES == ("ersfd", "gearpair")
    for name in KERNEL_PACKAGES:
        folder = Path(next(iter(importlib.util.find_spec(name).submodule_search_locations)))
        stamp = folder / "__pycache__" / env.KERNEL_STAMP
        assert stamp.read_text().strip() == env.package_hash(folder), name
