"""The units' log messages reach the user (terminal and manifest), once each with a count, from the
chosen ``--log-level``, on every backend (tests/support/c_fmus/gcs_strict_stop.c logs on request)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from gearcosim.cli import main
from gearcosim.cosim.fmu_unit import FmuUnit
from gearcosim.cosim.interface import UnitError
from strict_stop_fmu import build_strict_stop_fmu


@pytest.fixture(scope="module")
def strict_fmu(tmp_path_factory) -> Path:
    return build_strict_stop_fmu(tmp_path_factory.mktemp("cfmu"))


def _scenario(tmp_path: Path, fmu: Path, log_each_step: int, stop: float = 0.01, step: float = 0.001) -> Path:
    path = tmp_path / "strict.toml"
    path.write_text(
        f"""[scenario]
name = "strict"
backend = "fmu"
[time]
stop = {stop!r}
step = {step!r}
[master]
mode = "explicit"
[units.u]
fmu = "{fmu}"
[units.u.parameters]
log_each_step = {log_each_step}
[outputs]
variables = ["u.y"]
figures = false
transient_fraction = 0.0
"""
    )
    return path


def _run(tmp_path: Path, scenario: Path, capsys, *extra: str) -> tuple[int, str, dict]:
    out = tmp_path / "run"
    code = main(["run", str(scenario), "--out", str(out), "--no-progress", "--overwrite", *extra])
    err = capsys.readouterr().err
    return code, err, json.loads((out / "manifest.json").read_text())


@pytest.mark.fmu
def test_a_step_past_the_stop_time_is_refused_with_the_units_message(strict_fmu):
    unit = FmuUnit("u", strict_fmu)
    try:
        unit.initialize(0.0, 0.01, {})
        with pytest.raises(UnitError, match=r"unit 'u': doStep\(t=0.009 s.*past the stop time 0.01"):
            unit.do_step(0.009, 0.002)
    finally:
        unit.terminate()
    (m,) = unit.log.messages()
    assert (m.status, m.category, m.time) == ("error", "logStatusError", 0.009)  # the step's start


@pytest.mark.fmu
def test_a_warning_every_step_is_one_line_with_a_count_on_the_terminal_and_in_the_manifest(
    tmp_path, capsys, strict_fmu
):
    code, err, m = _run(tmp_path, _scenario(tmp_path, strict_fmu, 1), capsys)
    assert code == 0 and m["status"] == "complete", err
    assert m["completed"]["t_reached"] == 0.01
    lines = [line for line in err.splitlines() if "the same text every step" in line]
    assert lines == ["gearcosim run: u [warning, t = 0 s] the same text every step (x 10)"]
    assert "u [warning, logStatusWarning, t = 0 .. 0.009 s] the same text every step (x 10)" in m["notes"]
    (entry,) = m["unit_messages"]["messages"]
    assert entry["count"] == 10 and entry["status"] == "warning" and entry["unit"] == "u"
    assert entry["time"] == 0.0 and entry["last_time"] == pytest.approx(0.009)


@pytest.mark.fmu
def test_the_log_level_chooses_the_messages(tmp_path, capsys, strict_fmu):
    scenario = _scenario(tmp_path, strict_fmu, 2)  # fmi2OK, category logEvents: info
    code, err, m = _run(tmp_path, scenario, capsys)
    assert code == 0 and "the same text" not in err and m["unit_messages"]["messages"] == []
    code, err, m = _run(tmp_path, scenario, capsys, "--log-level", "info")
    assert code == 0 and "gearcosim run: u [ok, t = 0 s] the same text every step (x 10)" in err
    assert m["unit_messages"]["log_level"] == "info"
    code, err, m = _run(tmp_path, _scenario(tmp_path, strict_fmu, 1), capsys, "--log-level", "error")
    assert code == 0 and "the same text" not in err and not m["notes"]


@pytest.mark.fmu
def test_a_new_text_every_step_is_bounded(tmp_path, capsys, strict_fmu):
    code, err, m = _run(tmp_path, _scenario(tmp_path, strict_fmu, 3, stop=0.3, step=0.001), capsys)
    assert code == 0, err
    assert len(m["unit_messages"]["messages"]) == 200
    assert "u: 100 more messages of other texts were counted, not kept (the first 200 distinct" in err


def test_an_unknown_log_level_is_refused_before_anything_runs(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", str(tmp_path / "x.toml"), "--log-level", "loud"])
    assert exc.value.code == 2
    assert "--log-level: invalid choice: 'loud'" in capsys.readouterr().err


QUICKSTART = Path(__file__).resolve().parents[2] / "scenarios" / "quickstart.toml"


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["fmu", "inprocess", "native"])
def test_the_quickstart_at_8_us_steps_shows_the_gears_substep_warning(tmp_path, capsys, backend):
    """Issue 26's case: 8 us steps of 4 sub-steps (2 us, over the recommended 1.99 us at 5000 rpm):
    the gear's warning on the terminal, once, and in the manifest, on every backend."""
    sets = ["time.step=8e-6", "time.n_mesh_periods=2"]
    args = [a for s in sets for a in ("--set", s)]
    code, err, m = _run(tmp_path, QUICKSTART, capsys, "--backend", backend, "--no-figures", *args)
    assert code == 0 and m["status"] == "complete", err
    text = (
        "RK4 sub-step h/n_substeps = 2e-06 s exceeds the recommended 1.99e-06 s (1/128 mesh period, "
        "1/20 fastest mode period); raise n_substeps to at least 5 for accurate results"
    )
    assert f"gearcosim run: gear [warning, t = 0 s] {text}" in err.splitlines()
    assert f"gear [warning, logStatusWarning, t = 0 s] {text}" in m["notes"]
    (entry,) = m["unit_messages"]["messages"]
    assert entry == {
        "unit": "gear",
        "time": 0.0,
        "last_time": 0.0,
        "status": "warning",
        "category": "logStatusWarning",
        "message": f"gear: {text}",
        "count": 1,
    }


def test_the_quickstarts_own_step_is_within_the_recommended_substep():
    from gearcosim.builtin import load_slave_class
    from gearcosim.cosim.inprocess_unit import InProcessUnit

    unit = InProcessUnit("gear", load_slave_class("gear_8dof"))
    unit.initialize(0.0, None, {"speed_rpm": 5000.0, "T_p": 500.0, "n_substeps": 4})
    pair = unit.slave.kernel()
    assert pair.substep_advice(pair.mesh_period / 32, 4) is None
    assert "raise n_substeps to at least 5" in str(pair.substep_advice(8e-6, 4))
    unit.terminate()


@pytest.mark.slow
def test_validate_prints_what_the_units_log_in_their_dry_initialisation(capsys):
    """A damper without a surrogate for its settings under backend = "auto" warns that it runs the full
    model: ``validate`` shows it from the default level, not at ``--log-level error``."""
    args = ["validate", str(QUICKSTART), "--backend", "inprocess"]
    args += ["--set", "damper_p.backend=auto", "--set", "damper_p.h_boss_mm=0.17"]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "gearcosim validate: damper_p [warning, t = 0 s] no surrogate for these settings" in err
    assert main([*args, "--log-level", "error"]) == 0
    assert "no surrogate for these settings" not in capsys.readouterr().err
