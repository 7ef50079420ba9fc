"""Run folders: manifest, time series (NetCDF via h5netcdf, and CSV), atomic writes, interruption.

One folder per run::

    manifest.json      scenario copy (text and resolved data), versions, git revision, timings,
                       convergence statistics, status (running | complete | interrupted | failed)
    timeseries.nc      xarray Dataset: dimension ``time`` (recorded variables, named "unit.variable",
                       attrs ``units`` and ``description``; typed: Real float64, Integer int32,
                       Boolean bool, String str) and ``step`` (per communication step:
                       ``iterations``, ``residual_force``, ``residual_displacement``, ``converged``)
    timeseries.csv     time and the recorded variables (Reals ``%.17g``, Integers as integers,
                       Booleans ``true``/``false``, Strings as text, CSV-quoted when needed: the
                       text of the FMI reference results)
    timeseries.units.csv  one row per column of timeseries.csv: ``column,unit,type,description``
                       (a sidecar, so that timeseries.csv stays one header row and numbers for
                       pandas, numpy and spreadsheets: docs/orchestrator.md "Run folders")
    convergence.csv    per-step statistics
    *.png              figures (gearcosim.plots.run)

Every file is written to a temporary name in the same folder and moved into place with
:func:`os.replace` (atomic on POSIX): a reader, or a run killed at any instant, never sees a half
file. While a run is going (in the temporary sibling ``OUT.partial``, :mod:`gearcosim.run.outdir`), a
checkpoint of everything computed so far is written every ``checkpoint_seconds`` (so even SIGKILL
leaves complete files up to the last checkpoint); on Ctrl-C, SIGTERM or SIGHUP the data up to the last
accepted step is written and the manifest says ``interrupted``.
"""

from __future__ import annotations

import csv as _csv
import io
import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.files import json_default, write_atomic, write_atomic_group
from gearcosim.netcdf import netcdf_bytes
from gearcosim.run.data import MasterSteps, RunData

__all__ = ["RunFolder", "read_manifest"]


class RunFolder:
    """One run's output folder.

    Parameters
    ----------
    path : path-like
        Created if needed (the runner gives it a fresh folder: files are never mixed with another run's).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        self.manifest: dict[str, Any] = {}

    def write_manifest(self, **updates: Any) -> Path:
        """Update the manifest and write it atomically."""
        self.manifest.update(updates)
        text = json.dumps(self.manifest, indent=2, default=json_default, sort_keys=False)
        return write_atomic(
            self.path / "manifest.json", lambda p: p.write_text(text + "\n", encoding="utf-8")
        )

    def write_timeseries(
        self,
        data: RunData,
        var_info: Mapping[str, tuple[str, str]],
        attrs: Mapping[str, Any],
        *,
        csv: bool = True,
        extra: Sequence[tuple[str, Callable[[Path], None]]] = (),
    ) -> list[str]:
        """Write ``timeseries.nc`` (and the CSV files), all or none; returns the file names written.

        Parameters
        ----------
        data : RunData
            What the run recorded (the master's statistics of each step, where a master ran, go into
            ``timeseries.nc`` and ``convergence.csv`` too).
        var_info : mapping
            ``name -> (units, description)``.
        attrs : mapping
            Global attributes (scalars or strings).
        csv : bool
            Also write ``timeseries.csv``, its units sidecar and ``convergence.csv``.
        extra : sequence of (name, write)
            Further files of the folder written in the same group (a checkpoint's resume file,
            :mod:`gearcosim.run.resume`): ``write(path)`` writes one to ``path``.
        """
        names, t, values, types, steps = data.names, data.t, data.values, data.types, data.steps
        columns = [_column(types[j], values[:, j], data.text, j) for j in range(len(names))]
        data_vars: dict[str, Any] = {}
        for j, n in enumerate(names):
            units, desc = var_info.get(n, ("", ""))
            data_vars[n] = ("time", columns[j], {"units": units, "long_name": desc})
        step_t = steps.t if steps is not None else np.zeros(0)
        if steps is not None and step_t.size:
            data_vars.update(_step_variables(steps))
        coords = {"time": ("time", np.asarray(t), {"units": "s", "long_name": "time"})}
        if step_t.size:
            coords["step_time"] = ("step", step_t, {"units": "s", "long_name": "end time of the step"})
        clean_attrs = {
            k: (v if isinstance(v, (int, float, str)) else json.dumps(v, default=json_default))
            for k, v in attrs.items()
            if v is not None
        }
        # in memory first: HDF5 on a full disk can crash (gearcosim.files)
        nc_bytes = netcdf_bytes(data_vars, coords=coords, attrs=clean_attrs)
        group: list[tuple[Path, Any]] = [(self.path / "timeseries.nc", lambda p: p.write_bytes(nc_bytes))]
        if csv:
            group += _csv_files(self.path, data, var_info, columns)
        group += [(self.path / name, write) for name, write in extra]
        # all or none: a write that fails half-way (full disk) leaves the previous checkpoint's files
        files = [p.name for p in write_atomic_group(group)]
        return files


def _step_variables(steps: MasterSteps) -> dict[str, Any]:
    """The NetCDF variables (dimension ``step``) of the master's statistics of each step."""
    return {
        "iterations": (
            "step",
            np.asarray(steps.iterations, dtype=np.int64),
            {"long_name": "master iterations of the step"},
        ),
        "residual_force": (
            "step",
            np.asarray(steps.residual_force),
            {"units": "N", "long_name": "final force residual max|F~ - F|"},
        ),
        "residual_displacement": (
            "step",
            np.asarray(steps.residual_displacement),
            {"long_name": "final residual of the leader's coupled outputs (SI units of each)"},
        ),
        "converged": (
            "step",
            np.asarray(steps.converged, dtype=np.int8),
            {"long_name": "1 if the step met the tolerances"},
        ),
    }


def _csv_files(
    path: Path, data: RunData, var_info: Mapping[str, tuple[str, str]], columns: Sequence[np.ndarray]
) -> list[tuple[Path, Any]]:
    """``(file, write)`` of ``timeseries.csv``, :data:`UNITS_CSV` and ``convergence.csv`` in the
    folder ``path`` (``columns``: the recorded variables in their types)."""
    names, t, values, types, steps = data.names, data.t, data.values, data.types, data.steps
    step_t = steps.t if steps is not None else np.zeros(0)
    group: list[tuple[Path, Any]] = []
    header = ",".join(["time", *names])
    if all(x == "Real" for x in types):
        table = np.column_stack([t, values]) if len(names) else np.asarray(t)[:, None]
        group.append(
            (
                path / "timeseries.csv",
                lambda p: np.savetxt(p, table, delimiter=",", header=header, comments="", fmt="%.17g"),
            )
        )
    else:
        text = _typed_csv(header, np.asarray(t), types, columns)
        group.append((path / "timeseries.csv", lambda p: p.write_text(text, encoding="utf-8")))
    units = _units_csv(names, types, var_info)
    group.append((path / UNITS_CSV, lambda p: p.write_text(units, encoding="utf-8")))
    conv = (
        np.column_stack(
            [step_t, steps.iterations, steps.residual_force, steps.residual_displacement, steps.converged]
        )
        if steps is not None and step_t.size
        else np.zeros((0, 5))
    )
    group.append(
        (
            path / "convergence.csv",
            lambda p: np.savetxt(
                p,
                conv,
                delimiter=",",
                comments="",
                fmt="%.17g",
                header="step_time,iterations,residual_force,residual_displacement,converged",
            ),
        )
    )
    return group


#: The sidecar of ``timeseries.csv``: the unit, type and description of each of its columns.
UNITS_CSV = "timeseries.units.csv"


def _units_csv(names: Sequence[str], types: Sequence[str], var_info: Mapping[str, tuple[str, str]]) -> str:
    """The text of :data:`UNITS_CSV`: ``column,unit,type,description``, ``time`` first, then the
    recorded variables in the order of ``timeseries.csv``'s columns (``unit`` empty for a variable
    without one: strings, counts, flags)."""
    out = io.StringIO()
    writer = _csv.writer(out, lineterminator="\n")
    writer.writerow(["column", "unit", "type", "description"])
    writer.writerow(["time", "s", "Real", "time"])
    for name, vtype in zip(names, types, strict=True):
        unit, description = var_info.get(name, ("", ""))
        writer.writerow([name, unit, vtype, description])
    return out.getvalue()


def _column(vtype: str, values: np.ndarray, text: Any, j: int) -> np.ndarray:
    """One recorded column in its type: float64, int32 (Integers are exact in the float64 record),
    bool, or str (from the recording's text columns)."""
    if vtype == "Integer":
        return values.astype(np.int32)
    if vtype == "Boolean":
        return values != 0
    if vtype == "String":
        return np.asarray(text[:, j] if text is not None else [""] * len(values), dtype=object).astype(str)
    return values


def _typed_csv(header: str, t: np.ndarray, types: Sequence[str], columns: Sequence[np.ndarray]) -> str:
    """The CSV text of a recording with non-Real columns, in the text of the FMI reference results."""

    def cell(vtype: str, v: Any) -> str:
        if vtype == "Real":
            return f"{v:.17g}"  # as np.savetxt's "%.17g" for all-Real runs: round-trips exactly
        if vtype == "Integer":
            return f"{int(v):d}"
        if vtype == "Boolean":
            return "true" if v else "false"
        return str(v)

    out = io.StringIO()
    out.write(header + "\n")
    writer = _csv.writer(out, lineterminator="\n")
    for i in range(len(t)):
        writer.writerow([f"{t[i]:.17g}", *(cell(vt, col[i]) for vt, col in zip(types, columns, strict=True))])
    return out.getvalue()


def read_manifest(folder: str | Path) -> dict[str, Any]:
    """The manifest of a run folder."""
    return json.loads((Path(folder) / "manifest.json").read_text(encoding="utf-8"))
