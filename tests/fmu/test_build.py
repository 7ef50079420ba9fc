"""build_all: both FMUs from the sources, rebuilt only when stale, with unique module/package names."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import pytest
from gearcosim.builtin import FMU_SOURCES, FmuSource, build_all
from gearcosim.builtin.build import is_stale
from gearcosim.commands.build import main as build_main


def test_both_fmus_are_built(fmus):
    # and the standalone C damper FMUs (tests/standalone)
    assert set(fmus) == {"ErsfdDamper", "Gear8Dof", "ErsfdDamperStandalone", "ErsfdDamperStandalone3"}
    for name, path in fmus.items():
        assert path.name == f"{name}.fmu" and zipfile.is_zipfile(path)


def test_up_to_date_fmus_are_not_rebuilt(fmus):
    before = {n: p.stat().st_mtime_ns for n, p in fmus.items()}
    again = build_all(next(iter(fmus.values())).parent)
    assert {n: p.stat().st_mtime_ns for n, p in again.items()} == before


def test_staleness_follows_source_mtimes(tmp_path):
    script = tmp_path / "s.py"
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "m.py").write_text("")
    script.write_text("")
    fmu = tmp_path / "S.fmu"
    source = FmuSource("S", script, (pkg,))
    assert is_stale(fmu, source)  # missing
    fmu.write_bytes(b"")
    old = fmu.stat().st_mtime
    for f in (script, pkg / "m.py"):
        os.utime(f, (old - 10, old - 10))
    assert not is_stale(fmu, source)
    os.utime(pkg / "m.py", (old + 10, old + 10))
    assert is_stale(fmu, source)


def _resources(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as z:
        return {n: z.read(n) for n in z.namelist() if n.startswith("resources/")}


def test_fmus_bundle_their_slave_and_package_under_unique_names(fmus):
    damper, gear = _resources(fmus["ErsfdDamper"]), _resources(fmus["Gear8Dof"])
    assert damper["resources/slavemodule.txt"].decode().strip() == "ersfd_damper_slave"
    assert gear["resources/slavemodule.txt"].decode().strip() == "gear_8dof_slave"

    def top(names):
        return {n.split("/")[1] for n in names if n.count("/") >= 2} - {"pythonfmu"}

    assert top(damper) == {"ersfd"} and top(gear) == {"gearpair"}
    # every file of each physics package is bundled (incl. the shipped surrogates ersfd/data/*.npz)
    for name, res in (("ErsfdDamper", damper), ("Gear8Dof", gear)):
        (pkg,) = FMU_SOURCES[name].packages
        for f in pkg.rglob("*"):
            if f.is_file() and "__pycache__" not in f.parts:
                assert f"resources/{pkg.name}/{f.relative_to(pkg).as_posix()}" in res
    # the modules both slaves share (host check, plumbing, state format), byte for byte, in both FMUs
    from gearcosim.builtin.catalog import COMMON_MODULES

    assert [p.name for p in COMMON_MODULES] == ["gcs_fmu_env.py", "gcs_fmi_slave.py", "gcs_fmu_state.py"]
    for res in (damper, gear):
        for shared in COMMON_MODULES:
            assert res[f"resources/{shared.name}"] == shared.read_bytes()
        assert b"numpy>=" in res["resources/requirements.txt"]


@pytest.mark.fmu
def test_build_command_line(tmp_path, capsys):
    assert build_main(["--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "ErsfdDamper" in out and (tmp_path / "Gear8Dof.fmu").is_file()


@pytest.mark.fmu
def test_unknown_fmu_is_refused():
    from gearcosim.builtin import build_fmu

    with pytest.raises(ValueError, match="unknown FMU 'Nope'"):
        build_fmu("Nope")


@pytest.mark.slow
@pytest.mark.fmu
def test_build_fmus_script_works_without_the_project_installed(tmp_path):
    """``python build_fmus.py`` from a clean clone: dependencies installed, gearcosim not (``-S``)."""
    import site
    import subprocess
    import sys

    from fmpy.validation import validate_fmu
    from gearcosim.builtin.catalog import REPO_ROOT

    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env["PYTHONPATH"] = os.pathsep.join(site.getsitepackages())  # no .pth: no editable install
    probe = subprocess.run([sys.executable, "-S", "-c", "import gearcosim"], env=env, capture_output=True)
    assert probe.returncode != 0  # really not importable
    r = subprocess.run(
        [sys.executable, "-S", str(REPO_ROOT / "build_fmus.py"), "--out", str(tmp_path)],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    for name in ("ErsfdDamper", "Gear8Dof"):
        assert validate_fmu(str(tmp_path / f"{name}.fmu")) == []


def test_requirement_ranges_come_from_pyproject_or_the_installed_metadata(tmp_path):
    """A checkout reads pyproject.toml; an installed gearcosim (no pyproject.toml) its metadata: the
    same ranges, clause for clause."""
    from gearcosim.builtin.catalog import PYPROJECT
    from gearcosim.builtin.model_description import dependency_ranges, requirements_text

    checkout = dependency_ranges(PYPROJECT)
    installed = dependency_ranges(tmp_path / "no_pyproject.toml")
    for name in ("numpy", "scipy", "numba"):
        assert set(checkout[name].split(",")) == set(installed[name].split(",")), name
    with pytest.raises(KeyError, match="tensorflow is not a dependency of gearcosim"):
        requirements_text(["numpy", "tensorflow"], PYPROJECT)
