"""The FMUs in fresh Python hosts that have the dependencies but not the project (subprocesses).

- loaded, freed and loaded again in one process: twice from the same file (``fmpy.simulate_fmu``),
  from different extraction folders after the earlier one is deleted, two dampers from one file by
  path, and again after libcosim freed an instance: identical, non-zero forces every time (the bundled
  ``ersfd`` stays imported from the first folder; the slave finds its surrogates in its own resources
  and imports everything it needs while the first folder exists);
- ``fmpy simulate`` of each FMU exits 0 (pythonfmu 0.7's use-after-free at exit, guarded:
  ``gcs_fmu_env``), five times for the damper;
- the compile cache: a second fresh extraction loads every cached kernel and compiles none of them;
- a host Python without numba: instantiation fails with a message naming numba and the command that
  installs the FMU's requirements.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from fmu_helpers import fresh_host_env, run_fresh_python

pytestmark = pytest.mark.slow

LOADS = """
import json, shutil, sys
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

damper, gear = sys.argv[1], sys.argv[2]
START = {"x": 3e-5, "y": -1e-5, "vx": 0.01, "vy": 0.02}
SOURCE = {"ring": "kinematic", "film": "pi", "backend": "surrogate"}  # memoryless: every host alike
out = {"simulate": [], "folders": [], "libcosim": []}

def last(r, name):
    return float(r[name][-1])

for k in range(2):  # twice from the same file (fmpy extracts and deletes a folder each time)
    r = simulate_fmu(
        damper, stop_time=1e-4, step_size=1e-5, start_values={**START, **SOURCE}, output=["Fx", "Fy"]
    )
    g = simulate_fmu(gear, stop_time=2e-4, step_size=2e-5, output=["x_p", "dtheta_p"])
    out["simulate"].append([last(r, "Fx"), last(r, "Fy"), last(g, "x_p"), last(g, "dtheta_p")])

def one_step(folder, name):  # load, step, free: from an extraction folder given by path
    md = read_model_description(folder)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier="ErsfdDamper", instanceName=name)
    f.instantiate()
    f.setString([vr[n] for n in SOURCE], list(SOURCE.values()))
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.setReal([vr[n] for n in START], list(START.values()))
    f.doStep(0.0, 1e-5)
    forces = f.getReal([vr["Fx"], vr["Fy"]])
    f.terminate()
    f.fmi2FreeInstance(f.component)
    return forces

a = extract(damper)
b = extract(damper)  # two dampers from one file, two folders
out["folders"].append(one_step(a, "pinion"))
out["folders"].append(one_step(b, "gear_journal"))
shutil.rmtree(a)  # the folder the bundled ersfd was imported from
out["folders"].append(one_step(b, "again"))
c = extract(damper)
shutil.rmtree(b)
out["folders"].append(one_step(c, "third"))

for k in range(2):  # libcosim loads, steps, frees (its own extraction), then loads again
    ex = CosimExecution.from_step_size(step_size=10_000)
    s = CosimLocalSlave(fmu_path=damper, instance_name=f"lc{k}")
    i = ex.add_local_slave(s)
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
    for n, text in SOURCE.items():
        ex.string_initial_value(i, vr[n], text)
    man, obs = CosimManipulator.create_override(), CosimObserver.create_last_value()
    ex.add_manipulator(man)
    ex.add_observer(obs)
    man.slave_real_values(i, [vr[n] for n in START], list(START.values()))
    ex.step()
    ex.step()
    out["libcosim"].append(obs.last_real_values(i, [vr["Fx"], vr["Fy"]]))
    del ex, s, man, obs

out["ersfd"] = sys.modules["ersfd"].__file__
print("RESULT " + json.dumps(out))
"""


def _result(r: subprocess.CompletedProcess) -> dict:
    assert r.returncode == 0, (r.returncode, r.stdout[-2000:], r.stderr[-3000:])
    line = next(x for x in r.stdout.splitlines() if x.startswith("RESULT "))
    return json.loads(line[len("RESULT ") :])


def test_fmus_load_free_and_load_again_in_one_process(fmus, numba_cache, tmp_path):
    args = [str(fmus["ErsfdDamper"]), str(fmus["Gear8Dof"])]
    out = _result(run_fresh_python(LOADS, fresh_host_env(numba_cache), tmp_path, args=args))
    assert "/resources/ersfd/" in out["ersfd"]  # the bundled copy, not the project's
    first, second = out["simulate"]
    assert first == second and first[0] != 0.0 and first[1] != 0.0 and all(map(math.isfinite, first))
    folders = out["folders"]
    assert all(f == folders[0] for f in folders), folders
    assert folders[0] != [0.0, 0.0]
    assert out["libcosim"][0] == out["libcosim"][1] == folders[0]


def test_fmpy_simulate_exits_cleanly_five_times(fmus, numba_cache, tmp_path):
    env = fresh_host_env(numba_cache)
    fmpy_cli = [sys.executable, "-S", "-m", "fmpy.cli"]
    rcs = []
    for k in range(5):
        r = subprocess.run(
            [*fmpy_cli, "simulate", str(fmus["ErsfdDamper"])],
            env={**env, "PYTHONHASHSEED": str(k + 1)},  # the heap's history varies with the hash seed
            capture_output=True,
            text=True,
            cwd=tmp_path,
            timeout=600,
        )
        rcs.append((r.returncode, r.stderr[-300:]))
    assert [rc for rc, _ in rcs] == [0] * 5, rcs
    csv = tmp_path / "gear.csv"
    r = subprocess.run(
        [*fmpy_cli, "simulate", str(fmus["Gear8Dof"]), "--output-file", str(csv)],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    data = np.genfromtxt(csv, delimiter=",", names=True)
    assert data.size == 1001 and data["time"][-1] == pytest.approx(0.02)  # the DefaultExperiment
    for name in data.dtype.names:
        assert np.all(np.isfinite(data[name])), name
    assert np.ptp(data["dtheta_p"]) > 0  # it moves (mesh excitation), and stays bounded
    assert np.max(np.abs(data["x_p"])) < 1e-3


def test_a_second_fresh_extraction_compiles_nothing(fmus, tmp_path):
    cache = tmp_path / "cache"
    script = f"""
        from fmpy import simulate_fmu
        r = simulate_fmu({str(fmus["ErsfdDamper"])!r}, stop_time=1e-4, step_size=1e-5,
                         start_values={{"x": 3e-5, "vy": 0.02}})
        print("Fx", r["Fx"][-1])
    """
    runs = []
    for _ in range(2):
        r = run_fresh_python(script, fresh_host_env(cache, NUMBA_DEBUG_CACHE="1"), tmp_path)
        assert r.returncode == 0, r.stderr[-2000:]
        runs.append(r.stdout)
    assert runs[0].count("[cache] data saved") > 5 and "[cache] data loaded" not in runs[0]
    assert runs[1].count("[cache] data loaded") >= 1 and "[cache] data saved" not in runs[1]
    assert runs[0].splitlines()[-1] == runs[1].splitlines()[-1]  # same force
    assert any(p.name.startswith("ersfd-") for p in cache.glob("numba-*/*"))


@pytest.mark.parametrize(("name", "missing"), [("ErsfdDamper", "numba"), ("Gear8Dof", "scipy")])
def test_a_host_python_without_a_package_is_told_what_to_install(fmus, numba_cache, tmp_path, name, missing):
    fake = tmp_path / "shadow" / missing
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text(
        f"raise ModuleNotFoundError('No module named {missing!r}', name={missing!r})\n"
    )
    script = f"""
        import sys
        sys.path.insert(0, {str(tmp_path / "shadow")!r})  # this host's Python "lacks" {missing}
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
        d = extract({str(fmus[name])!r})
        md = read_model_description(d)
        f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier={name!r}, instanceName="x")
        messages = []
        def log(env, instance, status, category, message):
            messages.append(message.decode())
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(log)
        callbacks.allocateMemory = defaultCallbacks.allocateMemory
        callbacks.freeMemory = defaultCallbacks.freeMemory
        from ctypes import byref
        from fmpy.logging import addLoggerProxy
        addLoggerProxy(byref(callbacks))  # the message is a printf format (FMI 2.0)
        try:
            f.instantiate(callbacks=callbacks, loggingOn=True)
            print("INSTANTIATED")
        except Exception as exc:
            print("REFUSED", exc)
        for m in messages:
            print("LOG", " | ".join(m.splitlines()))
    """
    r = run_fresh_python(script, fresh_host_env(numba_cache), tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "REFUSED" in r.stdout and "INSTANTIATED" not in r.stdout
    assert f"{name}.fmu cannot run in this Python" in r.stderr  # also said where no logger listens
    log = "\n".join(x for x in r.stdout.splitlines() if x.startswith("LOG"))
    assert f"{name}.fmu cannot run in this Python" in log and f"{missing} missing" in log, log
    assert "-m pip install -r " in log and "resources/requirements.txt" in log, log


def test_a_scenario_with_the_damper_fmu_by_path_for_both_journals(fmus, numba_cache, tmp_path):
    """Both journals' dampers from one FMU file given by path, in a ``gearcosim run`` process that
    imports ``ersfd`` only through the FMU: the validator's dry initialisations extract and delete
    folders before the run extracts its own; every instance finds its surrogate."""
    import os

    from gearcosim.builtin.catalog import REPO_ROOT

    text = (REPO_ROOT / "scenarios" / "quickstart.toml").read_text()
    text = text.replace('fmu = "ersfd_damper"', f"fmu = {str(fmus['ErsfdDamper'])!r}")
    assert text.count(str(fmus["ErsfdDamper"])) == 2
    scenario = tmp_path / "by_path.toml"
    scenario.write_text(text)
    out = tmp_path / "run"
    code = (
        "import sys\nfrom gearcosim.cli import main\n"
        f"rc = main(['run', {str(scenario)!r}, '--set', 'time.n_mesh_periods=2', '--out', {str(out)!r}, "
        "'--no-progress', '--no-figures'])\n"
        "print('ERSFD', sys.modules['ersfd'].__file__)\nraise SystemExit(rc)\n"
    )
    env = {**os.environ, "GEARCOSIM_NUMBA_CACHE": str(numba_cache)}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, (r.stdout[-2000:], r.stderr[-2000:])
    assert "/resources/ersfd/" in r.stdout  # the FMU's bundled copy served the whole process
    data = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    for col in ("damper_pFx", "damper_gFy"):
        assert np.all(np.isfinite(data[col])) and np.abs(data[col]).max() > 0, col
