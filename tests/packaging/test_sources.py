"""Where the built-in FMUs' sources and the example scenarios are, the per-user FMU cache, and the
failure paths of building, loading and copying (gearcosim.builtin; the installed case end to end is
test_installed_wheel.py)."""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from faultkit import PROGRESS
from gearcosim.builtin import (
    EXAMPLES_DIR,
    FMU_SOURCES,
    BuiltinError,
    ExamplesExist,
    build_fmu,
    builtin_fmu_path,
    catalog,
    copy_examples,
    example_files,
    fmu_cache_dir,
    load_slave_class,
    source_hash,
)
from gearcosim.builtin import build as build_module
from gearcosim.builtin.catalog import REPO_ROOT, locate_sources
from gearcosim.builtin.examples import locate_examples
from gearcosim.cli import main as cli_main

PLUMBING = Path("common") / "gcs_fmi_slave.py"


def _tracked(folder: str) -> list[str]:
    out = subprocess.run(
        ["git", "-C", str(REPO_ROOT), "ls-files", folder], capture_output=True, text=True, check=True
    )
    return sorted(out.stdout.split())


# -- where the sources are ---------------------------------------------------------------------------
def test_checkout_sources_are_the_fmus_folder_beside_the_package():
    assert locate_sources() == REPO_ROOT / "fmus"
    assert FMU_SOURCES["ErsfdDamper"].script == REPO_ROOT / "fmus" / "ersfd_damper" / "ersfd_damper_slave.py"
    assert FMU_SOURCES["ErsfdDamper"].packages == (REPO_ROOT / "fmus" / "ersfd_damper" / "ersfd",)
    assert FMU_SOURCES["Gear8Dof"].packages == (REPO_ROOT / "fmus" / "gear_8dof" / "gearpair",)
    common = REPO_ROOT / "fmus" / "common"
    assert FMU_SOURCES["Gear8Dof"].modules == tuple(
        common / m for m in ("gcs_fmu_env.py", "gcs_fmi_slave.py", "gcs_fmu_state.py")
    )


def test_installed_sources_are_package_data_and_win_over_a_checkout(tmp_path):
    pkg, repo = tmp_path / "site" / "gearcosim" / "builtin", tmp_path / "repo"
    (repo / "fmus" / "common").mkdir(parents=True)
    assert locate_sources(pkg, repo) == repo / "fmus"  # nothing installed: the checkout
    (pkg / "fmus" / "common").mkdir(parents=True)
    assert locate_sources(pkg, repo) == repo / "fmus"  # a folder without the plumbing is not the sources
    (pkg / "fmus" / PLUMBING).write_text("")
    assert locate_sources(pkg, repo) == pkg / "fmus"


def test_installed_physics_packages_are_found_without_importing_them(tmp_path, monkeypatch):
    (tmp_path / "gcs_probe_pkg").mkdir()
    (tmp_path / "gcs_probe_pkg" / "__init__.py").write_text("raise RuntimeError('imported')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    unit_dir = tmp_path / "fmus" / "unit"  # no package beside the slave (installed layout)
    assert catalog._physics_package(unit_dir, "gcs_probe_pkg") == (tmp_path / "gcs_probe_pkg").resolve()
    assert "gcs_probe_pkg" not in sys.modules
    assert catalog._physics_package(unit_dir, "gcs_no_such_pkg") == unit_dir / "gcs_no_such_pkg"


def test_examples_are_the_scenarios_folder_and_every_tracked_file_of_it():
    assert EXAMPLES_DIR == REPO_ROOT / "scenarios"
    assert [f"scenarios/{p.as_posix()}" for p in example_files()] == _tracked("scenarios")
    pkg = REPO_ROOT / "nowhere"
    assert locate_examples(pkg, REPO_ROOT) == REPO_ROOT / "scenarios"


# -- the per-user cache ------------------------------------------------------------------------------
def test_cache_folder_follows_gearcosim_cache_then_xdg_then_home(monkeypatch, tmp_path):
    tail = Path("fmus") / f"{build_module.__version__}-{source_hash(FMU_SOURCES['Gear8Dof'])}"
    monkeypatch.setenv("GEARCOSIM_CACHE", str(tmp_path / "g"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert fmu_cache_dir("Gear8Dof") == tmp_path / "g" / tail
    monkeypatch.setenv("GEARCOSIM_CACHE", "")  # empty counts as unset
    assert fmu_cache_dir("Gear8Dof") == tmp_path / "x" / "gearcosim" / tail
    monkeypatch.delenv("GEARCOSIM_CACHE")
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert fmu_cache_dir("Gear8Dof") == tmp_path / "home" / ".cache" / "gearcosim" / tail
    with pytest.raises(ValueError, match="unknown FMU 'Nope'; available: ErsfdDamper, Gear8Dof"):
        fmu_cache_dir("Nope")


def _copy_source(tmp_path: Path, name: str) -> catalog.FmuSource:
    """A copy of one FMU's sources (so they can be edited) with the checkout's layout."""
    src = FMU_SOURCES[name]
    root = tmp_path / "fmus"
    unit = root / src.script.parent.name
    shutil.copytree(
        src.packages[0], unit / src.packages[0].name, ignore=shutil.ignore_patterns("__pycache__")
    )
    shutil.copy2(src.script, unit)
    (root / "common").mkdir()
    for module in src.modules:
        shutil.copy2(module, root / "common")
    modules = tuple(root / "common" / m.name for m in src.modules)
    return catalog.FmuSource(
        name, unit / src.script.name, (unit / src.packages[0].name,), modules, src.requirements
    )


def test_source_hash_covers_every_bundled_file_and_not_its_location(tmp_path):
    source = FMU_SOURCES["Gear8Dof"]
    copy = _copy_source(tmp_path, "Gear8Dof")
    assert source_hash(copy) == source_hash(source)  # same content elsewhere: same FMU
    (copy.packages[0] / "__pycache__").mkdir()
    (copy.packages[0] / "__pycache__" / "x.nbi").write_bytes(b"numba cache")
    assert source_hash(copy) == source_hash(source)  # caches are not sources
    seen = {source_hash(source)}
    for path in (copy.script, copy.modules[0], copy.packages[0] / "mesh.py"):
        text = path.read_text()
        path.write_text(text + "\n# edited\n")
        seen.add(source_hash(copy))
        path.write_text(text)
    (copy.packages[0] / "new_module.py").write_text("")
    seen.add(source_hash(copy))
    assert len(seen) == 5  # every change gives another folder


@pytest.mark.fmu
def test_builtin_fmus_are_built_once_into_the_cache_and_reused(monkeypatch, tmp_path):
    monkeypatch.setenv("GEARCOSIM_CACHE", str(tmp_path))
    path = builtin_fmu_path("gear_8dof")
    assert path == fmu_cache_dir("Gear8Dof") / "Gear8Dof.fmu" and zipfile.is_zipfile(path)
    assert [p.name for p in path.parent.iterdir()] == ["Gear8Dof.fmu"]  # no temporary file left
    before = path.stat().st_mtime_ns
    os.utime(FMU_SOURCES["Gear8Dof"].script)  # touched, same content: still up to date
    assert builtin_fmu_path("gear_8dof").stat().st_mtime_ns == before


@pytest.mark.fmu
def test_an_edited_source_gives_a_new_cache_folder(monkeypatch, tmp_path):
    monkeypatch.setenv("GEARCOSIM_CACHE", str(tmp_path / "cache"))
    copy = _copy_source(tmp_path, "Gear8Dof")
    monkeypatch.setitem(FMU_SOURCES, "Gear8Dof", copy)
    first = build_fmu("Gear8Dof")
    copy.script.write_text(copy.script.read_text() + "\n# edited\n")
    second = build_fmu("Gear8Dof")
    assert first.parent != second.parent and first.is_file() and second.is_file()
    with zipfile.ZipFile(second) as z:
        assert z.read("resources/gear_8dof_slave.py").endswith(b"# edited\n")


# -- failure paths -------------------------------------------------------------------------------------
def _without_script(monkeypatch, name: str) -> Path:
    src = FMU_SOURCES[name]
    missing = Path("/nonexistent/fmus") / src.script.parent.name / src.script.name
    monkeypatch.setitem(FMU_SOURCES, name, dataclasses.replace(src, script=missing))
    monkeypatch.delitem(sys.modules, src.script.stem, raising=False)
    return missing


@pytest.mark.fmu
def test_missing_sources_are_named_not_a_traceback(monkeypatch, tmp_path, capsys):
    missing = _without_script(monkeypatch, "Gear8Dof")
    with pytest.raises(BuiltinError, match=f"cannot build Gear8Dof: missing {missing} \\(reinstall"):
        build_fmu("Gear8Dof", tmp_path)
    with pytest.raises(BuiltinError, match=f"cannot load the built-in unit 'gear_8dof': missing {missing}"):
        load_slave_class("gear_8dof")
    assert cli_main(["build-fmus", "--out", str(tmp_path / "fm")]) == 2
    err = capsys.readouterr().err
    # after the progress lines of what was built (gearcosim.status), the one line of the refusal
    last = [line for line in err.splitlines() if not PROGRESS.match(line)]
    assert (
        len(last) == 1 and last[0].startswith("gearcosim build-fmus: cannot build") and "Traceback" not in err
    )


@pytest.mark.fmu
def test_a_slave_that_fails_to_import_is_a_builtin_error(monkeypatch, tmp_path):
    src = FMU_SOURCES["Gear8Dof"]
    bad = tmp_path / src.script.name
    bad.write_text("import gcs_no_such_module\n")
    monkeypatch.setitem(FMU_SOURCES, "Gear8Dof", dataclasses.replace(src, script=bad))
    monkeypatch.delitem(sys.modules, src.script.stem, raising=False)
    with pytest.raises(BuiltinError, match=f"from {bad}: ModuleNotFoundError: No module named 'gcs_no_such"):
        load_slave_class("gear_8dof")
    assert src.script.stem not in sys.modules  # no half-imported module left behind
    with pytest.raises(BuiltinError, match=f"cannot build Gear8Dof into {tmp_path / 'fm'}: "):
        build_fmu("Gear8Dof", tmp_path / "fm")
    assert not list((tmp_path / "fm").glob("*"))  # nothing half-written


@pytest.mark.fmu
def test_an_output_folder_that_cannot_be_created_is_named(tmp_path, capsys, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert cli_main(["build-fmus", "--out", str(blocker / "fm")]) == 2
    err = capsys.readouterr().err
    assert f"cannot create the folder {blocker / 'fm'}" in err and "Traceback" not in err
    monkeypatch.setenv("GEARCOSIM_CACHE", str(blocker))
    with pytest.raises(BuiltinError, match="set GEARCOSIM_CACHE to a writable folder"):
        builtin_fmu_path("gear_8dof")


@pytest.mark.fmu
@pytest.mark.slow
def test_build_fmus_without_out_builds_into_the_cache(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("GEARCOSIM_CACHE", str(tmp_path))
    assert cli_main(["build-fmus"]) == 0
    out = capsys.readouterr().out
    for name in FMU_SOURCES:
        assert f"{name}: {fmu_cache_dir(name) / f'{name}.fmu'}" in out


# -- gearcosim examples --------------------------------------------------------------------------------
def test_examples_are_copied_with_their_layout(tmp_path, capsys):
    out = tmp_path / "ex"
    assert cli_main(["examples", "--out", str(out)]) == 0
    for rel in example_files():
        assert (out / rel).read_bytes() == (EXAMPLES_DIR / rel).read_bytes()
    text = capsys.readouterr().out
    assert f"gearcosim run {out / 'quickstart.toml'}" in text
    assert (
        f"pythonfmu build -f {out / 'user_fmus' / 'linear_bearing.py'} -d {tmp_path / 'build' / 'user_fmus'}"
        in text
    )
    assert all(action == "unchanged" for _, action in copy_examples(out))  # again: nothing to do


def test_examples_help_lists_exactly_the_files_it_copies(tmp_path, capsys):
    """``gearcosim examples --help`` names every file the command copies and no other (issue 25: the
    help listed fewer files than it copied); both come from ``example_files``."""
    import re

    with pytest.raises(SystemExit):
        cli_main(["examples", "--help"])
    help_text = capsys.readouterr().out
    block = help_text.split("files copied (", 1)[1].split("\n\n", 1)[0]
    count, body = block.split("):", 1)
    listed = re.findall(r"[\w./-]+\.(?:toml|csv|py|c|xml)\b", body)
    out = tmp_path / "ex"
    assert cli_main(["examples", "--out", str(out)]) == 0
    copied = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    assert sorted(listed) == copied
    assert int(count) == len(copied) == len(set(listed))


def test_examples_never_overwrite_a_users_edit_unless_forced(tmp_path, capsys):
    out = tmp_path / "ex"
    copy_examples(out)
    edited = out / "quickstart.toml"
    edited.write_text("# mine\n")
    (out / "flsfd_swap.toml").unlink()
    with pytest.raises(ExamplesExist) as info:
        copy_examples(out)
    assert info.value.paths == [edited]
    assert not (out / "flsfd_swap.toml").exists()  # nothing copied before all clashes are named
    assert cli_main(["examples", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{edited}" in err and "--force" in err and "Traceback" not in err
    assert edited.read_text() == "# mine\n"
    assert cli_main(["examples", "--out", str(out), "--force"]) == 0
    assert edited.read_bytes() == (EXAMPLES_DIR / "quickstart.toml").read_bytes()
    assert "overwritten" in capsys.readouterr().out


def test_examples_into_a_file_or_over_a_folder_are_refused(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert cli_main(["examples", "--out", str(blocker)]) == 2
    assert "gearcosim examples: " in capsys.readouterr().err
    (tmp_path / "ex" / "quickstart.toml").mkdir(parents=True)
    assert cli_main(["examples", "--out", str(tmp_path / "ex")]) == 2
    assert "exists and is not a file" in capsys.readouterr().err


def test_missing_examples_are_a_clear_error(monkeypatch, tmp_path, capsys):
    from gearcosim.builtin import examples

    monkeypatch.setattr(examples, "EXAMPLES_DIR", tmp_path / "none")
    assert cli_main(["examples", "--out", str(tmp_path / "ex")]) == 2
    assert f"no example scenarios in {tmp_path / 'none'} (reinstall gearcosim)" in capsys.readouterr().err


def test_pyproject_lists_every_package_of_the_gearcosim_folder():
    """A subpackage missing from pyproject's list installs nothing and breaks only an installed copy."""
    import tomllib

    listed = set(tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    folder = REPO_ROOT / "orchestrator"
    found = {
        ".".join(("gearcosim", *p.parent.relative_to(folder).parts)).rstrip(".")
        for p in folder.rglob("__init__.py")
        if "__pycache__" not in p.parts
    }
    assert found <= listed, sorted(found - listed)


def test_fmu_surrogate_and_compile_caches_share_one_root_rule(monkeypatch, tmp_path):
    """The three caches (FMUs here, surrogates in ersfd, compiled kernels in the FMUs' gcs_fmu_env) live
    in one root that follows GEARCOSIM_CACHE, then XDG_CACHE_HOME, then ~/.cache."""
    import ersfd_damper_slave  # noqa: F401  (puts fmus/common on sys.path, as in a checkout)
    from ersfd.surrogate import default_cache_dir
    from gcs_fmu_env import compile_cache_root
    from gearcosim.builtin.build import cache_root

    monkeypatch.delenv("GEARCOSIM_NUMBA_CACHE", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    for gcs, xdg, root in (
        ("g", "x", tmp_path / "g"),
        ("", "x", tmp_path / "x" / "gearcosim"),
        (None, None, tmp_path / "home" / ".cache" / "gearcosim"),
    ):
        for name, value in (("GEARCOSIM_CACHE", gcs), ("XDG_CACHE_HOME", xdg)):
            if value is None:
                monkeypatch.delenv(name, raising=False)
            else:
                monkeypatch.setenv(name, str(tmp_path / value) if value else "")
        assert cache_root() == root
        assert default_cache_dir() == root / "surrogates"
        assert compile_cache_root() == root / "numba"
