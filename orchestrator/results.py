"""Run folders: manifest, time series (NetCDF via xarray/h5netcdf, and CSV), atomic writes, interruption.

One folder per run::

    manifest.json      scenario copy (text and resolved data), versions, git revision, timings,
                       convergence statistics, status (running | complete | interrupted | failed)
    timeseries.nc      xarray Dataset: dimension ``time`` (recorded variables, named "unit.variable",
                       attrs ``units`` and ``description``) and ``step`` (per communication step:
                       ``iterations``, ``residual_force``, ``residual_displacement``, ``converged``)
    timeseries.csv     time and the recorded variables
    convergence.csv    per-step statistics
    *.png              figures (gearcosim.plots)

Every file is written to a temporary name in the same folder and moved into place with
:func:`os.replace` (atomic on POSIX): a reader, or a run killed at any instant, never sees a half
file. While a run is going, a checkpoint of everything computed so far is written every
``checkpoint_seconds`` (so even SIGKILL leaves complete files up to the last checkpoint); on Ctrl-C or
SIGTERM the data up to the last accepted step is written and the manifest says ``interrupted``.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import platform
import re
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "RunFolder",
    "RunInterrupted",
    "StopFlag",
    "environment",
    "interruptible",
    "read_manifest",
    "write_atomic",
]

REPO_ROOT = Path(__file__).resolve().parents[1]
PACKAGES = (
    "numpy",
    "scipy",
    "numba",
    "fmpy",
    "pythonfmu",
    "xarray",
    "h5netcdf",
    "h5py",
    "matplotlib",
    "tqdm",
)


class RunInterrupted(KeyboardInterrupt):
    """Raised in the main thread on SIGTERM (and used for Ctrl-C) to stop a run cleanly."""


class StopFlag:
    """Set by SIGINT/SIGTERM; the run loop checks it between steps (see :func:`interruptible`)."""

    def __init__(self) -> None:
        self.signal: str | None = None

    def __bool__(self) -> bool:
        return self.signal is not None


@contextlib.contextmanager
def interruptible() -> Iterator[StopFlag]:
    """Catch SIGINT (Ctrl-C) and SIGTERM as a flag, checked between communication steps.

    A signal must not raise inside a unit: the FMUs run Python code called from C, where an exception
    would turn into an FMI error instead of a clean stop. A second signal raises
    :class:`RunInterrupted` at once.
    """
    flag = StopFlag()

    def handler(signum: int, frame: Any) -> None:
        if flag:
            raise RunInterrupted(f"signal {signal.Signals(signum).name} (second)")
        flag.signal = signal.Signals(signum).name

    try:
        previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:  # not in the main thread: leave signals alone
        yield flag
        return
    try:
        yield flag
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def write_atomic(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Write a file through ``write(tmp_path)`` and move it into place atomically."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        write(tmp_path)
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()
    return path


def _json_default(obj: Any) -> Any:
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, (_dt.date, _dt.datetime)):
        return obj.isoformat()
    return str(obj)


def git_revision() -> dict[str, Any]:
    """Git revision of the source tree (``None`` outside a checkout) and whether it has local changes."""
    try:
        rev = subprocess.run(
            ["git", "-C", str(REPO_ROOT), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(REPO_ROOT), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        return {"revision": rev, "dirty": bool(dirty)}
    except (OSError, subprocess.SubprocessError):
        return {"revision": None, "dirty": None}


def environment() -> dict[str, Any]:
    """Python, platform, package versions and git revision."""
    from importlib.metadata import PackageNotFoundError, version

    versions = {}
    for name in ("gearcosim", *PACKAGES):
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = None
    return {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "versions": versions,
        "git": git_revision(),
    }


def units_from_description(desc: str) -> str:
    """The unit in a description ending in ``[unit]`` (our FMUs' convention), else ``""``."""
    m = re.search(r"\[([^\]]*)\]\s*$", desc or "")
    return m.group(1) if m else ""


class RunFolder:
    """One run's output folder.

    Parameters
    ----------
    path : path-like
        Created if needed; files of an earlier run there are replaced.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        self.manifest: dict[str, Any] = {}

    def write_manifest(self, **updates: Any) -> Path:
        """Update the manifest and write it atomically."""
        self.manifest.update(updates)
        text = json.dumps(self.manifest, indent=2, default=_json_default, sort_keys=False)
        return write_atomic(
            self.path / "manifest.json", lambda p: p.write_text(text + "\n", encoding="utf-8")
        )

    def write_timeseries(
        self,
        names: list[str],
        t: np.ndarray,
        values: np.ndarray,
        steps: Mapping[str, np.ndarray],
        var_info: Mapping[str, tuple[str, str]],
        attrs: Mapping[str, Any],
        csv: bool = True,
    ) -> list[str]:
        """Write ``timeseries.nc`` (and the CSV files); returns the file names written.

        Parameters
        ----------
        names : list of str
            Recorded variables ("unit.variable").
        t : ndarray (n,)
            Recorded times (s).
        values : ndarray (n, len(names))
        steps : mapping
            Per-step arrays: ``step_t``, ``iterations``, ``residual_force``, ``residual_displacement``,
            ``converged``.
        var_info : mapping
            ``name -> (units, description)``.
        attrs : mapping
            Global attributes (scalars or strings).
        """
        import xarray as xr

        data_vars: dict[str, Any] = {}
        for j, n in enumerate(names):
            units, desc = var_info.get(n, ("", ""))
            data_vars[n] = ("time", values[:, j], {"units": units, "long_name": desc})
        step_t = np.asarray(steps.get("step_t", np.zeros(0)))
        if step_t.size:
            data_vars["iterations"] = (
                "step",
                np.asarray(steps["iterations"], dtype=np.int64),
                {"long_name": "master iterations of the step"},
            )
            data_vars["residual_force"] = (
                "step",
                np.asarray(steps["residual_force"]),
                {"units": "N", "long_name": "final force residual max|F~ - F|"},
            )
            data_vars["residual_displacement"] = (
                "step",
                np.asarray(steps["residual_displacement"]),
                {"long_name": "final residual of the leader's coupled outputs (SI units of each)"},
            )
            data_vars["converged"] = (
                "step",
                np.asarray(steps["converged"], dtype=np.int8),
                {"long_name": "1 if the step met the tolerances"},
            )
        coords = {"time": ("time", np.asarray(t), {"units": "s", "long_name": "time"})}
        if step_t.size:
            coords["step_time"] = ("step", step_t, {"units": "s", "long_name": "end time of the step"})
        clean_attrs = {
            k: (v if isinstance(v, (int, float, str)) else json.dumps(v, default=_json_default))
            for k, v in attrs.items()
            if v is not None
        }
        ds = xr.Dataset(data_vars, coords=coords, attrs=clean_attrs)
        write_atomic(self.path / "timeseries.nc", lambda p: ds.to_netcdf(p, engine="h5netcdf"))
        files = ["timeseries.nc"]
        if csv:
            header = ",".join(["time", *names])
            table = np.column_stack([t, values]) if len(names) else np.asarray(t)[:, None]
            write_atomic(
                self.path / "timeseries.csv",
                lambda p: np.savetxt(p, table, delimiter=",", header=header, comments="", fmt="%.17g"),
            )
            conv = (
                np.column_stack(
                    [
                        step_t,
                        steps.get("iterations", []),
                        steps.get("residual_force", []),
                        steps.get("residual_displacement", []),
                        steps.get("converged", []),
                    ]
                )
                if step_t.size
                else np.zeros((0, 5))
            )
            write_atomic(
                self.path / "convergence.csv",
                lambda p: np.savetxt(
                    p,
                    conv,
                    delimiter=",",
                    comments="",
                    fmt="%.17g",
                    header="step_time,iterations,residual_force,residual_displacement,converged",
                ),
            )
            files += ["timeseries.csv", "convergence.csv"]
        return files


def read_manifest(folder: str | Path) -> dict[str, Any]:
    """The manifest of a run folder."""
    return json.loads((Path(folder) / "manifest.json").read_text(encoding="utf-8"))


def now() -> str:
    """UTC time stamp (ISO 8601, seconds)."""
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
