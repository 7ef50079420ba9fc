"""The report's "Continuation" section: the bifurcations of the continued orbits beside the brute-force
study and the source's claims (docs/design.md section 9).

:func:`continuation_section` reads continuation folders (``branch.json``, from ``gearcosim continue``)
and, optionally, the study's sweep folder. For each branch it lists the bifurcations at which the orbit
gains or loses stability (the ones a brute-force sweep can see), each beside the nearest change of the
brute-force study along a sweep direction: a class change between neighbouring speeds, or a jump
(the peak-to-peak changes by more than 30 % between neighbours), with the distance in grid steps.
Then the three claims of the source that concern bifurcations: the jump near 5000 rpm (0.15 mm), the
period-doubling route into chaos at 7100 rpm and the quasi-periodicity near 5600 rpm (0.20 mm).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["brute_force_changes", "continuation_section", "nearest_change"]

#: Neighbouring peak-to-peak values differing by more than this factor count as a jump.
JUMP_RATIO = 1.3
#: The claims about bifurcations: (claim, bifurcation type, speed, window half-width), rpm.
CLAIMS = (
    ("jump near 5000 rpm (h_boss 0.15 mm)", "fold", 5000.0, 300.0),
    ("period-doubling route into chaos at 7100 rpm (0.20 mm)", "period-doubling", 7100.0, 300.0),
    ("quasi-periodicity near 5600 rpm (0.20 mm)", "neimark-sacker", 5600.0, 300.0),
)


def _family(label: str) -> str:
    return "period-k" if label.startswith("period-") and label != "period-1" else label


def brute_force_changes(sweep_dir: str | Path, case: int = 0) -> tuple[list[dict[str, Any]], float]:
    """Class changes and jumps between neighbouring values of each direction of a sweep's case.

    Returns
    -------
    changes, step
        ``{direction, lo, hi, kind ("class" or "jump"), from, to}`` and the grid step.
    """
    import xarray as xr

    ds = xr.load_dataset(Path(sweep_dir) / "sweep.nc", engine="h5netcdf")
    v = ds["value"].values
    out = []
    for di, d in enumerate(ds["direction"].values):
        lab = ds["label"].values[case, di]
        ptp = ds["ptp"].values[case, di, :, 0]
        done = ds["done"].values[case, di]
        for i in range(v.size - 1):
            if not (done[i] and done[i + 1]):
                continue
            a, b = _family(str(lab[i])), _family(str(lab[i + 1]))
            if a != b:
                out.append(
                    {
                        "direction": str(d),
                        "lo": float(v[i]),
                        "hi": float(v[i + 1]),
                        "kind": "class",
                        "from": a,
                        "to": b,
                    }
                )
            elif np.isfinite(ptp[i]) and np.isfinite(ptp[i + 1]) and min(ptp[i], ptp[i + 1]) > 0:
                r = max(ptp[i], ptp[i + 1]) / min(ptp[i], ptp[i + 1])
                if r > JUMP_RATIO:
                    out.append(
                        {
                            "direction": str(d),
                            "lo": float(v[i]),
                            "hi": float(v[i + 1]),
                            "kind": "jump",
                            "from": a,
                            "to": f"{a} (x{r:.2g} in p-p)",
                        }
                    )
    step = float(np.median(np.diff(v))) if v.size > 1 else 1.0
    return out, step


def nearest_change(value: float, changes: Iterable[dict[str, Any]], step: float) -> tuple[dict | None, float]:
    """The brute-force change nearest to ``value`` and the distance in grid steps (0 inside its interval)."""
    best, dist = None, np.inf
    for c in changes:
        d = 0.0 if c["lo"] <= value <= c["hi"] else min(abs(value - c["lo"]), abs(value - c["hi"]))
        if d < dist:
            best, dist = c, d
    return best, dist / step


def _observable(b: dict[str, Any]) -> bool:
    return bool(b.get("stable_before", True) != b.get("stable_after", True))


def _fmt_mu(m: list[float]) -> str:
    return f"{m[0]:+.3f}{m[1]:+.3f}i" if m[1] else f"{m[0]:+.4f}"


def continuation_section(
    branch_dirs: Iterable[str | Path], sweep_dir: str | Path | None = None, case: int | None = None
) -> list[str]:
    """Markdown lines of the section "Continuation" (empty when no branch folder holds ``branch.json``)."""
    branches = []
    for d in branch_dirs:
        p = Path(d) / "branch.json"
        if p.exists():
            branches.append((Path(d), json.loads(p.read_text())))
    if not branches:
        return []
    changes: list[dict[str, Any]] = []
    step = 1.0
    if sweep_dir is not None and (Path(sweep_dir) / "sweep.nc").exists():
        changes, step = brute_force_changes(sweep_dir, case or 0)
    lines = [
        "## Continuation",
        "",
        "Periodic orbits continued in speed by shooting and pseudo-arclength steps, their stability from "
        'their Floquet multipliers (`gearcosim continue`, docs/analysis.md "Continuation"). The orbits '
        "are those of the mesh-periodic system (mass eccentricity off); a bifurcation is listed where the "
        "orbit gains or loses stability (the ones a brute-force sweep can see), beside the nearest class "
        "change or jump of the brute-force sweep"
        + (f" (grid step {step:g} rpm)." if changes else " (no sweep folder given)."),
        "",
    ]
    for folder, br in branches:
        lines += _branch_summary(folder, br)
        lines += _bifurcation_table(br, changes, step)
        lines += _claim_lines(br)
    return lines


def _branch_summary(folder: Path, br: dict[str, Any]) -> list[str]:
    """The paragraph on the branch ``br`` (``branch.json`` of ``folder``): orbits, coverage, stability."""
    pts = br["points"]
    k0 = br["period"]
    main = [p for p in pts if p["period"] == k0]
    stable = [p for p in main if p["stable"]]
    lo, hi = br["range"]
    return [
        f"**{br.get('scenario', {}).get('name', folder.name)}** ({folder.name}): {len(pts)} orbits, "
        f"{100 * br['coverage']:.0f} % of {lo:g}-{hi:g} rpm covered by the period-{k0} branch, "
        f"{len(stable)} of its {len(main)} points stable (largest |mu| "
        f"{max((p['max_abs_multiplier'] for p in main), default=float('nan')):.3f}); "
        f"{len(br['bifurcations'])} bifurcations, "
        f"{sum(_observable(b) for b in br['bifurcations'])} of them where the stability changes; "
        f"{br.get('compute_seconds', br.get('wall_seconds', float('nan'))):.0f} s of computing.",
        "",
    ]


def _bifurcation_table(br: dict[str, Any], changes: list[dict[str, Any]], step: float) -> list[str]:
    """The table of the branch's bifurcations where the stability changes, each beside the nearest of
    the brute-force ``changes`` (grid ``step``, rpm); empty when there are none."""
    seen = [b for b in br["bifurcations"] if _observable(b)]
    if not seen:
        return []
    lines = [
        "| type | speed (rpm) | period | multiplier | stability | nearest brute-force change | steps |",
        "|---|---|---|---|---|---|---|",
    ]
    for b in sorted(seen, key=lambda x: x["value"]):
        c, dist = nearest_change(b["value"], changes, step) if changes else (None, np.inf)
        where = (
            f"{c['direction']} {c['lo']:g}-{c['hi']:g}: {c['from']} -> {c['to']}" if c is not None else "-"
        )
        smooth = "" if b["smooth"] else " (jumps)"
        lines.append(
            f"| {b['type']}{smooth} | {b['value']:.1f} | {b['period']} | "
            f"{_fmt_mu(b['multiplier'])} | "
            f"{'stable' if b['stable_before'] else 'unstable'} -> "
            f"{'stable' if b['stable_after'] else 'unstable'} | {where} | "
            f"{'-' if not np.isfinite(dist) else f'{dist:.1f}'} |"
        )
    lines.append("")
    return lines


def _claim_lines(br: dict[str, Any]) -> list[str]:
    """The branch's bifurcations against the source's claims (:data:`CLAIMS`)."""
    lines = ["Against the source's claims:", ""]
    for claim, kind, speed, width in CLAIMS:
        near = [b for b in br["bifurcations"] if b["type"] == kind and abs(b["value"] - speed) <= width]
        if near:
            items = ", ".join(
                f"{b['value']:.0f} rpm (period {b['period']}, "
                f"{'stability changes' if _observable(b) else 'between unstable orbits'})"
                for b in sorted(near, key=lambda x: x["value"])
            )
            lines.append(f"- {claim}: {kind} within +-{width:.0f} rpm at {items}.")
        else:
            any_kind = sorted(b["value"] for b in br["bifurcations"] if b["type"] == kind)
            rest = (
                f"; the nearest at {min(any_kind, key=lambda x: abs(x - speed)):.0f} rpm" if any_kind else ""
            )
            lines.append(f"- {claim}: no {kind} within +-{width:.0f} rpm{rest}.")
    lines.append("")
    return lines
