"""Every number finite and in its physical range, scenario files that cannot be read, FMUs that cannot
run here: refused before anything runs, in one line naming the key or the file; and what validate
accepts runs (docs/reliability.md, "Scenarios")."""

from __future__ import annotations

import math
import os
import shutil
import zipfile
from pathlib import Path

import pytest
from faultkit import QUICKSTART, REPO, cli, one_line
from gearcosim.run import run_scenario
from gearcosim.scenario import ScenarioError, load_scenario
from gearcosim.scenario.ranges import PARAMETER_RANGES, parameter_problem, record_size_problem

STUDY = REPO / "scenarios" / "study_h020.toml"


@pytest.fixture(scope="module")
def stop_file(tmp_path_factory):
    """The quickstart with its span and step in seconds (time.stop, time.step)."""
    text = QUICKSTART.read_text()
    text = text.replace("n_mesh_periods = 200 ", "stop = 0.01 ").replace(
        "steps_per_mesh_period = 32 ", "step = 1e-5 "
    )
    p = tmp_path_factory.mktemp("scen") / "stop.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    ("file", "override", "key", "fragment"),
    [
        ("stop", "time.stop=nan", "time.stop", "nan is not a finite number"),
        ("stop", "time.stop=inf", "time.stop", "inf is not a finite number"),
        ("stop", "time.step=inf", "time.step", "inf is not a finite number"),
        ("stop", "time.start=-inf", "time.start", "is not a finite number"),
        ("quick", "time.n_mesh_periods=nan", "time.n_mesh_periods", "not a finite number"),
        ("quick", "time.n_mesh_periods=inf", "time.n_mesh_periods", "not a finite number"),
        ("quick", "master.atol_force=inf", "master.atol_force", "not a finite number"),
        (
            "quick",
            "gear.speed_rpm=1e300",
            "units.gear.parameters.speed_rpm",
            "out of range: allowed [0, 100000] rpm",
        ),
        ("quick", "gear.n_teeth_p=0", "units.gear.parameters.n_teeth_p", "out of range: allowed 5..300"),
        ("quick", "gear.n_teeth_g=-3", "units.gear.parameters.n_teeth_g", "out of range"),
        ("quick", "gear.T_p=1e300", "units.gear.parameters.T_p", "T_p = 1e+300 N m out of range"),
        ("quick", "gear.b_c=1e294", "units.gear.parameters.b_c", "b_c = 1e+294 m out of range"),
        ("quick", "gear.b_c_um=0", "units.gear.parameters.b_c_um", "half backlash"),
        ("quick", "gear.speed_rpm=nan", "units.gear.parameters.speed_rpm", "not finite"),
        ("quick", "gear.kh_cos_3=5.0", "units.gear.parameters.kh_cos_3", "mesh stiffness harmonic"),
        ("quick", "ersfd_damper.h_boss_mm=50", "units.damper_p.parameters.h_boss_mm", "h_boss = 0.05 m"),
        ("quick", "damper_g.c1_mm=1e-9", "units.damper_g.parameters.c1_mm", "0 or [1e-06, 0.005] m"),
        ("quick", "damper_g.n_boss=1", "units.damper_g.parameters.n_boss", "2..64"),
        ("quick", "units.gear.inputs.Fpx=nan", "units.gear.inputs.Fpx", "not a finite number"),
        ("quick", "time.n_mesh_periods=1e6", "time", "GB): allowed 1e+08"),  # would not fit in memory
        ("study", "sweep.analysis.record_periods=32", "sweep.analysis.record_periods", "0-1 test needs 100"),
        ("study", "sweep.analysis.lyapunov_periods=1", "sweep.analysis.lyapunov_periods", ">= 2"),
        ("study", "sweep.analysis.orbit_periods=2000", "sweep.analysis.orbit_periods", "<= record_periods"),
        ("study", "sweep.analysis.observable=16", "sweep.analysis", "16 states"),
        ("study", "sweep.values.stop=nan", "sweep.values", "must be finite"),
        ("study", "sweep.values=[1000.0, inf]", "sweep.values", "finite numbers"),
        ("study", "sweep.values=[1000.0, 2e5]", "sweep.parameter", "speed_rpm = 200000 rpm out of range"),
        ("study", "sweep.analysis.period_rel_tol=nan", "sweep.analysis.period_rel_tol", "finite"),
    ],
)
def test_numbers_out_of_range_are_refused_with_the_key(stop_file, capsys, file, override, key, fragment):
    path = {"stop": stop_file, "quick": QUICKSTART, "study": STUDY}[file]
    code, _, err = cli(["validate", path, "--backend", "inprocess", "--set", override], capsys)
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert "Traceback" not in err
    hit = [line for line in lines if line.strip().startswith(f"{path}: {key}: ")]
    assert any(fragment in h for h in hit), err


@pytest.mark.fmu
def test_every_problem_is_listed_and_one_problem_is_one_line(capsys):
    code, _, err = cli(["validate", QUICKSTART, "--set", "gear.n_teeth_p=0"], capsys)
    assert code == 2 and one_line(err).startswith(f"{QUICKSTART}: units.gear.parameters.n_teeth_p: ")
    code, _, err = cli(
        ["validate", QUICKSTART, "--set", "gear.n_teeth_p=0", "--set", "gear.T_p=1e300"], capsys
    )
    assert code == 2 and err.startswith("scenario refused (2 problem(s)):")


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        (b"\x00\x01\x02binary\xff\xfe data", "not UTF-8 text: byte 0xff at line 1"),
        (b'[scenario]\nname = "x"\n\x00\x00\n', "binary data (control byte 0x00 at line 3)"),
        ("# caf\u00e9\n[scenario]\n".encode("latin-1"), "not UTF-8 text: byte 0xe9 at line 1, column 6"),
        (b"\xef\xbb\xbf[scenario]\nname = 'x'\n", "byte-order mark (BOM)"),
        ("[scenario]\n".encode("utf-16"), "is UTF-16 text"),
    ],
)
def test_files_that_are_not_utf8_toml_are_one_line(tmp_path, capsys, content, fragment):
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    code, _, err = cli(["validate", path], capsys)
    line = one_line(err)
    assert code == 2 and line.startswith(f"{path}: ") and fragment in line, line
    code, _, err = cli(["run", path], capsys)  # run refuses it the same way
    assert code == 2 and fragment in one_line(err)


def test_a_directory_and_a_missing_file_are_one_line(tmp_path, capsys):
    for path, fragment in ((tmp_path, "is a directory"), (tmp_path / "nowhere.toml", "file not found")):
        code, _, err = cli(["validate", path], capsys)
        line = one_line(err)
        assert code == 2 and line.startswith(f"{path}: ") and fragment in line, line


def test_an_unreadable_file_is_one_line(tmp_path, capsys):
    if os.geteuid() == 0:
        pytest.skip("runs as root, which reads a file of mode 000 anyway: no unreadable file to give")
    locked = tmp_path / "locked.toml"
    locked.write_text(QUICKSTART.read_text())
    locked.chmod(0)
    try:
        code, _, err = cli(["validate", locked], capsys)
    finally:
        locked.chmod(0o644)
    line = one_line(err)
    assert code == 2 and line.startswith(f"{locked}: ") and "cannot read the file: Permission denied" in line


@pytest.mark.fmu
@pytest.mark.parametrize(
    ("kind", "fragment"),
    [
        ("folder", "is a folder, not a file: give "),
        ("fifo", "is not a regular file (a FIFO): give "),
        ("/dev/zero", "is not a regular file (a character device): give "),
        ("missing", "file not found: "),
    ],
)
@pytest.mark.parametrize(
    ("scenario", "key", "what"),
    [
        (QUICKSTART, "units.damper_p.fmu", "an .fmu file"),
        (REPO / "scenarios" / "damper_orbit.toml", "units.damper.input_table.file", "a CSV file"),
    ],
)
def test_an_fmu_or_input_table_that_is_no_regular_file_says_what_it_is(
    tmp_path, capsys, kind, fragment, scenario, key, what
):
    path = {"folder": tmp_path, "fifo": tmp_path / "pipe", "/dev/zero": Path("/dev/zero")}.get(
        kind, tmp_path / "missing"
    )
    if kind == "fifo":
        os.mkfifo(path)
    code, _, err = cli(["validate", scenario, "--set", f"{key}='{path}'"], capsys)
    line = one_line(err)
    assert code == 2 and f"{key}: " in line, line
    if kind == "missing":
        assert f"{fragment}{path}" in line, line
    else:
        assert f"{path} {fragment}{what}" in line and "not found" not in line, line


@pytest.mark.fmu
def test_an_fmu_without_a_binary_for_this_platform_is_refused_at_validation(tmp_path, capsys):
    from gearcosim.builtin import builtin_fmu_path

    fmu = tmp_path / "Damper.fmu"
    with zipfile.ZipFile(builtin_fmu_path("ersfd_damper")) as src, zipfile.ZipFile(fmu, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/linux64/"):
                dst.writestr(item, src.read(item.filename))
    code, _, err = cli(["validate", QUICKSTART, "--set", f"units.damper_p.fmu='{fmu}'"], capsys)
    line = one_line(err)
    assert code == 2 and "units.damper_p.fmu: FMU Damper.fmu cannot run on this machine" in line
    assert "binaries/linux64/ErsfdDamper.so" in line and "it has binaries for win64" in line
    assert not list(tmp_path.glob("gcs*"))


@pytest.mark.fmu
def test_the_ranges_hold_the_shipped_defaults_and_scenarios():
    from gearcosim.builtin import load_slave_class
    from gearcosim.cosim.interface import describe_slave

    for builtin, table in PARAMETER_RANGES.items():
        iface = describe_slave(load_slave_class(builtin)(instance_name="x"))
        params = {v.name: v for v in iface.variables.values() if v.causality == "parameter"}
        for name, var in params.items():
            if var.type in ("Real", "Integer"):
                assert parameter_problem(builtin, name, var.start) is None, (builtin, name, var.start)
        known = {n.rsplit("_", 1)[0] if n[-1].isdigit() else n for n in params}
        assert set(table) <= known, set(table) - known  # no range for a parameter that does not exist
    for f in sorted((REPO / "scenarios").glob("*.toml")):
        if f.name not in ("user_bearing.toml", "rigid_rotor.toml"):  # need the user FMU built first
            load_scenario(f, backend="inprocess", check_units=False)
    assert record_size_problem(6400, 1, 18, True) is None and record_size_problem(10**8, 1, 18, False)


def _bound_values():
    """Both ends of each gear parameter's range (one parameter of each group of equal ranges)."""
    seen = set()
    for name, b in PARAMETER_RANGES["gear_8dof"].items():
        if (b.lo, b.hi, b.unit) in seen:
            continue
        seen.add((b.lo, b.hi, b.unit))
        key = f"{name}_1" if name in ("kh_cos", "kh_sin", "ste_cos", "ste_sin") else name
        for v in (b.lo, b.hi):
            yield key, (int(v) if b.integer else float(v))


@pytest.mark.slow
def test_what_validate_accepts_at_the_range_bounds_runs(tmp_path):
    """Each gear parameter at both ends of its range: refused with its key, or it runs (to complete or
    to a failed run with a message), never an exception."""
    ran = refused = 0
    for i, (key, value) in enumerate(_bound_values()):
        text = f"gear.{key}={value!r}"
        try:
            s = load_scenario(
                QUICKSTART, [text, "time.n_mesh_periods=2", "time.steps_per_mesh_period=16"], "native"
            )
        except ScenarioError as exc:
            assert exc.issues and all(k.startswith(("units.gear.parameters", "time")) for k, _ in exc.issues)
            refused += 1
            continue
        o = run_scenario(s, tmp_path / str(i), progress=False, figures=False)
        assert o.status in ("complete", "failed"), (text, o.status)
        assert o.status == "complete" or o.message, text
        assert all(math.isfinite(x) for x in o.arrays["values"].ravel()), text
        ran += 1
        shutil.rmtree(o.folder)
    assert ran > 20 and refused > 0, (ran, refused)
