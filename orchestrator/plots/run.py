"""Figures of one run folder: time histories, journal orbits, spectrum, convergence.

Reads ``timeseries.nc`` (and ``manifest.json`` for the mesh period and the transient share) and writes
PNG files into the folder, each atomically:

- ``time_histories.png``: up to six recorded variables against time;
- ``orbits.png``: every recorded pair ``U.x_S`` / ``U.y_S`` (journal centre orbits, um), after the
  transient;
- ``spectrum.png``: Hann-windowed amplitude spectrum of the first orbit coordinate (or the first
  variable) after the transient, against orders of the mesh frequency when the run has a gear
  (:func:`gearcosim.analysis.spectra.order_spectrum`), else against frequency (Hz);
- ``convergence.png``: master iterations and final force residual per step.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
from gearcosim.analysis.spectra import order_spectrum
from gearcosim.files import write_atomic

__all__ = ["plot_run"]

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


def _figure():
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> str:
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
    """Write the figures of a run folder; returns the file names written."""
    import xarray as xr

    folder = Path(folder)
    plt = _figure()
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
    files: list[str] = []

    def label(n: str) -> str:
        u = ds[n].attrs.get("units", "")
        return f"{n} [{u}]" if u else n

    # time histories
    shown = [n for n in PREFERRED if n in names] + [n for n in names if n not in PREFERRED]
    shown = shown[:6]
    if shown:
        fig, axes = plt.subplots(
            len(shown), 1, figsize=(8, 1.6 * len(shown) + 0.8), sharex=True, squeeze=False
        )
        for ax, n in zip(axes[:, 0], shown, strict=True):
            ax.plot(t * 1e3, ds[n].values, lw=0.8)
            ax.set_ylabel(label(n), fontsize=7)
            ax.grid(alpha=0.3)
        axes[-1, 0].set_xlabel("time [ms]")
        fig.suptitle(f"{ds.attrs.get('scenario', folder.name)}: time histories", fontsize=10)
        fig.tight_layout()
        files.append(_save(fig, folder / "time_histories.png"))
        plt.close(fig)
    # orbits
    pairs = _orbit_pairs(names)
    if pairs:
        fig, axes = plt.subplots(1, len(pairs), figsize=(4 * len(pairs), 4), squeeze=False)
        for ax, (nx, ny) in zip(axes[0], pairs, strict=True):
            ax.plot(ds[nx].values[keep] * 1e6, ds[ny].values[keep] * 1e6, lw=0.6)
            ax.set_xlabel(f"{nx} [um]")
            ax.set_ylabel(f"{ny} [um]")
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(alpha=0.3)
        fig.suptitle(f"orbits (last {100 * (1 - frac):.0f} % of the run)", fontsize=10)
        fig.tight_layout()
        files.append(_save(fig, folder / "orbits.png"))
        plt.close(fig)
    # spectrum
    target = pairs[0][0] if pairs else (names[0] if names else None)
    if target is not None and keep.sum() >= 16:
        x = ds[target].values[keep]
        tk = t[keep]
        fig, ax = plt.subplots(figsize=(8, 3.5))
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
        ax.set_ylabel(f"amplitude of {label(target)}", fontsize=8)
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        files.append(_save(fig, folder / "spectrum.png"))
        plt.close(fig)
    # convergence
    if "iterations" in ds:
        st = ds["step_time"].values
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 4), sharex=True)
        a1.plot(st * 1e3, ds["iterations"].values, lw=0.8, drawstyle="steps-mid")
        a1.set_ylabel("iterations")
        a2.semilogy(st * 1e3, np.maximum(ds["residual_force"].values, 1e-30), lw=0.8)
        a2.set_ylabel("force residual [N]")
        a2.set_xlabel("time [ms]")
        for a in (a1, a2):
            a.grid(alpha=0.3)
        fig.tight_layout()
        files.append(_save(fig, folder / "convergence.png"))
        plt.close(fig)
    return files
