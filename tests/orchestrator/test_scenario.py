"""Scenario validation: every refusal names the file, the key path and the reason."""

from __future__ import annotations

from pathlib import Path

import pytest
from gearcosim.scenario import ScenarioError, apply_overrides, load_scenario

REPO = Path(__file__).resolve().parents[2]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"

BASE = """
[scenario]
name = "t"
backend = "inprocess"

[time]
n_mesh_periods = 2
steps_per_mesh_period = 16

[master]
rtol = 1e-6

[units.gear]
fmu = "gear_8dof"
[units.gear.parameters]
speed_rpm = 5000.0
[units.damper_p]
fmu = "ersfd_damper"
[units.damper_p.parameters]
h_boss_mm = 0.2
[units.damper_g]
fmu = "ersfd_damper"

[coupling]
connections = [
  "gear.x_p -> damper_p.x", "gear.y_p -> damper_p.y", "gear.vx_p -> damper_p.vx", "gear.vy_p -> damper_p.vy",
  "damper_p.Fx -> gear.Fpx", "damper_p.Fy -> gear.Fpy",
  "gear.x_g -> damper_g.x", "gear.y_g -> damper_g.y", "gear.vx_g -> damper_g.vx", "gear.vy_g -> damper_g.vy",
  "damper_g.Fx -> gear.Fgx", "damper_g.Fy -> gear.Fgy",
]
"""


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def refused(path: Path, overrides=(), **kw) -> list[tuple[str, str]]:
    with pytest.raises(ScenarioError) as err:
        load_scenario(path, overrides, **kw)
    assert str(path) in str(err.value)  # the file is named
    return err.value.issues


def keys(issues):
    return [k for k, _ in issues]


@pytest.mark.fmu
def test_shipped_quickstart_validates_through_the_fmus():
    s = load_scenario(QUICKSTART)
    assert s.backend == "fmu" and s.units["gear"].path.suffix == ".fmu"
    assert s.units["damper_p"].fmi_parameters["h_boss"] == pytest.approx(0.2e-3)
    assert s.units["damper_p"].memoryless and not s.units["gear"].memoryless
    assert s.n_steps == 200 * 32
    assert s.mesh_period == pytest.approx(60 / (5000 * 47))


def test_base_validates_and_converts_units(tmp_path):
    s = load_scenario(write(tmp_path, BASE))
    # the elastic ring (the default) fed by the gear reads its inputs at the step's end, with rollback
    assert s.units["damper_p"].fmi_parameters == {
        "h_boss": pytest.approx(2e-4),
        "ring_inputs_at_step_end": True,
    }
    assert not s.units["damper_p"].memoryless and not s.units["damper_g"].memoryless
    assert s.order == ["gear", "damper_p", "damper_g"] and len(s.connections) == 12


def test_unknown_keys_are_refused_with_key_path_and_suggestion(tmp_path):
    text = BASE.replace("[master]\nrtol = 1e-6", "[master]\nrtoll = 1e-6\n[extra]\na = 1")
    text = text.replace("speed_rpm = 5000.0", "speed_rpn = 5000.0")
    issues = dict(refused(write(tmp_path, text)))
    assert "did you mean 'rtol'" in issues["master.rtoll"]
    assert "unknown key 'extra'" in issues["extra"]
    assert "did you mean 'speed_rpm'" in issues["units.gear.parameters.speed_rpn"]


def test_toml_table_gotcha_gets_a_hint(tmp_path):
    text = BASE.replace("[coupling]\n", "")  # connections now belong to [units.damper_g]
    issues = dict(refused(write(tmp_path, text)))
    assert "belongs in [coupling]" in issues["units.damper_g.connections"]
    assert any("is not connected" in r for r in issues.values())


def test_wrong_types_are_refused(tmp_path):
    p = write(tmp_path, BASE)
    issues = dict(refused(p, ["master.max_iterations='ten'", "gear.T_p=true", "damper_p.model=3"]))
    assert "expected an integer" in issues["master.max_iterations"]
    assert "expected a number" in issues["units.gear.parameters.T_p"]
    assert "expected a string" in issues["units.damper_p.parameters.model"]


def test_out_of_range_values_are_refused(tmp_path):
    p = write(tmp_path, BASE)
    issues = dict(refused(p, ["master.rtol=2", "time.steps_per_mesh_period=0", "master.omega0=1.5"]))
    assert "2 out of range" in issues["master.rtol"]
    assert "out of range" in issues["time.steps_per_mesh_period"]
    # the first settings error is reported (one MasterSettings at a time)
    issues = dict(refused(p, ["master.omega0=1.5"]))
    assert "(0, 1]" in issues["master.omega0"]


def test_parameters_the_unit_refuses_point_at_the_key(tmp_path):
    issues = dict(refused(write(tmp_path, BASE), ["damper_p.h_boss_mm=-1", "gear.m_p=-2.0"]))
    assert "h_boss" in issues["units.damper_p.parameters.h_boss_mm"]
    assert "m_p = -2 kg out of range" in issues["units.gear.parameters.m_p"]  # (scenario.ranges)
    # inside the physical ranges, but refused by the unit's own constraints
    over = ["gear.face_width=0.5", "damper_p.boss_width_deg=60"]
    issues = dict(refused(write(tmp_path, BASE), over))
    assert "refused by the unit" in issues["units.gear.parameters.face_width"]
    assert "boss_width" in issues["units.damper_p.parameters.boss_width_deg"]


def test_the_elastic_ring_in_runs_needs_the_full_2pi_model_and_takes_part_in_the_rollback(tmp_path):
    issues = dict(
        refused(
            write(tmp_path, BASE), ["damper_p.backend='surrogate'", "damper_p.film='pi'"]
        )  # ring: default
    )
    assert "has no surrogate" in issues["units.damper_p.parameters.backend"]
    assert "allowed: '2pi'" in issues["units.damper_p.parameters.film"]
    flsfd = dict(refused(write(tmp_path, BASE), ["damper_p.model='flsfd'", "damper_p.ring='elastic'"]))
    assert "applies to model 'ersfd'" in flsfd["units.damper_p.parameters.ring"]
    s = load_scenario(
        write(tmp_path, BASE),
        [
            "damper_p.ring='elastic'",
            "damper_p.backend='full'",
            "damper_g.ring='kinematic'",
            "damper_g.film='pi'",
        ],
    )
    assert not s.units["damper_p"].memoryless and s.units["damper_g"].memoryless  # the kinematic one stays
    assert s.units["damper_p"].fmi_parameters["ring_inputs_at_step_end"] is True  # coupled: inputs at t + h
    load_scenario(write(tmp_path, BASE), ["damper_p.ring='kinematic'"])  # the kinematic ring: accepted


def test_missing_fmu_file(tmp_path):
    issues = dict(refused(write(tmp_path, BASE), ["units.damper_g.fmu='nowhere/Bearing.fmu'"]))
    assert "FMU file not found" in issues["units.damper_g.fmu"]


def test_incompatible_fmus(tmp_path, toy_fmus):
    junk = tmp_path / "junk.fmu"
    junk.write_text("not a zip")
    issues = dict(refused(write(tmp_path, BASE), [f"units.damper_g.fmu='{junk}'"]))
    assert "not a readable FMU" in issues["units.damper_g.fmu"]
    # a bearing FMU that cannot save its state, not declared memoryless, in the iteration
    bearing = toy_fmus["LinearBearing"]
    issues = dict(
        refused(write(tmp_path, BASE), [f"units.damper_g.fmu='{bearing}'", "units.damper_g.memoryless=false"])
    )
    assert "canGetAndSetFMUstate" in issues["units.damper_g.fmu"]
    # declared memoryless: accepted
    s = load_scenario(
        write(tmp_path, BASE), [f"units.damper_g.fmu='{bearing}'", "units.damper_g.memoryless=true"]
    )
    assert s.units["damper_g"].path == bearing


def test_unconnected_and_doubly_connected_inputs(tmp_path):
    text = BASE.replace('"damper_p.Fy -> gear.Fpy",', "")
    issues = refused(write(tmp_path, text))
    assert (
        "coupling.connections",
        "input 'gear.Fpy' is not connected (connect it, or give a constant in [units.gear.inputs] "
        "or a column of [units.gear.input_table])",
    ) in issues
    text = BASE.replace('"damper_p.Fy -> gear.Fpy",', '"damper_p.Fy -> gear.Fpy", "damper_g.Fy -> gear.Fpy",')
    issues = dict(refused(write(tmp_path, text)))
    assert any("already connected" in r for r in issues.values())
    # a constant input replaces the connection
    text = BASE.replace('"damper_p.Fy -> gear.Fpy",', "") + "\n[units.gear.inputs]\nFpy = 0.0\n"
    text = text.replace("[coupling]", "[units.gear.inputs]\nFpy = 0.0\n[coupling]").rsplit(
        "\n[units.gear.inputs]\nFpy = 0.0\n", 1
    )[0]
    assert load_scenario(write(tmp_path, text)).fixed_inputs() == {"gear.Fpy": 0.0}


def test_wrong_causality_and_unknown_variables(tmp_path):
    text = BASE.replace('"gear.x_p -> damper_p.x"', '"gear.x_p -> damper_p.Fx"')
    issues = dict(refused(write(tmp_path, text)))
    assert "is a Real output, not an input" in issues["coupling.connections[0]"]
    text = BASE.replace('"gear.x_p -> damper_p.x"', '"gear.xp -> damper_p.x"')
    issues = dict(refused(write(tmp_path, text)))
    assert "did you mean 'x_p'" in issues["coupling.connections[0]"]


def test_native_backend_refuses_user_fmus(tmp_path, toy_fmus):
    issues = dict(
        refused(
            write(tmp_path, BASE),
            ["scenario.backend='native'", f"units.damper_g.fmu='{toy_fmus['LinearBearing']}'"],
        )
    )
    assert "native needs exactly one gear_8dof" in issues["scenario.backend"]


def test_sweep_block_is_validated_by_the_sweep_module(tmp_path):
    """The scenario layer knows no sweeps: the study's check comes in through ``table_checks``."""
    from gearcosim.study import sweep_problems

    checks = {"table_checks": {"sweep": sweep_problems}}
    text = BASE + '\n[sweep]\nparameter = "gear.speed_rpm"\nvalues = [4000.0, 5000.0]\nbogus = 1\n'
    issues = refused(write(tmp_path, text), **checks)
    assert any(k.startswith("sweep") and "bogus" in r for k, r in issues)
    text = BASE + '\n[sweep]\nparameter = "gear.speed_rpmm"\nvalues = [4000.0, 5000.0]\n'
    assert "did you mean 'speed_rpm'" in dict(refused(write(tmp_path, text), **checks))["sweep.parameter"]
    text = (
        BASE
        + '\n[sweep]\nparameter = "gear.speed_rpm"\nvalues = [4000.0]\n'
        + 'cases = {"damper_p.h_boss_mm" = [0.2, "x"]}\n'
    )
    reason = dict(refused(write(tmp_path, text), **checks))["sweep.cases.damper_p.h_boss_mm"]
    assert "value 'x': expected a number" in reason  # every swept value is checked before any runs
    text = BASE + '\n[sweep]\nparameter = "gear.speed_rpm"\nvalues = [4000.0, 5000.0]\n'
    assert load_scenario(write(tmp_path, text), **checks).sweep["parameter"] == "gear.speed_rpm"


def test_overrides_shorthand_and_dotted():
    data = {"units": {"gear": {"parameters": {"speed_rpm": 1.0}}}, "master": {}}
    out = apply_overrides(data, ["gear.speed_rpm=6000", "master.relaxation=iqn-ils", "gear.fmu='x.fmu'"])
    assert out["units"]["gear"]["parameters"]["speed_rpm"] == 6000
    assert out["master"]["relaxation"] == "iqn-ils"
    assert out["units"]["gear"]["fmu"] == "x.fmu"
    assert data["units"]["gear"]["parameters"]["speed_rpm"] == 1.0  # input untouched
    with pytest.raises(ValueError, match="KEY=VALUE"):
        apply_overrides(data, ["gear.speed_rpm"])


@pytest.mark.slow
def test_shipped_scenarios_validate():
    for path in sorted((REPO / "scenarios").glob("*.toml")):
        if path.name in ("user_bearing.toml", "rigid_rotor.toml"):
            continue  # need the user's FMU built first (tests/orchestrator/test_run.py, tests/rigid_rotor)
        load_scenario(path, backend="inprocess")


@pytest.mark.parametrize("step", ["0.0", "-0.0", "-1e-05", "-inf"])
def test_a_step_that_is_not_positive_is_refused(tmp_path, step):
    """time.step <= 0 (no step count or an endless run) is refused with the key; a positive one runs."""
    text = BASE.replace("steps_per_mesh_period = 16", f"step = {step}")
    issues = dict(refused(write(tmp_path, text)))
    assert issues == {"time.step": f"{step} out of range: allowed > 0 s"}
    s = load_scenario(write(tmp_path, BASE.replace("steps_per_mesh_period = 16", "step = 1e-05")))
    assert s.step == 1e-05 and s.n_steps >= 1
