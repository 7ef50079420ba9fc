"""A model description that contradicts itself (a variable name declared twice, an output sharing an
input's value reference) is refused at validation, naming the FMU and the variables; it changed what
was recorded without a word (docs/reliability.md, "FMUs and their cache")."""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import pytest
from faultkit import QUICKSTART, cli, one_line
from gearcosim.builtin import builtin_fmu_path


def _edited(tmp_path: Path, name: str, edit) -> Path:
    """A copy of the standalone C damper FMU with its modelDescription.xml edited."""
    src = builtin_fmu_path("ersfd_damper_standalone")
    out = tmp_path / name
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as d:
        for item in z.infolist():
            data = z.read(item.filename)
            if item.filename == "modelDescription.xml":
                new = edit(data.decode())
                assert new != data.decode()
                data = new.encode()
            d.writestr(item, data)
    return out


def _validate(fmu: Path, capsys) -> tuple[int, str]:
    code, _, err = cli(["validate", QUICKSTART, "--set", f"units.damper_p.fmu='{fmu}'"], capsys)
    return code, err


@pytest.mark.fmu
def test_a_duplicated_variable_name_is_refused(tmp_path, capsys):
    """p_max_outer renamed Fx: 'damper_p.Fx' meant one of the two, undefined which (fmpy's dict of
    variables keeps the last: the pressure recorded as the force)."""
    fmu = _edited(tmp_path, "Dup.fmu", lambda x: x.replace('name="p_max_outer"', 'name="Fx"', 1))
    code, err = _validate(fmu, capsys)
    line = one_line(err)
    assert code == 2 and "units.damper_p.fmu: " in line and str(fmu) in line, line
    assert re.search(r"the variable name 'Fx' is declared twice \(lines \d+ and \d+\)", line), line


@pytest.mark.fmu
def test_an_output_sharing_an_inputs_value_reference_is_refused(tmp_path, capsys):
    """Fx given the value reference of the input x: the recorded force was the journal position."""
    fmu = _edited(
        tmp_path,
        "Alias.fmu",
        lambda x: re.sub(r'(name="Fx"\s+valueReference=)"\d+"', r'\1"0"', x, count=1),
    )
    code, err = _validate(fmu, capsys)
    line = one_line(err)
    assert code == 2 and "units.damper_p.fmu: " in line and str(fmu) in line, line
    assert "output 'Fx' has the value reference 0 of input 'x'" in line, line
    assert "give the output its own value reference" in line, line


@pytest.mark.fmu
def test_fmpy_flags_the_duplicate_too(tmp_path):
    from fmpy.validation import validate_fmu

    fmu = _edited(tmp_path, "Dup.fmu", lambda x: x.replace('name="p_max_outer"', 'name="Fx"', 1))
    assert any('"Fx"' in p and "not unique" in p for p in validate_fmu(str(fmu)))


def test_aliases_among_outputs_stay_allowed():
    from types import SimpleNamespace as V

    from gearcosim.cosim.interface import description_problems

    def var(name, vr, causality, type_="Real"):
        return V(name=name, valueReference=vr, causality=causality, type=type_, sourceline=1)

    assert description_problems([var("u", 0, "input"), var("y", 1, "output"), var("y2", 1, "output")]) == []
    assert description_problems([var("u", 0, "input"), var("b", 0, "output", "Boolean")]) == []  # other type
    assert (
        len(description_problems([var("p", 3, "parameter", "Integer"), var("e", 3, "output", "Enumeration")]))
        == 1
    )
