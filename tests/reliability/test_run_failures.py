"""A run that fails, on every backend: manifest ``failed`` with the message, the data up to the last
accepted step kept, exit code 1, one line on stderr; contact clamped under ``contact = "saturate"``
counted per unit, warned once, in the manifest (docs/reliability.md, "Runs that fail")."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from faultkit import CONTACT, QUICKSTART, SHORT, cli, manifest, one_line, sets
from gearcosim.run import run_scenario
from gearcosim.scenario import load_scenario


def _data(folder):
    with xr.open_dataset(folder / "timeseries.nc", engine="h5netcdf") as ds:
        return ds.load()


@pytest.mark.parametrize("backend", ["native", "inprocess", "fmu"])
def test_a_run_reaching_the_contact_limit_fails_keeps_its_data_and_says_so(tmp_path, capsys, backend):
    out = tmp_path / "contact"
    code, stdout, err = cli(
        ["run", QUICKSTART, "--backend", backend, *sets(CONTACT), "--out", out, "--no-progress"], capsys
    )
    assert code == 1
    line = one_line(err)
    assert line.startswith("gearcosim run: failed: t = ") and "damper_p" in line and "contact" in line
    assert str(out) in stdout and str(out) in line
    m = manifest(out)
    assert m["status"] == "failed" and m["interrupted"] is False and "contact" in m["error"]
    assert "eps = e/c1 = 0.924" in m["error"] and "ended_by" not in m  # the damper's own reason
    assert m["traceback"] is None  # a failure of the model, not of the program
    ds = _data(out)
    steps = m["completed"]["steps"]
    assert 0 < steps < 20 * 32 and ds.sizes["time"] == steps + 1  # the initial state and every step
    np.testing.assert_allclose(ds["time"].values[-1], m["completed"]["t_reached"], rtol=1e-12)
    assert np.all(np.isfinite(ds["gear.x_p"].values))
    eps = ds["damper_p.eps"].values
    assert eps.max() <= 0.9  # nothing beyond the limit was accepted
    assert (out / "timeseries.csv").is_file() and not (tmp_path / "contact.partial").exists()


@pytest.mark.fmu
def test_native_and_fmu_path_stop_at_the_same_step(tmp_path):
    """The native engine stops where the damper FMU refuses (in-process and as an FMU file): the same
    accepted steps, every backend ``failed``."""
    steps = {}
    for backend in ("native", "inprocess", "fmu"):
        s = load_scenario(QUICKSTART, CONTACT, backend=backend)
        o = run_scenario(s, tmp_path / backend, progress=False, figures=False)
        assert o.status == "failed"
        steps[backend] = manifest(o.folder)["completed"]["steps"]
    assert steps["native"] == steps["inprocess"] == steps["fmu"] == 25


#: Two communication steps per mesh period, one RK4 sub-step each: 128 us, beyond the gear's RK4
#: stability limit (67 us).
UNSTABLE = ["time.n_mesh_periods=3", "time.steps_per_mesh_period=2", "gear.n_substeps=1"]


@pytest.mark.parametrize("backend", ["native", "inprocess", "fmu"])
def test_a_gear_step_beyond_the_rk4_stability_limit_fails_with_the_substeps_needed(tmp_path, capsys, backend):
    """The gear refuses a sub-step beyond RK4's stability limit, on every backend: ``failed``, exit 1,
    the gear's reason with the ``n_substeps`` needed (pythonfmu's fmi2Terminated after the discard is
    no end of the simulation), only the initial state recorded."""
    out = tmp_path / "unstable"
    code, _, err = cli(["run", QUICKSTART, "--backend", backend, *sets(UNSTABLE), "--out", out], capsys)
    assert code == 1, err
    m = manifest(out)
    assert m["status"] == "failed" and "ended_by" not in m, m.get("ended_by")
    assert "beyond the stability limit" in m["error"] and "raise n_substeps to at least" in m["error"]
    assert m["completed"]["steps"] == 0 and _data(out).sizes["time"] == 1


#: The issue's run: one step per mesh period, one RK4 sub-step, contact clamped (native: complete,
#: |x_p| ~ 1e17 m). With the gear's default 4 sub-steps the sub-step (64 us) is within the limit.
SATURATED_COARSE = [
    "time.n_mesh_periods=20",
    "time.steps_per_mesh_period=1",
    "gear.n_substeps=1",
    "ersfd_damper.contact=saturate",
]


def test_a_native_step_beyond_the_stability_limit_is_refused_not_integrated(tmp_path, capsys):
    out = tmp_path / "coarse"
    code, _, err = cli(
        ["run", QUICKSTART, "--backend", "native", *sets(SATURATED_COARSE), "--out", out], capsys
    )
    assert code == 1, err
    m = manifest(out)
    assert m["status"] == "failed" and "gear: RK4 sub-step h/n_substeps = 0.000255 s" in m["error"]
    assert "beyond the stability limit 6.67e-05 s" in m["error"] and m["completed"]["steps"] == 0


def test_a_native_integration_that_blows_up_fails_with_numbers(tmp_path, capsys, monkeypatch):
    """Past the stability check (switched off here), a state that leaves any physical size is not
    ``complete``: the run fails at the first such step with the variable and value, the data before
    it kept and finite."""
    from gearpair.pair import GearPair

    monkeypatch.setattr(GearPair, "substep_refusal", lambda self, h, n: None)
    out = tmp_path / "blows"
    code, _, err = cli(
        ["run", QUICKSTART, "--backend", "native", *sets(SATURATED_COARSE), "--out", out], capsys
    )
    assert code == 1, err
    m = manifest(out)
    assert m["status"] == "failed" and "the native integration blew up: " in m["error"], m["error"]
    assert " m (a displacement beyond 1 m or a non-finite state)" in m["error"] or "not finite" in m["error"]
    ds = _data(out)
    steps = m["completed"]["steps"]
    assert 0 < steps < 20 and ds.sizes["time"] == steps + 1
    assert np.all(np.abs(ds["gear.x_p"].values) < 1.0) and np.all(np.isfinite(ds["gear.x_p"].values))


def test_an_unexpected_error_is_a_failed_run_with_its_type_and_traceback(tmp_path, monkeypatch):
    import gearcosim.run.backends as backends

    calls = {"n": 0}
    real = backends.integrate_system

    def breaks(*args, **kw):  # from the 4th chunk on (and the step-by-step redo of it)
        calls["n"] += 1
        if calls["n"] >= 4:
            raise ZeroDivisionError("float division by zero")
        return real(*args, **kw)

    monkeypatch.setattr(backends, "integrate_system", breaks)
    s = load_scenario(QUICKSTART, ["time.n_mesh_periods=10"], backend="native")
    o = run_scenario(s, tmp_path / "bug", progress=False, figures=False)
    assert o.status == "failed" and "ZeroDivisionError: float division by zero" in o.message
    m = manifest(o.folder)
    assert m["status"] == "failed" and "ZeroDivisionError" in m["traceback"]
    chunk = s.n_steps // backends.NativeBackend.CHUNKS
    assert m["completed"]["steps"] == 3 * chunk == _data(o.folder).sizes["time"] - 1


def test_a_failure_while_drawing_the_figures_fails_the_run_with_the_data_complete(tmp_path, monkeypatch):
    import gearcosim.run.runner as runner

    def broken(folder):
        raise RuntimeError("no font")

    monkeypatch.setattr(runner, "plot_run", broken)
    o = run_scenario(load_scenario(QUICKSTART, SHORT, backend="native"), tmp_path / "fig", progress=False)
    assert (
        o.status == "failed" and "figures: RuntimeError: no font (the data files are complete)" in o.message
    )
    assert _data(o.folder).sizes["time"] == 49 and manifest(o.folder)["status"] == "failed"


def test_saturated_contact_is_counted_per_unit_warned_once_and_in_the_manifest(tmp_path, capsys):
    counts = {}
    for backend in ("native", "inprocess"):
        out = tmp_path / backend
        args = [
            *sets([*CONTACT, "ersfd_damper.contact=saturate"]),
            "--out",
            out,
            "--no-progress",
            "--no-figures",
        ]
        code, _, err = cli(["run", QUICKSTART, "--backend", backend, *args], capsys)
        assert code == 0 and "Traceback" not in err
        warned = [line for line in err.splitlines() if "journal beyond the contact limit" in line]
        assert len(warned) == 1 and warned[0].startswith("gearcosim run: warning: damper_p:")  # once
        summary = [line for line in err.splitlines() if "clamped onto the contact limit" in line]
        assert len(summary) == 1 and "damper_p at" in summary[0]
        m = manifest(out)
        assert m["status"] == "complete" and m["notes"] == [summary[0].split("warning: ", 1)[1]]
        c = m["contact"]
        assert c["damper_p"]["contact"] == "saturate" and c["damper_p"]["saturated_steps"] > 0
        assert c["damper_p"]["max_eps_beyond_limit"] > 0.9 and c["damper_g"]["saturated_steps"] == 0
        assert c["damper_p"]["of_steps"] == 640
        counts[backend] = c["damper_p"]["saturated_steps"]
    assert counts["native"] == counts["inprocess"]  # the same steps beyond the limit


def test_a_run_without_contact_records_zero_clamped_steps(tmp_path):
    o = run_scenario(load_scenario(QUICKSTART, SHORT, backend="native"), tmp_path / "ok", figures=False)
    c = manifest(o.folder)["contact"]
    # the only notes: the gear's sub-step advice at 16 steps per mesh period (docs/orchestrator.md)
    assert o.status == "complete" and o.notes == [m.note() for m in o.unit_messages]
    assert [m.unit for m in o.unit_messages] == ["gear"] and "RK4 sub-step" in o.unit_messages[0].message
    assert {u: v["saturated_steps"] for u, v in c.items()} == {"damper_p": 0, "damper_g": 0}
