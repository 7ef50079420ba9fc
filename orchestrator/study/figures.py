"""Figures of a sweep: bifurcation diagram coloured by class, Poincaré maps, spectra, orbits, amplitudes.

All functions read a sweep folder written by :func:`gearcosim.study.run_sweep` (``sweep.nc`` and the
point files) and return a :class:`matplotlib.figure.Figure` (no pyplot, no backend switch:
:mod:`gearcosim.plots.canvas`); :func:`sweep_figures` returns the whole set and :func:`study_figures`
writes it as PNG files.

Plotting decisions (also in ``docs/analysis.md``):

- the bifurcation diagram shows the Poincaré values of the observable (pinion x for the gear system)
  in micrometres when the parameter is a speed, up sweep in dark dots and down sweep in orange dots
  (coexisting attractors show as two clouds at one speed); the class of every point is a colour band
  under the diagram, one strip per direction;
- the orbit, Poincaré map and spectrum at a chosen speed use the nearest swept value and say which;
- the amplitude plot draws peak-to-peak of the observable against the parameter, one colour per
  case, solid up and dashed down.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.analysis.measures import CLASSES
from gearcosim.plots.canvas import new_figure
from gearcosim.study.spec import AnalysisSettings
from gearcosim.study.storage import read_point, reclassify
from matplotlib.figure import Figure
from matplotlib.patches import Patch

__all__ = [
    "CLASS_COLOURS",
    "amplitude_vs_parameter",
    "bifurcation_diagram",
    "point_panels",
    "spread_values",
    "study_figures",
    "sweep_figures",
]

#: Colour of each class family in bands and legends.
CLASS_COLOURS = {
    "period-1": "#4c9be8",
    "period-k": "#55c667",
    "quasi-periodic": "#f2c12e",
    "chaotic": "#d62728",
    "unclassified": "#9e9e9e",
    "failed": "#000000",  # the simulation raised (e.g. contact); see index.csv
}
assert set(CLASSES) <= set(CLASS_COLOURS)

_UNIT_SCALE = 1e6  # m -> um for displacement observables


def _open(sweep_dir: Path):
    import xarray as xr

    return xr.load_dataset(Path(sweep_dir) / "sweep.nc", engine="h5netcdf")


def _family(label: str) -> str:
    if not label:
        return ""
    if label.startswith("period-") and label != "period-1":
        return "period-k"
    return label


def _param_label(ds) -> str:
    p = ds.attrs.get("parameter", "parameter")
    return "speed (rpm)" if p.endswith("speed_rpm") else p


def bifurcation_diagram(
    sweep_dir: str | Path, case: int = 0, scale: float = _UNIT_SCALE, unit: str = "um"
) -> Figure:
    """Poincaré values against the continuation parameter, up and down, with class bands.

    Parameters
    ----------
    sweep_dir : path
        Sweep folder.
    case : int
        Case index (see ``sweep.nc`` coordinate ``case``).
    scale, unit : float, str
        Display scale of the observable and its unit label (default metres shown in um).
    """
    ds = _open(Path(sweep_dir))
    v = ds["value"].values
    fig = new_figure((10.5, 5.2), layout="constrained")
    ax, band = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [6, 1]})
    colours = {"up": "#1f1f1f", "down": "#ff7f0e"}
    for di, d in enumerate(ds["direction"].values):
        pc = ds["poincare"].values[case, di] * scale  # (value, n)
        done = ds["done"].values[case, di]
        xs = np.repeat(v[done], pc.shape[1])
        ys = pc[done].ravel()
        ok = np.isfinite(ys)
        ax.plot(xs[ok], ys[ok], ".", ms=1.2, color=colours.get(str(d), "k"), alpha=0.5, rasterized=True)
        ax.plot([], [], "o", ms=3, color=colours.get(str(d), "k"), label=f"sweep {d}")
        labels = ds["label"].values[case, di]
        dv = np.median(np.diff(v)) if v.size > 1 else 1.0
        for x, lab, ok_ in zip(v, labels, done, strict=True):
            if ok_:
                band.bar(x, 0.9, width=dv, bottom=di, color=CLASS_COLOURS.get(_family(str(lab)), "w"), lw=0)
    band.set_yticks(np.arange(ds.sizes["direction"]) + 0.45, [str(d) for d in ds["direction"].values])
    band.set_ylim(0, ds.sizes["direction"])
    band.set_xlabel(_param_label(ds))
    ax.set_ylabel(f"Poincaré x_p ({unit})" if ds.attrs.get("observable", 0) == 0 else f"Poincaré ({unit})")
    ax.set_title(f"Bifurcation diagram, {ds['case'].values[case]}")
    # the legends beside the axes, never over the points (docs/analysis.md "Figures")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, title="Poincaré points")
    class_legend(band, ds["label"].values[case])
    return fig


def class_legend(ax, labels: Any) -> None:
    """The legend of the class bands beside ``ax`` (right, bottom-aligned): the classes that occur in
    ``labels`` (any shape; every class when none occurs)."""
    present = {_family(str(x)) for x in np.ravel(labels)}
    shown = {k: c for k, c in CLASS_COLOURS.items() if k in present} or CLASS_COLOURS
    handles = [Patch(color=c, label=k) for k, c in shown.items()]
    ax.legend(
        handles=handles, loc="lower left", bbox_to_anchor=(1.01, 0.0), fontsize=7, title="class (bands)"
    )


def _nearest(ds, value: float) -> int:
    return int(np.argmin(np.abs(ds["value"].values - value)))


def point_panels(
    sweep_dir: str | Path,
    values: Sequence[float],
    cases: Sequence[int] | None = None,
    direction: str = "up",
    scale: float = _UNIT_SCALE,
    unit: str = "um",
) -> Figure:
    """Orbit, Poincaré map and order spectrum at chosen parameter values (rows: value x case).

    Columns: orbit (coordinates 0 vs 1 of the stored Poincaré set, e.g. x_p vs y_p), Poincaré map
    (coordinate 0 against its velocity, coordinate 2), spectrum of the observable in mesh orders.
    """
    sweep_dir = Path(sweep_dir)
    ds = _open(sweep_dir)
    cases = list(range(ds.sizes["case"])) if cases is None else list(cases)
    if direction not in list(ds["direction"].values):
        raise ValueError(f"direction {direction!r} not in the sweep: {list(ds['direction'].values)}")
    # nearest swept values, each once (a coarse sweep may map several requested values to one)
    near = list(dict.fromkeys(float(ds["value"].values[_nearest(ds, val)]) for val in values))
    rows = [(val, c) for val in near for c in cases]
    fig = new_figure((12, 2.6 * len(rows)))
    axes = fig.subplots(len(rows), 3, squeeze=False)
    for r, (val, c) in enumerate(rows):
        i = _nearest(ds, val)
        chain = f"{c:03d}_{direction}"
        path = sweep_dir / "points" / chain / f"{i:05d}.npz"
        a0, a1, a2 = axes[r]
        if not path.exists():
            for a in axes[r]:
                a.text(0.5, 0.5, "not computed", ha="center", transform=a.transAxes)
            continue
        z = read_point(path)
        spec_json = sweep_dir / "sweep.json"
        if spec_json.exists():
            an = json.loads(spec_json.read_text()).get("analysis", {})
            an["poincare_coords"] = tuple(an.get("poincare_coords", (0,)))
            s = reclassify(z["scalars"], AnalysisSettings(**an))
        else:
            s = z["scalars"]
        if s["label"] == "failed":
            a0.text(0.05, 0.5, f"failed: {s['reason'][:80]}", transform=a0.transAxes, fontsize=7)
            continue
        title = f"{ds['case'].values[c]} @ {ds['value'].values[i]:g}: {s['label']}"
        orb = z["orbit"] * scale
        a0.plot(orb[:, 0], orb[:, 1], lw=0.6)
        a0.set_xlabel(f"x_p ({unit})")
        a0.set_ylabel(f"y_p ({unit})")
        a0.set_title(title, fontsize=8)
        pc = z["poincare"]
        if pc.shape[1] >= 3:  # phase portrait x_p vs vx_p with the Poincaré points on top
            a1.plot(orb[:, 0], z["orbit"][:, 2] * 1e3, lw=0.4, color="0.7")
            a1.plot(pc[:, 0] * scale, pc[:, 2] * 1e3, ".", ms=2.5, color="C3")
            a1.set_ylabel("vx_p (mm/s)")
        else:  # return map of the observable, at the scale of the orbit
            a1.plot(pc[:-1, 0] * scale, pc[1:, 0] * scale, ".", ms=2.5, color="C3")
            lo, hi = orb[:, 0].min(), orb[:, 0].max()
            a1.set_xlim(lo, hi)
            a1.set_ylim(lo, hi)
            a1.set_ylabel(f"next x_p ({unit})")
        a1.set_xlabel(f"x_p ({unit})")
        a1.set_title(f"Poincaré map, K = {s['K']:.2f}", fontsize=8)
        amp = np.maximum(z["spectrum"] * scale, 1e-12)
        a2.semilogy(z["orders"], amp, lw=0.7)
        a2.set_xlabel("order of mesh frequency")
        a2.set_ylabel(f"amplitude ({unit})")
        lam = s.get("lam_T")
        a2.set_title(
            f"spectrum, lambda T = {lam:.3g}" if lam is not None else "spectrum (no Lyapunov)", fontsize=8
        )
    fig.tight_layout()
    return fig


def amplitude_vs_parameter(
    sweep_dir: str | Path, coord: int = 0, scale: float = _UNIT_SCALE, unit: str = "um"
) -> Figure:
    """Peak-to-peak of a stored coordinate against the parameter, every case on one plot."""
    ds = _open(Path(sweep_dir))
    v = ds["value"].values
    fig = new_figure((9, 4.5))
    ax = fig.subplots()
    styles = {"up": "-", "down": "--"}
    for c, name in enumerate(ds["case"].values):
        colour = f"C{c}"
        for di, d in enumerate(ds["direction"].values):
            y = ds["ptp"].values[c, di, :, coord] * scale
            ax.plot(v, y, styles.get(str(d), ":"), color=colour, lw=1.1, label=f"{name} ({d})")
    ax.set_xlabel(_param_label(ds))
    ax.set_ylabel(f"peak-to-peak x_p ({unit})" if coord == 0 else f"peak-to-peak ({unit})")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Peak-to-peak pinion lateral displacement")
    return fig


def spread_values(sweep_dir: str | Path, n: int = 3) -> list[float]:
    """``n`` of a sweep's values spread over its range (first, middle, last): where
    ``gearcosim plot SWEEP_DIR`` draws the point panels of a sweep of any parameter.

    Parameters
    ----------
    sweep_dir : path
        Sweep folder (``sweep.nc``).
    n : int
        How many values (at most the number swept).
    """
    v = np.sort(_open(Path(sweep_dir))["value"].values)
    return sorted({float(v[i]) for i in np.linspace(0, v.size - 1, min(n, v.size)).round().astype(int)})


def sweep_figures(sweep_dir: str | Path, values: Sequence[float] = (2200, 5800, 7600)) -> dict[str, Figure]:
    """Every study figure of a sweep, by name: ``bifurcation_case<c>`` for each case, ``amplitude``
    and ``points_at_speeds``.

    Parameters
    ----------
    sweep_dir : path
        Sweep folder.
    values : sequence of float
        Parameter values (speeds, rpm) for the orbit / Poincaré / spectrum panels (source: 2200, 5800,
        7600 rpm).

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        Shown by a notebook as they are; saved with ``fig.savefig``.
    """
    sweep_dir = Path(sweep_dir)
    figs = {
        f"bifurcation_case{c}": bifurcation_diagram(sweep_dir, c)
        for c in range(_open(sweep_dir).sizes["case"])
    }
    figs["amplitude"] = amplitude_vs_parameter(sweep_dir)
    figs["points_at_speeds"] = point_panels(sweep_dir, values)
    return figs


#: Resolution of each written study figure (dpi); the point panels are the largest.
_DPI = {"points_at_speeds": 110}


def study_figures(
    sweep_dir: str | Path, out_dir: str | Path | None = None, values: Sequence[float] = (2200, 5800, 7600)
) -> dict[str, Any]:
    """Write every study figure (:func:`sweep_figures`) as PNG; returns name -> path.

    Parameters
    ----------
    sweep_dir : path
        Sweep folder.
    out_dir : path, optional
        Figure folder (default ``<sweep_dir>/figures``).
    values : sequence of float
        Parameter values (speeds, rpm) for the orbit / Poincaré / spectrum panels (source: 2200, 5800,
        7600 rpm).
    """
    sweep_dir = Path(sweep_dir)
    out = Path(out_dir) if out_dir is not None else sweep_dir / "figures"
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Any] = {}
    for name, fig in sweep_figures(sweep_dir, values).items():
        p = out / f"{name}.png"
        fig.savefig(p, dpi=_DPI.get(name, 130))
        paths[name] = p
    return paths
