"""`gearcosim schema`: the JSON Schema of scenario files, checked with the `jsonschema` package against
every shipped scenario and against the validator's own refusals."""

from __future__ import annotations

import copy
import json
import tomllib
from pathlib import Path

import jsonschema
import pytest
from gearcosim.cli import main
from gearcosim.scenario import ScenarioError, scenario_from_data

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = sorted((REPO / "scenarios").glob("*.toml"))


@pytest.fixture(scope="module")
def schema(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("schema") / "scenario.schema.json"
    assert main(["schema", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    jsonschema.Draft202012Validator.check_schema(doc)
    return doc


@pytest.fixture(scope="module")
def validator(schema) -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator(schema)


def _quickstart() -> dict:
    return tomllib.loads((REPO / "scenarios" / "quickstart.toml").read_text())


def test_the_schema_is_draft_2020_12_and_goes_to_stdout(schema, capsys):
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out) == schema


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.name for p in SCENARIOS])
def test_every_shipped_scenario_validates(validator, path):
    errors = [
        f"{list(e.absolute_path)}: {e.message}"
        for e in validator.iter_errors(tomllib.loads(path.read_text()))
    ]
    assert errors == []


def _set(data: dict, path: str, value) -> dict:
    out = copy.deepcopy(data)
    *parents, last = path.split(".")
    node = out
    for p in parents:
        node = node[p]
    node[last] = value
    return out


#: (key path, value, what the schema says): each refused by the schema and by the validator.
REFUSED = [
    ("master.rtol", "tight", "is not of type 'number'"),
    ("time.steps_per_mesh_period", 2.5, "is not of type 'integer'"),
    ("outputs.csv", 1, "is not of type 'boolean'"),
    ("units.gear.parameters.n_teeth_p", "47", "is not of type 'integer'"),
    ("master.rtoll", 1e-6, "'rtoll' was unexpected"),
    ("units.gear.parameters.n_teeth_pp", 47, "'n_teeth_pp' was unexpected"),
    ("units.damper_p.parameters.h_boss_mm", 50.0, "greater than the maximum"),
    ("units.damper_p.parameters.film", "3pi", "is not one of"),
    ("master.relaxation", "anderson", "is not one of"),
    ("master.rtol", 2.0, "greater than or equal to the maximum"),
    ("scenario.backend", "gpu", "is not one of"),
    ("tiem", {}, "'tiem' was unexpected"),
    ("units.gear.colour", "red", "'colour' was unexpected"),
    ("units.gear.surrogate", "s.npz", "is not one of ['ersfd_damper', 'ersfd_damper_standalone']"),
]


@pytest.mark.parametrize(("key", "value", "message"), REFUSED, ids=[r[0] + "=" + repr(r[1]) for r in REFUSED])
def test_wrong_types_unknown_keys_and_ranges_are_refused_as_the_validator_refuses_them(
    validator, key, value, message, tmp_path
):
    data = _set(_quickstart(), key, value)
    errors = list(validator.iter_errors(data))
    assert errors and any(message in e.message for e in errors), [e.message for e in errors]
    with pytest.raises(ScenarioError) as refused:
        backend = None if key == "scenario.backend" else "inprocess"
        # a String parameter's allowed values are the unit's own check (the validator's dry initialisation)
        check_units = key.endswith(".film")
        scenario_from_data(data, backend=backend, path=tmp_path / "x.toml", check_units=check_units)
    assert any(k.startswith(key.rsplit(".", 1)[0]) for k, _ in refused.value.issues), refused.value.issues


def test_si_forms_and_user_fmu_parameters_are_accepted(validator):
    data = _set(_quickstart(), "units.damper_p.parameters.h_boss_um", 150.0)
    data = _set(data, "units.gear.parameters.beta_m_deg", 30.0)
    data["units"]["bearing"] = {"fmu": "my/bearing.fmu", "parameters": {"anything": 1}}
    data["units"]["damper_p"]["surrogate"] = "trained/s018.npz"  # a damper's trained surrogate file
    assert list(validator.iter_errors(data)) == []


def test_time_needs_one_end_and_one_step(validator):
    data = _quickstart()
    data["time"]["stop"] = 0.1  # with n_mesh_periods: two ends
    assert list(validator.iter_errors(data))
    data = _quickstart()
    del data["units"]
    assert any("'units' is a required property" in e.message for e in validator.iter_errors(data))


def test_parameters_carry_units_and_defaults_in_the_schema(schema):
    gear = schema["$defs"]["parameters_gear_8dof"]["properties"]
    assert gear["speed_rpm"]["default"] == 3000.0 and "[rpm]" in gear["speed_rpm"]["description"]
    assert gear["b_c_um"]["maximum"] == pytest.approx(1000.0)
    assert gear["b_c_um"]["description"].startswith("b_c in um: half backlash")
    damper = schema["$defs"]["parameters_ersfd_damper"]["properties"]
    assert damper["c1"]["anyOf"][0] == {"const": 0}
    assert "[m, m/s]" in schema["properties"]["master"]["properties"]["atol_displacement"]["description"]


def test_out_into_a_folder_is_refused(tmp_path, capsys):
    assert main(["schema", "--out", str(tmp_path)]) == 2
    assert "is a folder; give a file name" in capsys.readouterr().err
