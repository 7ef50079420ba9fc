"""Scenarios with typed variables and input tables: what is accepted, and every refusal, which names the
file, the key, the variable's type or causality, and what is allowed."""

from __future__ import annotations

from pathlib import Path

import pytest
from gearcosim.cli import main as cli_main
from gearcosim.scenario import ScenarioError, load_scenario

ONE = """
[scenario]
name = "t"
backend = "fmu"

[time]
stop = 2.0
step = 0.25

[units.t]
fmu = "{fmu}"
[units.t.parameters]
n0 = 10
[units.t.inputs]
u = 1.0
k = 2
b = true
s = "q"
"""

TWO = """
[scenario]
name = "t2"
backend = "fmu"

[time]
stop = 1.0
step = 0.25

[units.a]
fmu = "{fmu}"
[units.a.inputs]
u = 0.0
k = 0
b = false
s = ""

[units.b]
fmu = "{fmu}"
[units.b.inputs]
b = false
s = ""

[coupling]
connections = [{conns}]
"""


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def refused(path: Path, overrides=()) -> dict[str, str]:
    with pytest.raises(ScenarioError) as err:
        load_scenario(path, overrides)
    assert str(path) in str(err.value)
    return dict(err.value.issues)


def test_parameters_and_inputs_of_every_type_are_set(types_fmu, tmp_path):
    p = write(tmp_path, ONE.format(fmu=types_fmu))
    s = load_scenario(p, ["t.gain=0.5", "t.direction=2", "t.enabled=false", "t.label='lab'"])
    assert s.units["t"].fmi_parameters == {
        "n0": 10,
        "gain": 0.5,
        "direction": 2,
        "enabled": False,
        "label": "lab",
    }
    assert s.fixed_inputs() == {"t.u": 1.0, "t.k": 2, "t.b": True, "t.s": "q"}
    # the default outputs are every output, of every type
    assert s.outputs == [f"t.{v}" for v in ("y", "counter", "ksum", "direction_out", "even", "both", "text")]


def test_parameter_values_of_the_wrong_type_name_the_type(types_fmu, tmp_path):
    p = write(tmp_path, ONE.format(fmu=types_fmu))
    issues = refused(p, ["t.n0=2.5", "t.enabled=1", "t.label=3", "t.direction=3", "t.gain='x'"])
    key = "units.t.parameters."
    assert issues[key + "n0"] == "expected an integer, got float 2.5 ('n0' is an Integer parameter)"
    assert issues[key + "enabled"] == "expected true or false, got int 1 ('enabled' is a Boolean parameter)"
    assert issues[key + "label"] == "expected a string, got int 3 ('label' is a String parameter)"
    assert issues[key + "direction"] == "3 is not an item of the enumeration 'direction' (1 = up, 2 = down)"
    assert issues[key + "gain"] == "expected a number, got str 'x' ('gain' is a Real parameter)"
    issues = refused(p, ["t.n0=5000", "t.direction=true"])
    assert issues[key + "n0"] == "5000 out of range [-1000.0, 1000.0] declared by the FMU"
    assert "('direction' is an Enumeration (an Integer) parameter)" in issues[key + "direction"]
    issues = refused(p, ["t.n0=3000000000"])
    assert "an FMI Integer has 32 bits" in issues[key + "n0"]


def test_a_variable_of_another_causality_says_what_it_is(types_fmu, tmp_path):
    p = write(tmp_path, ONE.format(fmu=types_fmu))
    issues = refused(p, ["t.counter=3", "t.k=1", "t.n0_mm=1"])
    key = "units.t.parameters."
    assert issues[key + "counter"].startswith("'counter' of unit 't' is an Integer output, not a parameter")
    assert issues[key + "k"].startswith("'k' of unit 't' is an Integer input, not a parameter")
    assert "(parameters of 't': gain, n0, direction, enabled, label)" in issues[key + "k"]
    assert issues[key + "n0_mm"] == "the suffix '_mm' converts Reals to SI; 'n0' is Integer: write 'n0'"


def test_constant_inputs_are_typed(types_fmu, tmp_path):
    p = write(tmp_path, ONE.format(fmu=types_fmu))
    base = "units.t.inputs."
    issues = refused(
        p, [f"{base}k=1.5", f"{base}b='yes'", f"{base}s=1", f"{base}counter=1", f"{base}gain=2.0"]
    )
    assert issues[base + "k"] == "expected an integer, got float 1.5 ('k' is an Integer input)"
    assert issues[base + "b"] == "expected true or false, got str 'yes' ('b' is a Boolean input)"
    assert issues[base + "s"] == "expected a string, got int 1 ('s' is a String input)"
    assert issues[base + "counter"].startswith("'counter' of unit 't' is an Integer output, not an input")
    assert issues[base + "gain"] == (
        "'gain' of unit 't' is a Real parameter, not an input (inputs of 't': u, k, b, s)"
    )


@pytest.mark.parametrize(
    ("conn", "reason"),
    [
        ("a.y -> b.k", "'y' is Real, 'k' is Integer"),
        ("a.even -> b.k", "'even' is Boolean, 'k' is Integer"),
        ("a.counter -> b.b", "'counter' is Integer, 'b' is Boolean"),
        ("a.text -> b.u", "'text' is String, 'u' is Real"),
        ("a.direction_out -> b.b", "'direction_out' is Enumeration (an Integer), 'b' is Boolean"),
    ],
)
def test_connections_between_types_are_refused_with_both_types(types_fmu, tmp_path, conn, reason):
    issues = refused(write(tmp_path, TWO.format(fmu=types_fmu, conns=f'"{conn}"')))
    text = issues["coupling.connections[0]"]
    assert reason in text and "the one widening is Integer -> Real" in text


def test_an_enumeration_feeds_an_integer_and_an_integer_widens_to_a_real(types_fmu, tmp_path):
    conns = '"a.direction_out -> b.k", "a.ksum -> b.u"'
    s = load_scenario(write(tmp_path, TWO.format(fmu=types_fmu, conns=conns)))
    assert [c.target for c in s.connections] == ["b.k", "b.u"]


def test_connection_causality_messages_name_the_type(types_fmu, tmp_path):
    conns = '"a.k -> b.k", "a.ksum -> b.counter", "a.ksum -> b.u"'
    issues = refused(write(tmp_path, TWO.format(fmu=types_fmu, conns=conns)))
    assert "'k' of unit 'a' is an Integer input, not an output" in issues["coupling.connections[0]"]
    assert "'counter' of unit 'b' is an Integer output, not an input" in issues["coupling.connections[1]"]


def test_outputs_of_any_type_are_recorded_and_unknown_ones_refused(types_fmu, tmp_path):
    p = write(
        tmp_path, ONE.format(fmu=types_fmu) + '\n[outputs]\nvariables = ["t.counter", "t.even", "t.text"]\n'
    )
    assert load_scenario(p).outputs == ["t.counter", "t.even", "t.text"]
    p = write(tmp_path, ONE.format(fmu=types_fmu) + '\n[outputs]\nvariables = ["t.countr"]\n')
    assert "did you mean 'counter'" in refused(p)["outputs.variables[0]"]


# -- input tables ------------------------------------------------------------------------------------
TABLE = """time,u,k,b,s
0,1,3,false,alpha
1,2,4,true,"beta, gamma"
2,0,5,1,delta
"""


def with_table(fmu: Path, table: str = "in.csv", extra: str = "", inputs: str = "") -> str:
    text = ONE.format(fmu=fmu).replace('u = 1.0\nk = 2\nb = true\ns = "q"\n', inputs)
    return text + f'\n[units.t.input_table]\nfile = "{table}"\n{extra}'


def test_an_input_table_feeds_every_type(types_fmu, tmp_path):
    (tmp_path / "in.csv").write_text(TABLE)
    s = load_scenario(write(tmp_path, with_table(types_fmu, extra='interpolation = "hold"\n')))
    table = s.input_tables()["t"]
    assert table.names == ("u", "k", "b", "s") and table.interpolation == "hold"
    assert table.values_at(1.5) == [2.0, 4, True, "beta, gamma"]  # held
    s = load_scenario(write(tmp_path, with_table(types_fmu)))
    assert s.input_tables()["t"].values_at(1.5) == [1.0, 4, True, "beta, gamma"]  # u linear


@pytest.mark.parametrize(
    ("table", "where", "reason"),
    [
        ("tme,u\n0,1\n2,1\n", "line 1", "the first column must be 'time' (s), found 'tme'"),
        ("time,uu\n0,1\n2,1\n", "line 1, column 'uu'", "unit 't' has no variable 'uu'; did you mean 'u'?"),
        ("time,y\n0,1\n2,1\n", "line 1, column 'y'", "'y' of unit 't' is a Real output, not an input"),
        (
            "time,gain\n0,1\n2,1\n",
            "line 1, column 'gain'",
            "'gain' of unit 't' is a Real parameter, not an input",
        ),
        ("time,u,u\n0,1,1\n2,1,1\n", "line 1", "column 'u' appears twice"),
        ("time,u\n0,1\n2\n", "line 3", "1 fields, the header has 2"),
        ("time,u\n0,1\nsoon,1\n", "line 3", "time 'soon' is not a finite number (s)"),
        ("time,u\n0,1\n2,1\n1,1\n", "line 4", "time 1.0 s is before the previous row's 2.0 s"),
        ("time,k\n0,1\n2,2.5\n", "line 3, column 'k'", "'2.5' is not an integer, for an Integer input"),
        ("time,b\n0,yes\n2,true\n", "line 2, column 'b'", "'yes' is not a Boolean (true/false or 1/0)"),
        ("time,u\n0,x\n2,1\n", "line 2, column 'u'", "'x' is not a number, for a Real input"),
        ("time,u\n0,nan\n2,1\n", "line 2, column 'u'", "nan is not finite"),
        ("time,k\n0,1\n2,3000000000\n", "line 3, column 'k'", "an FMI Integer has 32 bits"),
        ("time,u\n", "", "needs a header row (time, then one input per column) and at least one row"),
    ],
)
def test_input_table_file_problems_name_line_column_and_type(types_fmu, tmp_path, table, where, reason):
    (tmp_path / "in.csv").write_text(table)
    inputs = "".join(f"{n} = {v}\n" for n, v in (("u", 1.0), ("k", 2), ("b", "true"), ("s", '"q"')))
    columns = table.splitlines()[0].split(",")[1:]
    inputs = "".join(line for line in inputs.splitlines(keepends=True) if line.split(" = ")[0] not in columns)
    issues = refused(write(tmp_path, with_table(types_fmu, inputs=inputs)))
    text = issues["units.t.input_table.file"]
    assert f"{tmp_path / 'in.csv'}{' ' + where if where else ''}: " in text and reason in text, text


def test_input_table_keys_span_and_double_inputs(types_fmu, tmp_path):
    (tmp_path / "in.csv").write_text(TABLE)
    issues = refused(write(tmp_path, with_table(types_fmu, extra='interpolation = "cubic"\nfle = 1\n')))
    assert issues["units.t.input_table.interpolation"].startswith("'cubic' is not one of linear, hold")
    assert "unknown key 'fle'; did you mean 'file'?" in issues["units.t.input_table.fle"]
    issues = refused(write(tmp_path, with_table(types_fmu, table="nowhere.csv")))
    assert issues["units.t.input_table.file"].startswith(f"file not found: {tmp_path / 'nowhere.csv'}")
    text = ONE.format(fmu=types_fmu).replace('u = 1.0\nk = 2\nb = true\ns = "q"\n', "")
    issues = refused(write(tmp_path, text + '\n[units.t.input_table]\ninterpolation = "hold"\n'))
    assert issues["units.t.input_table.file"].startswith("missing: a CSV file")
    # the table must cover the run
    issues = refused(write(tmp_path, with_table(types_fmu)), ["time.stop=3.0"])
    assert "covers 0.0 .. 2.0 s, the run 0.0 .. 3.0 s" in issues["units.t.input_table.file"]
    issues = refused(write(tmp_path, with_table(types_fmu)), ["time.start=-0.5"])
    assert "the table must cover the whole run" in issues["units.t.input_table.file"]
    # an input given twice: by the table and as a constant
    issues = refused(write(tmp_path, with_table(types_fmu, inputs="k = 2\n")))
    assert (
        issues["units.t.inputs.k"]
        == "input 't.k' is given by [units.t.inputs] and [units.t.input_table]; give it once"
    )


def test_native_backend_refuses_input_tables(tmp_path):
    (tmp_path / "in.csv").write_text("time,Fpx\n0,0\n1,0\n")
    repo = Path(__file__).resolve().parents[2]
    text = (repo / "scenarios" / "quickstart.toml").read_text()
    text = text.replace('"damper_p.Fx -> gear.Fpx", ', "").replace('"damper_p.Fx -> gear.Fpx",', "")
    text += '\n[units.gear.input_table]\nfile = "in.csv"\n'
    p = write(tmp_path, text)
    issues = refused(p, ["scenario.backend='native'", "time.n_mesh_periods=1"])
    assert "input tables are fed by the master" in issues["units.gear.input_table"]


def test_gearcosim_validate_lists_typed_problems_without_a_traceback(types_fmu, tmp_path, capsys):
    p = write(tmp_path, ONE.format(fmu=types_fmu).replace("n0 = 10", "n0 = 2.5\ncounter = 1"))
    assert cli_main(["validate", str(p)]) != 0
    err = capsys.readouterr().err
    assert (
        f"{p}: units.t.parameters.n0: expected an integer, got float 2.5 ('n0' is an Integer parameter)"
        in err
    )
    assert f"{p}: units.t.parameters.counter: 'counter' of unit 't' is an Integer output" in err
    assert "Traceback" not in err
