"""The Python FMUs' FMI binary checks its arguments (issue 24, item 11; docs/fmus.md, "The FMI binary").

pythonfmu 0.7's prebuilt wrapper crashed on NULL arguments (``fmi2GetFMUstate(c, NULL)``,
``fmi2FreeFMUstate(c, NULL)``, ``fmi2SerializedFMUstateSize(c, s, NULL)``, ``fmi2DeSerializeFMUstate(c,
b, n, NULL)``, a NULL instance name at instantiation), answered an undersized ``fmi2SerializeFMUstate``
buffer with fmi2OK and a cut state, and a Python exception with fmi2Fatal after freeing the objects the
instance still used. Our FMUs carry the wrapper built from PythonFMU's sources with the checks
(:mod:`gearcosim.builtin.pythonfmu_export`). Each probe runs in its own process (``wrapper_probe.py``),
so a segmentation fault fails the test instead of ending pytest.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest
from gearcosim.builtin.build import build_fmu, cache_root
from gearcosim.builtin.c_fmu import elf_needed
from gearcosim.builtin.pythonfmu_export import export_library

pytestmark = pytest.mark.fmu

HERE = Path(__file__).resolve().parent
FMUS = ("ErsfdDamper", "Gear8Dof")

#: Cases answered with fmi2OK (valid calls, a NULL state to free, an oversized buffer, empty arrays).
ACCEPTED = {
    "GetFMUstate(valid)",
    "SerializedFMUstateSize(valid)",
    "SerializeFMUstate(size=n+64)",
    "DeSerializeFMUstate(valid)",
    "SetFMUstate(deserialized)",
    "FreeFMUstate(valid)",
    "FreeFMUstate(*FMUstate=NULL)",
    "GetReal(nvr=0, NULL arrays)",
    "DoStep(after)",
}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> dict[str, Path]:
    """Both Python FMUs, built for this module (the binary comes from the session's cache)."""
    out = tmp_path_factory.mktemp("fmus")
    return {name: build_fmu(name, out) for name in FMUS}


@pytest.fixture(scope="module")
def unzipped(fmus, tmp_path_factory) -> dict[str, Path]:
    from fmpy import extract

    root = tmp_path_factory.mktemp("unzipped")
    return {name: Path(extract(str(path), str(root / name))) for name, path in fmus.items()}


def _pythonfmu_binary() -> bytes:
    import pythonfmu

    return (
        Path(pythonfmu.__file__).parent / "resources/binaries/linux64/libpythonfmu-export.so"
    ).read_bytes()


def _probe(unzipdir: Path) -> dict[str, dict]:
    r = subprocess.run(
        [sys.executable, str(HERE / "wrapper_probe.py"), str(unzipdir)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    results = {}
    for line in r.stdout.splitlines():
        if line.startswith("{"):
            item = json.loads(line)
            results[item["case"]] = item
    last = list(results)[-1] if results else "(none)"
    assert r.returncode == 0 and "done" in results, (
        f"the probe ended with rc {r.returncode} after case {last!r}: {r.stderr[-2000:]}"
    )
    return results


@pytest.mark.parametrize("name", FMUS)
def test_null_arguments_and_undersized_buffer_are_errors(unzipped, name):
    results = _probe(unzipped[name])
    for case, item in results.items():
        if case == "done":
            continue
        if case.startswith("Instantiate("):
            assert item["instance"] is False, case
            if case != "Instantiate(functions=NULL)":  # no logger to tell
                assert item["log"] and item["log"][0].startswith("fmi2Instantiate: "), (case, item)
        elif case in ACCEPTED:
            assert item["status"] == 0, (case, item)
        else:
            assert item["status"] == 3, (case, item)  # fmi2Error, never a crash
            if "c=NULL" not in case:  # a NULL instance has no logger
                function = "fmi2" + case.split("(")[0]
                assert len(item["log"]) == 1 and item["log"][0].startswith(f"{function}: "), (case, item)
    # the buffer: nothing written into an undersized one, nothing past the state into an oversized one
    assert results["SerializeFMUstate(size=4)"]["untouched"]
    assert results["SerializeFMUstate(size=n-1)"]["untouched"]
    assert "needs" in results["SerializeFMUstate(size=4)"]["log"][0]
    assert results["SerializeFMUstate(size=n+64)"]["tail_untouched"]
    assert results["FreeFMUstate(valid)"]["nulled"]  # FMI 2.0: a freed state is returned as NULL


@pytest.mark.parametrize("name", FMUS)
def test_fmus_carry_the_checked_binary(fmus, name):
    with zipfile.ZipFile(fmus[name]) as zf:
        binary = zf.read(f"binaries/linux64/{name}.so")
        names = zf.namelist()
    assert binary == export_library(cache_root()).read_bytes()
    assert binary != _pythonfmu_binary()
    assert f"binaries/win64/{name}.dll" in names  # pythonfmu's, unchanged (not built here)


def test_binary_links_no_libpython():
    needed = elf_needed(export_library(cache_root()))
    assert not [lib for lib in needed if "python" in lib], needed


def test_library_is_cached(tmp_path):
    first = export_library(tmp_path)
    mtime = first.stat().st_mtime_ns
    assert export_library(tmp_path) == first and first.stat().st_mtime_ns == mtime  # not compiled again
    assert first.parent.parent == tmp_path / "pythonfmu-export"


RAISER = '''
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability


class GcsRaiser(Fmi2Slave):
    """Raises in do_step while its input `fail` is true."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fail = False
        discrete = Fmi2Variability.discrete
        self.register_variable(Boolean("fail", causality=Fmi2Causality.input, variability=discrete))

    def do_step(self, current_time, step_size):
        if self.fail:
            raise ValueError("raised on purpose")
        return True
'''

DRIVE = """
import sys
from ctypes import c_double, c_int, c_void_p
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

unzipdir = sys.argv[1]
md = read_model_description(unzipdir)
fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="GcsRaiser", instanceName="r")
fmu.instantiate(loggingOn=True)
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
fmu.exitInitializationMode()
step, terminate = fmu.dll.fmi2DoStep, fmu.dll.fmi2Terminate
step.argtypes, step.restype = [c_void_p, c_double, c_double, c_int], c_int
terminate.argtypes, terminate.restype = [c_void_p], c_int
vr = md.modelVariables[0].valueReference
fmu.setBoolean([vr], [True])
print("raising", step(fmu.component, 0.0, 0.1, 1), flush=True)
fmu.setBoolean([vr], [False])
print("after", step(fmu.component, 0.0, 0.1, 1), flush=True)
print("terminate", terminate(fmu.component), flush=True)
fmu.freeInstance()
print("done", flush=True)
"""


def test_python_exception_is_an_error_and_the_instance_lives(tmp_path):
    """A Python exception is fmi2Error (pythonfmu 0.7: fmi2Fatal, and its next call used freed objects)."""
    from fmpy import extract
    from pythonfmu import FmuBuilder

    script = tmp_path / "gcs_raiser.py"
    script.write_text(textwrap.dedent(RAISER))
    built = Path(FmuBuilder.build_FMU(script, dest=tmp_path / "out"))
    fmu = tmp_path / "GcsRaiser.fmu"
    with zipfile.ZipFile(built) as src, zipfile.ZipFile(fmu, "w") as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "binaries/linux64/GcsRaiser.so":
                data = export_library(cache_root()).read_bytes()
            dst.writestr(info.filename, data)
    unzipdir = extract(str(fmu), str(tmp_path / "x"))
    r = subprocess.run(
        [sys.executable, "-c", DRIVE, unzipdir], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    lines = dict(line.split(" ", 1) if " " in line else (line, "") for line in r.stdout.splitlines())
    assert r.returncode == 0 and "done" in lines, (r.returncode, r.stdout, r.stderr[-2000:])
    assert lines["raising"] == "3"  # fmi2Error
    assert "raised on purpose" in r.stdout + r.stderr  # the exception, through fmpy's logger
    assert lines["after"] == "0" and lines["terminate"] == "0"  # the instance still works


REFUSE = """
import sys
from fmpy_driver import FmuDriver

d = FmuDriver(sys.argv[1], "d", raise_from=9)
d.initialize(backend="full")
print("refused", d.set(Fx=123.0), flush=True)
print("logged", any("FmiRefusal: d fmi2SetReal: Fx" in m[-1] for m in d.messages), flush=True)
"""


@pytest.mark.slow  # two fresh hosts that start the damper (~10 s)
@pytest.mark.parametrize("binary", ["ours", "pythonfmu"])
def test_a_refusal_is_an_error_with_our_binary_and_fatal_with_pythonfmus(fmus, tmp_path, binary):
    """The known limit of docs/fmus.md ("Known limits of the statuses"): with pythonfmu 0.7's own
    binary (the win64 DLL, GEARCOSIM_PYTHONFMU_WRAPPER=pythonfmu) a refused call is fmi2Fatal."""
    from fmpy import extract

    fmu = tmp_path / "ErsfdDamper.fmu"
    with zipfile.ZipFile(fmus["ErsfdDamper"]) as src, zipfile.ZipFile(fmu, "w") as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "binaries/linux64/ErsfdDamper.so" and binary == "pythonfmu":
                data = _pythonfmu_binary()
            dst.writestr(info.filename, data)
    unzipdir = extract(str(fmu), str(tmp_path / "x"))
    support = str(HERE.parent / "support")
    r = subprocess.run(
        [sys.executable, "-c", f"import sys; sys.path.insert(0, {support!r})\n" + REFUSE, unzipdir],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    lines = dict(line.split(" ", 1) for line in r.stdout.splitlines() if " " in line)
    assert r.returncode == 0 and "refused" in lines, (r.returncode, r.stdout, r.stderr[-2000:])
    if binary == "ours":
        assert lines["refused"] == "3" and lines["logged"] == "True"  # fmi2Error, the message logged
    else:
        assert lines["refused"] == "4"  # fmi2Fatal (pythonfmu logs the exception without a category)
