"""The standalone damper FMUs outside this project: a fresh virtual environment holding only fmpy, libcosim,
the C host tests/fmu/c_host.c with no Python in the process, and rebuilding the binary from the FMU's
sources (its CMakeLists.txt, and fmpy's ``build_platform_binary``)."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import fmpy
import pytest
from fmpy_driver import SOURCE_RING
from gearcosim.builtin.catalog import REPO_ROOT
from sa_helpers import INPUTS, close, driver, reference

SA = ("ErsfdDamperStandalone", "ErsfdDamperStandalone3")
STATE = (4e-5, -2.5e-5, 0.03, 0.01)


def _clean_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "LD_PRELOAD", "VIRTUAL_ENV"))}


# ------------------------------------------------------------------ a fresh venv with fmpy only
def _fmpy_pin() -> str:
    for line in (REPO_ROOT / "constraints.txt").read_text().splitlines():
        if line.lower().startswith("fmpy=="):
            return line.strip()
    pytest.fail("constraints.txt pins no fmpy version")


@pytest.fixture(scope="module")
def fmpy_only_venv(tmp_path_factory) -> Path:
    """``python -m venv`` + ``pip install fmpy==<pin>`` (its dependencies pinned by constraints.txt; pip's
    cache reused). Skipped, saying why, when the install fails (no registry)."""
    venv = tmp_path_factory.mktemp("fmpy_only") / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, env=_clean_env(), timeout=300)
    py = venv / "bin" / "python"
    r = subprocess.run(
        [str(py), "-m", "pip", "install", "--disable-pip-version-check", "-q", _fmpy_pin(), "-c",
         str(REPO_ROOT / "constraints.txt")],
        capture_output=True, text=True, env=_clean_env(), timeout=900,
    )  # fmt: skip
    if r.returncode != 0:
        pytest.skip(f"could not install {_fmpy_pin()} into a fresh venv: {r.stderr.strip()[-500:]}")
    return py


SIMULATE = textwrap.dedent(
    """
    import importlib.util, json, sys
    absent = [m for m in ("numba", "scipy", "pythonfmu", "gearcosim", "ersfd") if importlib.util.find_spec(m)]
    from fmpy import simulate_fmu
    from fmpy.validation import validate_fmu
    fmu, start = sys.argv[1], json.loads(sys.argv[2])
    outputs = ["Fx", "Fy", "eps", "beta", "h_min", "p_max_inner", "p_max_outer", "Fx_outer", "Fy_outer"]
    r = simulate_fmu(
        fmu, stop_time=1e-3, step_size=1e-4, output_interval=1e-4, start_values=start, output=outputs
    )
    print(json.dumps({"present": absent, "problems": validate_fmu(fmu), "rows": len(r),
                      "last": [float(r[n][-1]) for n in outputs], "sys_path": sys.path}))
    """
)


@pytest.mark.slow
@pytest.mark.parametrize("name", SA)
def test_simulates_from_a_fresh_venv_with_only_fmpy(fmpy_only_venv, sa_fmus, name):
    start = dict(zip(INPUTS, STATE, strict=True)) | {"h_boss": 0.25e-3} | SOURCE_RING
    r = subprocess.run(
        [str(fmpy_only_venv), "-c", SIMULATE, str(sa_fmus[name]), json.dumps(start)],
        capture_output=True, text=True, env=_clean_env(), timeout=300, cwd=fmpy_only_venv.parent,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads(r.stdout.splitlines()[-1])
    assert out["present"] == [], f"the venv is not fmpy-only: {out['present']}"
    assert not any(str(REPO_ROOT) in p for p in out["sys_path"])
    assert out["problems"] == [] and out["rows"] == 11
    assert close(out["last"], reference(STATE, h_boss=0.25e-3))


# ------------------------------------------------------------------ a C host, no Python in the process
@pytest.fixture(scope="module")
def c_host(tmp_path_factory) -> Path:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    exe = tmp_path_factory.mktemp("c_host") / "c_host"
    include = Path(fmpy.__file__).parent / "c-code"
    src = REPO_ROOT / "tests" / "fmu" / "c_host.c"
    subprocess.run([cc, "-O1", "-o", str(exe), str(src), f"-I{include}", "-ldl"], check=True)
    return exe


def test_c_host_without_libpython_runs_the_standalone_fmu(c_host, sa_unzipped):
    d = sa_unzipped["ErsfdDamperStandalone"]
    md = fmpy.read_model_description(str(d))
    vr = {v.name: str(v.valueReference) for v in md.modelVariables}
    args = [str(d), "ErsfdDamperStandalone", *(vr[n] for n in (*INPUTS, "Fx", "Fy")), *map(repr, STATE)]
    args += [vr["ring"], "kinematic"]  # the host sets one string: film and backend keep their defaults
    env = _clean_env() | {"LD_DEBUG": "libs"}  # the loader reports every library it loads on stderr
    r = subprocess.run([str(c_host), *args], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, (r.returncode, r.stdout[-2000:], r.stderr[-2000:])
    assert "freed" in r.stdout.splitlines()  # terminate and free succeeded; a normal exit, no _exit needed
    loaded = [ln for ln in r.stderr.splitlines() if "calling init:" in ln]
    assert any("ErsfdDamperStandalone.so" in ln for ln in loaded)
    assert not any("python" in ln.lower() for ln in loaded), loaded
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("out "))
    Fx, Fy = map(float, line.split()[1:])
    assert close([Fx, Fy], reference(STATE, film="2pi", backend="auto")[:2])  # the shipped 2pi surrogate


# ------------------------------------------------------------------ rebuilding from the shipped sources
def _copy_without_binaries(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    shutil.rmtree(dst / "binaries")
    return dst


def _same_outputs_as(original: Path, rebuilt: Path) -> None:
    a, b = driver(original, "orig"), driver(rebuilt, "rebuilt")
    a.initialize()
    b.initialize()
    for k in range(50):
        st = (1e-4 * math.cos(0.3 * k), 8e-5 * math.sin(0.5 * k), 0.04 * math.sin(k), 0.02)
        a.set_inputs(st)
        b.set_inputs(st)
        assert a.step() == 0 and b.step() == 0
        assert close(b.outputs(), a.outputs(), rtol=1e-12)
    a.free()
    b.free()


@pytest.mark.slow
@pytest.mark.parametrize("name", SA)
def test_the_shipped_cmakelists_rebuilds_the_binary(sa_unzipped, tmp_path, name):
    cmake = shutil.which("cmake")
    if cmake is None:
        pytest.skip("cmake not installed")
    fmu = _copy_without_binaries(sa_unzipped[name], tmp_path / "fmu")
    build = tmp_path / "build"
    for cmd in (
        [cmake, "-S", str(fmu / "sources"), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release"],
        [cmake, "--build", str(build), "--config", "Release", "--target", "install"],
    ):
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    platform = "x86_64-linux" if name.endswith("3") else "linux64"
    assert (
        fmu
        / "binaries"
        / platform
        / f"{fmpy.read_model_description(str(fmu)).coSimulation.modelIdentifier}.so"
    ).is_file()
    _same_outputs_as(sa_unzipped[name], fmu)


@pytest.mark.slow
@pytest.mark.parametrize("name", SA)
def test_fmpy_build_platform_binary_rebuilds_it_from_the_model_description(sa_unzipped, tmp_path, name):
    if shutil.which("cmake") is None:
        pytest.skip("cmake not installed")
    from fmpy.build import build_platform_binary

    fmu = _copy_without_binaries(sa_unzipped[name], tmp_path / "fmu")
    (tmp_path / "build").mkdir()
    build_platform_binary(str(fmu), build_dir=str(tmp_path / "build"))
    _same_outputs_as(sa_unzipped[name], fmu)
