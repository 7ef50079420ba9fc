"""RigidRotor.fmu on its own, built in the test from its C source against fmpy's FMI 2.0 headers: a clean
`fmpy validate`, `fmpy simulate` of its DefaultExperiment, the physics against closed forms (static sag,
unbalance response, the impulse of an input held over a step), Gear8Dof's coupling variables, the FMI 2.0
state machine, refusals naming the variable, FMU state for rollback, no global state, libcosim."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from gearcosim.builtin import build_fmu
from gearcosim.builtin.c_fmu import elf_needed
from rr_helpers import INPUTS, ROTOR, STATE, Rotor, build_script, call, equilibrium


def test_fmpy_validate_finds_no_problem(rotor_fmu):
    assert validate_fmu(str(rotor_fmu)) == []
    r = subprocess.run(
        [sys.executable, "-m", "fmpy", "validate", str(rotor_fmu)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0 and "No problems found" in r.stdout, r.stdout + r.stderr


def test_the_fmu_carries_its_source_and_needs_only_libc_and_libm(rotor_fmu, rotor_dir):
    with zipfile.ZipFile(rotor_fmu) as z:
        names = set(z.namelist())
    assert {"modelDescription.xml", "binaries/linux64/RigidRotor.so", "sources/rigid_rotor.c"} <= names
    assert {"sources/fmi2Functions.h", "sources/fmi2FunctionTypes.h", "sources/fmi2TypesPlatform.h"} <= names
    needed = elf_needed(rotor_dir / "binaries" / "linux64" / "RigidRotor.so")
    assert needed and all(n.startswith(("libc.so", "libm.so")) for n in needed), needed


def test_no_writable_global_data_in_the_binary(rotor_dir):
    if not shutil.which("objdump"):
        pytest.skip("objdump (binutils) not installed")
    so = rotor_dir / "binaries" / "linux64" / "RigidRotor.so"
    table = subprocess.run(["objdump", "-t", str(so)], capture_output=True, text=True, check=True).stdout
    writable = {
        line.split()[-1]
        for line in table.splitlines()
        if " O " in line and (" .data\t" in line or " .bss\t" in line)
    }
    assert writable <= {"completed.0", "__dso_handle", "__TMC_END__"}, writable


def test_coupling_variables_are_gear8dofs(rotor_fmu):
    """Same names, units, causalities, variability and types as Gear8Dof's coupling variables to the
    dampers (the scenario's connections do not change with the swap), and the same descriptions."""
    gear = {v.name: v for v in read_model_description(str(build_fmu("Gear8Dof"))).modelVariables}
    rotor = {v.name: v for v in read_model_description(str(rotor_fmu)).modelVariables}
    for name in (*INPUTS, *STATE):
        g, r = gear[name], rotor[name]
        assert (r.causality, r.variability, r.type, r.unit, r.description) == (
            g.causality,
            g.variability,
            g.type,
            g.unit,
            g.description,
        ), name
    assert "inputs_at_step_end" not in rotor  # a standard FMI 2.0 unit: inputs at the communication point
    md = read_model_description(str(rotor_fmu))
    assert md.coSimulation.canGetAndSetFMUstate and not md.coSimulation.needsExecutionTool
    assert {u.name for u in md.unitDefinitions} >= {"N", "m", "m/s", "kg", "N/m", "rpm"}
    assert all(o.dependencies == [] for o in md.outputs)  # the outputs are the state: no feedthrough


def test_fmpy_simulate_runs_the_default_experiment(rotor_fmu, tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "fmpy", "simulate", str(rotor_fmu), "--output-file", str(tmp_path / "o.csv")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    res = simulate_fmu(str(rotor_fmu))  # stop 0.05 s, steps of 40 us (4 RK4 sub-steps)
    assert res["time"][-1] == pytest.approx(0.05)
    for name in STATE:
        assert np.all(np.isfinite(res[name])) and np.abs(res[name]).max() > 0, name


def test_static_sag_at_initialisation(rotor_dir):
    """The outputs after initialisation are the static equilibrium under gravity and the start inputs:
    y_p = (Fpy + m_p g) / k_py, y_g = (Fgy - m_g g) / k_gy, x = F / k, velocities 0."""
    rotor = Rotor(rotor_dir)
    rotor.initialize(Fpx=300.0, Fgy=-50.0, k_gx=5e6)
    got = rotor.get(*STATE)
    want = [300.0 / 2e6, 0.8 * 9.81 / 2e6, 0, 0, 0.0, (-50.0 - 1.5 * 9.81) / 2e6, 0, 0]
    np.testing.assert_allclose(got, want, rtol=1e-15, atol=0)
    rotor.free()


def test_an_input_is_held_over_the_step_fmi2(rotor_dir):
    """FMI 2.0: an input set before doStep(t, h) is the value at t, held over the step. From rest, a force F
    for one short step gives the pinion F h / m_p of velocity (the support's reaction is of order
    zeta w_n h = 3e-5 of it; a ramp from the previous input, 0, would give half), exactly the damped
    oscillator's step response v = F / (m w_d) exp(-zeta w_n h) sin(w_d h), x = F / k (1 - exp(-zeta w_n h)
    (cos w_d h + zeta / sqrt(1 - zeta^2) sin w_d h))."""
    rotor = Rotor(rotor_dir)
    rotor.initialize(e_p=0.0, e_g=0.0, gravity=0.0)
    assert rotor.set(Fpx=1000.0) == "ok"
    h, m, k, zeta = 1e-6, 0.8, 2e6, 0.02
    assert rotor.step(h) == "ok"
    vx, x = rotor.get("vx_p", "x_p")
    assert vx == pytest.approx(1000.0 * h / m, rel=1e-4)
    wn = math.sqrt(k / m)
    wd, decay = wn * math.sqrt(1 - zeta**2), math.exp(-zeta * wn * h)
    assert vx == pytest.approx(1000.0 / (m * wd) * decay * math.sin(wd * h), rel=1e-10)
    x_exact = 1000.0 / k * (1 - decay * (math.cos(wd * h) + zeta / math.sqrt(1 - zeta**2) * math.sin(wd * h)))
    assert x == pytest.approx(x_exact, rel=1e-6)  # 1 - cos cancels: the closed form itself loses digits
    assert np.all(rotor.get("x_g", "y_g", "vx_g", "vy_g", "y_p", "vy_p") == 0.0)
    rotor.free()


@pytest.mark.parametrize("zeta", [0.2, 0.5])
def test_unbalance_response_matches_the_closed_form(rotor_dir, zeta):
    """With no journal force each direction is a damped oscillator driven by m e w^2 at w; after the
    transient (decay exp(-zeta w_n t)), the amplitude is m e w^2 / |k - m w^2 + i c w|, c = 2 zeta sqrt(k m),
    on x and on y (the gravity sag is the mean of y). RK4 at w_n h = 0.05 is accurate to ~1e-7."""
    rotor = Rotor(rotor_dir)
    rotor.initialize(zeta_support=zeta, speed_rpm=9000.0, n_substeps=1)
    h = 2.5e-5
    t_settle = 30.0 / (zeta * math.sqrt(2e6 / 1.5))  # exp(-30): the transient is gone
    while rotor.time < t_settle:
        assert rotor.step(h) == "ok"
    samples = []
    for _ in range(800):  # two periods of the slower (gear) speed, ample in phase
        assert rotor.step(h) == "ok"
        samples.append(rotor.get(*STATE))
    s = np.array(samples)
    w_p = 2 * math.pi * 9000.0 / 60
    for b, (m, w, sag) in enumerate(((0.8, w_p, 0.8 * 9.81 / 2e6), (1.5, w_p * 47 / 53, -1.5 * 9.81 / 2e6))):
        k, c = 2e6, 2 * zeta * math.sqrt(2e6 * m)
        amp = m * 20e-6 * w * w / abs(k - m * w * w + 1j * c * w)
        x, y = s[:, 4 * b], s[:, 4 * b + 1]
        assert np.abs(x).max() == pytest.approx(amp, rel=2e-4)
        assert np.abs(y - sag).max() == pytest.approx(amp, rel=2e-4)
        # a circular orbit about the sag: |(x, y - sag)| = amp at every sample
        np.testing.assert_allclose(np.hypot(x, y - sag), amp, rtol=1e-6)
    rotor.free()


def test_fmu_state_rolls_a_step_back_bit_for_bit(rotor_dir):
    rotor = Rotor(rotor_dir)
    rotor.initialize()
    for _ in range(5):
        rotor.step(1e-5)
    state = rotor.fmu.getFMUstate()
    t0 = rotor.time
    rotor.set(Fpx=10.0)
    rotor.step(1e-5)
    first = rotor.get(*STATE)
    rotor.set(Fpx=-40.0)  # another iterate
    rotor.step(1e-5)
    rotor.fmu.setFMUstate(state)
    rotor.time = t0
    rotor.set(Fpx=10.0)
    assert rotor.step(1e-5) == "ok"
    np.testing.assert_array_equal(rotor.get(*STATE), first)
    rotor.fmu.freeFMUstate(state)
    rotor.free()


def test_a_non_finite_input_refuses_the_step_naming_it(rotor_dir):
    rotor = Rotor(rotor_dir)
    rotor.initialize()
    rotor.step(1e-5)
    before = rotor.get(*STATE)
    state = rotor.fmu.getFMUstate()
    for value in (math.nan, math.inf):
        rotor.messages.clear()
        assert rotor.set(Fgy=value) == "ok"
        assert rotor.step(1e-5) == "discard"
        assert any(f"input Fgy = {value:g} is not finite" in m for m in rotor.texts("discard")), (
            rotor.messages
        )
        np.testing.assert_array_equal(rotor.get(*STATE), before)  # unchanged, never NaN
        # stepFailed: no step until a state is restored (FMI 2.0: redo the step)
        assert rotor.step(1e-5) == "error" and "stepFailed" in rotor.texts("error")[-1]
        rotor.fmu.setFMUstate(state)
    assert rotor.set(Fgy=1.0) == "ok" and rotor.step(1e-5) == "ok"
    rotor.fmu.freeFMUstate(state)
    rotor.free()


def test_a_sub_step_beyond_rk4_stability_is_refused_with_the_substeps_needed(rotor_dir):
    rotor = Rotor(rotor_dir)
    rotor.initialize(k_px=1e10, n_substeps=1)  # w = sqrt(1e10 / 0.8) = 1.1e5 rad/s: limit 22 us
    assert rotor.step(1e-4) == "discard"
    text = rotor.texts("discard")[-1]
    assert "beyond the stability limit" in text and "set n_substeps >= 5" in text, text
    rotor.free()
    rotor = Rotor(rotor_dir)
    rotor.initialize(k_px=1e10, n_substeps=5)
    assert rotor.step(1e-4) == "ok"
    rotor.free()


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("m_p", -1.0, "parameter m_p = -1 out of range: allowed [0.001, 1000]"),
        ("zeta_support", 1.0, "parameter zeta_support = 1 out of range: allowed [0, 0.999]"),
        ("k_gy", math.nan, "parameter k_gy = nan out of range"),
        ("n_substeps", 0, "parameter n_substeps = 0 out of range: allowed 1..10000"),
        ("Fpx", math.inf, "input Fpx = inf is not finite"),
    ],
)
def test_initialisation_refuses_values_out_of_the_declared_range(rotor_dir, name, value, message):
    rotor = Rotor(rotor_dir, logging_on=False)  # errors reach the host with logging off too
    rotor.fmu.setupExperiment(startTime=0.0)
    assert rotor.set(**{name: value}) == "ok"
    rotor.fmu.enterInitializationMode()
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode failed"):
        rotor.fmu.exitInitializationMode()
    assert any(message in m for m in rotor.texts("error")), rotor.messages
    assert rotor.step(1e-5) == "error"  # the error state: nothing runs
    assert "not allowed in state error" in rotor.texts("error")[-1]
    rotor.fmu.reset()  # back to instantiated, with the defaults
    rotor.initialize()
    assert rotor.step(1e-5) == "ok"
    rotor.free()


def test_the_fmi2_state_machine_is_enforced(rotor_dir):
    rotor = Rotor(rotor_dir)
    assert rotor.step(1e-5) == "error"
    assert "fmi2DoStep: not allowed in state instantiated" in rotor.texts("error")[-1]
    with pytest.raises(FMICallException):
        rotor.fmu.getReal(rotor.vr("x_p"))  # no getter before initialization mode
    assert "fmi2GetReal: not allowed in state instantiated" in rotor.texts("error")[-1]
    with pytest.raises(FMICallException):
        rotor.fmu.exitInitializationMode()
    assert "fmi2ExitInitializationMode: not allowed in state instantiated" in rotor.texts("error")[-1]
    rotor.initialize()
    assert rotor.set(m_p=2.0) == "error"
    assert "parameter m_p is fixed: it can be set only before fmi2ExitInitializationMode" in rotor.texts()[-1]
    assert rotor.set(x_p=1.0) == "error" and "x_p is an output and cannot be set" in rotor.texts()[-1]
    assert rotor.set(speed_rpm=6000.0, n_substeps=2) == "ok"  # tunable
    assert call_step_at(rotor, rotor.time + 1e-3) == "error"
    assert "currentCommunicationPoint" in rotor.texts()[-1]
    assert call_step_at(rotor, rotor.time, h=0.0) == "error"
    assert rotor.step(1e-5) == "ok"
    rotor.fmu.terminate()
    assert rotor.step(1e-5) == "error" and "not allowed in state terminated" in rotor.texts()[-1]
    rotor.free()


def call_step_at(rotor: Rotor, t: float, h: float = 1e-5) -> str:
    return call(rotor.fmu.fmi2DoStep, rotor.fmu.component, t, h, 1)


def test_a_guid_of_another_build_is_refused(rotor_dir):
    messages: list = []
    with pytest.raises(Exception, match="Failed to instantiate"):  # fmpy's words for a NULL instance
        Rotor(rotor_dir, guid="{00000000-0000-0000-0000-000000000000}", messages=messages)
    assert any("the GUID is not this binary's" in m for s, _, m in messages if s == "error"), messages


def test_two_instances_are_independent(rotor_dir):
    a, b = Rotor(rotor_dir, "a"), Rotor(rotor_dir, "b")
    a.initialize()
    b.initialize(speed_rpm=3000.0)
    for _ in range(50):
        a.step(1e-5)
        b.step(1e-5)
    alone = Rotor(rotor_dir, "alone")
    alone.initialize()
    for _ in range(50):
        alone.step(1e-5)
    np.testing.assert_array_equal(a.get(*STATE), alone.get(*STATE))
    assert not np.array_equal(a.get(*STATE), b.get(*STATE))
    for r in (a, b, alone):
        r.free()


def test_equilibrium_helper_is_the_fmus(rotor_dir):
    rotor = Rotor(rotor_dir)
    rotor.initialize()
    np.testing.assert_array_equal(rotor.get(*STATE), equilibrium(ROTOR))
    rotor.free()


def test_libcosim_runs_the_rotor_as_fmpy_does(rotor_fmu, rotor_dir):
    libcosimpy = pytest.importorskip("libcosimpy")  # noqa: F841
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(step_size=20_000)  # 20 us
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(obs)
    slave = CosimLocalSlave(fmu_path=str(rotor_fmu), instance_name="rotor")
    idx = ex.add_local_slave(slave)
    assert idx >= 0
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
    assert ex.real_initial_value(idx, vr["speed_rpm"], 9000.0)
    assert ex.simulate_until(target_time=10_000_000)  # 10 ms
    got = obs.last_real_values(idx, [vr[n] for n in STATE])
    own = Rotor(rotor_dir)  # the same 500 steps through fmpy
    own.initialize(speed_rpm=9000.0)
    for n in range(500):
        assert call(own.fmu.fmi2DoStep, own.fmu.component, n * 2e-5, 2e-5, 1) == "ok"
    np.testing.assert_allclose(got, own.get(*STATE), rtol=1e-12, atol=0)
    own.free()


@pytest.mark.fmu
def test_the_build_script_says_why_it_cannot_build(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    assert build_script().main(["--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: cannot build RigidRotor.fmu:") and "no-such-cc" in err
    assert "Traceback" not in err and not (tmp_path / "out" / "RigidRotor.fmu").exists()
