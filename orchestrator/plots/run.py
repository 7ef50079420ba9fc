"""Figures of one run folder: time histories, journal orbits, spectrum, convergence.

Reads ``timeseries.nc`` (and ``manifest.json`` for the mesh period and the transient share);
:func:`run_figures` returns the figures (:class:`matplotlib.figure.Figure`, no pyplot, no backend
switch: :mod:`gearcosim.plots.canvas`) and :func:`plot_run` writes them as PNG files into the folder,
each atomically:

- ``time_histories.png``: up to six recorded variables against time;
- ``orbits.png``: every recorded pair ``U.x_S`` / ``U.y_S`` (journal centre orbits), after the
  transient;

every figure draws displacements (``m``) in um and velocities (``m/s``) in mm/s
(:data:`DISPLAY_UNITS`), with plain tick labels (no offset such as ``1e-5 + ...``);
- ``spectrum.png``: Hann-windowed amplitude spectrum of the first orbit coordinate (or the first
  variable) after the transient, against orders of the mesh frequency when the run has a gear
  (:func:`gearcosim.analysis.spectra.order_spectrum`), else against frequency (Hz);
- ``convergence.png``: master iterations and final force residual per step.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from gearcosim.analysis.spectra import order_spectrum
from gearcosim.files import write_atomic

if TYPE_CHECKING:  # matplotlib is imported by the first figure, not by a run that draws none
    from matplotlib.figure import Figure

__all__ = ["plot_run", "run_figures"]

#: Variables shown first in the time histories when recorded.
PREFERRED = (
    "gear.x_p",
    "gear.y_p",
    "gear.x_g",
    "gear.y_g",
    "gear.dte",
    "gear.mesh_force",
    "damper_p.Fx",
    "damper_p.Fy",
)


#: SI unit -> (unit drawn, factor): displacements of the journals in um, as the orbits are read.
DISPLAY_UNITS = {"m": ("um", 1e6), "m/s": ("mm/s", 1e3)}


def display_unit(unit: str) -> tuple[str, float]:
    """The unit a figure draws a variable of SI ``unit`` in, and the factor to it (``m`` -> ``um``,
    1e6); any other unit as it is."""
    return DISPLAY_UNITS.get(unit, (unit, 1.0))


def _plain_ticks(ax) -> None:
    """Tick labels without an offset or a common factor (``1e-5`` above the axis hides the values)."""
    ax.ticklabel_format(axis="both", style="plain", useOffset=False)


def _save(fig: Figure, path: Path) -> str:
    def write(tmp: Path) -> None:
        fig.savefig(tmp, format="png", dpi=110)

    write_atomic(path, write)
    return path.name


def _orbit_pairs(names: list[str]) -> list[tuple[str, str]]:
    pairs = []
    for n in names:
        unit, var = n.split(".", 1)
        if var.startswith("x"):
            partner = f"{unit}.y{var[1:]}"
            if partner in names:
                pairs.append((n, partner))
    return pairs


def plot_run(folder: str | Path) -> list[str]:
    """Write the figures of a run folder (:func:`run_figures`) as PNG; returns the file names written."""
    folder = Path(folder)
    return [_save(fig, folder / f"{name}.png") for name, fig in run_figures(folder).items()]


def run_figures(folder: str | Path) -> dict[str, Figure]:
    """The figures of a run folder, by name (``time_histories``, ``orbits``, ``spectrum``,
    ``convergence``: the module docstring), each drawn only when the run recorded what it shows.

    Parameters
    ----------
    folder : path
        A run folder (``timeseries.nc``, ``manifest.json``).

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        Shown by a notebook as they are; saved with ``fig.savefig``.
    """
    import xarray as xr

    folder = Path(folder)
    manifest = (
        json.loads((folder / "manifest.json").read_text()) if (folder / "manifest.json").exists() else {}
    )
    with xr.open_dataset(folder / "timeseries.nc", engine="h5netcdf") as ds:
        ds = ds.load()
    # numbers and Booleans (a String column is not drawn)
    names = [str(v) for v in ds.data_vars if "time" in ds[v].dims and ds[v].dtype.kind in "biuf"]
    t = ds["time"].values
    mesh_period = (manifest.get("time") or {}).get("mesh_period") or ds.attrs.get("mesh_period")
    frac = (
        (manifest.get("scenario") or {}).get("resolved", {}).get("outputs", {}).get("transient_fraction", 0.5)
    )
    keep = t >= t[0] + frac * (t[-1] - t[0])
    figs: dict[str, Figure] = {}
    shown = [n for n in PREFERRED if n in names] + [n for n in names if n not in PREFERRED]
    shown = shown[:6]
    if shown:
        figs["time_histories"] = _time_histories(ds, shown, str(ds.attrs.get("scenario", folder.name)))
    pairs = _orbit_pairs(names)
    if pairs:
        figs["orbits"] = _orbits(ds, pairs, keep, frac)
    target = pairs[0][0] if pairs else (names[0] if names else None)
    if target is not None and keep.sum() >= 16:
        figs["spectrum"] = _spectrum(ds, target, keep, mesh_period)
    if "iterations" in ds:
        figs["convergence"] = _convergence(ds)
    return figs


def _label(ds: Any, n: str) -> str:
    """The axis label of variable ``n``: its name and the unit it is drawn in."""
    u = display_unit(ds[n].attrs.get("units", ""))[0]
    return f"{n} [{u}]" if u else n


def _values(ds: Any, n: str) -> np.ndarray:
    """A variable's values in the unit its label names (:func:`display_unit`)."""
    return ds[n].values * display_unit(ds[n].attrs.get("units", ""))[1]


def _time_histories(ds: Any, shown: list[str], scenario: str) -> Figure:
    """The variables ``shown`` against time (ms), one axis each."""
    from gearcosim.plots.canvas import new_figure

    t = ds["time"].values
    fig = new_figure((8, 1.6 * len(shown) + 0.8))
    axes = fig.subplots(len(shown), 1, sharex=True, squeeze=False)
    for ax, n in zip(axes[:, 0], shown, strict=True):
        ax.plot(t * 1e3, _values(ds, n), lw=0.8)
        ax.set_ylabel(_label(ds, n), fontsize=7)
        ax.grid(alpha=0.3)
        _plain_ticks(ax)
    axes[-1, 0].set_xlabel("time [ms]")
    fig.suptitle(f"{scenario}: time histories", fontsize=10)
    fig.tight_layout()
    return fig


def _orbits(ds: Any, pairs: list[tuple[str, str]], keep: np.ndarray, frac: float) -> Figure:
    """The orbits of the ``pairs`` (x, y) over the samples ``keep`` (after the transient share ``frac``)."""
    from gearcosim.plots.canvas import new_figure

    fig = new_figure((4 * len(pairs), 4))
    axes = fig.subplots(1, len(pairs), squeeze=False)
    for ax, (nx, ny) in zip(axes[0], pairs, strict=True):
        ax.plot(_values(ds, nx)[keep], _values(ds, ny)[keep], lw=0.6)
        ax.set_xlabel(_label(ds, nx))
        ax.set_ylabel(_label(ds, ny))
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        _plain_ticks(ax)
    fig.suptitle(f"orbits (last {100 * (1 - frac):.0f} % of the run)", fontsize=10)
    fig.tight_layout()
    return fig


def _spectrum(ds: Any, target: str, keep: np.ndarray, mesh_period: Any) -> Figure:
    """The amplitude spectrum of ``target`` over the samples ``keep``: against orders of the mesh
    frequency with a ``mesh_period`` (s), else against frequency (Hz)."""
    from gearcosim.plots.canvas import new_figure

    x = _values(ds, target)[keep]
    tk = ds["time"].values[keep]
    fig = new_figure((8, 3.5))
    ax = fig.subplots()
    if mesh_period:
        orders, amp = order_spectrum(tk, x - x.mean(), float(mesh_period))
        ax.semilogy(orders, np.maximum(amp, 1e-30), lw=0.8)
        ax.set_xlabel("order of the mesh frequency [-]")
        ax.set_xlim(0, min(orders[-1], 4.0))
    else:
        w = np.hanning(x.size)
        amp = 2 * np.abs(np.fft.rfft((x - x.mean()) * w)) / w.sum()
        f = np.fft.rfftfreq(x.size, d=float(tk[1] - tk[0]))
        ax.semilogy(f, np.maximum(amp, 1e-30), lw=0.8)
        ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"amplitude of {_label(ds, target)}", fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return fig


def _convergence(ds: Any) -> Figure:
    """Master iterations and final force residual (N) per step."""
    from gearcosim.plots.canvas import new_figure

    st = ds["step_time"].values
    fig = new_figure((8, 4))
    a1, a2 = fig.subplots(2, 1, sharex=True)
    a1.plot(st * 1e3, ds["iterations"].values, lw=0.8, drawstyle="steps-mid")
    a1.set_ylabel("iterations")
    a2.semilogy(st * 1e3, np.maximum(ds["residual_force"].values, 1e-30), lw=0.8)
    a2.set_ylabel("force residual [N]")
    a2.set_xlabel("time [ms]")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.tight_layout()
    return fig
