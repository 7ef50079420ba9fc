"""The Python API: the objects ``gearcosim run`` uses, for scripts and notebooks.

>>> import gearcosim
>>> r = gearcosim.run("scenarios/quickstart.toml", set={"time.n_mesh_periods": 10}, backend="native")
>>> r.status, r.dataset["gear.x_p"].attrs["units"]
('complete', 'm')

- :func:`load_scenario` reads, overrides and validates a scenario file (the command line's checks,
  those of ``[sweep]`` and ``[continuation]`` included), or an SSP file (``.ssp``, ``.ssd``) as the
  scenario it runs as;
- :func:`run` runs it into a folder, as ``gearcosim run`` does, and returns a :class:`RunResult` (one
  operating point) or a :class:`SweepResult` (a scenario with a ``[sweep]`` table);
- ``gearcosim.parameters(unit)`` lists a unit's parameters (:mod:`gearcosim.scenario.parameters`).

Overrides are given as a mapping ``{"KEY": value}`` with the keys of ``--set`` (``"gear.speed_rpm"``,
``"ersfd_damper.h_boss_mm"``, ``"master.rtol"``), Python values (bool, numbers, strings, lists), or as
``--set`` strings ``"KEY=VALUE"``. A failed or interrupted run is a result with that status (and its
data up to the failure), as on the command line; a scenario that is refused raises
:class:`gearcosim.scenario.ScenarioError` with every problem.
"""

from __future__ import annotations

import datetime as _dt
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gearcosim.scenario import Scenario
from gearcosim.scenario import load_scenario as _load
from gearcosim.scenario.overrides import format_value

__all__ = ["RunResult", "SweepResult", "load_scenario", "run"]

Overrides = Mapping[str, Any] | Sequence[str] | None


def _override_items(overrides: Overrides) -> list[str]:
    """``--set`` items from a mapping (values formatted as TOML) or a sequence of ``KEY=VALUE``."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        items = []
        for key, value in overrides.items():
            if not isinstance(key, str) or not key or "=" in key:
                raise ValueError(f"set: key {key!r} must be a dotted scenario key such as 'gear.speed_rpm'")
            items.append(f"{key}={format_value(value)}")
        return items
    if isinstance(overrides, str):
        raise TypeError("set: give a mapping {'KEY': value} or a list of 'KEY=VALUE' strings, not one string")
    items = list(overrides)
    bad = [i for i in items if not isinstance(i, str) or "=" not in i]
    if bad:
        raise ValueError(f"set: {bad[0]!r} is not 'KEY=VALUE' (e.g. 'gear.speed_rpm=6000')")
    return items


def load_scenario(path: str | Path, set: Overrides = None, backend: str | None = None) -> Scenario:
    """Read, override and validate a scenario file.

    Parameters
    ----------
    path : path-like
        The scenario (TOML), or an SSP file (``.ssp``, or ``.ssd`` with its files beside it).
    set : mapping or sequence of str, optional
        Overrides (module docstring).
    backend : {"fmu", "inprocess", "native"}, optional
        Overrides ``scenario.backend``.

    Returns
    -------
    gearcosim.scenario.Scenario

    Raises
    ------
    gearcosim.scenario.ScenarioError
        With every problem found (file, key, reason).
    """
    from gearcosim.study.checks import TABLE_CHECKS

    if Path(path).suffix.lower() in (".ssp", ".ssd"):  # an SSP system (docs/ssp.md)
        from gearcosim.ssp import load_ssp

        return load_ssp(Path(path), _override_items(set), backend=backend, table_checks=TABLE_CHECKS)
    return _load(Path(path), _override_items(set), backend=backend, table_checks=TABLE_CHECKS)


def _short(path: Path) -> str:
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


@dataclass
class RunResult:
    """One run's folder and outcome (``gearcosim run`` of a scenario without ``[sweep]``).

    Attributes
    ----------
    folder : Path
        The run folder (manifest.json, timeseries.nc, figures).
    status : str
        ``complete``, ``failed`` or ``interrupted``.
    message : str or None
        Why it failed or stopped.
    notes : list of str
        Warnings (e.g. steps at a damper's contact limit).
    """

    folder: Path
    status: str
    message: str | None = None
    notes: list[str] = field(default_factory=list)
    _manifest: dict[str, Any] | None = field(default=None, repr=False)
    _dataset: Any = field(default=None, repr=False)

    @property
    def manifest(self) -> dict[str, Any]:
        """The run's manifest (``manifest.json``: scenario, versions, timings, convergence, status)."""
        if self._manifest is None:
            self._manifest = json.loads((self.folder / "manifest.json").read_text())
        return self._manifest

    @property
    def dataset(self) -> Any:
        """The recorded variables as an ``xarray.Dataset`` (loaded on first use): variables
        ``"unit.variable"`` over ``time`` (s), SI, each with its ``units`` and ``description``."""
        if self._dataset is None:
            import xarray as xr

            with xr.open_dataset(self.folder / "timeseries.nc", engine="h5netcdf") as ds:
                self._dataset = ds.load()
        return self._dataset

    def figures(self) -> dict[str, Any]:
        """The run's figures, drawn from its folder (:func:`gearcosim.plots.run.run_figures`).

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            ``time_histories``, ``orbits``, ``spectrum``, ``convergence`` (those the run recorded
            data for): a notebook shows one as a cell's value; ``fig.savefig(path)`` writes it. No
            backend is selected and pyplot's state is left alone.
        """
        from gearcosim.plots.run import run_figures

        return run_figures(self.folder)

    def __repr__(self) -> str:
        m = self.manifest
        sc = m.get("scenario", {})
        done = (m.get("completed") or {}).get("steps", (m.get("checkpoint") or {}).get("steps"))
        total = (m.get("time") or {}).get("n_steps")
        steps = f", {done}/{total} steps" if done is not None and total is not None else ""
        why = f": {self.message}" if self.status != "complete" and self.message else ""
        return (
            f"<RunResult {sc.get('name', '?')!r} ({sc.get('backend', '?')}) {self.status}{steps}, "
            f"folder {_short(self.folder)}{why}>"
        )


@dataclass
class SweepResult:
    """A sweep's folder and summary (``gearcosim run`` of a scenario with ``[sweep]``).

    Attributes
    ----------
    folder : Path
        The sweep folder (``index.csv``, ``sweep.nc``, ``points/``, the report if any).
    summary : dict
        The ``sweep.json`` summary (points computed, resumed, failed, wall time, report).
    """

    folder: Path
    summary: dict[str, Any]
    _dataset: Any = field(default=None, repr=False)

    @property
    def dataset(self) -> Any:
        """The sweep's index as an ``xarray.Dataset`` (``sweep.nc``: one entry per point, its swept
        value, case, motion class and measures), loaded on first use."""
        if self._dataset is None:
            import xarray as xr

            with xr.open_dataset(self.folder / "sweep.nc", engine="h5netcdf") as ds:
                self._dataset = ds.load()
        return self._dataset

    @property
    def points(self) -> list[Path]:
        """The point files (``points/<chain>/<index>.npz``), in chain and index order."""
        return sorted((self.folder / "points").glob("*/*.npz"), key=lambda p: (p.parent.name, int(p.stem)))

    def point(self, path: str | Path) -> dict[str, Any]:
        """One point's stored arrays and metadata (:func:`gearcosim.study.storage.read_point`)."""
        from gearcosim.study.storage import read_point

        return read_point(Path(path))

    def figures(self, values: Sequence[float] | None = None) -> dict[str, Any]:
        """The sweep's figures (:func:`gearcosim.study.figures.sweep_figures`).

        Parameters
        ----------
        values : sequence of float, optional
            Parameter values of the orbit / Poincaré / spectrum panels (default: three spread over
            the swept range, as ``gearcosim plot SWEEP_DIR``).

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            ``bifurcation_case<c>`` per case, ``amplitude``, ``points_at_speeds``; no backend is
            selected and pyplot's state is left alone.
        """
        from gearcosim.study.figures import spread_values, sweep_figures

        return sweep_figures(self.folder, spread_values(self.folder) if values is None else values)

    @property
    def failed(self) -> int:
        """Points that failed (stored with their reason)."""
        return int(self.summary.get("failed", 0))

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"<SweepResult {s.get('stored', '?')} points ({s.get('computed', '?')} computed, "
            f"{s.get('skipped', 0)} resumed, {self.failed} failed), folder {_short(self.folder)}>"
        )


def run(
    scenario: str | Path | Scenario,
    out: str | Path | None = None,
    backend: str | None = None,
    set: Overrides = None,
    *,
    progress: bool = True,
    figures: bool | None = None,
    overwrite: bool = False,
    checkpoint_seconds: float = 10.0,
) -> RunResult | SweepResult:
    """Run a scenario into a folder, as ``gearcosim run`` does.

    Parameters
    ----------
    scenario : path-like or Scenario
        A scenario file, or a scenario from :func:`load_scenario` (then ``set`` and ``backend`` are
        refused: give them to :func:`load_scenario`).
    out : path-like, optional
        The results folder (default ``results/<name>-<UTC time stamp>``).
    backend : {"fmu", "inprocess", "native"}, optional
    set : mapping or sequence of str, optional
        Overrides (module docstring).
    progress : bool
        Show a progress bar on stderr.
    figures : bool, optional
        Draw the figures (default: the scenario's ``outputs.figures``).
    overwrite : bool
        Replace a run (or sweep) already in ``out``.
    checkpoint_seconds : float
        Wall time between checkpoints of the data computed so far (s).

    Returns
    -------
    RunResult or SweepResult

    Raises
    ------
    gearcosim.scenario.ScenarioError
        The scenario is refused (every problem listed).
    gearcosim.run.RunFolderError
        ``out`` holds another run (without ``overwrite``) or is being written by another run.
    """
    from gearcosim.run import default_run_folder, folder_lock, run_scenario

    if isinstance(scenario, Scenario):
        if set is not None or backend is not None:
            raise TypeError("run: set and backend apply to a scenario file; give them to load_scenario")
        sc = scenario
    else:
        sc = load_scenario(scenario, set=set, backend=backend)
    if out is None:
        out = default_run_folder(sc.name, stamp=_dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ"))
    out = Path(out)
    if sc.sweep is not None:
        from gearcosim.report import run_study
        from gearcosim.study.storage import prepare_sweep_folder

        with folder_lock(out, "sweep folder"):
            prepare_sweep_folder(out, resume=False, overwrite=overwrite)
            summary = run_study(sc, out, progress=progress)
        return SweepResult(out.resolve(), dict(summary))
    outcome = run_scenario(
        sc,
        out,
        progress=progress,
        figures=figures,
        overwrite=overwrite,
        checkpoint_seconds=checkpoint_seconds,
    )
    return RunResult(Path(outcome.folder).resolve(), outcome.status, outcome.message, list(outcome.notes))
