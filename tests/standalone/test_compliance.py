"""The standalone damper FMUs as files: fmpy validate (API and command line), the Python damper FMU's
variables, a binary that needs no Python, its sources, no global state, several instances and loads."""

from __future__ import annotations

import shutil
import subprocess
import sys
import threading
import zipfile

import ersfd_damper_slave as slave
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from gearcosim.builtin.c_fmu import elf_needed
from sa_helpers import OUTPUTS, Fmi2, driver

SA = ("ErsfdDamperStandalone", "ErsfdDamperStandalone3")
BINARY = {"ErsfdDamperStandalone": "linux64", "ErsfdDamperStandalone3": "x86_64-linux"}


@pytest.mark.parametrize("name", SA)
def test_fmpy_validate_finds_no_problem(sa_fmus, name):
    assert validate_fmu(str(sa_fmus[name])) == []
    r = subprocess.run(
        [sys.executable, "-m", "fmpy", "validate", str(sa_fmus[name])],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0 and "No problems found" in r.stdout, (r.stdout, r.stderr)


@pytest.mark.parametrize("name", SA)
def test_variables_are_the_python_damper_fmus(sa_fmus, name):
    py = {v.name: v for v in read_model_description(str(sa_fmus["ErsfdDamper"])).modelVariables}
    md = read_model_description(str(sa_fmus[name]))
    sa = {v.name: v for v in md.modelVariables}
    assert set(sa) - set(py) == {"saturated"} | ({"time"} if name.endswith("3") else set())
    # every variable of the Python FMU, the elastic ring's too, with its value reference, but the named
    # surrogate file (the C FMU has it packed instead: its value reference 56 stays unused here)
    assert set(py) - set(sa) == {"surrogate_file"} and py["surrogate_file"].valueReference == 56
    py.pop("surrogate_file")
    ring = {*slave.RING_PARAMS, *slave.RING_OUTPUTS, "ring_inputs_at_step_end", "ring_max_step"}
    assert ring <= set(sa)
    # saturated: Boolean 33 in FMI 2.0 (value references are unique per type there; 33 is also the String
    # ring), 57 in FMI 3.0 (unique over all variables), time 58
    if name.endswith("3"):
        assert (sa["saturated"].valueReference, sa["time"].valueReference) == (57, 58)
        assert len({v.valueReference for v in md.modelVariables}) == len(md.modelVariables)
    else:
        assert sa["saturated"].valueReference == 33 and py["ring"].valueReference == 33
    types = {"Float64": "Real", "Int32": "Integer"}
    for n, v in py.items():
        w = sa[n]
        assert (w.valueReference, w.causality, w.variability) == (
            v.valueReference,
            v.causality,
            v.variability,
        ), n
        assert types.get(w.type, w.type) == v.type, n
        assert str(w.start) == str(v.start) or float(w.start) == float(v.start), (n, w.start, v.start)
        if n not in ("model", "backend"):  # the two descriptions say what the standalone FMU refuses
            assert w.description == v.description, n
        assert w.initial == v.initial or (v.initial is None and w.initial is None), n
    units = {v.name: v.declaredType.unit if v.declaredType else v.unit for v in md.modelVariables}
    assert units["x"] == "m" and units["vx"] == "m/s" and units["Fx"] == "N" and units["p_max_inner"] == "Pa"
    assert units["mu"] == "Pa.s" and units["beta"] == "rad" and units["eps"] == "1"  # as the Python FMU
    assert md.defaultExperiment is not None and float(md.defaultExperiment.stepSize) > 0
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and not cs.canBeInstantiatedOnlyOncePerProcess
    outputs = [u.variable.name for u in md.outputs]
    assert outputs == [*OUTPUTS, *slave.RING_OUTPUTS, "saturated"]
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    assert deps["Fx"] == ["x", "y", "vx", "vy"] and deps["eps"] == ["x", "y"]


@pytest.mark.parametrize("name", SA)
def test_binary_links_only_libc_and_libm(sa_unzipped, name):
    so = (
        sa_unzipped[name]
        / "binaries"
        / BINARY[name]
        / f"{read_model_description(str(sa_unzipped[name])).coSimulation.modelIdentifier}.so"
    )
    needed = elf_needed(so)
    assert sorted(needed) == ["libc.so.6", "libm.so.6"], needed
    if shutil.which("readelf"):  # the same from binutils, independently of our ELF reader
        out = subprocess.run(["readelf", "-d", str(so)], capture_output=True, text=True, check=True).stdout
        assert sorted(
            line.split("[")[1].rstrip("]") for line in out.splitlines() if "(NEEDED)" in line
        ) == sorted(needed)
        assert "python" not in out.lower()


@pytest.mark.parametrize("name", SA)
def test_no_writable_global_data_in_the_binary(sa_unzipped, name):
    if not shutil.which("objdump"):
        pytest.skip("objdump (binutils) not installed")
    so = next((sa_unzipped[name] / "binaries" / BINARY[name]).glob("*.so"))
    table = subprocess.run(["objdump", "-t", str(so)], capture_output=True, text=True, check=True).stdout
    writable = {
        line.split()[-1]
        for line in table.splitlines()
        if " O " in line and (" .data\t" in line or " .bss\t" in line)
    }
    # only the C runtime's own bookkeeping; our tables are const (.rodata / .data.rel.ro)
    assert writable <= {"completed.0", "__dso_handle", "__TMC_END__"}, writable


@pytest.mark.parametrize("name", SA)
def test_sources_and_build_files_are_shipped(sa_fmus, name):
    with zipfile.ZipFile(sa_fmus[name]) as z:
        names = set(z.namelist())
        config = z.read("sources/gcs_config.h").decode()
    wrapper = "gcs_fmi3.c" if name.endswith("3") else "gcs_fmi2.c"
    header = "fmi3Functions.h" if name.endswith("3") else "fmi2Functions.h"
    for f in (
        "gcs_ersfd_surrogate.c",
        "gcs_ersfd_damper.c",
        wrapper,
        "gcs_ersfd_damper.h",
        "CMakeLists.txt",
        header,
    ):
        assert f"sources/{f}" in names, f
    assert ("sources/buildDescription.xml" in names) == name.endswith("3")
    md = read_model_description(str(sa_fmus[name]))
    assert f'"{md.guid}"' in config  # the binary checks the token of its model description
    shipped = sorted(n for n in names if n.endswith(".gcsur"))
    assert len(shipped) == 6 and "resources/surrogates.txt" in names and "resources/surrogates.json" in names


@pytest.mark.parametrize("name", SA)
def test_two_instances_are_independent(sa_unzipped, name):
    a, b = driver(sa_unzipped[name], "a"), driver(sa_unzipped[name], "b")
    a.initialize(h_boss=0.15e-3)
    b.initialize(film="2pi")
    ref_a, ref_b = driver(sa_unzipped[name], "ra"), driver(sa_unzipped[name], "rb")
    ref_a.initialize(h_boss=0.15e-3)
    ref_b.initialize(film="2pi")
    for k in range(20):
        sa_, sb = (2e-5 * k / 20, 1e-5, 0.01, -0.02 * k / 20), (-4e-5, 3e-5 * k / 20, 0.03, 0.01)
        a.set_inputs(sa_)
        b.set_inputs(sb)
        assert a.step() == 0 and b.step() == 0
        ref_a.set_inputs(sa_)
        assert ref_a.step() == 0
        ref_b.set_inputs(sb)
        assert ref_b.step() == 0
        assert a.outputs() == ref_a.outputs() and b.outputs() == ref_b.outputs()
    for d in (a, b, ref_a, ref_b):
        d.free()


def test_two_loads_in_one_process_and_both_fmi_versions_side_by_side(sa_fmus, tmp_path):
    from fmpy import extract

    dirs = [extract(str(sa_fmus["ErsfdDamperStandalone"]), str(tmp_path / f"copy{i}")) for i in range(2)]
    one, two = Fmi2(dirs[0], "one"), Fmi2(dirs[1], "two")
    assert one.fmu.dll._handle != two.fmu.dll._handle  # two copies of the library in this process
    three = driver(extract(str(sa_fmus["ErsfdDamperStandalone3"]), str(tmp_path / "v3")), "three")
    for d in (one, two, three):
        d.initialize()
    state = (5e-5, -3e-5, 0.02, 0.04)
    results = []
    for d in (one, two, three):
        d.set_inputs(state)
        assert d.step() == 0
        results.append(d.outputs())
    assert results[0] == results[1] == results[2]
    one.fmu.freeInstance()  # frees the instance and unloads its library (dlclose)
    one.fmu = None
    two.set_inputs((1e-5, 1e-5, 0.01, 0.0))
    assert two.step() == 0 and three.step() == 0
    two.free()
    three.free()


def test_instances_step_concurrently_in_threads(sa_unzipped):
    """ctypes releases the GIL during the calls: instances in two threads run at the same time, and give
    what they give alone (no shared mutable state)."""
    states = [
        (1e-4 * ((k * 37) % 19 - 9) / 9, 1e-4 * ((k * 11) % 17 - 8) / 9, 0.02, -0.01) for k in range(400)
    ]

    def run(d, out):
        for st in states:
            d.set_inputs(st)
            assert d.step() == 0
            out.append(d.outputs())

    alone: list = []
    solo = Fmi2(sa_unzipped["ErsfdDamperStandalone"], "solo")
    solo.initialize()
    run(solo, alone)
    pair = [Fmi2(sa_unzipped["ErsfdDamperStandalone"], f"t{i}") for i in range(2)]
    outs: list[list] = [[], []]
    for d in pair:
        d.initialize()
    threads = [threading.Thread(target=run, args=(d, o)) for d, o in zip(pair, outs, strict=True)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert outs[0] == alone and outs[1] == alone
    for d in (solo, *pair):
        d.free()
