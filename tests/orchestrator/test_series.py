"""The series support end to end: native engine, in-process and FMU co-simulation, scenario refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from gearcosim.cli import main
from gearcosim.native import CoupledSystem, simulate
from gearcosim.run import run_scenario
from gearcosim.scenario import ScenarioError, load_scenario

REPO = Path(__file__).resolve().parents[2]
SERIES = REPO / "scenarios" / "quickstart_series_kinematic.toml"
QUICKSTART = REPO / "scenarios" / "quickstart.toml"
SHORT = ["time.n_mesh_periods=12", "master.on_nonconvergence=warn"]


def _open(folder: Path) -> xr.Dataset:
    with xr.open_dataset(folder / "timeseries.nc", engine="h5netcdf") as ds:
        return ds.load()


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, xr.Dataset]:
    out = tmp_path_factory.mktemp("series")
    got = {}
    for backend in ("native", "inprocess", "fmu"):
        extra = ["time.steps_per_mesh_period=128", "time.record_every=4"] if backend == "native" else []
        s = load_scenario(SERIES, [*SHORT, *extra], backend=backend)
        r = run_scenario(s, out / backend, progress=False, figures=False)
        assert r.status == "complete"
        got[backend] = _open(r.folder)
    return got


@pytest.mark.fmu
@pytest.mark.slow
def test_cosimulation_of_the_series_scenario_agrees_with_the_native_engine(runs) -> None:
    nat, inp, fmu = runs["native"], runs["inprocess"], runs["fmu"]
    for v in inp.data_vars:
        np.testing.assert_array_equal(inp[v].values, fmu[v].values)  # the FMU is the slave class
    # the dampers see the journals: the damper eccentricity is the journal's, not the body's
    for b in ("p", "g"):
        e = np.hypot(fmu[f"gear.xj_{b}"].values, fmu[f"gear.yj_{b}"].values) / 2e-4
        np.testing.assert_allclose(fmu[f"damper_{b}.eps"].values, e, rtol=1e-9, atol=1e-12)
        assert not np.allclose(fmu[f"gear.x_{b}"].values, fmu[f"gear.xj_{b}"].values)
    # against the monolithic reference (128 RK4 steps per mesh period, damper at every stage). The
    # ERSFD force jumps where the journal crosses the centre (the ring's boss contact switches,
    # docs/gearpair.md "Support topology"), which bounds the agreement of the coupled solution.
    np.testing.assert_allclose(nat["time"].values, fmu["time"].values, rtol=1e-12)
    for v, tol in (("gear.dte", 2e-3), ("gear.x_p", 0.1), ("gear.yj_g", 0.1), ("damper_g.eps", 0.1)):
        a, b = nat[v].values, fmu[v].values
        assert np.abs(a - b).max() <= tol * np.ptp(a), v
    # journals near the damper centre, bodies carried by the bearing (static load taken by the offset)
    assert np.abs(fmu["damper_p.eps"].values).max() < 0.05
    assert np.abs(fmu["gear.y_p"].values).mean() > 2e-5


@pytest.mark.slow
def test_native_series_journal_is_centred_and_dampers_see_it() -> None:
    s = load_scenario(SERIES, backend="native")
    system, _ = CoupledSystem.from_scenario(s)
    assert system.n_state == 24 and system.journal_p == (16, 17, 20, 21)
    y = system.equilibrium()
    assert np.abs(y[16:20]).max() < 1e-15
    r = simulate(system, 4, 64)
    assert r.y.shape[1] == 24 and r.path == "compiled"
    i = len(r.t) // 2
    F = system.forces(r.t[i], r.y[i])
    np.testing.assert_allclose(r.F[i], F, rtol=1e-12, atol=1e-12)


def test_without_the_offset_the_journal_is_in_contact_at_500_Nm() -> None:
    s = load_scenario(SERIES, ["gear.static_offset=false"], backend="native")
    system, _ = CoupledSystem.from_scenario(s)
    with pytest.raises(Exception, match="eps"):
        system.equilibrium()
    light = load_scenario(SERIES, ["gear.static_offset=false", "gear.T_p=20.0"], backend="native")
    y = CoupledSystem.from_scenario(light)[0].equilibrium()
    eps = np.hypot(y[[16, 18]], y[[17, 19]]) / 2e-4
    assert np.all((eps > 0.2) & (eps < 0.6))  # ring + centring spring carry the light load


@pytest.mark.parametrize(
    ("overrides", "fragment"),
    [
        (["ersfd_damper.journal_force=inner"], 'journal force must be "total"'),
        (["gear.support=parallel"], None),  # the journal outputs equal the body outputs in parallel
    ],
)
def test_series_scenario_checks(overrides, fragment) -> None:
    if fragment is None:
        assert load_scenario(SERIES, overrides, backend="inprocess").units["gear"].fmi_parameters
        return
    with pytest.raises(ScenarioError, match=fragment):
        load_scenario(SERIES, overrides, backend="inprocess")


def test_body_wiring_with_series_support_is_refused_once_per_damper() -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario(
            QUICKSTART, ["gear.support=series", "ersfd_damper.journal_force=total"], backend="native"
        )
    text = str(err.value)
    assert text.count("must see the journal, not the body") == 2
    assert "connect gear.xj_p, gear.yj_p, gear.vxj_p, gear.vyj_p" in text
    assert "native backend" not in text  # the same root cause, said once


def test_gear_modes_series_json(capsys) -> None:
    import json

    assert main(["gear", "modes", "--set", "support=series", "--format", "json"]) == 0
    ser = json.loads(capsys.readouterr().out)
    assert main(["gear", "modes", "--format", "json"]) == 0
    par = json.loads(capsys.readouterr().out)
    assert ser["support"] == "series" and ser["damper"]["force"] == "total" and par["damper"] is None
    low_s, low_p = ser["lowest_lateral_mode"]["f_hz"], par["lowest_lateral_mode"]["f_hz"]
    assert low_s < 0.15 * low_p
    support = [m for m in ser["modes"] if m["support_mode"]]
    assert len(support) >= 4 and all(m["zeta"] > 0.05 for m in support if m["f_hz"] < 1000)
    zetas = []
    for h in ("1.5e-4", "2.5e-4"):
        assert (
            main(
                [
                    "gear",
                    "modes",
                    "--set",
                    "support=series",
                    "--damper-set",
                    f"h_boss={h}",
                    "--format",
                    "json",
                ]
            )
            == 0
        )
        zetas.append(json.loads(capsys.readouterr().out)["modes"][1]["zeta"])
    assert zetas[0] > 2 * zetas[1]  # a thinner boss: a stiffer film, more damping


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--damper", "none", "--damper-set", "h_boss=1e-4"], "--damper-set needs a damper"),
        (["--set", "support=series", "--damper-set", "h_boss"], "expected KEY=VALUE"),
        (["--set", "support=series", "--damper-set", "hboss=1e-4"], "hboss"),
        (["--set", "support=series", "--set", "static_offset=false"], "cannot linearise the damper"),
    ],
)
def test_gear_modes_damper_errors_name_the_option(argv, fragment, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["gear", "modes", *argv])
    assert exc.value.code == 2 and fragment in capsys.readouterr().err
