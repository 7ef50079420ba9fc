"""The Reference FMUs of the Modelica Association (BSD-2-Clause, https://github.com/modelica/Reference-FMUs)
through ``gearcosim run``: Dahlquist, BouncingBall, VanDerPol and Stair, FMI 3.0 (and FMI 2.0 where
given), reproduce their reference results.

Neither the FMUs nor their sources or results are copied into this repository. Point
``GEARCOSIM_REFERENCE_FMUS`` at a folder that holds them as the project's release archive lays them
out (``3.0/<Model>.fmu``, ``2.0/<Model>.fmu``) and each model's reference result ``<Model>_out.csv``
(in the repository's ``<Model>/`` folder) anywhere below it; the tests skip without it.

Each run is a scenario of the one FMU, explicit master, on the FMU's ``DefaultExperiment`` (start,
stop, step): the reference results are the outputs at those communication points of a fixed-step
co-simulation (the FMUs integrate with forward Euler at their ``fixedInternalStepSize`` inside each
step). BouncingBall handles its bounces inside ``doStep`` when instantiated without event mode, as
the master instantiates FMI 3.0 units, so its result compares as it stands. Stair ends the
simulation at t = 9 s (``terminateSimulation``; FMI 2.0: ``fmi2Discard`` with ``fmi2Terminated``):
the run is complete there, its last row the one of t = 9 s (counter 10), as in the reference.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np
import pytest
from gearcosim.cli import main as cli_main

_GIVEN = os.environ.get("GEARCOSIM_REFERENCE_FMUS", "")
DATA = Path(_GIVEN) if _GIVEN and (Path(_GIVEN) / "3.0").is_dir() else None
pytestmark = [
    pytest.mark.fmu,
    pytest.mark.skipif(DATA is None, reason="the Reference FMUs not found (GEARCOSIM_REFERENCE_FMUS)"),
]
MODELS = ("Dahlquist", "BouncingBall", "VanDerPol", "Stair")
#: Relative tolerance on the reference results (the issue's done-when; the runs measured 0 difference).
RTOL = 1e-9


def _fmu(version: str, model: str) -> Path:
    assert DATA is not None
    fmu = DATA / version / f"{model}.fmu"
    if not fmu.is_file():
        pytest.skip(f"no {fmu}")
    return fmu


def _reference(model: str) -> list[dict[str, str]]:
    assert DATA is not None
    found = sorted(DATA.rglob(f"{model}_out.csv"))
    if not found:
        pytest.skip(f"no {model}_out.csv under {DATA}")
    with found[0].open(newline="") as f:
        return list(csv.DictReader(f))


def _run(fmu: Path, outputs: list[str], out: Path) -> tuple[list[dict[str, str]], dict]:
    from fmpy import read_model_description

    exp = read_model_description(str(fmu), validate=False).defaultExperiment
    scenario = out.with_suffix(".toml")
    recorded = ", ".join(f'"m.{o}"' for o in outputs)
    scenario.write_text(
        f'[scenario]\nname = "{fmu.stem}"\nbackend = "fmu"\n'
        f"[time]\nstart = {float(exp.startTime)!r}\nstop = {float(exp.stopTime)!r}\n"
        f"step = {float(exp.stepSize)!r}\n"
        f'[master]\nmode = "explicit"\n[units.m]\nfmu = "{fmu}"\n'
        f"[outputs]\nvariables = [{recorded}]\ntransient_fraction = 0.0\nfigures = false\n"
    )
    assert cli_main(["run", str(scenario), "--out", str(out), "--no-progress"]) == 0
    with (out / "timeseries.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    return rows, json.loads((out / "manifest.json").read_text())


@pytest.mark.parametrize("version", ["3.0", "2.0"])
@pytest.mark.parametrize("model", MODELS)
def test_a_reference_fmu_reproduces_its_reference_result(tmp_path, model, version):
    fmu = _fmu(version, model)
    ref = _reference(model)
    outputs = [k for k in ref[0] if k != "time"]
    rows, m = _run(fmu, outputs, tmp_path / f"{model}{version[0]}")
    assert m["status"] == "complete"
    assert len(rows) == len(ref)
    t = np.array([float(r["time"]) for r in rows])
    np.testing.assert_allclose(t, [float(r["time"]) for r in ref], rtol=0, atol=1e-12)
    for name in outputs:
        got = np.array([float(r[f"m.{name}"]) for r in rows])
        want = np.array([float(r[name]) for r in ref])
        scale = max(1.0, float(np.abs(want).max()))
        assert np.abs(got - want).max() <= RTOL * scale, (model, version, name)
    if model == "Stair":  # it ends the simulation itself, at t = 9 s, and its row there is kept
        assert m["ended_by"]["unit"] == "m" and m["ended_by"]["t"] == pytest.approx(9.0)
        assert (t[-1], float(rows[-1]["m.counter"])) == (pytest.approx(9.0), 10.0)
    else:
        assert "ended_by" not in m
