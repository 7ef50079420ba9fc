"""SSP export: the exported quickstart is a valid SSP 1.0 file and runs in libcosim like our master.

libcosim runs the system with its fixed-step Jacobi master (inputs from the previous communication
point); our master iterates each step to convergence. The difference is the host's coupling error: it
is measured here at the issue's settings (8 us, 5 ms) and at half the step, where it must halve (first
order in the step).
"""

from __future__ import annotations

import re
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from gearcosim.cli import main as cli_main
from gearcosim.export import export_ssp
from gearcosim.export.ssp import NS
from gearcosim.run import run_scenario
from gearcosim.scenario import load_scenario

pytest.importorskip("libcosimpy")

REPO = Path(__file__).resolve().parents[2]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"
RUNNER = Path(__file__).with_name("libcosim_ssp_run.py")
GEAR_SIGNALS = ["gear.x_p", "gear.y_p", "gear.x_g", "gear.y_g", "gear.mesh_force"]


def _quickstart(tmp: Path, step: float, stop: float) -> Path:
    """The quickstart with a span and step in seconds (a step of whole nanoseconds: libcosim's clock)."""
    text = QUICKSTART.read_text()
    text = re.sub(r"^n_mesh_periods = .*$", f"stop = {stop!r}", text, flags=re.M)
    text = re.sub(r"^steps_per_mesh_period = .*$", f"step = {step!r}", text, flags=re.M)
    path = tmp / f"quickstart_{step:g}.toml"
    path.write_text(text)
    return path


@pytest.mark.fmu
def test_the_exported_file_is_ssp_and_carries_the_scenario(tmp_path):
    from fmpy.ssp.ssd import read_ssd

    scenario = load_scenario(QUICKSTART, check_units=False)
    path = export_ssp(scenario, tmp_path / "q.ssp")
    ssd = read_ssd(str(path))  # validates against the SSP 1.0 schema
    comps = {c.name: c for c in ssd.system.elements}
    assert list(comps) == scenario.order
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
    assert sorted(names) == ["SystemStructure.ssd", "resources/ErsfdDamper.fmu", "resources/Gear8Dof.fmu"]
    assert comps["damper_p"].source == comps["damper_g"].source == "resources/ErsfdDamper.fmu"
    for name, comp in comps.items():
        (binding,) = comp.parameterBindings
        (pset,) = binding.parameterValues
        got = {p.name: p.value for p in pset.parameters}
        want = scenario.units[name].fmi_parameters
        assert set(got) == set(want)
        for k, v in want.items():
            assert (float(got[k]) == v) if isinstance(v, float) else (str(got[k]) == str(v)), (name, k)
    conns = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert conns == {(*c.source.split("."), *c.target.split(".")) for c in scenario.connections}
    root = ET.fromstring(zipfile.ZipFile(path).read("SystemStructure.ssd"))  # fmpy skips the experiment
    exp = root.find("ssd:DefaultExperiment", NS)
    assert float(exp.get("startTime")) == 0.0 and float(exp.get("stopTime")) == scenario.stop
    step = exp.find("ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    # 32 steps per mesh period: 7978.72 ns, given to other hosts as whole nanoseconds that libcosim
    # reads as 7979 ns (not truncated to 7978); our annotation keeps the exact step
    assert step.get("baseStepSize") == "7.979000000000001e-06" and int(7.979000000000001e-06 * 1e9) == 7979
    ours = exp.find("ssd:Annotations/ssc:Annotation/gcs:Experiment", NS)
    assert float(ours.get("step")) == scenario.step
    fx = root.find(".//ssd:Component[@name='damper_p']/ssd:Connectors/ssd:Connector[@name='Fx']/ssc:Real", NS)
    assert fx.get("unit") == "N" and root.find("ssd:Units/ssc:Unit[@name='N']/ssc:BaseUnit", NS).attrib == {
        "kg": "1",
        "m": "1",
        "s": "-2",
    }


@pytest.mark.fmu
def test_export_command_refuses_a_bad_target_with_one_line(tmp_path, capsys):
    assert cli_main(["export-ssp", str(QUICKSTART), "--out", str(tmp_path / "missing" / "q.ssp")]) == 2
    assert cli_main(["export-ssp", str(QUICKSTART), "--out", str(tmp_path / "q.zip")]) == 2
    err = capsys.readouterr().err
    assert "does not exist" in err and "ending in .ssp" in err and "Traceback" not in err
    assert cli_main(["export-ssp", str(QUICKSTART), "--out", str(tmp_path / "q.ssp")]) == 0
    # an existing file is not replaced without --overwrite (issue 26), a folder never
    before = (tmp_path / "q.ssp").read_bytes()
    capsys.readouterr()
    assert cli_main(["export-ssp", str(QUICKSTART), "--out", str(tmp_path / "q.ssp")]) == 2
    assert "--overwrite replaces it" in capsys.readouterr().err
    assert (tmp_path / "q.ssp").read_bytes() == before
    assert cli_main(["export-ssp", str(QUICKSTART), "--out", str(tmp_path / "q.ssp"), "--overwrite"]) == 0
    (tmp_path / "d.ssp").mkdir()
    assert cli_main(["export-ssp", str(QUICKSTART), "--out", str(tmp_path / "d.ssp"), "--overwrite"]) == 2
    assert "not a file" in capsys.readouterr().err


def _difference(tmp: Path, step: float, stop: float) -> np.ndarray:
    """max |libcosim - our master| / max |our master| per gear signal, over the run."""
    path = _quickstart(tmp, step, stop)
    ours = run_scenario(load_scenario(path, backend="inprocess"), tmp / f"ours_{step:g}", progress=False)
    assert ours.status == "complete"
    cols = [ours.names.index(n) for n in GEAR_SIGNALS]
    ref = ours.arrays["values"][1:, cols]
    ssp = export_ssp(load_scenario(path, check_units=False), tmp / f"q_{step:g}.ssp")
    out = tmp / f"libcosim_{step:g}.npy"
    proc = subprocess.run(
        [sys.executable, str(RUNNER), str(ssp), str(len(ref)), str(out), *GEAR_SIGNALS],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    theirs = np.load(out)
    assert theirs.shape == ref.shape
    return np.max(np.abs(theirs - ref), axis=0) / np.max(np.abs(ref), axis=0)


@pytest.mark.fmu
@pytest.mark.slow
def test_libcosim_runs_the_exported_quickstart_and_agrees_with_our_master(tmp_path):
    d8 = _difference(tmp_path, 8e-6, 5e-3)
    assert np.all(d8 < 5e-3), dict(zip(GEAR_SIGNALS, d8, strict=True))
    d4 = _difference(tmp_path, 4e-6, 5e-3)
    ratio = d4 / d8
    assert np.all((ratio > 0.35) & (ratio < 0.65)), dict(zip(GEAR_SIGNALS, ratio, strict=True))  # first order
