"""The continuation figure: stable and unstable branches and their bifurcations, over a brute-force sweep.

``branch.png`` (:func:`branch_figure`): top, the observable at the Poincaré section (pinion x in um for
the gear system) against the parameter, each branch segment a line per section crossing of its
period (period 1 blue, 2 green, 4 purple, 8 brown), solid where the orbit is stable and dashed where
it is not; folds (squares), period-doublings (diamonds), Neimark-Sacker points (circles), filled
where the crossing is smooth, large and red where the orbit gains or loses stability there (what a
brute-force sweep can see), small and grey between unstable orbits. Bottom, the peak-to-peak of the
observable (log scale). With a sweep folder (``--over``) its Poincaré points (up black, down orange
dots) and peak-to-peak are drawn underneath, and the class band of each brute-force direction between
the two panels (without one there is no band). The legends sit beside the panels, not over the data.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from gearcosim.scenario.schema import key_unit
from gearcosim.study.continuation.spec import ContinuationError
from gearcosim.study.continuation.storage import require_branch
from gearcosim.study.spec import SweepSpec

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["branch_figure", "branch_plot", "match_case", "observable"]

PERIOD_COLOURS = {1: "#1f77b4", 2: "#2ca02c", 4: "#9467bd", 8: "#8c564b"}
MARKERS = {"fold": "s", "branch-point": "X", "period-doubling": "D", "neimark-sacker": "o"}
_SCALE = 1e6  # m -> um


def _scenario_value(data: Mapping[str, Any], key: str) -> list[Any]:
    """Values of a dotted parameter key (``unit.param`` or ``builtin.param``) in scenario data."""
    unit, _, name = key.partition(".")
    units = data.get("units", {}) if isinstance(data.get("units"), Mapping) else {}
    names = (
        [unit]
        if unit in units
        else [u for u, s in units.items() if isinstance(s, Mapping) and s.get("fmu") == unit]
    )
    return [units[u].get("parameters", {}).get(name) for u in names]


def match_case(sweep_dir: str | Path, data: Mapping[str, Any]) -> int | None:
    """The case of a sweep folder whose parameters the scenario data has (None when not exactly one)."""
    info = (
        json.loads((Path(sweep_dir) / "sweep.json").read_text())
        if (Path(sweep_dir) / "sweep.json").exists()
        else {}
    )
    cases = info.get("cases") or [{}]
    hits = []
    for i, case in enumerate(cases):
        ok = True
        for k, v in SweepSpec.case_parameters(case).items():
            vals = _scenario_value(data, k)
            if not vals or any(x is None or not np.isclose(float(x), float(v)) for x in vals):
                ok = False
                break
        if ok:
            hits.append(i)
    return hits[0] if len(hits) == 1 else None


def observable(bif: Mapping[str, Any]) -> bool:
    """A bifurcation where the orbit gains or loses stability (the ones a brute-force sweep can see)."""
    return bool(bif.get("stable_before", True) != bif.get("stable_after", True))


def _runs(points: list[dict[str, Any]]) -> list[tuple[bool, list[dict[str, Any]]]]:
    """Consecutive points of equal stability, each run sharing its end points with the next."""
    out: list[tuple[bool, list[dict[str, Any]]]] = []
    for p in points:
        if out and out[-1][0] == p["stable"]:
            out[-1][1].append(p)
        else:
            if out:
                out[-1][1].append(p)
            out.append((p["stable"], [p]))
    return out


def branch_figure(out_dir: str | Path, *, over: str | Path | None = None, case: int | None = None) -> Path:
    """Write ``branch.png`` (:func:`branch_plot`) into a continuation folder; returns its path.

    Parameters and errors as :func:`branch_plot`.
    """
    path = Path(out_dir) / "branch.png"
    branch_plot(out_dir, over=over, case=case).savefig(path, dpi=120)
    return path


def branch_plot(out_dir: str | Path, *, over: str | Path | None = None, case: int | None = None) -> Figure:
    """The continuation figure of a folder (the module docstring), as a :class:`matplotlib.figure.Figure`
    (no pyplot, no backend switch: :mod:`gearcosim.plots.canvas`).

    Parameters
    ----------
    out_dir : path
        The continuation folder (``branch.json``).
    over : path, optional
        A brute-force sweep folder (``sweep.nc``) of the same parameter, drawn underneath.
    case : int, optional
        Its case to draw (default: the only case, or 0).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ContinuationError
        No ``branch.json``; ``over`` is no sweep folder, sweeps another parameter or has no such case.
    """
    from gearcosim.plots.canvas import new_figure

    out = Path(out_dir)
    br = require_branch(out)
    # the class band only over a sweep (without one it would stay empty); legends beside the axes
    if over is not None:
        fig = new_figure((11.5, 7.5), layout="constrained")
        ax, band, amp = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [5, 0.8, 3]})
    else:
        fig = new_figure((11.5, 6.8), layout="constrained")
        ax, amp = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [5, 3]})
    title = f"Continuation, {br.get('scenario', {}).get('name', out.name)}"
    if over is not None:
        ds, c = _sweep(over, br["parameter"], case)
        title += f", over the sweep's case {ds['case'].values[c]!s}"
        _draw_sweep(ax, band, amp, ds, c)
    _draw_branches(ax, amp, br["points"])
    _draw_bifurcations(ax, amp, br["bifurcations"])
    ax.set_ylabel("Poincaré x_p (um)" if br.get("observable", 0) == 0 else "Poincaré observable (um)")
    ax.set_title(title)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    amp.set_yscale("log")
    amp.set_ylabel("peak-to-peak (um)")
    unit = key_unit(br["parameter"])
    amp.set_xlabel("speed (rpm)" if br["parameter"].endswith("speed_rpm") else f"{br['parameter']} ({unit})")
    amp.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    return fig


def _draw_sweep(ax: Any, band: Any, amp: Any, ds: Any, c: int) -> None:
    """The brute-force sweep ``ds`` (its case ``c``) underneath: its Poincaré points on ``ax``, its
    peak-to-peak on ``amp`` and the class band of each direction on ``band``."""
    from gearcosim.study.figures import CLASS_COLOURS, class_legend

    v = ds["value"].values
    colours = {"up": "#1f1f1f", "down": "#ff7f0e"}
    dv = float(np.median(np.diff(v))) if v.size > 1 else 1.0
    for di, d in enumerate(ds["direction"].values):
        pc = ds["poincare"].values[c, di] * _SCALE
        done = ds["done"].values[c, di]
        xs, ys = np.repeat(v[done], pc.shape[1]), pc[done].ravel()
        ok = np.isfinite(ys)
        col = colours.get(str(d), "k")
        ax.plot(xs[ok], ys[ok], ".", ms=1.0, color=col, alpha=0.35, rasterized=True)
        ax.plot([], [], "o", ms=3, color=col, alpha=0.6, label=f"brute force {d}")
        ptp = ds["ptp"].values[c, di, :, 0] * _SCALE
        amp.plot(v[done], ptp[done], "o", ms=2.2, color=col, alpha=0.6, label=f"brute force {d}")
        for x, lab, ok_ in zip(v, ds["label"].values[c, di], done, strict=True):
            if ok_:
                fam = "period-k" if str(lab).startswith("period-") and str(lab) != "period-1" else str(lab)
                band.bar(x, 0.9, width=dv, bottom=di, color=CLASS_COLOURS.get(fam, "w"), lw=0)
    band.set_yticks(np.arange(ds.sizes["direction"]) + 0.45, [str(d) for d in ds["direction"].values])
    band.set_ylim(0, ds.sizes["direction"])
    class_legend(band, ds["label"].values[c])


def _draw_branches(ax: Any, amp: Any, points: list[dict[str, Any]]) -> None:
    """The branch segments of ``points`` (``branch.json``): their Poincaré crossings on ``ax`` and
    peak-to-peak on ``amp``, solid where stable, dashed where not, one colour per period."""
    by_seg: dict[str, list[dict[str, Any]]] = {}
    for p in points:
        by_seg.setdefault(p["segment"], []).append(p)
    shown = set()
    for _, pts in by_seg.items():
        k = pts[0]["period"]
        col = PERIOD_COLOURS.get(k, "#7f7f7f")
        for stable, run in _runs(pts):
            x = [p["value"] for p in run]
            style = "-" if stable else "--"
            lw = 1.6 if stable else 0.9
            label = f"period-{k} {'stable' if stable else 'unstable'}"
            for j in range(k):
                y = [p["poincare"][j] * _SCALE for p in run]
                ax.plot(x, y, style, color=col, lw=lw, label=None if (label in shown or j) else label)
            amp.plot(
                x,
                [p["ptp"] * _SCALE for p in run],
                style,
                color=col,
                lw=lw,
                label=None if label in shown else label,
            )
            shown.add(label)


def _draw_bifurcations(ax: Any, amp: Any, bifurcations: list[dict[str, Any]]) -> None:
    """The bifurcations (``branch.json``) on ``ax`` and ``amp``: large and red where the orbit gains
    or loses stability, small and grey between unstable orbits, filled where the crossing is smooth."""
    for kind, marker in MARKERS.items():
        for smooth in (True, False):
            for seen in (True, False):
                sel = [
                    b
                    for b in bifurcations
                    if b["type"] == kind and b["smooth"] == smooth and observable(b) == seen
                ]
                if not sel:
                    continue
                col = "crimson" if seen else "0.55"
                face = col if smooth else "none"
                ms = 6 if seen else 3.5
                marker_label: str | None = None
                if seen:
                    marker_label = f"{kind}{'' if smooth else ' (multiplier jumps)'}"
                elif smooth and not any(x.get_label() == "on unstable orbits" for x in ax.lines):
                    marker_label = "on unstable orbits"
                ax.plot(
                    [b["value"] for b in sel],
                    [b["poincare"][0] * _SCALE for b in sel],
                    marker,
                    ms=ms,
                    mfc=face,
                    mec=col,
                    ls="none",
                    label=marker_label,
                )
                amp.plot(
                    [b["value"] for b in sel],
                    [b["ptp"] * _SCALE for b in sel],
                    marker,
                    ms=ms - 1,
                    mfc=face,
                    mec=col,
                    ls="none",
                )


def _sweep(sweep_dir: str | Path, parameter: str, case: int | None) -> tuple[Any, int]:
    import xarray as xr

    nc = Path(sweep_dir) / "sweep.nc"
    if not nc.exists():
        raise ContinuationError(
            f"--over {sweep_dir}: no sweep.nc there (a folder of 'gearcosim run' with a [sweep])"
        )
    ds = xr.load_dataset(nc, engine="h5netcdf")
    if ds.attrs.get("parameter") != parameter:
        raise ContinuationError(
            f"--over {sweep_dir}: the sweep varies {ds.attrs.get('parameter')!r}, the continuation "
            f"{parameter!r}"
        )
    n = ds.sizes["case"]
    c = 0 if case is None else case
    if not 0 <= c < n:
        raise ContinuationError(f"--over-case {case}: the sweep has cases 0..{n - 1}")
    return ds, c
