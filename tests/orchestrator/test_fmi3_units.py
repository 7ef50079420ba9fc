"""FMI 3.0 co-simulation units (gearcosim.cosim.fmu3_unit) on GcsTypes3, our FMI 3.0 test FMU
(tests/support/c_fmus/gcs_types3.c): every scalar type through a scenario run, FMU state in the block
iteration and as bytes, the end of a simulation the unit asks for, the FMU's log in errors, and what
is refused by name (Binary, Clock and array variables, model exchange or scheduled execution only,
values outside a type's range, connections between types)."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from faultkit import cli, manifest
from fmi3_testkit import VARIABLES, build_types3, model_description, xml_only_fmu
from gearcosim.cosim.fmu3_unit import FmuUnit3
from gearcosim.cosim.fmu_unit import FmuUnit, fmu_unit
from gearcosim.cosim.interface import UnitError, describe_fmu

INPUTS = {"f32": 0.25, "i8": 3, "u8": 7, "i16": -4, "u16": 9, "i32": 5, "u32": 10, "i64": -6, "u64": 11}
#: a's outputs -> b's inputs, one of each type.
WIRES = [("x", "u"), ("y32", "f32"), ("y8", "i8"), ("yu8", "u8"), ("y16", "i16"), ("yu16", "u16")]
WIRES += [("y32i", "i32"), ("yu32", "u32"), ("y64", "i64"), ("yu64", "u64"), ("yb", "b"), ("ys", "s")]
WIRES += [("ye", "e")]

pytestmark = pytest.mark.fmu  # every test builds GcsTypes3 or reads an FMU file


@pytest.fixture(scope="module")
def types3(tmp_path_factory) -> Path:
    return build_types3(tmp_path_factory.mktemp("types3"))


def _toml_value(v: object) -> str:
    return (
        ("true" if v else "false") if isinstance(v, bool) else (f'"{v}"' if isinstance(v, str) else repr(v))
    )


def _scenario(
    tmp_path: Path,
    fmu: Path,
    mode: str = "explicit",
    a: dict | None = None,
    b: dict | None = None,
    connections: list[str] | None = None,
    stop: float = 0.1,
) -> Path:
    a_inputs = {**INPUTS, "b": True, "s": "hi", "e": 2, "u": 0.0}
    a_params = {"label": "a", **(a or {})}
    b_params = {"label": "b", "k": 0.5, **(b or {})}
    if connections is None:
        connections = [f"a.{o} -> b.{i}" for o, i in WIRES]
    if mode == "iterative":
        connections = [*connections, "b.x -> a.u"]
        del a_inputs["u"]
    lines = [
        '[scenario]\nname = "types3"\nbackend = "fmu"',
        f"[time]\nstart = 0.0\nstop = {stop}\nstep = 0.01",
        f'[master]\nmode = "{mode}"' + ("\nmax_iterations = 20\nrtol = 1e-12" if mode == "iterative" else ""),
        f'[units.a]\nfmu = "{fmu}"',
        "[units.a.parameters]\n" + "\n".join(f"{k} = {_toml_value(v)}" for k, v in a_params.items()),
        "[units.a.inputs]\n" + "\n".join(f"{k} = {_toml_value(v)}" for k, v in a_inputs.items()),
        f'[units.b]\nfmu = "{fmu}"',
        "[units.b.parameters]\n" + "\n".join(f"{k} = {_toml_value(v)}" for k, v in b_params.items()),
        "[coupling]\nconnections = [" + ", ".join(f'"{c}"' for c in connections) + "]",
        "[outputs]\nvariables = ["
        + ", ".join(f'"b.{o}"' for o, _ in WIRES)
        + ', "a.x", "a.steps", "b.steps"]\ntransient_fraction = 0.0\nfigures = false',
    ]
    path = tmp_path / "types3.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _rows(run: Path) -> list[dict[str, str]]:
    with (run / "timeseries.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def test_the_interface_maps_each_fmi3_type_to_the_masters(types3):
    it = describe_fmu(types3)
    assert it.fmi_version == "3.0" and it.can_get_and_set_state and it.can_serialize_state
    got = {n: (v.type, v.fmi_type) for n, v in it.variables.items()}
    assert got["f32"] == ("Real", "Float32") and got["u64"] == ("Integer", "UInt64")
    assert got["e"] == ("Enumeration", "Enumeration") and it.variables["e"].items == ((1, "off"), (2, "on"))
    assert got["b"] == ("Boolean", "Boolean") and got["s"] == ("String", "String")
    assert "blob" not in it.variables  # a local Binary: left out
    assert it.variables["i8"].label == "Int8 (an Integer)" and it.variables["s"].label == "String"
    assert isinstance(fmu_unit("u", types3), FmuUnit3)
    with pytest.raises(
        UnitError, match=r"is an FMI 3\.0 FMU: open it with gearcosim\.cosim\.fmu_unit\.fmu_unit"
    ):
        FmuUnit("u", types3)


@pytest.mark.slow  # 4-6 s on the 2-core machine, most of it the first run's imports
def test_every_type_crosses_a_scenario_run_between_two_fmi3_units(types3, tmp_path, capsys):
    code, _, err = cli(["run", _scenario(tmp_path, types3), "--out", tmp_path / "run"], capsys)
    assert code == 0, err
    rows = _rows(tmp_path / "run")
    assert len(rows) == 11
    last = rows[-1]
    # b's outputs of a's outputs of the constant inputs (gcs_types3.c), every step
    want = {"b.y32": 1.0, "b.y8": 12, "b.yu8": 9, "b.y16": -4, "b.yu16": 11, "b.yu32": 12, "b.y64": -24}
    want |= {"b.yu64": 13, "b.ye": 2}
    for name, value in want.items():
        assert float(last[name]) == value, name
    assert last["b.yb"] == "true" and last["b.ys"] == "b:a:hi"
    assert [int(float(r["b.y32i"])) for r in rows] == [5 + 2 * n for n in range(11)]  # i32 + both step counts
    # forward Euler, one step per communication step; b gets a.x at the step's end (explicit master)
    xa, xb = 1.0, 1.0
    for n, r in enumerate(rows):
        assert (float(r["a.x"]), float(r["b.x"])) == (xa, xb), n  # bit for bit: the CSV has 17 digits
        xa = xa + 0.01 * (-1.0 * xa + 0.0)
        xb = xb + 0.01 * (-0.5 * xb + xa)


def test_the_block_iteration_rolls_fmi3_units_back(types3, tmp_path, capsys):
    code, _, err = cli(["run", _scenario(tmp_path, types3, "iterative"), "--out", tmp_path / "run"], capsys)
    assert code == 0, err
    rows = _rows(tmp_path / "run")
    with (tmp_path / "run" / "convergence.csv").open() as f:
        iterations = [int(r["iterations"]) for r in csv.DictReader(f)]
    assert max(iterations) > 1  # steps were redone ...
    assert [int(float(r["a.steps"])) for r in rows] == list(range(11))  # ... from the saved state
    assert [int(float(r["b.steps"])) for r in rows] == list(range(11))


def test_the_state_as_bytes_restores_a_new_instance(types3):
    a, b = fmu_unit("a", types3), fmu_unit("b", types3)
    try:
        for u in (a, b):
            u.initialize(0.0, 1.0, {"k": 2.0, "seed": 2**64 - 1, "label": "L"})
        assert a.get_value("seed") == 2**64 - 1 and a.get_value("label") == "L"
        a.set_real(a.channel(["u"]), [1.0])
        for n in range(3):
            a.do_step(n * 0.01, 0.01)
        b.restore_serialized_state(a.serialize_state())
        assert b.get_value("x") == a.get_value("x") and b.get_value("steps") == 3
        refused = r"deserializeFMUState failed.*a serialized state of \d+ bytes; this FMU's have \d+"
        with pytest.raises(UnitError, match=refused):
            b.restore_serialized_state(a.serialize_state()[:-1])
        with pytest.raises(UnitError, match=r"'i8' is an FMI 3.0 Int8: 500 is out of its range -128..127"):
            a.set_values(a.channel(["i8"], "Integer"), [500])
    finally:
        a.terminate()
        b.terminate()


def test_a_unit_that_ends_the_simulation_keeps_its_last_row(types3, tmp_path, capsys):
    scenario = _scenario(tmp_path, types3, a={"t_end": 0.055}, stop=0.1)
    code, out, err = cli(["run", scenario, "--out", tmp_path / "run"], capsys)
    assert code == 0, err
    m = manifest(tmp_path / "run")
    assert m["status"] == "complete" and m["ended_by"]["unit"] == "a" and m["ended_by"]["t"] == 0.055
    assert "returned terminateSimulation = true" in m["ended_by"]["reason"]
    rows = _rows(tmp_path / "run")
    assert [float(r["time"]) for r in rows][-2:] == [0.05, 0.055]
    assert int(float(rows[-1]["a.steps"])) == 6  # five steps and the half step a ended in
    assert "ended the simulation at t = 0.055 s" in out + err


@pytest.mark.parametrize(
    ("end_mode", "words"),
    [
        (0, "doStep(t=0.05 s, h=0.01 s) refused (fmi3Discard) (t_end reached: step refused)"),
        (
            2,
            "doStep(t=0.05 s, h=0.01 s) returned early at t = 0.055 s, though instantiated with "
            "earlyReturnAllowed = false",
        ),
    ],
)
def test_a_discard_or_an_early_return_is_a_failure_naming_the_unit(types3, tmp_path, capsys, end_mode, words):
    scenario = _scenario(tmp_path, types3, a={"t_end": 0.055, "end_mode": end_mode})
    code, _, _ = cli(["run", scenario, "--out", tmp_path / "run"], capsys)
    assert code == 1
    m = manifest(tmp_path / "run")
    assert m["status"] == "failed" and f"unit 'a': {words}" in m["error"] and "ended_by" not in m


def test_what_the_fmu_logs_is_in_the_validation_error(types3, tmp_path, capsys):
    code, out, err = cli(["validate", _scenario(tmp_path, types3, a={"k": -1.0})], capsys)
    assert code != 0
    assert "units.a" in out + err and "initialization: k = -1: the decay rate must be >= 0" in out + err


@pytest.mark.parametrize(
    ("params", "words"),
    [
        ({"gain": 300}, "gain: 300 out of range: an FMI 3.0 Int8 (-128..127)"),
        ({"seed": -1}, "seed: -1 out of range: an FMI 3.0 UInt64 (0..18446744073709551615)"),
        ({"gain": 2.5}, "expected an integer"),
    ],
)
def test_a_value_outside_its_fmi3_type_is_refused_by_name(types3, tmp_path, capsys, params, words):
    code, out, err = cli(["validate", _scenario(tmp_path, types3, a=params)], capsys)
    assert code != 0 and "units.a.parameters" in out + err and words in out + err


def test_a_connection_between_types_names_both(types3, tmp_path, capsys):
    connections = [f"a.{o} -> b.{i}" for o, i in WIRES if i != "u"] + ["a.ys -> b.u"]
    code, out, err = cli(["validate", _scenario(tmp_path, types3, connections=connections)], capsys)
    assert code != 0
    assert "types differ: 'ys' is String, 'u' is Float64 (a Real)" in out + err


def _variant(tmp_path: Path, name: str, variables=VARIABLES, interfaces: str | None = None) -> Path:
    kw = {} if interfaces is None else {"interfaces": interfaces}
    return xml_only_fmu(tmp_path / f"{name}.fmu", model_description(variables, **kw))


@pytest.mark.parametrize(
    ("name", "change", "words"),
    [
        ("binary", ("label", "Binary"), "parameter 'label' (line"),
        (
            "binary",
            ("label", "Binary"),
            ") is a Binary variable: the master exchanges scalar Float64/Float32",
        ),
        ("clock", ("b", "Clock"), "input 'b' (line"),
        ("array", ("x", "Float64+dim"), "output 'x' (line"),
        ("array", ("x", "Float64+dim"), "is an array (Float64 with <Dimension>)"),
    ],
)
def test_variables_the_master_cannot_exchange_are_refused_by_name(tmp_path, capsys, name, change, words):
    target, new_type = change
    variables = []
    for v in VARIABLES:
        if v[0] == target:
            v = (v[0], v[1], new_type.split("+")[0], v[3], v[4], "")
        variables.append(v)
    text = model_description(variables)
    if new_type.endswith("+dim"):
        text = text.replace(
            '<Float64 name="x" valueReference="30" causality="output" variability="continuous"/>',
            '<Float64 name="x" valueReference="30" causality="output" variability="continuous">'
            '<Dimension start="2"/></Float64>',
        )
    fmu = xml_only_fmu(tmp_path / f"{name}.fmu", text)
    with pytest.raises(UnitError) as exc:
        describe_fmu(fmu)
    assert str(fmu) in str(exc.value) and words in str(exc.value)
    code, out, err = cli(["params", fmu], capsys)  # gearcosim params FILE.fmu says the same
    assert code != 0 and words in out + err


@pytest.mark.parametrize(
    ("interfaces", "offers"),
    [
        ('<ModelExchange modelIdentifier="GcsTypes3"/>', "model exchange"),
        ('<ScheduledExecution modelIdentifier="GcsTypes3"/>', "scheduled execution"),
    ],
)
def test_an_fmi3_fmu_without_co_simulation_is_refused_in_a_scenario(
    types3, tmp_path, capsys, interfaces, offers
):
    fmu = _variant(tmp_path, "noncs", interfaces=interfaces)
    scenario = _scenario(tmp_path, types3)
    scenario.write_text(scenario.read_text().replace(f'fmu = "{types3}"', f'fmu = "{fmu}"', 1))
    code, out, err = cli(["validate", scenario], capsys)
    assert code != 0 and "units.a.fmu" in out + err
    assert (
        f"FMI 3.0 FMU without <CoSimulation> (it offers {offers}): only co-simulation FMUs run here"
        in out + err
    )


def test_params_lists_an_fmi3_fmus_parameters_with_their_types(types3, capsys):
    code, out, err = cli(["params", types3], capsys)
    assert code == 0, err
    for name in ("k", "t_end", "end_mode", "gain", "label", "seed"):
        assert name in out
    assert "Int8 -128..127" in out and "UInt64 0..18446744073709551615" in out


class _Killed(BaseException):
    """Stands for SIGKILL: no handler of the run catches it."""


def test_a_run_of_fmi3_units_stopped_at_a_checkpoint_resumes_to_the_same_results(
    types3, tmp_path, monkeypatch
):
    """The resume file holds both units' serialized FMI 3.0 states (fmi3SerializeFMUState), read back
    by new instances: the resumed run ends with the numbers of the run that was not stopped."""
    from gearcosim.run import RunFolder, resume_run, run_scenario
    from gearcosim.run.resume import RESUME_FILE
    from gearcosim.scenario import load_scenario

    scenario = load_scenario(_scenario(tmp_path, types3, "iterative"))
    whole = run_scenario(scenario, tmp_path / "whole", progress=False, figures=False)
    assert whole.status == "complete"
    write = RunFolder.write_manifest

    def write_then_die(self, **updates):
        path = write(self, **updates)
        if (updates.get("checkpoint") or {}).get("steps", 0) >= 4:
            raise _Killed
        return path

    monkeypatch.setattr(RunFolder, "write_manifest", write_then_die)
    with pytest.raises(_Killed):
        run_scenario(scenario, tmp_path / "cut", progress=False, checkpoint_seconds=1e-9, figures=False)
    monkeypatch.undo()
    assert (tmp_path / "cut.partial" / RESUME_FILE).is_file()
    outcome = resume_run(tmp_path / "cut", progress=False)
    assert outcome.status == "complete"
    assert (tmp_path / "cut" / "timeseries.csv").read_bytes() == (
        tmp_path / "whole" / "timeseries.csv"
    ).read_bytes()
    assert [r["from_step"] for r in manifest(tmp_path / "cut")["resumed"]] == [4]


def test_an_fmi3_unit_without_fmu_state_in_the_block_iteration_is_refused(tmp_path, capsys):
    from fmi3_testkit import C_FMUS
    from gearcosim.builtin.c_fmu import build_c_fmu

    fmu = build_c_fmu(
        tmp_path / "GcsTypes3.fmu",
        model_description=model_description(interfaces='<CoSimulation modelIdentifier="GcsTypes3"/>'),
        model_identifier="GcsTypes3",
        fmi_version="3.0",
        sources=[C_FMUS / "gcs_types3.c", C_FMUS / "gcs_fmi3_stubs.c"],
    )
    code, out, err = cli(["validate", _scenario(tmp_path, fmu, "iterative")], capsys)
    assert code != 0 and "units.a.fmu" in out + err
    assert "it cannot save its state (canGetAndSetFMUState is false) but takes part in the block" in out + err
    code, out, err = cli(["validate", _scenario(tmp_path, fmu, "explicit")], capsys)
    assert code == 0, out + err
