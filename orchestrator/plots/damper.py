"""Figures of the damper films: force–eccentricity curves and pressure fields.

Each function returns its :class:`matplotlib.figure.Figure` and writes it to ``path`` when one is given
(:mod:`gearcosim.plots.canvas`: no pyplot, no backend switch).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.plots.canvas import new_figure
from matplotlib.figure import Figure

__all__ = ["plot_compare", "plot_curves", "plot_field"]


def _save(fig: Figure, path: str | Path | None) -> Figure:
    """Write ``fig`` to ``path`` (its folder made) when a path is given; returns ``fig``."""
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=130)
    return fig


#: Smallest y span of a force panel, as a share of the largest |F| of the figure: a component that
#: is zero to rounding (Fr of the 2pi film, ~1e-13 N) is drawn as the flat line it is, not as noise
#: blown up to the full height.
MIN_SPAN = 0.02


def plot_curves(curves: dict[str, list[dict]], path: str | Path | None = None, title: str = "") -> Figure:
    """Fr, Ft and |F| (N) against eps for each named curve.

    Each panel spans at least :data:`MIN_SPAN` of the largest force of the figure, with plain tick
    labels (no offset). Returns the figure, written to ``path`` when given.
    """
    fig = new_figure((13, 4), layout="constrained")
    axes = fig.subplots(1, 3)
    keys = ("Fr", "Ft", "F")
    scale = max((abs(r[k]) for rows in curves.values() for r in rows for k in keys), default=0.0)
    for name, rows in curves.items():
        eps = [r["eps"] for r in rows]
        for ax, key in zip(axes, keys, strict=True):
            ax.plot(eps, [r[key] for r in rows], "o-", ms=3, label=name)
    for ax, key, lab in zip(axes, keys, ("Fr (along e) [N]", "Ft (along whirl) [N]", "|F| [N]"), strict=True):
        ax.set_xlabel("eccentricity ratio eps")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
        ax.legend()
        _at_least(ax, [r[key] for rows in curves.values() for r in rows], MIN_SPAN * scale)
    fig.suptitle(title)
    return _save(fig, path)


def _at_least(ax, values: list[float], span: float) -> None:
    """Widen ``ax``'s y-limits to at least ``span`` about the middle of ``values``; plain tick labels."""
    ax.ticklabel_format(axis="y", style="plain", useOffset=False)
    if not values or span <= 0:
        return
    lo, hi = min(values), max(values)
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - 0.5 * span, mid + 0.5 * span)


def plot_compare(
    curves: dict[str, list[dict]],
    path: str | Path | None = None,
    title: str = "",
    measures: dict[str, float] | None = None,
) -> Figure:
    """ERSFD vs FLSFD: |F| against eps (log scale) and |F| normalised by its value at eps = 0.5.

    Returns the figure, written to ``path`` when given.
    """
    fig = new_figure((12, 4.5), layout="constrained")
    axes = fig.subplots(1, 2)
    for name, rows in curves.items():
        eps = np.array([r["eps"] for r in rows])
        F = np.array([r["F"] for r in rows])
        lab = name if not measures else f"{name}: |F|(0.9)/|F|(0.7) = {measures[name]:.2f}"
        axes[0].semilogy(eps[eps > 0], F[eps > 0], "o-", ms=3, label=lab)
        axes[1].plot(eps, F / np.interp(0.5, eps, F), "o-", ms=3, label=name)
    e = np.linspace(0, 0.95, 50)
    axes[1].plot(e, e / 0.5, "k:", label="linear in eps")
    for ax in axes:
        ax.axvspan(0.7, 0.95, color="0.9", zorder=0)
        ax.set_xlabel("eccentricity ratio eps")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("|F| on the journal [N]")
    axes[1].set_ylabel("|F| / |F|(eps = 0.5)")
    axes[1].set_ylim(0, min(10, axes[1].get_ylim()[1]))
    fig.suptitle(title)
    return _save(fig, path)


def _film_map(ax, film, label: str, vmax: float):
    mesh = None
    for k in range(film.theta.shape[0]):
        th = np.degrees(film.theta[k])
        for shift in _wraps(th):  # a cavity across 0 / 360 deg is drawn on both sides
            mesh = ax.pcolormesh(
                th + shift,
                1e3 * film.z,
                film.p[k].T / 1e3,
                shading="gouraud",
                cmap="viridis",
                vmin=0.0 if film.p.min() >= 0 else -vmax / 1e3,
                vmax=vmax / 1e3,
            )
    ax.set_xlim(0.0, 360.0)
    ax.set_ylabel("z [mm]")
    ax.set_title(label, fontsize=9)
    return mesh


def _wraps(th_deg: np.ndarray) -> list[float]:
    """Shifts (deg) that bring every part of an angle range into [0, 360]."""
    shifts = [0.0]
    if th_deg.min() < 0.0:
        shifts.append(360.0)
    if th_deg.max() > 360.0:
        shifts.append(-360.0)
    return shifts


def plot_field(field: Any, path: str | Path | None = None, title: str = "") -> Figure:
    """Pressure maps p(theta, z) of each film (kPa) and the mid-plane pressure against theta.

    ``field`` is an :class:`ersfd.ERSFDField` (inner + outer) or an :class:`ersfd.FilmField`. Returns
    the figure, written to ``path`` when given.
    """
    films = (
        [("inner film", field.inner), ("outer film", field.outer)]
        if hasattr(field, "inner")
        else [("film", field)]
    )
    fig = new_figure((11, 2.6 * (len(films) + 1)), layout="constrained")
    axes = fig.subplots(len(films) + 1, 1, sharex=True)
    for ax, (name, film) in zip(axes, films, strict=False):
        vmax = max(float(np.abs(film.p).max()), 1e-12)
        mesh = _film_map(ax, film, f"{name}: p_max = {film.p.max() / 1e3:.4g} kPa", vmax)
        fig.colorbar(mesh, ax=ax, label="p [kPa]")
    ax = axes[-1]
    for name, film in films:
        jm = film.p.shape[2] // 2
        for k in range(film.theta.shape[0]):
            th = np.degrees(film.theta[k])
            for shift in _wraps(th):
                ax.plot(
                    th + shift,
                    film.p[k, :, jm] / 1e3,
                    color="C0" if "outer" not in name else "C1",
                    label=name if (k == 0 and shift == 0.0) else None,
                )
    ax.set_xlim(0.0, 360.0)
    ax.set_xlabel("theta [deg]")
    ax.set_ylabel("p(z = 0) [kPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)
