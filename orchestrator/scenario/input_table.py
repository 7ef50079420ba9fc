"""Input tables: inputs of a unit given as a table of time (``[units.NAME.input_table]``).

Keys: ``file`` (a CSV file, relative to the scenario file) and ``interpolation`` (``"linear"``,
the default, or ``"hold"``).

The file has the layout of the FMI cross-check's ``<model>_in.csv`` files: comma-separated, a header
row naming ``time`` first and then one input of the unit per column (names may be double-quoted),
then one row per time (s). Times must not decrease; a time listed twice is a jump (the row before
holds up to that time, the row after from it on). Cells: numbers for Reals and Integers (an Integer
cell may read ``3.0``, never ``2.5``), ``true``/``false`` or ``1``/``0`` for Booleans, the text for
Strings (CSV quotes when it holds a comma).

Values (FMI semantics, as fmpy's ``Input`` gives them to an FMU): before each ``doStep(t, h)`` an input
is set to its value at the communication point ``t`` and held by the unit over the step. A Real input
of continuous variability is interpolated linearly between the rows around ``t`` with
``interpolation = "linear"``; every other column (Integer, Boolean, String, a discrete Real, or any
column with ``"hold"``) holds the value of the last row at or before ``t``. At a jump listed at ``t``
the value after the jump is used while stepping, the value before it at the start (initialization).
Times within ``math.isclose`` (relative 1e-9) count as equal, so ``3 * 0.1`` meets a row at ``0.3``;
up to the first row's time the first row holds (as in fmpy), after the last row the last. The
validator checks that the table covers the whole run, ``time.start`` to ``time.stop``.
"""

from __future__ import annotations

import bisect
import csv
import difflib
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gearcosim.cosim.interface import Interface, Variable
from gearcosim.files import file_problem
from gearcosim.scenario.values import causality_problem, cell_value, number_text, type_problem

__all__ = [
    "INTERPOLATIONS",
    "TABLE_KEYS",
    "InputTable",
    "input_table_problems",
    "read_input_table",
    "span_problem",
]

INTERPOLATIONS = ("linear", "hold")
TABLE_KEYS = {"file": str, "interpolation": str}
#: Problems listed per file before the rest are counted.
MAX_PROBLEMS = 8
#: Largest input table read (bytes): its rows are held in memory, several times the file's size.
MAX_TABLE_BYTES = 512 * 2**20
#: Longest line of an input table (characters): a file without line breaks is refused after this much.
MAX_LINE_CHARS = 2**20


@dataclass(frozen=True)
class InputTable:
    """A validated input table of one unit.

    Attributes
    ----------
    path : Path
        The CSV file.
    names : tuple of str
        The inputs, in column order.
    time : tuple of float
        Row times (s), not decreasing.
    columns : tuple of tuple
        Per input, one value per row (float, int, bool or str).
    linear : tuple of bool
        Per input: interpolated linearly (continuous Reals with ``interpolation = "linear"``).
    interpolation : str
    """

    path: Path
    names: tuple[str, ...]
    time: tuple[float, ...]
    columns: tuple[tuple[Any, ...], ...]
    linear: tuple[bool, ...]
    interpolation: str = "linear"

    def values_at(self, t: float, after_event: bool = True) -> list[Any]:
        """The inputs' values at time ``t`` (s), one per name (module docstring).

        The rule is fmpy's ``Input.interpolate`` (FMI 2.0 hosts feed tables that way), so both hosts
        set the same doubles: times within ``math.isclose`` (relative 1e-9) of a jump count as the
        jump's time; before the first row the first row holds, after the last the last.

        Parameters
        ----------
        t : float
            Time (s).
        after_event : bool
            At a jump listed at ``t``, the value after it (stepping) or before it (initialization).
        """
        times = self.time
        n = len(times)
        i0 = bisect.bisect_left(times, t)
        if n < 2 or i0 == 0:
            return [col[0] for col in self.columns]
        if i0 == n:
            return [col[-1] for col in self.columns]
        # held columns: the last row before t, or at t (the last of a jump) after the event
        held = i0 - 1
        if after_event:
            while held + 1 < n and (times[held + 1] < t or math.isclose(t, times[held + 1])):
                held += 1
        # linear columns: a jump at t gives a row; otherwise interpolate between the rows around t
        row = None
        if math.isclose(t, times[i0]) and i0 < n - 1 and math.isclose(times[i0], times[i0 + 1]):
            row = i0
            if after_event:
                while row < n - 1 and math.isclose(times[row], times[row + 1]):
                    row += 1
        t0, t1 = times[i0 - 1], times[i0]
        w0 = (t1 - t) / (t1 - t0)
        w1 = 1.0 - w0
        out = []
        for col, lin in zip(self.columns, self.linear, strict=True):
            if not lin:
                out.append(col[held])
            elif row is not None:
                out.append(col[row])
            else:
                out.append(w0 * col[i0 - 1] + w1 * col[i0])
        return out


def input_table_problems(
    raw: Mapping[str, Any], unit: str, interface: Interface, base: Path
) -> tuple[InputTable | None, list[tuple[str, str]]]:
    """Check the ``[units.NAME.input_table]`` table of one unit and read its file.

    Parameters
    ----------
    raw : mapping
        The table as written.
    unit : str
        The unit's name.
    interface : Interface
        The unit's variables.
    base : Path
        The folder relative file names start from (the scenario file's).

    Returns
    -------
    (InputTable or None, list of (key path, reason))
    """
    key = f"units.{unit}.input_table"
    problems: list[tuple[str, str]] = []
    for k, v in raw.items():
        if k not in TABLE_KEYS:
            close = difflib.get_close_matches(k, list(TABLE_KEYS), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            problems.append((f"{key}.{k}", f"unknown key {k!r}{hint} (allowed: {', '.join(TABLE_KEYS)})"))
        elif type_problem(v, TABLE_KEYS[k]):
            problems.append((f"{key}.{k}", str(type_problem(v, TABLE_KEYS[k]))))
    interpolation = raw.get("interpolation", "linear")
    if isinstance(interpolation, str) and interpolation not in INTERPOLATIONS:
        problems.append(
            (
                f"{key}.interpolation",
                f"{interpolation!r} is not one of {', '.join(INTERPOLATIONS)} (linear: interpolated "
                "between rows, for Reals of continuous variability; hold: the last row's value)",
            )
        )
    file = raw.get("file")
    if file is None:
        problems.append((f"{key}.file", "missing: a CSV file with a time column and one column per input"))
    if problems or not isinstance(file, str) or not isinstance(interpolation, str):
        return None, problems
    path = Path(file).expanduser()
    if not path.is_absolute():
        path = (base / path).resolve()
    problem = file_problem(path, "a CSV file with a time column and one column per input")
    if problem is not None:
        return None, [(f"{key}.file", f"{problem} (paths are relative to the scenario file)")]
    table, found = read_input_table(path, unit, interface.variables, interpolation)
    return table, [(f"{key}.file", p) for p in found]


def span_problem(table: InputTable, start: float, stop: float, step: float) -> str | None:
    """Why ``table`` does not cover the run ``start`` .. ``stop`` (s), or None.

    The run's stop is ``start + n step``, which may differ from ``time.stop`` in the last bits; a
    billionth of a step is allowed for that.
    """
    if not (math.isfinite(start) and math.isfinite(stop) and math.isfinite(step)):
        return None  # the time table has its own problems
    tol = 1e-9 * step
    if table.time[0] <= start + tol and table.time[-1] >= stop - tol:
        return None
    return (
        f"{table.path} covers {table.time[0]!r} .. {table.time[-1]!r} s, the run {start!r} .. {stop!r} s "
        "(time.start .. time.stop): the table must cover the whole run"
    )


def read_input_table(
    path: Path, unit: str, variables: Mapping[str, Variable], interpolation: str = "linear"
) -> tuple[InputTable | None, list[str]]:
    """Read and check an input table for one unit.

    Parameters
    ----------
    path : Path
        The CSV file.
    unit : str
        The unit's name (for messages).
    variables : mapping
        The unit's variables by name.
    interpolation : {"linear", "hold"}

    Returns
    -------
    (InputTable or None, list of str)
        The table (None when there are problems) and every problem found, each naming the file and,
        where it applies, the line and the column.
    """
    try:
        rows = _rows(path)
    except _Unreadable as exc:
        return None, [str(exc)]
    if len(rows) < 2:
        return None, [f"{path}: needs a header row (time, then one input per column) and at least one row"]
    problems: list[str] = []
    names, var_list = _header(path, rows[0][1], unit, variables, problems)
    times, cols = _body(path, rows[1:], names, var_list, problems)
    if len(problems) > MAX_PROBLEMS:
        problems = [*problems[:MAX_PROBLEMS], f"{path}: and {len(problems) - MAX_PROBLEMS} more problems"]
    if problems:
        return None, problems
    linear = tuple(
        interpolation == "linear" and v.base_type == "Real" and v.variability == "continuous"
        for v in var_list
        if v is not None
    )
    table = InputTable(
        path=path,
        names=tuple(names),
        time=tuple(times),
        columns=tuple(tuple(c) for c in cols),
        linear=linear,
        interpolation=interpolation,
    )
    return table, []


class _Unreadable(Exception):
    """An input table that cannot be read at all (the message names the file and why)."""


def _rows(path: Path) -> list[tuple[int, list[str]]]:
    """The table's non-blank rows with their line numbers; :class:`_Unreadable` if too large, with a
    too long line, or not readable as UTF-8 CSV."""
    try:
        size = path.stat().st_size
        if size > MAX_TABLE_BYTES:
            raise _Unreadable(
                f"{path}: {size / 2**20:.0f} MiB, larger than the {MAX_TABLE_BYTES // 2**20} MiB an input "
                "table may have (its rows are held in memory): thin it out, or split the run"
            )
        with path.open(newline="", encoding="utf-8") as f:
            reader = csv.reader(_bounded_lines(f, path))
            return [(i, r) for i, r in enumerate(reader, start=1) if r and any(c.strip() for c in r)]
    except _LongLine as exc:
        raise _Unreadable(str(exc)) from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise _Unreadable(f"cannot read {path}: {exc}") from None


def _body(
    path: Path,
    rows: list[tuple[int, list[str]]],
    names: list[str],
    var_list: list[Variable | None],
    problems: list[str],
) -> tuple[list[float], list[list[Any]]]:
    """The times (s) and the columns' values of the data rows; every problem appended to ``problems``
    with its line (and column)."""
    times: list[float] = []
    cols: list[list[Any]] = [[] for _ in var_list]
    for line, row in rows:
        if len(row) != len(names) + 1:
            problems.append(f"{path} line {line}: {len(row)} fields, the header has {len(names) + 1}")
            continue
        t = _time(row[0])
        if t is None:
            hint = " (an underscore is not allowed in a number)" if "_" in row[0] else ""
            problems.append(f"{path} line {line}: time {row[0]!r} is not a finite number (s){hint}")
        elif times and t < times[-1]:
            problems.append(
                f"{path} line {line}: time {t!r} s is before the previous row's {times[-1]!r} s (times must "
                "not decrease; a time listed twice is a jump)"
            )
        else:
            times.append(t)
        for j, (name, var) in enumerate(zip(names, var_list, strict=True)):
            if var is None:
                continue
            try:
                cols[j].append(cell_value(var, row[j + 1]))
            except ValueError as exc:
                problems.append(f"{path} line {line}, column {name!r}: {exc}")
    return times, cols


class _LongLine(ValueError):
    """A line of an input table longer than :data:`MAX_LINE_CHARS`."""


def _bounded_lines(f: Any, path: Path) -> Iterator[str]:
    """The lines of ``f``, none read beyond :data:`MAX_LINE_CHARS` (a file without line breaks would
    otherwise be read whole into memory before the CSV reader sees it)."""
    number = 0
    while True:
        line = f.readline(MAX_LINE_CHARS + 1)
        if not line:
            return
        number += 1
        if len(line) > MAX_LINE_CHARS:
            raise _LongLine(
                f"{path} line {number}: longer than {MAX_LINE_CHARS} characters (no line break): not a CSV "
                "table of one row per time"
            )
        yield line


def _header(
    path: Path, header: Sequence[str], unit: str, variables: Mapping[str, Variable], problems: list[str]
) -> tuple[list[str], list[Variable | None]]:
    cells = [h.strip().strip('"') for h in header]
    if cells[0] != "time":
        problems.append(f"{path} line 1: the first column must be 'time' (s), found {cells[0]!r}")
    names = cells[1:]
    if not names:
        problems.append(f"{path} line 1: no input columns after 'time'")
    inputs = [v.name for v in variables.values() if v.causality == "input"]
    out: list[Variable | None] = []
    seen: set[str] = set()
    for name in names:
        var = variables.get(name)
        if name in seen:
            problems.append(f"{path} line 1: column {name!r} appears twice")
            var = None
        elif var is None:
            close = difflib.get_close_matches(name, inputs, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            problems.append(
                f"{path} line 1, column {name!r}: unit {unit!r} has no variable {name!r}{hint} "
                f"(inputs of {unit!r}: {', '.join(inputs) or 'none'})"
            )
        elif var.causality != "input":
            problems.append(
                f"{path} line 1, column {name!r}: {causality_problem(unit, var, 'input', inputs)}"
            )
            var = None
        seen.add(name)
        out.append(var)
    return names, out


def _time(text: str) -> float | None:
    try:
        t = number_text(text)
    except ValueError:
        return None
    return t if math.isfinite(t) else None
