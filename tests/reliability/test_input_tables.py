"""Input tables that would be misread or would fill the memory: refused at validation in one line
naming the file, the line and the cell (docs/reliability.md, "Files")."""

from __future__ import annotations

import shutil
import time
import tracemalloc

import pytest
from faultkit import REPO, cli, one_line

ORBIT = REPO / "scenarios" / "damper_orbit.toml"
KEY = "units.damper.input_table.file"


@pytest.fixture
def orbit(tmp_path):
    """A copy of damper_orbit.toml and its table, to be edited."""
    shutil.copy(ORBIT, tmp_path / ORBIT.name)
    shutil.copy(ORBIT.with_name("damper_orbit_in.csv"), tmp_path / "damper_orbit_in.csv")
    return tmp_path / ORBIT.name, tmp_path / "damper_orbit_in.csv"


def _validate(scenario, capsys) -> tuple[int, str]:
    code, _, err = cli(["validate", scenario, "--backend", "inprocess"], capsys)
    return code, err


@pytest.mark.parametrize(("cell", "column"), [("8_0e-6", "x"), ("1_0", "time")])
def test_a_number_with_an_underscore_is_refused(orbit, capsys, cell, column):
    """``float("8_0e-6")`` is 8e-5: the cell was read as ten times its digits."""
    scenario, table = orbit
    lines = table.read_text().splitlines()
    fields = lines[2].split(",")
    fields[0 if column == "time" else 1] = cell
    lines[2] = ",".join(fields)
    table.write_text("\n".join(lines) + "\n")
    code, err = _validate(scenario, capsys)
    line = one_line(err)
    assert code == 2 and f"{KEY}: " in line and f"{table} line 3" in line, line
    assert repr(cell) in line and "an underscore is not allowed in a number" in line, line


def test_ordinary_numbers_are_still_read(orbit, capsys):
    scenario, table = orbit
    text = table.read_text().replace("8e-05,", " 8E-05 ,", 1).replace("0.0,", "+.0,", 1)
    table.write_text(text)
    code, err = _validate(scenario, capsys)
    assert code == 0, err


def test_a_table_without_line_breaks_is_refused_quickly_and_without_reading_it_whole(orbit, capsys):
    """The issue's 2 GB table without newlines took 21 s and 4.4 GB before it was refused; 64 MB here."""
    scenario, table = orbit
    with table.open("w") as f:
        f.write("time,x,y,vx,vy\n")
        chunk = "0.0," * (2**20 // 4)
        for _ in range(64):
            f.write(chunk)
    tracemalloc.start()
    t0 = time.perf_counter()
    code, err = _validate(scenario, capsys)
    seconds = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    line = one_line(err)
    assert code == 2 and f"{KEY}: {table} line 2: longer than 1048576 characters (no line break)" in line
    assert peak < 32 * 2**20, f"peak {peak / 2**20:.0f} MiB while refusing a 64 MiB line"
    assert seconds < 20, seconds


def test_a_huge_table_is_refused_by_its_size(orbit, capsys):
    scenario, table = orbit
    with table.open("r+b") as f:  # a sparse 2 GB file: nothing to read
        f.truncate(2 * 2**30)
    t0 = time.perf_counter()
    code, err = _validate(scenario, capsys)
    line = one_line(err)
    assert code == 2 and f"{KEY}: {table}: 2048 MiB, larger than the 512 MiB" in line, line
    assert time.perf_counter() - t0 < 20
