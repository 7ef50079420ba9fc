"""FMI compliance: fmpy validate, variable attributes, fmpy.simulate_fmu with input signals.

Also the two platform facts of docs/design.md section 2 that the variable attributes work around, shown on
a tiny FMU built here: an output without ``initial="exact"`` fails ``fmpy validate`` on
InitialUnknowns, and a parameter without an explicit variability is refused by fmpy.
"""

from __future__ import annotations

import re
import textwrap

import numpy as np
import pytest
from ersfd_damper_slave import INPUTS as DAMPER_INPUTS
from ersfd_damper_slave import OUTPUTS as DAMPER_OUTPUTS
from ersfd_damper_slave import RING_OUTPUTS as DAMPER_RING_OUTPUTS
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from gear_8dof_slave import INPUTS as GEAR_INPUTS
from gear_8dof_slave import OUTPUTS as GEAR_OUTPUTS

CONTRACT = {
    "ErsfdDamper": (
        ["x", "y", "vx", "vy"],
        ["Fx", "Fy", "eps", "beta", "h_min", "p_max_inner", "p_max_outer", "Fx_outer", "Fy_outer"]
        + [f"ring_in_{k}" for k in range(8)]
        + [f"ring_out_{k}" for k in range(8)],
    ),
    "Gear8Dof": (
        ["Fpx", "Fpy", "Fgx", "Fgy"],
        [
            "x_p",
            "y_p",
            "z_p",
            "theta_p",
            "x_g",
            "y_g",
            "z_g",
            "theta_g",
            "vx_p",
            "vy_p",
            "vz_p",
            "dtheta_p",
            "vx_g",
            "vy_g",
            "vz_g",
            "dtheta_g",
            "dte",
            "mesh_force",
            "lambda_n",
            # the journals the dampers see (series: the bearings' outer races; parallel: = the bodies)
            "xj_p",
            "yj_p",
            "vxj_p",
            "vyj_p",
            "xj_g",
            "yj_g",
            "vxj_g",
            "vyj_g",
        ],
    ),
}


@pytest.mark.parametrize("name", ["ErsfdDamper", "Gear8Dof"])
def test_fmpy_validate_reports_no_problem(fmus, name):
    assert validate_fmu(str(fmus[name])) == []


@pytest.mark.parametrize("name", ["ErsfdDamper", "Gear8Dof"])
def test_variables_follow_the_contract(fmus, name):
    md = read_model_description(str(fmus[name]))
    by = {c: [v.name for v in md.modelVariables if v.causality == c] for c in ("input", "output")}
    inputs, outputs = CONTRACT[name]
    assert by["input"] == inputs and by["output"] == outputs
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    for v in md.modelVariables:
        assert re.search(r"\[[^\]]+\]", v.description or ""), f"{v.name}: no unit in {v.description!r}"
        if v.causality == "output":
            assert v.initial == "exact" and v.start is not None
        if v.causality == "parameter":
            assert v.variability in ("fixed", "tunable")


def test_every_gear_parameter_has_a_unit_and_a_description():
    from dataclasses import fields

    import gear_8dof_slave as gs
    from gearpair import GearParams

    names = {f.name for f in fields(GearParams)}
    assert names <= set(gs._UNITS) and names <= set(gs._WHAT)


def test_slave_tables_match_the_contract():
    assert list(DAMPER_INPUTS) == CONTRACT["ErsfdDamper"][0]
    assert [*DAMPER_OUTPUTS, *DAMPER_RING_OUTPUTS] == CONTRACT["ErsfdDamper"][1]
    assert list(GEAR_INPUTS) == CONTRACT["Gear8Dof"][0]
    assert list(GEAR_OUTPUTS) == CONTRACT["Gear8Dof"][1]


def test_simulate_fmu_damper_with_input_signal(fmus):
    """A circular orbit as input signal: |F| constant on the orbit (rotational invariance) and finite."""
    t = np.linspace(0.0, 4e-3, 41)
    w, e = 2 * np.pi * 500.0, 0.3 * 0.2e-3
    sig = np.array(
        list(
            zip(
                t,
                e * np.cos(w * t),
                e * np.sin(w * t),
                -e * w * np.sin(w * t),
                e * w * np.cos(w * t),
                strict=True,
            )
        ),
        dtype=[("time", float), ("x", float), ("y", float), ("vx", float), ("vy", float)],
    )
    res = simulate_fmu(
        str(fmus["ErsfdDamper"]),
        stop_time=4e-3,
        step_size=1e-4,
        output_interval=1e-4,
        input=sig,
        output=["Fx", "Fy", "eps"],
        start_values={"backend": "full"},
    )
    assert len(res) >= 40
    after = res[res["time"] > 1e-4]
    assert np.allclose(after["eps"], 0.3, rtol=1e-3)
    force = np.hypot(after["Fx"], after["Fy"])
    assert np.all(np.isfinite(force)) and force.min() > 0


def test_simulate_fmu_gear_with_input_signal(fmus):
    """A constant force step on the pinion journal moves the pinion the way the support springs say."""
    t = np.array([0.0, 1e-3, 1e-3, 20e-3])
    F = np.array([0.0, 0.0, 200.0, 200.0])
    sig = np.array(
        list(zip(t, F, 0 * t, 0 * t, 0 * t, strict=True)),
        dtype=[("time", float), ("Fpx", float), ("Fpy", float), ("Fgx", float), ("Fgy", float)],
    )
    res = simulate_fmu(
        str(fmus["Gear8Dof"]),
        stop_time=20e-3,
        step_size=2e-5,
        output_interval=2e-5,
        input=sig,
        output=["x_p", "mesh_force"],
        start_values={"speed_rpm": 0.0, "kh_cos_1": 0.0},
    )
    assert np.all(np.isfinite(res["x_p"]))
    before = res["x_p"][res["time"] < 1e-3]
    assert np.ptp(before) < 1e-12  # static equilibrium: at rest, constant stiffness, no excitation
    late = res["x_p"][res["time"] > 15e-3]
    # about 200 N / k_px more along x_p than the equilibrium; mesh coupling changes it by a little
    assert 0.3 < (late.mean() - before.mean()) / (200.0 / 3e8) < 3.0


# ------------------------------------------------------- platform facts (docs/design.md section 2)
_TINY = """
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Fmi2Initial, Real


class {cls}(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 1.0
        self.y = 0.0
        self.register_variable(Real("k", causality=Fmi2Causality.parameter{pvar}))
        self.register_variable(Real("y", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous{init}))

    def do_step(self, t, dt):
        self.y = {value}
        return True
"""


def build_tiny(tmp_path, cls: str, module: str, pvar: bool = True, init: bool = True, value: float = 1.0):
    """A minimal pythonfmu FMU (no numpy), for the platform-fact tests."""
    from pythonfmu import FmuBuilder

    src = tmp_path / f"{module}.py"
    src.write_text(
        textwrap.dedent(
            _TINY.format(
                cls=cls,
                value=value,
                pvar=", variability=Fmi2Variability.fixed" if pvar else "",
                init=", initial=Fmi2Initial.exact" if init else "",
            )
        )
    )
    import sys

    saved = list(sys.path)
    try:
        return FmuBuilder.build_FMU(src, dest=tmp_path / f"{cls}.fmu")
    finally:
        sys.path[:] = saved
        sys.modules.pop(module, None)


@pytest.mark.fmu
def test_fact_output_without_initial_exact_fails_validation(tmp_path):
    fmu = build_tiny(tmp_path, "NoInitial", "no_initial_slave", init=False)
    problems = validate_fmu(str(fmu))
    assert any("InitialUnknowns" in p for p in problems)
    ok = build_tiny(tmp_path, "WithInitial", "with_initial_slave")
    assert validate_fmu(str(ok)) == []


@pytest.mark.fmu
def test_fact_parameter_without_variability_is_refused(tmp_path):
    fmu = build_tiny(tmp_path, "NoVariability", "no_variability_slave", pvar=False)
    with pytest.raises(Exception, match='illegal combination of causality="parameter"'):
        read_model_description(str(fmu))


@pytest.mark.slow
def test_fmus_run_in_a_python_host_without_the_project(fmus, numba_cache, tmp_path):
    """A fresh interpreter that has numpy/fmpy but not gearcosim/ersfd/gearpair: the FMUs run on their
    bundled packages (and the damper on its bundled shipped surrogate), and the process exits normally."""
    from fmu_helpers import fresh_host_env, run_fresh_python

    script = f"""
        import sys
        from fmpy import simulate_fmu
        for name in ("ErsfdDamper", "Gear8Dof"):
            path = {str(fmus["ErsfdDamper"].parent)!r} + "/" + name + ".fmu"
            r = simulate_fmu(path, stop_time=2e-4, step_size=2e-5, output_interval=2e-5,
                             start_values={{"x": 3e-5, "vy": 0.02}} if name == "ErsfdDamper" else {{}})
            print(name, r[-1][1])
        for pkg in ("ersfd", "gearpair", "ersfd_damper_slave", "gear_8dof_slave"):
            print(pkg, sys.modules[pkg].__file__)
    """
    r = run_fresh_python(script, fresh_host_env(numba_cache), tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    lines = dict(line.split(" ", 1) for line in r.stdout.splitlines() if " " in line)
    for pkg in ("ersfd", "gearpair", "ersfd_damper_slave", "gear_8dof_slave"):
        assert "/resources/" in lines[pkg] and "/work/main/fmus/" not in lines[pkg], lines[pkg]
    assert np.isfinite(float(lines["ErsfdDamper"])) and float(lines["ErsfdDamper"]) != 0.0
    assert np.isfinite(float(lines["Gear8Dof"]))


# ------------------------------------------------------- units, structure, defaults, requirements
COUPLING_UNITS = {
    "ErsfdDamper": {"x": "m", "y": "m", "vx": "m/s", "vy": "m/s", "Fx": "N", "Fy": "N"},
    "Gear8Dof": {
        **{f"F{b}{c}": "N" for b in "pg" for c in "xy"},
        **{f"{q}_{b}": u for b in "pg" for q, u in (("x", "m"), ("y", "m"), ("vx", "m/s"), ("vy", "m/s"))},
    },
}


@pytest.mark.parametrize("name", ["ErsfdDamper", "Gear8Dof"])
def test_units_are_declared_on_every_real(fmus, name):
    from gearcosim.builtin.model_description import UNITS, unit_of

    md = read_model_description(str(fmus[name]))
    defined = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        if v.type == "Real":
            assert v.unit in defined, (v.name, v.unit)
            assert v.unit == UNITS[unit_of(v.description)][0]
    by_name = {v.name: v for v in md.modelVariables}
    assert {n: by_name[n].unit for n in COUPLING_UNITS[name]} == COUPLING_UNITS[name]
    newton = next(u for u in md.unitDefinitions if u.name == "N").baseUnit
    assert (newton.kg, newton.m, newton.s) == (1, 1, -2)


def test_output_dependencies_are_declared(fmus):
    damper = read_model_description(str(fmus["ErsfdDamper"]))
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in damper.outputs}
    assert deps["Fx"] == deps["p_max_outer"] == ["vx", "vy", "x", "y"]  # direct feedthrough
    assert deps["eps"] == deps["h_min"] == ["x", "y"]
    gear = read_model_description(str(fmus["Gear8Dof"]))
    assert all(u.dependencies == [] for u in gear.outputs)  # the state only


@pytest.mark.parametrize("name", ["ErsfdDamper", "Gear8Dof"])
def test_default_experiment_and_capabilities(fmus, name):
    md = read_model_description(str(fmus[name]))
    ex = md.defaultExperiment
    assert ex is not None and float(ex.startTime) == 0.0 and float(ex.stopTime) > 0 and float(ex.stepSize) > 0
    assert md.coSimulation.needsExecutionTool  # a Python with numpy and numba
    assert not md.coSimulation.canInterpolateInputs  # pythonfmu 0.7 refuses input derivatives
    assert md.version == "2.0"


def test_simulate_fmu_gear_with_its_defaults_gives_finite_outputs(fmus):
    """``fmpy simulate Gear8Dof.fmu`` with nothing given: the DefaultExperiment (2e-5 s steps to 0.02 s)."""
    res = simulate_fmu(str(fmus["Gear8Dof"]))
    assert res["time"][-1] == pytest.approx(0.02) and len(res) == 1001
    for name in res.dtype.names:
        assert np.all(np.isfinite(res[name])), name
    assert np.max(np.abs(res["x_p"])) < 1e-3


def test_gear_refuses_a_step_beyond_the_rk4_stability_limit(make_fmu):
    """fmpy's old default step for this FMU (2 ms, 8 sub-steps) would diverge (1e290 by 0.03 s):
    the step is refused with the sub-steps needed instead."""
    from fmpy.fmi1 import FMICallException

    g = make_fmu("Gear8Dof", "g")
    with pytest.raises(FMICallException) as err:
        g.step(2e-3)
    assert err.value.status == 2
    assert (
        "beyond the stability limit" in g.messages[-1][1]
        and "raise n_substeps to at least" in g.messages[-1][1]
    )


@pytest.mark.parametrize(
    ("name", "packages"), [("ErsfdDamper", ["numpy", "numba"]), ("Gear8Dof", ["numpy", "scipy", "numba"])]
)
def test_requirements_file_lists_the_packages_with_the_project_ranges(fmus, name, packages, monkeypatch):
    import tomllib
    import zipfile

    import pythonfmu.deploy
    from gearcosim.builtin.catalog import PYPROJECT

    with zipfile.ZipFile(fmus[name]) as z:
        text = z.read("resources/requirements.txt").decode()
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    assert [re.match(r"[a-z]+", ln).group() for ln in lines] == packages
    declared = tomllib.loads(PYPROJECT.read_text())["project"]["dependencies"]
    for line in lines:
        assert any(d.replace(" ", "").split("#")[0].startswith(line) for d in declared), line
    calls = []  # pythonfmu deploy finds it (the pip call itself is not run here)
    monkeypatch.setattr(pythonfmu.deploy.subprocess, "run", lambda cmd, **kw: calls.append(cmd))
    pythonfmu.deploy.deploy(fmus[name])
    (cmd,) = calls
    assert cmd[1:4] == ["-m", "pip", "install"] and cmd[cmd.index("-r") + 1].endswith("requirements.txt")
