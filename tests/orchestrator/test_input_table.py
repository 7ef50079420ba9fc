"""Input tables: the values at communication points (FMI semantics, against fmpy's own ``Input``), and the
shipped example that drives the damper FMU with a prescribed orbit from a CSV file."""

from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.simulation import Input
from gearcosim.builtin import builtin_fmu_path
from gearcosim.cosim import FmuUnit, Variable
from gearcosim.run import run_scenario
from gearcosim.scenario import load_scenario, read_input_table

REPO = Path(__file__).resolve().parents[2]
ORBIT = REPO / "scenarios" / "damper_orbit.toml"
ORBIT_CSV = REPO / "scenarios" / "damper_orbit_in.csv"


def var(name: str, vtype: str, variability: str = "discrete") -> Variable:
    return Variable(name, 0, "input", variability, vtype)


VARS = {
    "u": var("u", "Real", "continuous"),
    "r": var("r", "Real", "discrete"),
    "k": var("k", "Integer"),
    "e": Variable("e", 0, "input", "discrete", "Enumeration", items=((1, "a"), (2, "b"))),
    "b": var("b", "Boolean"),
    "s": var("s", "String"),
}


def test_values_at_are_fmpys_at_every_time_and_jump(tmp_path):
    """Linear continuous Reals, held discrete Reals, Integers, Booleans, Strings; before and after
    jumps; before the first and after the last row: the values fmpy's ``Input`` would set."""
    rows = [
        (0.0, 1.0, 5.0, 1, 1, False, "a"),
        (0.3, 0.1, 6.0, 2, 2, True, "b"),
        (0.3, 7.0, 7.0, 3, 1, False, "c"),
        (0.3, -2.0, 8.0, 4, 2, True, "d"),
        (1.1, 4.0, 9.0, 5, 1, True, "e"),
        (2.0, 4.5, 1.5, -6, 2, False, "f,g"),
    ]
    lines = ["time,u,r,k,e,b,s"] + [
        ",".join([repr(t), repr(u), repr(r), str(k), str(e), "true" if b else "false", f'"{s}"'])
        for t, u, r, k, e, b, s in rows
    ]
    (tmp_path / "in.csv").write_text("\n".join(lines) + "\n")
    table, problems = read_input_table(tmp_path / "in.csv", "x", VARS)
    assert problems == [] and table.linear == (True, False, False, False, False, False)
    t = np.array([r[0] for r in rows])
    numbers = np.array([[r[j] for r in rows] for j in (1, 2, 3, 4, 5)], dtype=float)
    index = np.arange(len(rows), dtype=float)[None, :]
    times = [-0.5, 0.0, 0.1, np.nextafter(0.3, 0), 0.3, np.nextafter(0.3, 1), 0.7, 1.1, 1.5, 2.0, 3.0]
    for time in times:
        for after in (False, True):
            got = table.values_at(time, after)
            u = Input.interpolate(time, t.copy(), numbers[:1], discrete=False, after_event=after)[0][0]
            held = Input.interpolate(time, t.copy(), numbers[1:], discrete=True, after_event=after)[0]
            i = int(Input.interpolate(time, t.copy(), index, discrete=True, after_event=after)[0][0])
            want = [u, held[0], int(held[1]), int(held[2]), bool(held[3]), rows[i][6]]
            if not after and time == 0.3:  # before the jump: fmpy's discrete rule takes the row before
                assert got[0] == rows[1][1]
            assert got == want, (time, after)
    assert [type(v) for v in table.values_at(0.7)] == [float, float, int, int, bool, str]


def test_hold_holds_every_column(tmp_path):
    (tmp_path / "in.csv").write_text("time,u\n0,0\n1,10\n")
    table, _ = read_input_table(tmp_path / "in.csv", "x", VARS, interpolation="hold")
    assert table.values_at(0.5) == [0.0] and table.values_at(1.0) == [10.0]
    table, _ = read_input_table(tmp_path / "in.csv", "x", VARS)
    assert table.values_at(0.25) == [2.5]


@pytest.mark.fmu
def test_damper_driven_by_a_csv_orbit_gives_the_forces_of_its_states_set_one_by_one(tmp_path):
    """The shipped example: the damper FMU fed the orbit table through `gearcosim run` (FMU and in-process
    backends), fmpy's ``simulate_fmu`` fed the same table, and the FMU given each row by hand, one
    ``doStep`` per row: the same forces, bit for bit. FMI semantics: the row at t is set before the
    step from t, so the forces recorded at t + h are those of the row at t."""
    s = load_scenario(ORBIT)
    table = s.input_tables()["damper"]
    h, n = s.step, s.n_steps
    assert n == 400 and len(table.time) == n + 1 and np.allclose(table.time, h * np.arange(n + 1), rtol=0)
    out = run_scenario(s, tmp_path / "fmu", progress=False, figures=False)
    assert out.status == "complete"
    names, values = out.names, out.arrays["values"]
    F = values[:, [names.index("damper.Fx"), names.index("damper.Fy")]]
    inp = run_scenario(
        load_scenario(ORBIT, backend="inprocess"), tmp_path / "inp", progress=False, figures=False
    )
    np.testing.assert_array_equal(inp.arrays["values"], values)
    # one by one
    rows = np.column_stack([np.asarray(c, dtype=float) for c in table.columns])  # x, y, vx, vy
    unit = FmuUnit("d", builtin_fmu_path("ersfd_damper"), memoryless=True)
    ch_in, ch_out = unit.channel(["x", "y", "vx", "vy"]), unit.channel(["Fx", "Fy"])
    unit.initialize(0.0, s.stop, s.units["damper"].fmi_parameters, lambda u: u.set_real(ch_in, rows[0]))
    one = [unit.get_real(ch_out)]
    for k in range(n):
        unit.set_real(ch_in, rows[k])
        unit.do_step(k * h, h)
        one.append(unit.get_real(ch_out))
    unit.terminate()
    np.testing.assert_array_equal(F, np.array(one))
    # the recorded inputs are the row each step held: every recorded row pairs a state with its force
    np.testing.assert_array_equal(values[1:, names.index("damper.x")], rows[:-1, 0])
    # fmpy, another host, fed the same table
    signals = np.array(
        [tuple(r) for r in np.column_stack([table.time, rows])],
        dtype=[("time", float), ("x", float), ("y", float), ("vx", float), ("vy", float)],
    )
    res = fmpy.simulate_fmu(
        str(builtin_fmu_path("ersfd_damper")),
        stop_time=s.stop,
        output_interval=h,
        start_values={"h_boss": 2e-4, "ring": "kinematic", "film": "pi"},  # the scenario's
        input=signals,
        output=["Fx", "Fy"],
        fmi_type="CoSimulation",
    )
    np.testing.assert_array_equal(res["time"], out.arrays["t"])
    np.testing.assert_array_equal(np.column_stack([res["Fx"], res["Fy"]]), F)
    assert np.abs(F).max() > 1.0  # a real film force, not zeros
