"""Every FMI 2.0 type through `gearcosim run`: the GcsTypes C FMU against its reference files.

GcsTypes (``fmu_sources/gcs_types/gcs_types.c``, built here with gcc against fmpy's FMI 2.0 headers)
has a parameter, an input and outputs of every type: Real, Integer, Enumeration, Boolean, String.
Its reference files (``types_data/``) hold the closed forms of ``types_testkit.py``:

- ``GcsTypes_ref.csv``: one unit, parameters of every type, all four inputs from
  ``GcsTypes_in.csv`` (linear Real, held Integer/Boolean/String, a jump at t = 1 s), FMI semantics;
  fmpy's ``simulate_fmu`` (another host) gives the same numbers;
- ``GcsTypes_pair_ref.csv``: two units, an Integer output into an Integer input, Boolean, String, an
  Integer widened into a Real, and an Integer and a Real fed back to the leader.

Both are compared as the FMI cross-check compares results (fmpy's ``validate_result``: no sample
outside the tube) and, since the runs are deterministic, cell by cell as text.
"""

from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest
import xarray as xr
from fmpy.util import validate_result
from fmpy.validation import validate_fmu
from gearcosim.cli import main as cli_main
from gearcosim.cosim import Connection, FmuUnit, InProcessUnit, Master, MasterSettings, NonConvergenceError
from orch_toys import load_slave_class
from types_testkit import (
    DATA,
    columns,
    fmpy_inputs_at,
    numeric,
    pair_reference,
    read_typed_csv,
    single_reference,
    structured,
    write_reference,
)

SINGLE = """
[scenario]
name = "gcs_types"
backend = "fmu"

[time]
stop = 2.0
step = 0.25

[units.t]
fmu = "{fmu}"
[units.t.parameters]
gain = 0.5
n0 = 10
direction = 2
enabled = true
label = "run"
[units.t.input_table]
file = "{table}"
interpolation = "linear"

[outputs]
variables = ["t.y", "t.counter", "t.ksum", "t.direction_out", "t.even", "t.both", "t.text"]
"""

PAIR = """
[scenario]
name = "gcs_types_pair"
backend = "fmu"

[time]
stop = 2.0
step = 0.25

[master]
relaxation = "constant"   # substitution: every value of this pair is a short binary fraction, exact
omega0 = 1.0

[units.a]
fmu = "{fmu}"
[units.a.parameters]
n0 = 1
label = "A"
[units.a.inputs]
b = true
s = "x"

[units.b]
fmu = "{fmu}"
[units.b.parameters]
gain = 0.25
n0 = 100
label = "B"

[coupling]
connections = [
  "a.counter -> b.k", "a.even -> b.b", "a.text -> b.s", "a.ksum -> b.u",
  "b.ksum -> a.k", "b.y -> a.u",
]

[outputs]
variables = ["a.y", "a.counter", "a.ksum", "a.even", "a.text",
             "b.y", "b.counter", "b.ksum", "b.both", "b.text", "b.direction_out"]
"""


def run_cli(tmp_path: Path, text: str, name: str) -> Path:
    scenario = tmp_path / f"{name}.toml"
    scenario.write_text(text)
    out = tmp_path / name
    assert cli_main(["run", str(scenario), "--out", str(out), "--no-progress"]) == 0
    return out


def assert_matches_reference(result_csv: Path, ref_csv: Path, prefix: str = "") -> None:
    """As the FMI cross-check: fmpy's tube test finds no sample outside (the numbers and Booleans: the
    cross-check compares no texts); and every cell is equal."""
    res, ref = columns(result_csv, prefix), columns(ref_csv)
    assert list(res) == list(ref)
    names = [n for n in ref if n != "time" and not is_text(ref[n])]
    assert validate_result(structured(res, names), structured(ref, names)) == 0
    for n in ref:
        assert res[n] == ref[n], n


def is_text(column: list[str]) -> bool:
    try:
        numeric(column)
    except ValueError:
        return True
    return False


def test_the_fmu_is_valid_fmi_2_0(types_fmu):
    assert validate_fmu(str(types_fmu)) == []
    md = fmpy.read_model_description(str(types_fmu), validate=True)
    assert {v.type for v in md.modelVariables} == {"Real", "Integer", "Enumeration", "Boolean", "String"}


def test_reference_files_are_the_closed_forms(tmp_path):
    write_reference(single_reference(fmpy_inputs_at(DATA / "GcsTypes_in.csv")), tmp_path / "single.csv")
    write_reference(pair_reference(), tmp_path / "pair.csv")
    assert (tmp_path / "single.csv").read_text() == (DATA / "GcsTypes_ref.csv").read_text()
    assert (tmp_path / "pair.csv").read_text() == (DATA / "GcsTypes_pair_ref.csv").read_text()


def test_one_unit_with_every_type_matches_its_reference(types_fmu, tmp_path):
    out = run_cli(tmp_path, SINGLE.format(fmu=types_fmu, table=DATA / "GcsTypes_in.csv"), "single")
    assert_matches_reference(out / "timeseries.csv", DATA / "GcsTypes_ref.csv", prefix="t.")
    with xr.open_dataset(out / "timeseries.nc", engine="h5netcdf") as ds:
        dtypes = {v: ds[v].dtype for v in ds.data_vars if "time" in ds[v].dims}
        assert ds["t.text"].values[-1] == "run/beta, gamma"
    assert dtypes["t.y"] == np.float64 and dtypes["t.counter"] == np.int32
    assert dtypes["t.direction_out"] == np.int32 and dtypes["t.even"] == np.bool_
    assert dtypes["t.text"].kind in "UO"


def test_fmpy_simulate_fmu_gives_the_reference_too(types_fmu):
    """Another host (fmpy) with the same start values and inputs: the same results. fmpy's Input
    cannot set String inputs, so ``s`` stays at its start value and ``text`` is left out."""
    _, rows = read_typed_csv(DATA / "GcsTypes_in.csv")
    signals = np.array(
        [(float(r[0]), float(r[1]), int(r[2]), r[3].strip().lower() in ("true", "1")) for r in rows],
        dtype=[("time", np.float64), ("u", np.float64), ("k", np.int32), ("b", np.bool_)],
    )
    outputs = ["y", "counter", "ksum", "direction_out", "even", "both"]
    res = fmpy.simulate_fmu(
        str(types_fmu),
        start_time=0.0,
        stop_time=2.0,
        output_interval=0.25,
        start_values={"gain": 0.5, "n0": 10, "direction": 2, "enabled": True, "label": "run"},
        input=signals,
        output=outputs,
        fmi_type="CoSimulation",
    )
    ref = columns(DATA / "GcsTypes_ref.csv")
    assert validate_result(res, structured(ref, outputs)) == 0
    np.testing.assert_array_equal(res["time"], [float(t) for t in ref["time"]])
    np.testing.assert_array_equal(res["y"], [float(v) for v in ref["y"]])  # bit for bit
    for n in outputs[1:]:
        want = [v == "true" for v in ref[n]] if ref[n][0] in ("true", "false") else [int(v) for v in ref[n]]
        assert list(res[n]) == want, n


def test_two_units_connect_every_type_and_match_their_reference(types_fmu, tmp_path):
    out = run_cli(tmp_path, PAIR.format(fmu=types_fmu), "pair")
    assert_matches_reference(out / "timeseries.csv", DATA / "GcsTypes_pair_ref.csv")
    conv = np.loadtxt(out / "convergence.csv", delimiter=",", skiprows=1)
    # pass 1: a.k is last step's b.ksum; pass 2: the new one, a.ksum changes; pass 3: nothing changes
    assert set(conv[:, 1]) == {3} and set(conv[:, 4]) == {1}


def test_inprocess_and_fmu_typed_channels_agree(types_fmu, toy_fmus):
    """A pythonfmu follower with every pythonfmu type, in-process and as an FMU, fed by GcsTypes."""
    conns = [
        Connection("a.y", "c.u"),
        Connection("a.counter", "c.k"),
        Connection("a.even", "c.b"),
        Connection("a.text", "c.s"),
    ]
    record = ["c.y", "c.k1", "c.nb", "c.s1", "a.direction_out"]
    runs = []
    for follower in (
        InProcessUnit("c", load_slave_class("GcsToyTypes"), memoryless=True),
        FmuUnit("c", toy_fmus["GcsToyTypes"], memoryless=True),
    ):
        a = FmuUnit("a", types_fmu)
        m = Master([a, follower], conns, MasterSettings(mode="explicit"), {"a.u": 2.0, "a.s": "q"}, record)
        m.initialize(0.0, 1.0, {"a": {"n0": 4, "label": "L"}})
        runs.append(m.run(1.0, 0.25).as_arrays())
        m.terminate()
    inp, fmu = runs
    np.testing.assert_array_equal(inp["values"], fmu["values"])
    assert (inp["text"] == fmu["text"]).all() and list(inp["types"]) == [
        "Real",
        "Integer",
        "Boolean",
        "String",
        "Integer",
    ]
    # a after n steps: counter 4 + n, y = 2 n h; c holds the outputs of the inputs of its last step
    np.testing.assert_array_equal(inp["values"][1:, 1], [4 + n + 1 for n in range(1, 5)])
    np.testing.assert_array_equal(inp["values"][1:, 0], [2.0 * 2.0 * 0.25 * n for n in range(1, 5)])
    assert list(inp["text"][1:, 3]) == ["L/q!"] * 4 and np.isnan(inp["values"][:, 3]).all()


def test_a_discrete_value_that_never_settles_is_reported_by_name(types_fmu):
    """b.ksum -> a.k and a.ksum -> b.k: every pass adds to a.k, the Integer loop has no fixed point."""
    conns = [Connection("a.ksum", "b.k"), Connection("b.ksum", "a.k"), Connection("a.y", "b.u")]
    fixed = {"a.u": 0.0, "a.b": False, "a.s": "", "b.b": False, "b.s": ""}

    def master(policy: str) -> Master:
        m = Master(
            [FmuUnit("a", types_fmu), FmuUnit("b", types_fmu)],
            conns,
            MasterSettings(max_iterations=5, on_nonconvergence=policy),
            fixed,
        )
        m.initialize(0.0, 1.0, {})
        return m

    m = master("error")
    with pytest.raises(NonConvergenceError, match=r"non-Real values still changed in the last pass: a\.k"):
        m.step(0.25)
    m.terminate()
    m = master("warn")
    with pytest.warns(RuntimeWarning, match="non-Real values still changing: a.k"):
        stats = m.step(0.25)
    assert not stats.converged and stats.iterations == 5
    m.terminate()


def test_the_master_refuses_connections_of_different_types(types_fmu):
    a, b = FmuUnit("a", types_fmu), FmuUnit("b", types_fmu)
    for src, dst, types in (
        ("a.y", "b.k", "Real, 'k' is Integer"),
        ("a.even", "b.u", "Boolean, 'u' is Real"),
        ("a.text", "b.k", "String, 'k' is Integer"),
    ):
        with pytest.raises(ValueError, match=types):
            Master([a, b], [Connection(src, dst)])
    # an Enumeration is an Integer; an Integer widens to a Real
    Master([a, b], [Connection("a.direction_out", "b.k"), Connection("a.counter", "b.u")])
