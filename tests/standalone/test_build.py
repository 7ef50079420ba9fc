"""Building the standalone FMUs: rebuilt only when stale, a newly trained surrogate shipped in them, the
command line, and the failure paths of the C build helper (gearcosim.builtin.c_fmu)."""

from __future__ import annotations

import os
import shutil
import subprocess
import zipfile

import ersfd
import numpy as np
import pytest
from ersfd import surrogate
from fmpy import extract
from fmpy.fmi1 import FMICallException
from gearcosim.builtin import standalone
from gearcosim.builtin.c_fmu import (
    CBuildError,
    binary_dir,
    build_c_fmu,
    c_compiler,
    compile_shared_library,
    elf_needed,
    fmi_headers_dir,
)
from gearcosim.builtin.standalone import build_standalone
from gearcosim.cli import main as cli_main
from sa_helpers import OUTPUTS, driver

TINY_GRID = ersfd.Grid(8, 4)  # coarse, so that training here takes a fraction of a second
TINY_SPEC = surrogate.TrainSpec(
    n_eps=6, n_b=4, n_phi=12, n_val_pos=4, n_val_dir=3, widths=(1.7,), taus=(1e-9,)
)


def test_up_to_date_fmus_are_not_rebuilt_and_stale_ones_are(sa_fmus):
    out = sa_fmus["ErsfdDamperStandalone"].parent
    before = {n: sa_fmus[n].stat().st_mtime_ns for n in standalone.STANDALONE_FMUS}
    again = build_standalone(out)
    assert {n: p.stat().st_mtime_ns for n, p in again.items()} == before
    # an FMU older than a source is rebuilt (here: made older than the C core)
    core = standalone.C_SOURCE_DIR / "gcs_ersfd_damper.c"
    old = core.stat().st_mtime - 100
    fmu = sa_fmus["ErsfdDamperStandalone3"]
    os.utime(fmu, (old, old))
    rebuilt = build_standalone(out, names=["ErsfdDamperStandalone3"])
    assert rebuilt["ErsfdDamperStandalone3"].stat().st_mtime > core.stat().st_mtime


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A surrogate for h_boss = 0.22 mm on a coarse grid, saved as `gearcosim surrogate train` would."""
    params = ersfd.ERSFDParams(h_boss=0.22e-3)
    sur = surrogate.train(params, TINY_GRID, "pi", spec=TINY_SPEC)
    path = tmp_path_factory.mktemp("trained") / "ersfd_pi_h022_tiny.npz"
    sur.save(path)
    return sur, path


@pytest.mark.parametrize("name", list(standalone.STANDALONE_FMUS))
def test_a_newly_trained_surrogate_is_shipped_and_used(trained, sa_fmus, tmp_path, name):
    sur, path = trained
    settings = dict(h_boss=0.22e-3, n_theta=TINY_GRID.n_theta, n_z=TINY_GRID.n_z)
    plain = driver(extract(str(sa_fmus[name]), str(tmp_path / "plain")), "p")
    with pytest.raises(FMICallException):  # the shipped FMU has no surrogate for these settings
        plain.initialize(**settings)
    plain.free()
    fmu = build_standalone(tmp_path / "out", surrogates=[path], names=[name])[name]
    with zipfile.ZipFile(fmu) as z:
        index = z.read("resources/surrogates.txt").decode().split()
    assert index[0] == "ersfd_pi_h022_tiny.gcsur" and len(index) == 7  # given files first
    d = driver(extract(str(fmu), str(tmp_path / "with")), "d")
    d.initialize(**settings)
    rng = np.random.default_rng(3)
    for _ in range(100):
        r, th = 0.85 * 0.22e-3 * np.sqrt(rng.uniform()), rng.uniform(-np.pi, np.pi)
        st = (r * np.cos(th), r * np.sin(th), *rng.normal(0, 0.03, 2))
        d.set_inputs(st)
        assert d.step() == 0
        ref = sur.evaluate(*st)
        want = [float(getattr(ref, n)) for n in OUTPUTS]
        scale = max(abs(want[0]), abs(want[1]), 1e-300)
        got = d.outputs()
        assert all(abs(a - b) <= 1e-12 * max(scale, abs(b)) for a, b in zip(got[:2], want[:2], strict=True))
        assert got[2:5] == want[2:5]  # eps, beta, h_min: computed, not learnt
    d.free()
    # an unchanged request does not rebuild; another set of surrogates does
    mtime = fmu.stat().st_mtime_ns
    assert (
        build_standalone(tmp_path / "out", surrogates=[path], names=[name])[name].stat().st_mtime_ns == mtime
    )
    build_standalone(tmp_path / "out", names=[name])
    with zipfile.ZipFile(fmu) as z:
        assert len(z.read("resources/surrogates.txt").decode().split()) == 6


def test_a_surrogate_shipped_twice_is_packed_once(trained, tmp_path):
    _, path = trained
    copy = tmp_path / "again.npz"
    copy.write_bytes(path.read_bytes())
    packed = standalone.pack_surrogates(standalone.surrogate_sources([path, copy, path]))
    assert len(packed) == 7


@pytest.mark.fmu
def test_build_fmus_command_ships_surrogates_and_refuses_a_missing_file(trained, tmp_path, capsys):
    _, path = trained
    assert cli_main(["build-fmus", "--out", str(tmp_path / "cli"), "--surrogate", str(path)]) == 0
    out = capsys.readouterr().out
    for name in ("ErsfdDamper", "Gear8Dof", "ErsfdDamperStandalone", "ErsfdDamperStandalone3"):
        assert f"{name}: " in out
    with zipfile.ZipFile(tmp_path / "cli" / "ErsfdDamperStandalone.fmu") as z:
        assert "resources/ersfd_pi_h022_tiny.gcsur" in z.namelist()
    assert (
        cli_main(["build-fmus", "--out", str(tmp_path / "cli"), "--surrogate", str(tmp_path / "nope.npz")])
        == 2  # refused before anything is built (the exit codes of docs/reliability.md)
    )
    err = capsys.readouterr().err
    assert "gearcosim build-fmus: surrogate file not found" in err
    assert "nope.npz" in err and "Traceback" not in err


def test_a_slave_whose_variables_changed_stops_the_build(monkeypatch):
    monkeypatch.setattr(standalone, "C_VARIABLES", (*standalone.C_VARIABLES[:-1], "flag"))
    with pytest.raises(RuntimeError, match="no longer match the value references of the C core"):
        standalone.standalone_variables()


# ------------------------------------------------------------------ the C build helper
HELLO = "#include <math.h>\ndouble gcs_wave(double x) { return sin(x); }\n"  # needs libm


def test_compile_errors_and_missing_compilers_are_reported(tmp_path, monkeypatch):
    bad = tmp_path / "bad.c"
    bad.write_text("int broken( {\n")
    with pytest.raises(CBuildError, match=r"compiling bad\.so failed .*\n.*error"):
        compile_shared_library([bad], tmp_path / "bad.so")
    good = tmp_path / "good.c"
    good.write_text(HELLO)
    with pytest.raises(CBuildError, match="not found"):
        compile_shared_library([good], tmp_path / "good.so", compiler=str(tmp_path / "no-such-cc"))
    with monkeypatch.context() as m:
        m.setenv("CC", "")
        m.setenv("PATH", str(tmp_path))
        with pytest.raises(CBuildError, match="no C compiler found"):
            compile_shared_library([good], tmp_path / "good.so")
    lib = compile_shared_library([good], tmp_path / "good.so")
    assert "libm.so.6" in elf_needed(lib)
    with pytest.raises(ValueError, match="not a 64-bit little-endian ELF"):
        elf_needed(good)
    with pytest.raises(ValueError, match="fmi_version"):
        binary_dir("1.0")


@pytest.mark.fmu
def test_a_binary_needing_a_library_it_may_not_is_refused(tmp_path):
    src = tmp_path / "m.c"
    src.write_text(HELLO)
    with pytest.raises(CBuildError, match=r"needs \['libm.so.6'\]"):
        build_c_fmu(
            tmp_path / "M.fmu",
            model_description="<fmiModelDescription/>",
            model_identifier="M",
            fmi_version="2.0",
            sources=[src],
            allowed_libraries=("libc.so",),
        )
    assert not (tmp_path / "M.fmu").exists()
    fmu = build_c_fmu(
        tmp_path / "M.fmu", model_description="<x/>", model_identifier="M", fmi_version="3.0", sources=[src],
        resources={"a.txt": b"a"},
    )  # fmt: skip
    with zipfile.ZipFile(fmu) as z:
        names = set(z.namelist())
    assert {"modelDescription.xml", "binaries/x86_64-linux/M.so", "sources/m.c", "resources/a.txt"} <= names
    assert "sources/fmi3Functions.h" in names and not list(tmp_path.glob(".M.fmu.*"))
    assert oct(fmu.stat().st_mode & 0o777) != oct(0o600)  # an ordinary file, not mkstemp's private one


#: The layers of the C sources, top first (docs/standalone_fmu.md, "Source layout"): a file calls only
#: files of the layers below its own.
C_LAYERS = (
    ("gcs_fmi2", "gcs_fmi3", "gcs_fmi3_unsupported"),
    ("gcs_fmi_core",),
    ("gcs_ersfd_damper",),
    ("gcs_ersfd_library", "gcs_ersfd_ring_library"),
    ("gcs_ersfd_resource", "gcs_ersfd_surrogate", "gcs_ersfd_hmin", "gcs_ersfd_ring"),
    ("gcs_ersfd_ring_dynamics",),
    ("gcs_ersfd_ring_rate",),
    ("gcs_ersfd_common",),
)


@pytest.mark.parametrize("fmi_version", ["2.0", "3.0"])
def test_c_sources_compile_clean_with_all_warnings_and_call_one_way(tmp_path, fmi_version):
    """Every C source of a standalone FMU compiles without a warning under -Wall -Wextra (as errors), with
    the generated gcs_config.h of a build, and calls only functions of the files of a lower layer (nm: the
    symbols each object needs from another)."""
    model_id = next(m for v, m in standalone.STANDALONE_FMUS.values() if v == fmi_version)
    config = standalone.config_header(model_id, "{token}", standalone.standalone_variables())
    (tmp_path / "gcs_config.h").write_bytes(config)
    sources, _ = standalone.c_sources(fmi_version)
    includes = [f"-I{d}" for d in (tmp_path, standalone.C_SOURCE_DIR, fmi_headers_dir())]
    flags = ["-std=c99", "-O2", "-fPIC", "-Wall", "-Wextra", "-Werror", "-c"]
    for src in sources:
        r = subprocess.run(
            [c_compiler(), *flags, *includes, str(src), "-o", str(tmp_path / f"{src.stem}.o")],
            capture_output=True,
            text=True,
        )
        assert r.returncode == 0, r.stderr
    layer = {name: k for k, names in enumerate(C_LAYERS) for name in names}
    assert {s.stem for s in sources} <= set(layer)
    if not shutil.which("nm"):
        pytest.skip("nm (binutils) not installed")
    defined, needed = {}, {}
    for src in sources:
        table = subprocess.run(
            ["nm", str(tmp_path / f"{src.stem}.o")], capture_output=True, text=True, check=True
        )
        rows = [line.split() for line in table.stdout.splitlines() if line.strip()]
        defined[src.stem] = {r[-1] for r in rows if len(r) == 3 and r[1] in "TDRB"}
        needed[src.stem] = {r[-1] for r in rows if r[0] == "U"}
    calls = {(a, b) for a in defined for b in defined if a != b and needed[a] & defined[b]}
    upward = sorted((a, b) for a, b in calls if layer[b] <= layer[a])
    assert not upward, upward
