"""Campbell diagram of the gear pair (a :class:`matplotlib.figure.Figure`: :mod:`gearcosim.plots.canvas`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.plots.canvas import new_figure
from matplotlib.figure import Figure

__all__ = ["campbell_figure", "plot_campbell"]


def plot_campbell(
    data: dict, modal: Any, crits: list, path: str | Path, source_rpm: tuple[float, ...] = (2200.0, 4200.0)
) -> Path:
    """Write the Campbell diagram (:func:`campbell_figure`) to ``path``; returns the path."""
    path = Path(path)
    campbell_figure(data, modal, crits, source_rpm).savefig(path)
    return path


def campbell_figure(
    data: dict, modal: Any, crits: list, source_rpm: tuple[float, ...] = (2200.0, 4200.0)
) -> Figure:
    """Draw the Campbell diagram: modes (solid: mesh-coupled, dashed: support modes the mesh cannot
    excite), mesh-order lines ``k z_p rpm / 60``, critical speeds (markers) and the source's criticals.

    Parameters
    ----------
    data : dict
        :func:`gearpair.campbell` output.
    modal : gearpair.ModalResult
    crits : list of gearpair.CriticalSpeed
    source_rpm : tuple of float
        The source's critical speeds (rpm), drawn as dotted lines.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = new_figure((8, 5.5), dpi=120)
    ax = fig.subplots()
    rpm = data["rpm"]
    ymax = 1.1 * max(data["modes_hz"].max(), 1.0)
    ax.set_xlim(rpm[0], rpm[-1])
    ax.set_ylim(0, ymax)
    labelled: list[float] = []
    for i in range(data["modes_hz"].shape[1]):
        coupled = modal.mesh_energy[i] > 1e-6
        color = "C0" if coupled else "0.55"
        ax.plot(rpm, data["modes_hz"][:, i], color=color, ls="-" if coupled else "--", lw=1.4)
        f = float(modal.f_hz[i])
        same = [j for j in range(len(modal.f_hz)) if abs(modal.f_hz[j] - f) < 1e-6 * f]
        if any(abs(f - g) < 1e-6 * f for g in labelled):
            continue
        labelled.append(f)
        names = "/".join(str(j) for j in same)
        ax.annotate(
            f"mode {names}: {f:.0f} Hz{'' if coupled else ' (support, not mesh-excited)'}",
            (rpm[-1], data["modes_hz"][-1, i]),
            fontsize=7,
            ha="right",
            va="bottom",
            color=color,
        )
    for k, line in zip(data["orders"], data["orders_hz"], strict=True):
        ax.plot(rpm, line, color="C3", lw=1.0)
        j = int(np.clip(np.searchsorted(line, 0.9 * ymax) - 1, 0, len(rpm) - 1))
        ax.annotate(f"{k:g}x mesh", (rpm[j], line[j]), fontsize=8, color="C3", ha="right", va="bottom")
    for c in crits:
        ax.plot(c.rpm, c.f_hz, "o", ms=5, mfc="C1" if c.mesh_coupled else "white", mec="C1")
    for r in source_rpm:
        ax.axvline(r, color="k", ls=":", lw=1.0)
        ax.annotate(
            f"source ~{r:.0f} rpm", (r, 0.02 * ymax), rotation=90, fontsize=7, ha="right", va="bottom"
        )
    ax.set_xlabel("pinion speed (rpm)")
    ax.set_ylabel("frequency (Hz)")
    ax.set_title("Campbell diagram, 8-DOF spiral bevel pair (mesh at k_m, rigid mode excluded)", fontsize=9)
    fig.tight_layout()
    return fig
