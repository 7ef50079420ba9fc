"""A native sweep point whose motion passes a damper's contact limit is flagged, not silently mixed:
the compiled loop clamps the surrogate there (the damper FMUs would refuse the step), so each point
stores its journals' largest eccentricity and the samples beyond the limit, the sweep's summary counts
such points, and the command line warns (docs/reliability.md, "Sweeps")."""

from __future__ import annotations

import json

import pytest
from faultkit import QUICKSTART, cli
from gearcosim.study import read_point

ANALYSIS = {
    "transient_periods": 20,
    "max_transient_periods": 20,
    "record_periods": 100,
    "lyapunov_periods": 0,
    "steps_per_period": 32,
    "record_every": 1,
    "settle_block": 8,
    "orbit_periods": 2,
}


@pytest.mark.slow
def test_points_beyond_the_contact_limit_are_counted_and_said(tmp_path, capsys):
    lines = ["", "[sweep]", 'parameter = "gear.speed_rpm"', "values = [3000.0, 9000.0]"]
    lines.append('directions = ["up"]')
    lines += ["[sweep.analysis]", *(f"{k} = {json.dumps(v)}" for k, v in ANALYSIS.items())]
    text = QUICKSTART.read_text().replace("[units.gear.parameters]", "[units.gear.parameters]\ne_p = 0.05")
    scenario = tmp_path / "contact_sweep.toml"
    scenario.write_text(text + "\n".join(lines) + "\n")
    code, _, err = cli(["run", scenario, "--out", tmp_path / "sweep", "--no-progress"], capsys)
    assert code == 0, err
    rows = {}
    for p in sorted((tmp_path / "sweep" / "points").rglob("*.npz")):
        s = read_point(p)["scalars"]
        rows[s["value"]] = s
    low, high = rows[3000.0], rows[9000.0]
    assert low["contact_samples"] == low["contact_samples_transient"] == 0 and 0 < low["eps_max_p"] < 0.9
    # at 9000 rpm the start passes the limit (as the native run of the same case does after 25 steps),
    # then the motion settles inside it (eps 0.77)
    assert high["contact_samples_transient"] > 0 and high["contact_samples"] == 0
    assert 0.5 < high["eps_max_p"] < 0.9
    summary = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert summary["contact"]["points"] == 1 and summary["contact"]["in_record"] == 0
    assert "9000" in summary["contact"]["first"][0]
    assert "1 of 2 points reached a damper's contact limit (0 in the recorded motion" in err
    header = (tmp_path / "sweep" / "index.csv").read_text().splitlines()[0]
    assert "contact_samples" in header and "eps_max_p" in header
