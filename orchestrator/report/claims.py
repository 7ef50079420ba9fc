"""Claims 3-8 of the study (docs/design.md section 9) judged on a sweep folder, and the verdict rules.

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

import numpy as np

__all__ = ["Claim", "study_claims"]


@dataclass
class Claim:
    """One claim of the source set against our result."""

    claim: str
    ours: str
    verdict: str  # "agrees" | "differs" | "differs (partly)" | "cannot tell"
    reason: str = ""


def _load(sweep_dir: Path):
    """The sweep folder's ``sweep.nc`` as an xarray dataset.

    Raises
    ------
    ValueError
        The file is not a readable NetCDF file (damaged, cut short, or another file), naming it.
    """
    import xarray as xr

    path = Path(sweep_dir) / "sweep.nc"
    try:
        return xr.load_dataset(path, engine="h5netcdf")
    except FileNotFoundError:
        raise
    except Exception as exc:  # h5py/h5netcdf raise OSError, ValueError or their own errors
        raise ValueError(
            f"{path}: not a readable sweep file ({type(exc).__name__}: {exc}); it is rebuilt from the "
            "point files by running the sweep again with --resume"
        ) from exc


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
    """Claims 3-6 of docs/design.md section 9 from a sweep; returns (claims, caveats)."""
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
    if c15 is not None and c20 is not None and c25 is not None:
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
        "our criticals follow from our assumed module/face width (docs/design.md section 5)",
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
