"""SSP export details that other hosts depend on: the step as the decimal given (or whole nanoseconds,
with a note, where libcosim would truncate it), ``--step``, and one parameter set name for the whole
system (Ecos applies one named set to every component)."""

from __future__ import annotations

import math
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest
from gearcosim.cli import main
from gearcosim.export.ssp import NS, PARAMETER_SET, host_step
from gearcosim.ssp import load_ssp

QUICKSTART = Path(__file__).resolve().parents[2] / "scenarios" / "quickstart.toml"


@pytest.mark.parametrize("step", [8e-6, 1e-5, 2.5e-6, 1e-3, 0.1, 1.0])
def test_a_step_of_whole_nanoseconds_is_written_as_given(step):
    assert host_step(step) == (repr(step), None)


def test_a_step_from_steps_per_mesh_period_is_given_to_other_hosts_in_whole_nanoseconds():
    text, note = host_step(7.978723404255319e-06)  # the quickstart's 32 steps per mesh period
    assert text == "7.979000000000001e-06" and int(float(text) * 1e9) == 7979
    assert note is not None and "not a whole number of nanoseconds" in note and "--step" in note


def test_a_decimal_libcosim_would_read_one_nanosecond_short_is_nudged_up():
    assert int(1.57e-05 * 1e9) == 15699  # cosim::to_duration truncates
    text, note = host_step(1.57e-05)
    assert float(text) == math.nextafter(1.57e-05, 1.0) and int(float(text) * 1e9) == 15700
    assert note is not None and "15699 ns" in note


def test_every_whole_nanosecond_step_up_to_100_us_reaches_libcosim_whole():
    for k in range(1, 100_001):
        text, _ = host_step(k * 1e-9)
        assert int(float(text) * 1e9) == k, k


def test_a_step_under_a_nanosecond_is_kept_with_a_note():
    text, note = host_step(1e-10)
    assert text == "1e-10" and note is not None and "under a nanosecond" in note


def _ssd(path: Path) -> ET.Element:
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read("SystemStructure.ssd"))


@pytest.mark.fmu
@pytest.mark.slow
def test_export_step_writes_the_step_given_and_one_parameter_set_name(tmp_path, capsys):
    out = tmp_path / "q8.ssp"
    assert main(["export-ssp", str(QUICKSTART), "--step", "8e-6", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "whole number of nanoseconds" not in err  # nothing to say about 8 us
    root = _ssd(out)
    exp = root.find("ssd:DefaultExperiment", NS)
    alg = exp.find("ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    ours = exp.find("ssd:Annotations/ssc:Annotation/gcs:Experiment", NS)
    assert alg.get("baseStepSize") == ours.get("step") == "8e-06"
    names = {p.get("name") for p in root.iter(f"{{{NS['ssv']}}}ParameterSet")}
    assert names == {PARAMETER_SET} == {"initialValues"}
    back = load_ssp(out, check_units=False)
    assert back.step == 8e-6 and back.n_steps == round(back.stop / 8e-6)


@pytest.mark.fmu
@pytest.mark.slow
def test_export_of_the_quickstart_says_the_step_is_rounded_for_other_hosts(tmp_path, capsys):
    out = tmp_path / "q.ssp"
    assert main(["export-ssp", str(QUICKSTART), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "note: the step 7.978723404255319e-06 s is not a whole number of nanoseconds" in err
    assert "libcosim keeps time in whole nanoseconds" in err


def test_export_step_and_a_step_override_together_are_refused(tmp_path, capsys):
    out = tmp_path / "q.ssp"
    args = ["export-ssp", str(QUICKSTART), "--step", "8e-6", "--set", "time.step=1e-5", "--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "--step 8e-06 and --set time.step=1e-5 both set the step: give one" in err and not out.exists()


def test_export_step_must_be_a_finite_number(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["export-ssp", str(QUICKSTART), "--step", "nan", "--out", str(tmp_path / "q.ssp")])
    assert exc.value.code == 2 and "expected a finite number" in capsys.readouterr().err
