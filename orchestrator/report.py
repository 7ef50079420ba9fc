"""The study report: each claim of DESIGN.md section 9 beside our measured result.

:func:`write_report` reads a sweep folder (``sweep.nc``, point files, ``sweep.json``), the optional
sensitivity sweep beside it (``sensitivity/``) and measures the damper claims directly with the
``ersfd`` models; it writes ``report.md`` with the figures of :mod:`gearcosim.study_plots`.

Verdict rules (model decisions; also in ``docs/analysis.md``). Speed bands are the source's; a point's
class is the one the measures gave (``unclassified`` counts as "not the claimed class"):

- a band claim ("chaos 7100-8200 rpm") *agrees* when at least half of the swept points in the band (up
  and down chains together) have the claimed class, *differs* when none has it, otherwise *differs
  (partly)* with the share; "period-1 above 8200 rpm" needs >= 80 %;
- "no chaos" agrees when no point of the case is chaotic;
- amplitude claims compare the peak-to-peak of pinion x between cases at every speed (up chains):
  "larger" / "smallest" agree when they hold at >= 70 % of the speeds;
- a jump agrees when, within +-300 rpm of the claimed speed, the up and down chains differ by > 30 % in
  peak-to-peak, or neighbouring points of one chain jump by more than a factor 2;
- the 7600 rpm values are compared by ordering (the numbers cannot match: our parameters fill gaps);
- any verdict on a sweep coarser than the study (spacing > 50 rpm, < 1024 recorded or < 500 transient
  periods) becomes *cannot tell (coarse)* with the indicative verdict in the reason.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Claim", "damper_claims", "damper_figures", "study_claims", "write_report"]


@dataclass
class Claim:
    """One claim of the source set against our result."""

    claim: str
    ours: str
    verdict: str  # "agrees" | "differs" | "differs (partly)" | "cannot tell"
    reason: str = ""


# ----------------------------------------------------------------------------------------------------
# damper claims, measured with the full film models
# ----------------------------------------------------------------------------------------------------
def damper_claims(eps: float = 0.5, beta: float = 0.3, whirl_rpm: float = 5000.0) -> list[Claim]:
    """Claims 1-2 of DESIGN.md 9 measured on circular centred orbits (baseline ERSFD vs FLSFD)."""
    try:
        from gearcosim.commands.damper import build_model, linearity, orbit_curve
    except ImportError as exc:  # pragma: no cover - the damper command is another helper's
        return [Claim("ERSFD pressure and force claims", "not measured", "cannot tell", f"{exc}")]
    omega = whirl_rpm * 2 * math.pi / 60
    out: list[Claim] = []
    # --- claim 1: pressure field segmented, peaks off the offset line, asymmetric along it
    er = build_model("ersfd", {}, "pi")
    fl = build_model("flsfd", {}, "pi")
    state = _whirl_state(er.params.c1, eps, beta, omega)
    fld = er.pressure_field(*state).inner
    p_cav = fld.p.max(axis=(1, 2))  # peak per cavity
    th = fld.theta  # (n_cav, n_t)
    edge_p = float(np.abs(fld.p[:, [0, -1], :]).max())
    centres = np.angle(np.exp(1j * th.mean(axis=1)))
    on_line = int(np.argmin(np.abs(np.angle(np.exp(1j * (centres - beta))))))
    peak = int(np.argmax(p_cav))
    asym_er = _mirror_asymmetry(fld.theta.ravel(), fld.p.max(axis=2).ravel(), beta)
    ffl = fl.pressure_field(*state)
    asym_fl = _mirror_asymmetry(ffl.theta.ravel(), ffl.p.max(axis=-1).ravel(), beta)
    seg = edge_p == 0.0
    off = peak != on_line
    out.append(
        Claim(
            "ERSFD inner pressure segmented by bosses, peaks in cavities off the offset line, "
            "asymmetric along it",
            f"eps = {eps}, circular whirl {whirl_rpm:g} rpm: p = 0 at every boss edge ({seg}); peak in "
            f"cavity {peak} (centre {math.degrees(centres[peak]):.0f} deg), offset line in cavity {on_line} "
            f"({math.degrees(beta):.0f} deg); mirror asymmetry about the line {asym_er:.2f} "
            f"(FLSFD {asym_fl:.2f}; 0 symmetric, 1 one-sided)",
            "agrees" if (seg and off and asym_er > 0.1) else "differs",
            "segmentation holds by construction (p = 0 at the bosses is a boundary condition); peak "
            "position and asymmetry are results. Under a pi film the plain SFD is one-sided too, so the "
            "asymmetry is not special to the ERSFD in our model.",
        )
    )
    # --- claim 2: force more linear in eps than the FLSFD, most visibly above 0.7
    eps_list = [0.1, 0.3, 0.5, 0.6, 0.7, 0.8, 0.9]
    ce, cf = orbit_curve(er, eps_list, beta, omega), orbit_curve(fl, eps_list, beta, omega)
    le, lf = linearity(ce), linearity(cf)
    le_lo, lf_lo = linearity(ce, 0.3, 0.5), linearity(cf, 0.3, 0.5)
    out.append(
        Claim(
            "ERSFD force grows more linearly with eps than the FLSFD, most visibly for eps > 0.7",
            f"|F|(0.9)/|F|(0.7) = {le:.2f} (ERSFD) vs {lf:.2f} (FLSFD), linear = 1.29; "
            f"|F|(0.5)/|F|(0.3) = {le_lo:.2f} vs {lf_lo:.2f} (linear 1.67)",
            "agrees" if (abs(le - 9 / 7) < abs(lf - 9 / 7) and lf / le > lf_lo / le_lo) else "differs",
            "full Reynolds models (pi film, default grids), circular centred orbits",
        )
    )
    return out


def _whirl_state(c: float, eps: float, beta: float, omega: float) -> tuple[float, float, float, float]:
    """Journal state ``(x, y, vx, vy)`` (m, m/s) on a circular centred orbit: eccentricity ``eps c`` at
    attitude ``beta`` (rad, from the x axis), whirling in +theta at ``omega`` (rad/s)."""
    e = eps * c
    return (e * math.cos(beta), e * math.sin(beta), -e * omega * math.sin(beta), e * omega * math.cos(beta))


def damper_figures(
    out_dir: str | Path, eps: float = 0.5, beta: float = 0.3, whirl_rpm: float = 5000.0
) -> dict[str, Path]:
    """The figures behind claims 1-2: pressure fields and the force-eccentricity comparison (PNG).

    ``pressure_ersfd`` (inner and outer film) and ``pressure_flsfd`` at the state of claim 1 (eps,
    attitude beta from the x axis, circular whirl at ``whirl_rpm``); ``force_eccentricity``: |F| on
    circular centred orbits for the ERSFD at h_boss = 0.15 / 0.20 / 0.25 mm and the FLSFD of the
    baseline clearance (full Reynolds models, pi film, default grids). Returns name -> path.
    """
    from gearcosim.commands.damper import build_model, linearity, orbit_curve
    from gearcosim.damper_plots import plot_compare, plot_field

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    omega = whirl_rpm * 2 * math.pi / 60
    er = build_model("ersfd", {}, "pi")
    fl = build_model("flsfd", {}, "pi")
    state = _whirl_state(er.params.c1, eps, beta, omega)
    paths: dict[str, Path] = {}
    where = f"eps = {eps:g}, attitude {math.degrees(beta):.0f} deg, circular whirl {whirl_rpm:g} rpm, pi film"
    for name, model in (("ersfd", er), ("flsfd", fl)):
        p = out / f"pressure_{name}.png"
        plot_field(model.pressure_field(*state), p, title=f"{name.upper()} pressure, {where} (claim 1)")
        paths[f"pressure_{name}"] = p
    eps_list = [round(float(x), 4) for x in np.linspace(0.05, 0.9, 18)]
    curves = {}
    for h in (0.15, 0.20, 0.25):
        model = er if h == 0.20 else build_model("ersfd", {"h_boss": h * 1e-3}, "pi")
        curves[f"ERSFD h_boss = {h:.2f} mm"] = orbit_curve(model, eps_list, beta, omega)
    curves["FLSFD c = 0.20 mm"] = orbit_curve(fl, eps_list, beta, omega)
    p = out / "force_eccentricity.png"
    plot_compare(
        curves,
        p,
        title=f"Film force on circular centred orbits, {whirl_rpm:g} rpm whirl, pi film (claim 2)",
        measures={k: linearity(v) for k, v in curves.items()},
    )
    paths["force_eccentricity"] = p
    return paths


def _mirror_asymmetry(theta: np.ndarray, p: np.ndarray, beta: float) -> float:
    """||p(beta + a) - p(beta - a)|| / (||p(beta + a)|| + ||p(beta - a)||) on a common angle grid."""
    a = np.linspace(0.01, np.pi - 0.01, 181)
    rel = np.mod(theta - beta, 2 * np.pi)
    order = np.argsort(rel)
    rel, pp = rel[order], p[order]
    plus = np.interp(a, rel, pp, period=2 * np.pi)
    minus = np.interp(2 * np.pi - a, rel, pp, period=2 * np.pi)
    den = np.linalg.norm(plus) + np.linalg.norm(minus)
    return float(np.linalg.norm(plus - minus) / den) if den > 0 else 0.0


# ----------------------------------------------------------------------------------------------------
# study claims from a sweep
# ----------------------------------------------------------------------------------------------------
def _load(sweep_dir: Path):
    import xarray as xr

    return xr.load_dataset(sweep_dir / "sweep.nc", engine="h5netcdf")


def _case_index(ds, h_mm: float) -> int | None:
    for i, name in enumerate(ds["case"].values):
        s = str(name)
        if f"{h_mm:.2f}" in s or f"={h_mm:g}" in s:
            return i
    return None


def _family(label: str) -> str:
    if label.startswith("period-") and label != "period-1":
        return "period-k"
    return label


def _band(ds, c: int, lo: float, hi: float):
    v = ds["value"].values
    sel = (v >= lo) & (v <= hi)
    labels = ds["label"].values[c][:, sel].ravel()
    done = ds["done"].values[c][:, sel].ravel()
    return [str(x) for x, d in zip(labels, done, strict=True) if d]


def _share(labels: list[str], cls: str) -> float:
    if not labels:
        return float("nan")
    return sum(_family(x) == cls for x in labels) / len(labels)


def _ranges(ds, c: int, cls: str) -> str:
    """Contiguous speed ranges where any direction has class ``cls``."""
    v = ds["value"].values
    fam = np.vectorize(_family)(ds["label"].values[c].astype(str))
    hit = np.any(fam == cls, axis=0)
    out, start = [], None
    for i, h in enumerate(hit):
        if h and start is None:
            start = i
        if (not h or i == len(hit) - 1) and start is not None:
            end = i if h else i - 1
            out.append(f"{v[start]:g}-{v[end]:g}" if end > start else f"{v[start]:g}")
            start = None
    return ", ".join(out) if out else "none"


def _band_claim(ds, c, text, lo, hi, cls, need=0.5) -> Claim:
    labels = _band(ds, c, lo, hi)
    share = _share(labels, cls)
    counts = {k: sum(_family(x) == k for x in labels) for k in sorted({_family(x) for x in labels})}
    band = f"{lo:g}-{hi:g} rpm" if math.isfinite(hi) else f">= {lo:g} rpm"
    ours = (
        f"{band}: {len(labels)} points, {share:.0%} {cls} ({counts}); our {cls} ranges: {_ranges(ds, c, cls)}"
    )
    if not labels:
        return Claim(text, "no swept point in the band", "cannot tell", "sweep does not cover the band")
    if share >= need:
        return Claim(text, ours, "agrees")
    if share == 0:
        return Claim(text, ours, "differs")
    return Claim(text, ours, "differs (partly)", f"{share:.0%} < {need:.0%} of the band")


def _ptp(ds, c: int, d: int = 0) -> np.ndarray:
    return ds["ptp"].values[c, d, :, 0]


def study_claims(sweep_dir: str | Path) -> tuple[list[Claim], list[str]]:
    """Claims 3-6 of DESIGN.md 9 from a sweep; returns (claims, caveats)."""
    sweep_dir = Path(sweep_dir)
    ds = _load(sweep_dir)
    info = json.loads((sweep_dir / "sweep.json").read_text()) if (sweep_dir / "sweep.json").exists() else {}
    v = ds["value"].values
    an = info.get("analysis", {})
    spacing = float(np.median(np.diff(v))) if v.size > 1 else float("inf")
    coarse = []
    if spacing > 50:
        coarse.append(f"speed spacing {spacing:g} rpm > 50")
    if an.get("record_periods", 1024) < 1024:
        coarse.append(f"{an.get('record_periods')} recorded mesh periods < 1024")
    if an.get("transient_periods", 500) < 500:
        coarse.append(f"{an.get('transient_periods')} transient periods < 500")
    if not bool(ds["done"].values.all()):
        coarse.append(f"{int((~ds['done'].values).sum())} points not computed")
    caveats = []
    unset = int((~ds["settled"].values & ds["done"].values).sum())
    if unset:
        caveats.append(f"{unset} points did not settle within the maximum transient (flagged in index.csv)")
    n_fail = int(np.sum(ds["label"].values.astype(str) == "failed"))
    if n_fail:
        caveats.append(f"{n_fail} points failed (the simulation raised, e.g. contact; reasons in index.csv)")
    n_unc = int(np.sum(ds["label"].values.astype(str) == "unclassified"))
    if n_unc:
        caveats.append(f"{n_unc} points unclassified (the measures disagree; reasons in index.csv)")
    c15, c20, c25 = (_case_index(ds, h) for h in (0.15, 0.20, 0.25))
    claims: list[Claim] = []
    if c20 is not None:
        claims.append(_near_critical_claim(ds, c20))
        claims.append(
            _band_claim(ds, c20, "0.20 mm: quasi-period-2 near 5600 rpm", 5400, 5800, "quasi-periodic", 0.3)
        )
        claims.append(_band_claim(ds, c20, "0.20 mm: chaos 7100-8200 rpm", 7100, 8200, "chaotic"))
        claims.append(
            _band_claim(ds, c20, "0.20 mm: period-1 above 8200 rpm", 8250, math.inf, "period-1", 0.8)
        )
    if c15 is not None:
        claims.append(_band_claim(ds, c15, "0.15 mm: chaos 5200-8200 rpm", 5200, 8200, "chaotic"))
        if c20 is not None:
            claims.append(_amplitude_claim(ds, "0.15 mm: larger amplitudes than 0.20 mm", c15, [c20]))
        claims.append(_jump_claim(ds, c15, 5000.0))
    if c25 is not None:
        n_ch = sum(_family(str(x)) == "chaotic" for x in ds["label"].values[c25].ravel())
        claims.append(
            Claim(
                "0.25 mm: no chaos",
                f"{n_ch} chaotic points of {int(ds['done'].values[c25].sum())}; chaotic ranges: "
                f"{_ranges(ds, c25, 'chaotic')}",
                "agrees" if n_ch == 0 else "differs",
            )
        )
        claims.append(
            _band_claim(ds, c25, "0.25 mm: quasi-periodic 7300-8200 rpm", 7300, 8200, "quasi-periodic")
        )
        others = [c for c in (c15, c20) if c is not None]
        if others:
            claims.append(_amplitude_claim(ds, "0.25 mm: smallest amplitudes", c25, others, smaller=True))
    if None not in (c15, c20, c25):
        claims.append(_ptp7600_claim(ds, (c15, c20, c25)))
    if coarse:
        for cl in claims:
            if cl.verdict != "cannot tell":
                cl.reason = f"indicative verdict: {cl.verdict}. " + cl.reason
                cl.verdict = "cannot tell"
        caveats.insert(0, "coarse sweep: " + "; ".join(coarse) + " - verdicts are indicative only")
    return claims, caveats


def _near_critical_claim(ds, c: int) -> Claim:
    v = ds["value"].values
    other = np.zeros(v.shape, bool)
    for lo, hi in ((2000, 2400), (4000, 4400), (5400, 5800), (7100, 8200)):
        other |= (v >= lo) & (v <= hi)
    lab, done = ds["label"].values[c][:, ~other].ravel(), ds["done"].values[c][:, ~other].ravel()
    labels = [str(x) for x, d in zip(lab, done, strict=True) if d]
    share = _share(labels, "period-1")
    near = []
    ptp = _ptp(ds, c)
    typical = float(np.nanmedian(ptp))
    for vc in (2200.0, 4200.0):
        w = (v >= vc - 300) & (v <= vc + 300)
        labs = [_family(str(x)) for x in ds["label"].values[c][:, w].ravel()]
        idx = np.nonzero(w)[0]
        peak = False
        if idx.size >= 3:  # a resonance: an interior maximum of the window well above the typical level
            k = idx[np.nanargmax(ptp[idx])]
            peak = idx[0] < k < idx[-1] and ptp[k] > 1.5 * typical
        near.append(any(x != "period-1" for x in labs) or peak)
    if not labels:
        return Claim(
            "0.20 mm: period-1 except near the criticals (~2200, ~4200 rpm)",
            "no swept point outside the claimed special bands",
            "cannot tell",
            "sweep too sparse",
        )
    ours = (
        f"{share:.0%} of points outside the claimed special bands are period-1; around 2200 / 4200 rpm "
        f"(+-300): non-period-1 or a resonance peak of peak-to-peak: {near[0]} / {near[1]}"
    )
    ok = share >= 0.8 and all(near)
    return Claim(
        "0.20 mm: period-1 except near the criticals (~2200, ~4200 rpm)",
        ours,
        "agrees" if ok else ("differs" if share < 0.5 else "differs (partly)"),
        "our criticals follow from our assumed module/face width (DESIGN.md 5)",
    )


def _amplitude_claim(ds, text: str, c: int, others: Sequence[int], smaller: bool = False) -> Claim:
    a = _ptp(ds, c)
    o = np.vstack([_ptp(ds, k) for k in others])
    ok = np.isfinite(a) & np.all(np.isfinite(o), axis=0)
    hold = np.all(a[None, ok] < o[:, ok], axis=0) if smaller else np.all(a[None, ok] > o[:, ok], axis=0)
    share = float(hold.mean()) if ok.any() else float("nan")
    ratio = float(np.nanmedian(a[ok] / o[:, ok].min(axis=0))) if ok.any() else float("nan")
    ours = f"holds at {share:.0%} of {int(ok.sum())} speeds (up sweep); median ratio {ratio:.2f}"
    if not ok.any():
        return Claim(text, "no common points", "cannot tell", "")
    verdict = "agrees" if share >= 0.7 else ("differs" if share < 0.3 else "differs (partly)")
    return Claim(text, ours, verdict, _BOSS_MECHANISM)


#: What our damper model says about boss thickness (measured by :func:`damper_figures`).
_BOSS_MECHANISM = (
    "in our damper model h_boss sets both film clearances and the ring follows the journal, so at a "
    "given eps the film force scales as h_boss^-2 (figure force_eccentricity: same shape, lower level): "
    "a thicker boss is a weaker film (less damping), which tends to raise the resonance amplitudes"
)


def _jump_claim(ds, c: int, vc: float) -> Claim:
    v = ds["value"].values
    w = (v >= vc - 300) & (v <= vc + 300)
    dirs = list(ds["direction"].values)
    found = []
    if "up" in dirs and "down" in dirs:
        up, dn = _ptp(ds, c, dirs.index("up")), _ptp(ds, c, dirs.index("down"))
        rel = np.abs(up - dn) / np.maximum(np.minimum(up, dn), 1e-300)
        hits = v[w & (rel > 0.3)]
        if hits.size:
            found.append(f"up/down differ by > 30 % at {', '.join(f'{x:g}' for x in hits)} rpm")
    for di, d in enumerate(dirs):
        a = _ptp(ds, c, di)
        r = a[1:] / np.maximum(a[:-1], 1e-300)
        big = (np.maximum(r, 1 / np.maximum(r, 1e-300)) > 2) & w[1:] & w[:-1]
        if big.any():
            found.append(f"{d} sweep jumps x{r[big][0]:.1f} at {v[1:][big][0]:g} rpm")
    all_jumps = []
    for di in range(len(dirs)):
        a = _ptp(ds, c, di)
        r = a[1:] / np.maximum(a[:-1], 1e-300)
        jj = np.maximum(r, 1 / np.maximum(r, 1e-300)) > 2
        all_jumps += [f"{v[1:][k]:g}" for k in np.nonzero(jj)[0]]
    ours = ("; ".join(found) if found else "no jump within +-300 rpm") + (
        f"; jumps elsewhere at {', '.join(sorted(set(all_jumps), key=float))} rpm" if all_jumps else ""
    )
    return Claim("0.15 mm: jump near 5000 rpm", ours, "agrees" if found else "differs")


_SOURCE_PTP = (0.1951, 0.0870, 0.0603)


def _ptp7600_claim(ds, cases: Sequence[int]) -> Claim:
    v = ds["value"].values
    i = int(np.argmin(np.abs(v - 7600)))
    text = "peak-to-peak x_p at 7600 rpm: 0.1951 / 0.0870 / 0.0603 um for 0.15 / 0.20 / 0.25 mm"
    if abs(v[i] - 7600) > 100:
        return Claim(text, f"nearest swept value {v[i]:g}", "cannot tell", "7600 rpm not swept (+-100)")
    ours = [float(ds["ptp"].values[c, 0, i, 0]) * 1e6 for c in cases]
    ordered = ours[0] > ours[1] > ours[2]
    res = f"at {v[i]:g} rpm (up): " + " / ".join(f"{x:.4g}" for x in ours) + " um"
    rs, ro = _SOURCE_PTP[0] / _SOURCE_PTP[2], ours[0] / ours[2] if ours[2] > 0 else float("nan")
    return Claim(
        text,
        res + f"; ratio 0.15/0.25: ours {ro:.2f}, source {rs:.2f}",
        "agrees" if ordered else "differs",
        "ordering compared; absolute values depend on our parameters (b_c, e_n, k_h, support, ring)",
    )


# ----------------------------------------------------------------------------------------------------
# sensitivity
# ----------------------------------------------------------------------------------------------------
def sensitivity_table(sens_dir: str | Path) -> tuple[str, str]:
    """Markdown table of class and peak-to-peak per variation and speed; returns (table, summary)."""
    sens_dir = Path(sens_dir)
    ds = _load(sens_dir)
    v = ds["value"].values
    names = [str(n) for n in ds["case"].values]
    unit = " rpm" if str(ds.attrs.get("parameter", "")).endswith("speed_rpm") else ""
    head = "| variation | " + " | ".join(f"{x:g}{unit}" for x in v) + " |\n"
    head += "|---" * (len(v) + 1) + "|\n"
    rows = []
    base_lab = ds["label"].values[0, 0].astype(str)
    base_ptp = ds["ptp"].values[0, 0, :, 0]
    same, changes = 0, []
    for c, n in enumerate(names):
        cells = []
        for i in range(v.size):
            lab = str(ds["label"].values[c, 0, i])
            ptp = ds["ptp"].values[c, 0, i, 0] * 1e6
            cells.append(f"{lab}, {ptp:.3g} um" if lab else "-")
            if c:
                same += _family(lab) == _family(str(base_lab[i]))
                if base_ptp[i] > 0 and np.isfinite(ptp):
                    changes.append(abs(ptp / (base_ptp[i] * 1e6) - 1))
        rows.append(f"| {n} | " + " | ".join(cells) + " |")
    n_cmp = (len(names) - 1) * v.size
    med = float(np.median(changes)) if changes else 0.0
    summary = (
        f"the class is unchanged at {same} of {n_cmp} varied points; peak-to-peak changes by up to "
        f"{100 * max(changes, default=0):.0f} % (median {100 * med:.0f} %)"
    )
    return head + "\n".join(rows) + "\n", summary


# ----------------------------------------------------------------------------------------------------
# the report
# ----------------------------------------------------------------------------------------------------
_OURS = (
    "Parameters that are ours, not the source's (DESIGN.md 3 and 5, marked A): half backlash b_c = 50 um, "
    "STE amplitude e_n = 5 um (first harmonic), mesh stiffness variation 10 % (k_h = k_m (1 + 0.1 cos)), "
    "module 2.5 mm / face width 20 mm (they place the criticals), support damping 2 % of critical, axial "
    "support stiffness, gear mass eccentricity, ring thickness 1 mm, journal radius 50 mm, boss width 4 deg, "
    "the contact kinematics of the inner bosses, and h_boss setting both clearances."
)


def write_report(
    sweep_dir: str | Path,
    out: str | Path | None = None,
    figures: dict[str, Path] | None = None,
    sensitivity_dir: str | Path | None = None,
    wall_seconds: float | None = None,
    damper: bool = True,
) -> Path:
    """Write ``report.md`` for a study sweep; returns its path.

    Parameters
    ----------
    sweep_dir : path
        The sweep folder.
    out : path, optional
        Report file (default ``<sweep_dir>/report.md``).
    figures : dict, optional
        Name -> PNG path (from :func:`gearcosim.study_plots.study_figures`), linked relative to the report.
    sensitivity_dir : path, optional
        Sensitivity sweep folder (default ``<sweep_dir>/sensitivity`` if it exists).
    wall_seconds : float, optional
        Wall time of the study, reported.
    damper : bool
        Measure the damper claims (full Reynolds models, a few seconds); with ``figures``, also
        draw them (:func:`damper_figures`: pressure fields, force against eccentricity).
    """
    sweep_dir = Path(sweep_dir)
    out = Path(out) if out is not None else sweep_dir / "report.md"
    claims, caveats = study_claims(sweep_dir)
    if damper:
        claims = damper_claims() + claims
        if figures is not None:
            figures = {**damper_figures(out.parent / "figures"), **figures}
    info = json.loads((sweep_dir / "sweep.json").read_text()) if (sweep_dir / "sweep.json").exists() else {}
    lines = ["# Boss-thickness study: the source's claims beside our measured results", ""]
    an = info.get("analysis", {})
    lines += [
        f"Sweep: {info.get('parameter', '?')} {info.get('values', ['?', '?'])[0]:g}-"
        f"{info.get('values', ['?', '?'])[-1]:g}, {info.get('n_values', '?')} values, directions "
        f"{info.get('directions')}, cases {[_case_name(c) for c in info.get('cases', [])]}; per point "
        f"{an.get('transient_periods')} (+ until settled, max {an.get('max_transient_periods')}) transient "
        "and "
        f"{an.get('record_periods')} recorded mesh periods, {an.get('steps_per_period')} RK4 steps per mesh "
        f"period, Lyapunov over {an.get('lyapunov_periods')} periods; point function `{info.get('point')}`, "
        f"executor {info.get('executor')} with {info.get('workers')} workers.",
        "",
    ]
    if wall_seconds is not None or info.get("wall_seconds") is not None:
        ws = wall_seconds if wall_seconds is not None else info["wall_seconds"]
        lines += [
            f"Wall time of this run: {ws:.0f} s ({info.get('computed', '?')} points computed, "
            f"{info.get('skipped', '?')} resumed from disk); summed compute time of all stored points "
            f"{info.get('point_seconds_total', float('nan')):.0f} s "
            f"(over {info.get('workers', '?')} workers).",
            "",
        ]
    runs = info.get("runs") or []
    if runs:
        computing = [r for r in runs if r.get("computed")]
        total = sum(float(r.get("wall_seconds") or 0.0) for r in computing)
        lines += [
            f"Wall time to compute the stored points: {total:.0f} s ({total / 60:.1f} min) over "
            f"{len(computing)} run(s) that computed points, excluding the report step.",
            "",
            "Runs that produced this folder:",
            "",
        ]
        for r in runs:
            git = r.get("git") or {}
            rev = str(git.get("revision") or git.get("commit") or "?")[:10]
            dirty = " (uncommitted changes)" if git.get("dirty") else ""
            lines.append(
                f"- {r.get('finished', '?')}: {r.get('computed', '?')} points computed, "
                f"{r.get('skipped', '?')} resumed, {float(r.get('wall_seconds') or 0.0):.0f} s, "
                f"revision {rev}{dirty}"
            )
        lines.append("")
    check = info.get("fmu_check")
    if check:
        lines += _fmu_check_lines(check)
    lines += [
        "Classes are given by measures (period-k test, largest Lyapunov exponent, 0-1 test); a point"
        " where they disagree is *unclassified* (docs/analysis.md).",
        "",
    ]
    if caveats:
        lines += ["**Caveats**", ""] + [f"- {c}" for c in caveats] + [""]
    lines += ["| # | source claim | our result | verdict | reason |", "|---|---|---|---|---|"]
    for i, c in enumerate(claims, 1):
        lines.append(f"| {i} | {c.claim} | {c.ours} | **{c.verdict}** | {c.reason} |")
    lines.append("")
    counts: dict[str, int] = {}
    for c in claims:
        counts[c.verdict] = counts.get(c.verdict, 0) + 1
    lines += ["Summary: " + ", ".join(f"{n} {k}" for k, n in counts.items()) + ".", ""]
    lines += ["## Our parameters and sensitivity", "", _OURS, ""]
    sdir = Path(sensitivity_dir) if sensitivity_dir is not None else sweep_dir / "sensitivity"
    if (sdir / "sweep.nc").exists():
        table, summary = sensitivity_table(sdir)
        lines += [
            "Sensitivity (baseline case, selected speeds, each of our parameters varied alone; first row "
            f"is the baseline): {summary}.",
            "",
            table,
            "A conclusion above that rests on a class at one of these speeds is only as firm as this "
            "table: where the class changes under a factor-2 change of b_c, e_n or the k_h variation "
            "(our parameters), the agreement or difference is a property of our parameter choice, not "
            "of the ERSFD. Rows of the source's own parameters (e.g. the input torque T_p) show how far "
            "its operating point lies from other regimes of the same model.",
            "",
        ]
    else:
        lines += ["Sensitivity: not run for this sweep (set `[sweep.report] sensitivity = true`).", ""]
    if figures:
        lines += ["## Figures", ""]
        for name, p in figures.items():
            rel = Path(p).resolve().relative_to(out.parent.resolve()) if _inside(p, out.parent) else Path(p)
            lines += [f"![{name}]({rel.as_posix()})", ""]
    out.write_text("\n".join(lines))
    return out


def _case_name(c: dict[str, Any]) -> str:
    from gearcosim.sweep import SweepSpec

    return SweepSpec.case_label(c)


def _inside(p: Path, folder: Path) -> bool:
    try:
        Path(p).resolve().relative_to(Path(folder).resolve())
        return True
    except ValueError:
        return False


def _fmu_check_lines(check: dict) -> list[str]:
    """The FMU cross-check as a table (native engine against the FMU co-simulation)."""
    points = check.get("points") or []
    if not points:
        return [f"FMU cross-check: {check.get('status', '?')}", ""]
    out = [
        f"FMU cross-check ({check.get('status', '?')}): the same points through the FMU co-simulation "
        "and the native engine, from the static equilibrium.",
        "",
        "| case | value | mesh periods | p-p native (um) | p-p FMU (um) | max difference / p-p, second half "
        "| the same, first tenth |",
        "|---|---|---|---|---|---|---|",
    ]
    for pt in points:
        if pt.get("status") != "complete":
            out.append(f"| {pt.get('case')} | {pt.get('value')} | - | - | - | {pt.get('status')} | - |")
            continue
        early = pt.get("max_diff_rel_ptp_first_tenth")
        out.append(
            f"| {pt.get('case')} | {pt.get('value'):g} | {pt.get('n_mesh_periods')} | "
            f"{1e6 * pt['ptp_native']:.4g} | {1e6 * pt['ptp_fmu']:.4g} | {pt['max_diff_rel_ptp']:.2g} | "
            f"{'-' if early is None else format(early, '.2g')} |"
        )
    out += [
        "",
        "The largest difference over the second half measures the co-simulation's accuracy where the motion "
        "is regular; where it is chaotic, two orbits from the same start separate within the run whatever "
        "the method, and only the peak-to-peak values and the first tenth of the run compare.",
        "",
    ]
    return out
