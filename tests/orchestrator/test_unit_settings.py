"""One naming everywhere: `gear`, `damper` and `surrogate` take the scenario's parameter names (and SI
suffix forms) in --set, and a scenario file's unit (`gear modes SCENARIO`, `damper coefficients
SCENARIO --unit damper_p`), with --set on top."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest
from gearcosim.cli import main
from gearcosim.scenario.parameters import ParameterError
from gearcosim.scenario.unit_settings import builtin_parameters, gear_aliases, parse_sets

REPO = Path(__file__).resolve().parents[2]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"


def _json(capsys, argv: list[str]) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def _scenario(tmp_path: Path, old: str, new: str) -> Path:
    """The quickstart scenario with the first ``old`` replaced by ``new``."""
    text = QUICKSTART.read_text()
    assert old in text
    path = tmp_path / "s.toml"
    path.write_text(text.replace(old, new, 1))
    return path


def test_scenario_names_si_forms_and_aliases_convert_as_the_validator_does():
    si = builtin_parameters("gear_8dof", gear_aliases(parse_sets(["n_teeth_p=47", "b_c_um=50"])))
    assert si == {"n_teeth_p": 47, "b_c": pytest.approx(5e-5)}
    alias = builtin_parameters("gear_8dof", gear_aliases(parse_sets(["z_p=47", "kh_cos=0.1,0.02"])))
    assert alias["n_teeth_p"] == 47 and alias["kh_cos_2"] == 0.02 and alias["kh_cos_8"] == 0.0
    assert builtin_parameters("ersfd_damper", {"h_boss_mm": 0.15}) == {"h_boss": pytest.approx(1.5e-4)}
    with pytest.raises(ParameterError, match=r"did you mean 'h_boss_mm'\?"):
        builtin_parameters("ersfd_damper", {"h_boss_mmm": 0.15})
    with pytest.raises(ParameterError, match="sets 'b_c', which 'b_c' sets already; give one"):
        builtin_parameters("gear_8dof", {"b_c": 5e-5, "b_c_um": 50})


def test_gear_modes_take_the_scenario_names(capsys):
    named = _json(
        capsys, ["gear", "modes", "--set", "n_teeth_p=40", "--set", "b_c_um=50", "--format", "json"]
    )
    alias = _json(capsys, ["gear", "modes", "--set", "z_p=40", "--set", "b_c=5e-5", "--format", "json"])
    default = _json(capsys, ["gear", "modes", "--format", "json"])
    assert named == alias
    assert named["modes"] != default["modes"]  # fewer teeth: another pair


def test_gear_modes_read_a_scenario_with_set_on_top(capsys, tmp_path):
    soft = _scenario(tmp_path, "k_m = 3.0e8", "k_m = 1.5e8")
    from_file = _json(capsys, ["gear", "modes", str(soft), "--format", "json"])
    from_set = _json(capsys, ["gear", "modes", "--set", "k_m=1.5e8", "--format", "json"])
    assert from_file["modes"] == from_set["modes"]
    assert from_file["omega_n_hz"] < 0.75 * _json(capsys, ["gear", "modes", "--format", "json"])["omega_n_hz"]
    on_top = _json(capsys, ["gear", "modes", str(soft), "--set", "k_m=3e8", "--format", "json"])
    assert on_top["modes"] == _json(capsys, ["gear", "modes", "--format", "json"])["modes"]
    assert main(["gear", "modes", str(QUICKSTART)]) == 0
    assert "8-DOF spiral bevel pair" in capsys.readouterr().out


def test_gear_modes_of_a_series_scenario_linearise_its_dampers(capsys):
    series = REPO / "scenarios" / "quickstart_series_kinematic.toml"
    doc = _json(capsys, ["gear", "modes", str(series), "--format", "json"])
    assert doc["support"] == "series" and doc["damper"]["params"]["h_boss"] == pytest.approx(2e-4)
    thin = _json(capsys, ["gear", "modes", str(series), "--damper-set", "h_boss_mm=0.15", "--format", "json"])
    assert thin["damper"]["params"]["h_boss"] == pytest.approx(1.5e-4)
    assert thin["modes"][1]["zeta"] > doc["modes"][1]["zeta"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["gear", "modes", "nowhere.toml"], "file not found"),
        (["gear", "geometry", str(QUICKSTART), "--unit", "damper_p"], "this command takes gear_8dof units"),
        (["gear", "geometry", str(QUICKSTART), "--unit", "rotor"], "no unit 'rotor' (units: gear, damper_p"),
        (["gear", "modes", "--set", "n_teeth_pp=47"], "did you mean 'n_teeth_p'?"),
    ],
)
def test_gear_refusals_exit_2_in_one_line(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_damper_coefficients_take_the_scenario_names_and_a_scenario_unit(capsys, tmp_path):
    base = ["damper", "coefficients", "--format", "json"]
    named = _json(capsys, [*base, "--set", "h_boss_mm=0.15"])
    assert named["params"]["h_boss"] == pytest.approx(1.5e-4) and named["set"] == {"h_boss_mm": 0.15}
    si = _json(capsys, [*base, "--set", "h_boss=1.5e-4"])
    assert named["parts"] == si["parts"]
    thin = _scenario(tmp_path, "h_boss_mm = 0.20", "h_boss_mm = 0.15")
    from_file = _json(capsys, [*base, str(thin), "--unit", "damper_p"])
    assert from_file["parameters_from"].endswith("unit damper_p") and from_file["parts"] == named["parts"]
    quick = _json(capsys, [*base, str(QUICKSTART), "--unit", "damper_p"])
    assert quick["params"]["h_boss"] == pytest.approx(2e-4) and quick["parts"] != named["parts"]
    on_top = _json(capsys, [*base, str(QUICKSTART), "--unit", "damper_g", "--set", "h_boss_mm=0.15"])
    assert on_top["parts"] == named["parts"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["damper", "coefficients", str(QUICKSTART)], "several (damper_p, damper_g): choose one with --unit"),
        (["damper", "curve", str(QUICKSTART), "--unit", "gear"], "this command takes ersfd_damper"),
        (["damper", "coefficients", "--unit", "damper_p"], "names a unit of a SCENARIO"),
        (["damper", "coefficients", "--set", "h_boss_mm=50"], "h_boss = 0.05 m out of range"),
        (["damper", "field", "--eps", "0.5", "--plot", "f.png", "--set", "film=3pi"], "film"),
    ],
)
def test_damper_refusals_exit_2_in_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_refused_scenario_prints_the_validator_problems(capsys, tmp_path):
    bad = _scenario(tmp_path, "h_boss_mm = 0.20", "h_boss_mm = 50.0")
    assert main(["damper", "coefficients", str(bad), "--unit", "damper_p"]) == 2
    assert "units.damper_p.parameters.h_boss_mm: h_boss = 0.05 m out of range" in capsys.readouterr().err


def test_surrogate_takes_the_scenario_names():
    from gearcosim.commands.surrogate import _params

    params, film, grid = _params(argparse.Namespace(set=["h_boss_mm=0.15", "film=2pi"], film=None))
    assert params.h_boss == pytest.approx(1.5e-4) and params.c1 == pytest.approx(1.5e-4)
    assert (film, grid) == ("2pi", None)
    with pytest.raises(ValueError, match="disagree"):
        _params(argparse.Namespace(set=["film=2pi"], film="pi"))


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"rtol": 2.0}, "master.rtol"),
        ({"relaxation": "newton"}, "master.relaxation"),
        ({"omega0": 0.0}, "master.omega0"),
    ],
)
def test_a_master_setting_out_of_range_carries_its_key_as_data(kwargs, key):
    """The validator names the key from the error's data (SettingError.key), not by parsing its text."""
    from gearcosim.cosim.settings import MasterSettings, SettingError

    with pytest.raises(SettingError) as info:
        MasterSettings(**kwargs)
    assert info.value.key == key and "allowed" in info.value.reason
    assert str(info.value) == f"{key} = {info.value.reason}"
