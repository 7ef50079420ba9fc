"""scenarios/rigid_rotor.toml: the gear unit swapped for the C rotor FMU, the dampers the standalone C FMU (no
Python FMU in the system), run by `gearcosim run` (fmu backend) and checked against an independent
integration of the same rotor equations with the same damper forces (scipy's DOP853 on the ODE with the
surrogate's Python evaluation at every evaluation: no coupling error).

The coupling error. The rotor reads its inputs as FMI 2.0 says (held over the step from the communication
point; it declares no ``inputs_at_step_end``), and the master sets the converged forces at ``t + h``: the
rotor feels the force of the end of each step over the whole step, on average the force half a step
ahead, ``F(t + h/2)``. That is first order in h. For the steady unbalance orbit at the speed ``w`` of a
journal, a force ``h/2`` early is a phase error ``w h / 2`` of the damper force, and the orbit responds to
it as to a force ``|F_d| w h / 2`` beside the unbalance force ``m e w^2`` that drives it; the relative error
of each signal is about ``est = (max|F_d| / (m e w^2)) (w h / 2)`` (about 0.3 % at the scenario's 5 us). The
tests ask for the measured error within [0.5, 2] est, first order (halving h halves it), and, with the
smooth 2pi film, that Richardson extrapolation removes it (the pi film's cavitation kinks leave a force
field that is not smooth enough for an h^2 term: measured, extrapolation gains only 1.5x there).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from gearcosim.cli import main as cli_main
from gearcosim.cosim import FmuUnit
from gearcosim.cosim.master import unit_parameters
from gearcosim.scenario import load_scenario
from gearcosim.scenario.model import ScenarioError
from rr_helpers import ROTOR, SCENARIO, STATE, equilibrium, reference, rotor_rhs, surrogate_forces

QUICKSTART = SCENARIO.parent / "quickstart.toml"


def _run(rotor_fmu: Path, out: Path, *sets: str) -> xr.Dataset:
    args = ["run", str(SCENARIO), "--out", str(out), "--set", f"units.gear.fmu='{rotor_fmu}'"]
    for s in ("outputs.figures=false", "outputs.csv=false", *sets):
        args += ["--set", s]
    assert cli_main(args) == 0
    with xr.open_dataset(out / "timeseries.nc", engine="h5netcdf") as ds:
        return ds.load()


def _errors(ds: xr.Dataset, ref: np.ndarray, every: int = 1) -> dict[str, float]:
    """Largest difference of each rotor signal from the reference, relative to the reference's largest
    magnitude (the recorded rows ``::every`` on the reference's times)."""
    return {
        n: float(np.abs(ds[f"gear.{n}"].values[::every] - ref[:, i]).max() / np.abs(ref[:, i]).max())
        for i, n in enumerate(STATE)
    }


def _estimate(ds: xr.Dataset, h: float) -> dict[str, float]:
    """The first-order coupling error estimate of the module docstring, per rotor signal."""
    w_p = 2 * math.pi * ROTOR["speed_rpm"] / 60
    out = {}
    for s, damper, w in (("p", "damper_p", w_p), ("g", "damper_g", w_p * 47 / 53)):
        f_d = float(np.hypot(ds[f"{damper}.Fx"].values, ds[f"{damper}.Fy"].values).max())
        est = f_d / (ROTOR[f"m_{s}"] * ROTOR[f"e_{s}"] * w * w) * w * h / 2
        out.update({n: est for n in STATE if n.endswith(f"_{s}")})
    return out


def test_the_wiring_is_the_quickstarts_and_no_python_fmu_is_in_the_system():
    sc, qs = (tomllib.loads(p.read_text()) for p in (SCENARIO, QUICKSTART))
    assert sc["coupling"] == qs["coupling"]  # the dampers' connections do not change with the swap
    assert sc["units"]["gear"]["fmu"] == "../build/user_fmus/RigidRotor.fmu"
    assert [sc["units"][d]["fmu"] for d in ("damper_p", "damper_g")] == ["ersfd_damper_standalone"] * 2
    assert {k: v for k, v in sc["units"]["gear"]["parameters"].items() if k in ROTOR} == {
        k: v for k, v in ROTOR.items() if k in sc["units"]["gear"]["parameters"]
    }


def test_the_master_gives_this_unit_the_standard_input_reading(rotor_fmu):
    """A unit without ``inputs_at_step_end`` is initialised with what the scenario gives, nothing added;
    the built-in gear is asked for end-of-step inputs."""
    from gearcosim.builtin import build_fmu

    rotor = FmuUnit("gear", rotor_fmu)
    assert unit_parameters(rotor, {"speed_rpm": 9000.0}) == {"speed_rpm": 9000.0}
    gear = FmuUnit("gear", build_fmu("Gear8Dof"))
    assert unit_parameters(gear, {})["inputs_at_step_end"] is True


@pytest.mark.slow
def test_the_master_holds_the_converged_end_of_step_force_over_the_step(rotor_fmu, tmp_path):
    """Through the master, the rotor's inputs follow FMI 2.0: a Python model of the converged iteration,
    ``y_{n+1} = RK4(y_n; F(y_{n+1}) held over the step)``, gives the master's result to the iteration
    tolerance (1e-9 relative); reading the inputs as a ramp from the previous step's force (what
    ``inputs_at_step_end`` does for the built-in gear) would differ at first order in h."""
    h, n = 2e-5, 250
    ds = _run(
        rotor_fmu,
        tmp_path / "run",
        f"time.step={h}",
        f"time.stop={h * n}",
        "time.record_every=1",
        "master.rtol=1e-12",
        "master.atol_force=1e-10",
        "master.atol_displacement=1e-16",
    )
    assert bool(ds["converged"].values.all())
    force = surrogate_forces("pi")

    def rk4(f, t, y):
        k1 = f(t, y)
        k2 = f(t + h / 2, y + h / 2 * k1)
        k3 = f(t + h / 2, y + h / 2 * k2)
        k4 = f(t + h, y + h * k3)
        return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    def model(ramp: bool) -> np.ndarray:
        y, F, rows = equilibrium(ROTOR), np.asarray(force(0.0, equilibrium(ROTOR))), []
        for k in range(n):
            t, F0 = k * h, F
            for _ in range(100):  # the fixed point of the step
                if ramp:
                    f = rotor_rhs(ROTOR, lambda s, _y, F=F, F0=F0, t=t: F0 + (F - F0) * (s - t) / h)
                else:
                    f = rotor_rhs(ROTOR, lambda s, _y, F=F: F)
                y_new = rk4(f, t, y)
                F_new = np.asarray(force(t + h, y_new))
                done = np.abs(F_new - F).max() <= 1e-12 * np.abs(F_new).max()
                F = F_new
                if done:
                    break
            y = rk4(f, t, y) if not done else y_new
            rows.append(y)
        return np.array(rows)

    got = np.column_stack([ds[f"gear.{s}"].values[1:] for s in STATE])
    held, ramp = model(False), model(True)
    scale = np.abs(held).max(axis=0)
    assert np.all(np.abs(got - held).max(axis=0) <= 1e-9 * scale), np.abs(got - held).max(axis=0) / scale
    assert np.all(np.abs(got - ramp).max(axis=0) >= 1e-4 * scale)  # the other reading is visibly different


@pytest.mark.slow
def test_the_scenario_matches_the_independent_integration(rotor_fmu, tmp_path):
    """The shipped scenario (pi film, 5 us), 30 ms from the static sag: every rotor signal within [0.5, 2]
    of the first-order estimate of the reference; the master converged every step in a few iterations;
    the recorded damper forces are the surrogate's at the recorded states."""
    ds = _run(rotor_fmu, tmp_path / "run", "time.stop=0.03")  # 6000 steps, recorded every 4th (20 us)
    t = ds["time"].values
    assert ds.sizes["time"] == 1501 and t[-1] == pytest.approx(0.03)
    ref = reference(t, film="pi")
    err, est = _errors(ds, ref), _estimate(ds, 5e-6)
    for n in STATE:
        assert 0.5 * est[n] <= err[n] <= 2.0 * est[n], (n, err[n], est[n])
    assert max(err.values()) < 4e-3
    assert bool(ds["converged"].values.all()) and int(ds["iterations"].values.max()) <= 6
    force = surrogate_forces("pi")
    y = np.column_stack([ds[f"gear.{s}"].values for s in STATE])
    F = np.array([force(0.0, row) for row in y[::50]])
    got = np.column_stack(
        [ds[v].values[::50] for v in ("damper_p.Fx", "damper_p.Fy", "damper_g.Fx", "damper_g.Fy")]
    )
    np.testing.assert_allclose(got, F, rtol=0, atol=1e-9 * np.abs(F).max())
    eps_g = ds["damper_g.eps"].values
    assert 0.25 < eps_g.max() < 0.4  # the gear's orbit is well inside the damper's nonlinear range


@pytest.mark.slow
def test_the_coupling_error_is_first_order_and_extrapolates_away(rotor_fmu, tmp_path):
    """With the 2pi film (a smooth force field): halving the step halves every signal's error, within
    [0.5, 2] of the estimate, and the Richardson extrapolation 2 y(h/2) - y(h) is 20x closer to the
    reference than y(h/2): the error is the coupling's first-order term."""
    runs = {}
    for h, every in ((2e-5, 1), (1e-5, 2)):
        runs[h] = _run(
            rotor_fmu,
            tmp_path / f"h{h:g}",
            "ersfd_damper_standalone.film='2pi'",
            f"time.step={h}",
            "time.stop=0.03",
            f"time.record_every={every}",
        )
    t = runs[2e-5]["time"].values
    ref = reference(t, film="2pi")
    e1, e2 = _errors(runs[2e-5], ref), _errors(runs[1e-5], ref)
    est = _estimate(runs[1e-5], 1e-5)
    extrapolated = {
        n: float(
            np.abs(2 * runs[1e-5][f"gear.{n}"].values - runs[2e-5][f"gear.{n}"].values - ref[:, i]).max()
            / np.abs(ref[:, i]).max()
        )
        for i, n in enumerate(STATE)
    }
    for n in STATE:
        assert 1.85 <= e1[n] / e2[n] <= 2.15, (n, e1[n], e2[n])
        assert 0.5 * est[n] <= e2[n] <= 2.0 * est[n], (n, e2[n], est[n])
        assert extrapolated[n] <= e2[n] / 20, (n, extrapolated[n], e2[n])


@pytest.mark.slow
def test_the_pythonfmu_damper_variant_gives_the_same_run(rotor_fmu, tmp_path):
    """The same system with ErsfdDamper.fmu (pythonfmu) on both journals: the same numbers (the two damper
    FMUs agree to rounding) and the same iterations."""
    short = ("time.stop=0.005",)
    c = _run(rotor_fmu, tmp_path / "c", *short)
    py = _run(rotor_fmu, tmp_path / "py", *short, "damper_p.fmu=ersfd_damper", "damper_g.fmu=ersfd_damper")
    for v in [v for v in c.data_vars if v.startswith(("gear.", "damper_"))]:
        scale = np.abs(c[v].values).max()
        assert np.abs(py[v].values - c[v].values).max() <= 1e-9 * scale, v
    np.testing.assert_array_equal(py["iterations"].values, c["iterations"].values)


def test_native_backend_is_refused(rotor_fmu):
    with pytest.raises(ScenarioError) as exc:
        load_scenario(SCENARIO, [f"units.gear.fmu='{rotor_fmu}'"], backend="native")
    assert "scenario.backend" in str(exc.value)


def test_validation_names_a_parameter_outside_the_declared_range(rotor_fmu, capsys):
    code = cli_main(
        ["validate", str(SCENARIO), "--set", f"units.gear.fmu='{rotor_fmu}'", "--set", "gear.m_p=0"]
    )
    text = "".join(capsys.readouterr())
    assert code != 0 and "Traceback" not in text
    assert "units.gear.parameters.m_p" in text and "0.001" in text, text


@pytest.mark.fmu
def test_an_unbuilt_rotor_fmu_is_reported_with_the_build_command(tmp_path, capsys):
    copy = tmp_path / "scenarios" / "rigid_rotor.toml"
    copy.parent.mkdir()
    copy.write_text(SCENARIO.read_text())
    code = cli_main(["validate", str(copy)])
    text = "".join(capsys.readouterr())
    assert code != 0 and "Traceback" not in text
    assert "units.gear.fmu: FMU file not found" in text and str(tmp_path / "build" / "user_fmus") in text, (
        text
    )


def test_the_inprocess_backend_runs_the_same_fmus_through_fmpy(rotor_fmu, tmp_path):
    """No unit of this scenario has a slave class: `inprocess` runs the same FMUs, the same numbers."""
    fmu = _run(rotor_fmu, tmp_path / "fmu", "time.stop=0.002")
    inproc = _run(rotor_fmu, tmp_path / "inprocess", "time.stop=0.002", "scenario.backend=inprocess")
    assert fmu.sizes["step"] == 400
    for v in fmu.data_vars:
        np.testing.assert_array_equal(inproc[v].values, fmu[v].values, err_msg=v)
