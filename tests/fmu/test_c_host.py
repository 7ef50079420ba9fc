"""A C host (no Python in the process) runs the damper FMU once libpython is preloaded, and exits cleanly.

Platform fact (docs/design.md section 2): the pythonfmu binary does not link libpython; inside a Python
host it uses the host's interpreter, a C host must preload it (``LD_PRELOAD``) and point the embedded
interpreter at its standard library (``PYTHONHOME``) and at numpy/scipy/numba (``PYTHONPATH``).
The exact steps are in docs/fmu_hosts.md; this test runs them. The host ends with a normal ``exit``
(before the fix, pythonfmu 0.7's library teardown wrote into freed memory and scipy's libgfortran
aborted in its destructor: "free(): corrupted unsorted chunks", every run here; see ``gcs_fmu_env``).
"""

from __future__ import annotations

import os
import re
import shutil
import site
import subprocess
import sys
import sysconfig
from pathlib import Path

import fmpy
import pytest
from fmu_helpers import FmpySlave, start

HERE = Path(__file__).parent
STATE = (4e-5, -2.5e-5, 0.03, 0.01)
BACKEND = "auto"  # the defaults: the elastic ring's exact model


def libpython() -> Path:
    """The shared libpython of this interpreter (what a C host must preload)."""
    return Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")


@pytest.fixture(scope="module")
def c_host(tmp_path_factory) -> Path:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    exe = tmp_path_factory.mktemp("c_host") / "c_host"
    include = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([cc, "-O1", "-o", str(exe), str(HERE / "c_host.c"), f"-I{include}", "-ldl"], check=True)
    return exe


def _args(unzipped) -> list[str]:
    s = FmpySlave(unzipped["ErsfdDamper"], "probe")
    vr = {n: str(s.vars[n].valueReference) for n in ("x", "y", "vx", "vy", "Fx", "Fy", "backend")}
    s.free()
    return [
        str(unzipped["ErsfdDamper"]),
        "ErsfdDamper",
        vr["x"],
        vr["y"],
        vr["vx"],
        vr["vy"],
        vr["Fx"],
        vr["Fy"],
        *map(repr, STATE),
        vr["backend"],
        BACKEND,
    ]


def _clean_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "LD_PRELOAD", "VIRTUAL_ENV"))}
    return env


def test_fact_c_host_without_libpython_cannot_load(c_host, unzipped):
    if not libpython().is_file():
        pytest.skip("this Python has no shared libpython")
    r = subprocess.run(
        [str(c_host), *_args(unzipped)], capture_output=True, text=True, env=_clean_env(), timeout=60
    )
    assert r.returncode == 3 and re.search(r"undefined symbol: _?Py", r.stderr), (r.returncode, r.stderr)


@pytest.mark.slow
def test_c_host_with_preloaded_libpython_gives_the_inprocess_forces_and_exits_cleanly(
    c_host, unzipped, numba_cache
):
    lib = libpython()
    if not lib.is_file():
        pytest.skip("this Python has no shared libpython")
    env = _clean_env()
    env.update(
        LD_PRELOAD=str(lib),
        PYTHONHOME=sys.base_prefix,
        PYTHONPATH=os.pathsep.join(site.getsitepackages()),
        PYTHONNOUSERSITE="1",
        GEARCOSIM_NUMBA_CACHE=str(numba_cache),
    )
    outs = set()
    for seed in (1, 2, 3):  # a normal exit each time (the heap's history varies with the hash seed)
        r = subprocess.run(
            [str(c_host), *_args(unzipped)],
            capture_output=True,
            text=True,
            env={**env, "PYTHONHASHSEED": str(seed)},
            timeout=240,
        )
        assert r.returncode == 0, (r.returncode, r.stdout[-2000:], r.stderr[-2000:])
        assert "freed" in r.stdout.splitlines()  # terminate and free succeeded
        assert "refused 3 unchanged" in r.stdout.splitlines()  # a set of an output: fmi2Error, no effect
        assert "log [3] c_host logStatusError: Python exception: [setReal]" in r.stdout
        assert "FmiRefusal: c_host fmi2SetReal: Fx (continuous Real output) = 123.0 refused" in r.stdout
        outs.add([ln for ln in r.stdout.splitlines() if ln.startswith("out ")][-1])
    (line,) = outs
    Fx, Fy = map(float, line.split()[1:])
    from ersfd_damper_slave import ErsfdDamper

    ref = ErsfdDamper(instance_name="ref")  # the FMU's defaults (the elastic ring), as the host leaves them
    ref.backend = BACKEND
    start(ref)
    ref.x, ref.y, ref.vx, ref.vy = STATE
    assert ref.do_step(0.0, 1e-4)
    assert (Fx, Fy) == (ref.Fx, ref.Fy)
