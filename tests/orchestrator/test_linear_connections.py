"""``[coupling.linear]``: a connection's linear transformation (input = factor * output + offset) is
applied by the master, refused where it cannot apply, and written to SSP as ssc:LinearTransformation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gearcosim.export import export_ssp
from gearcosim.run import run_scenario
from gearcosim.scenario import ScenarioError, load_scenario, scenario_summary
from gearcosim.ssp import load_ssp

PAIR = """
[scenario]
name = "pair"

[time]
stop = 2.0
step = 0.25

[units.a]
fmu = "{fmu}"
[units.a.inputs]
u = 1.0
k = 0
b = false
s = ""

[units.b]
fmu = "{fmu}"
[units.b.inputs]
k = 0
b = false
s = ""
{b_u}
[coupling]
connections = [{conns}]
{linear}
"""


def _scenario(tmp: Path, fmu: Path, name: str, linear: str = "", conns: str = '"a.y -> b.u"', b_u: str = ""):
    path = tmp / f"{name}.toml"
    path.write_text(PAIR.format(fmu=fmu, conns=conns, linear=linear, b_u=b_u))
    return path


def _b_y(tmp: Path, path: Path) -> np.ndarray:
    r = run_scenario(load_scenario(path), tmp / path.stem, progress=False, figures=False)
    assert r.status == "complete"
    return r.arrays["values"][:, r.names.index("b.y")]


@pytest.mark.fmu
def test_the_master_applies_factor_and_offset(types_fmu, tmp_path):
    plain = _b_y(tmp_path, _scenario(tmp_path, types_fmu, "plain"))
    doubled = _b_y(
        tmp_path, _scenario(tmp_path, types_fmu, "doubled", '[coupling.linear]\n"b.u" = { factor = 2.0 }')
    )
    assert np.any(plain != 0) and np.array_equal(doubled, 2 * plain)  # b.y integrates u: twice the input
    # factor 0, offset c: the constant input c, bit for bit
    linear = '[coupling.linear]\n"b.u" = { factor = 0, offset = 1.5 }'
    held = _b_y(tmp_path, _scenario(tmp_path, types_fmu, "held", linear))
    const = _b_y(tmp_path, _scenario(tmp_path, types_fmu, "const", conns="", b_u="u = 1.5"))
    assert np.array_equal(held, const)
    # and the SSP export carries it, for the import to bring it back
    path = _scenario(tmp_path, types_fmu, "lin", '[coupling.linear]\n"b.u" = { factor = 2.0, offset = -1.0 }')
    back = load_ssp(export_ssp(load_scenario(path), tmp_path / "lin.ssp"))
    (c,) = back.connections
    assert (c.source, c.target, c.factor, c.offset) == ("a.y", "b.u", 2.0, -1.0)
    assert "(1 with a linear transformation)" in scenario_summary(back)  # gearcosim validate


@pytest.mark.fmu
def test_a_transformation_is_refused_where_it_cannot_apply(types_fmu, tmp_path):
    linear = (
        "[coupling.linear]\n"
        '"b.u" = { factor = 2.0, scale = 3 }\n'
        '"b.k" = { factor = 2.0 }\n'
        '"a.u" = { offset = 1.0 }\n'
        '"b.b" = { offset = "x" }\n'
    )
    path = _scenario(
        tmp_path, types_fmu, "bad", linear, conns='"a.y -> b.u", "a.ksum -> b.k", "a.even -> b.b"'
    )
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    issues = dict(err.value.issues)
    assert issues['coupling.linear."b.u"'] == "unknown key 'scale' (allowed: factor, offset)"
    assert (
        issues['coupling.linear."b.k"']
        == "'b.k' is an Integer input: only Real inputs take a linear transformation"
    )
    assert issues['coupling.linear."a.u"'].startswith(
        "no connection feeds 'a.u' (connected inputs: b.u, b.k, b.b)"
    )
    assert issues['coupling.linear."b.b".offset'] == "expected a finite number, got 'x'"


def test_the_native_backend_refuses_a_transformation(tmp_path):
    quick = Path(__file__).resolve().parents[2] / "scenarios" / "quickstart.toml"
    path = tmp_path / "q.toml"
    path.write_text(quick.read_text() + '\n[coupling.linear]\n"damper_p.x" = { factor = 2.0 }\n')
    with pytest.raises(ScenarioError) as err:
        load_scenario(path, backend="native", check_units=False)
    assert dict(err.value.issues)["coupling.linear"].startswith(
        "the native backend has no connections to transform"
    )
