"""The sweep folder: point files, the folder's fingerprint, the index and the combined dataset.

Layout (docs/analysis.md): ``points/<chain>/<index>.npz`` (one per finished point, written to a
temporary name and atomically renamed: a kill never leaves a half-written point),
``chains/<chain>.jsonl`` (a log only; the ``.npz`` files are the truth), ``sweep_spec.json`` (the
fingerprint a resume is checked against), ``index.csv`` and ``sweep.nc`` (rebuilt from the point
files), ``sweep.json`` (summary and provenance).

Damaged files (a disk error, a copy cut short): a point file that cannot be read whole is named
(:class:`CorruptPoint`), moved aside to ``<index>.npz.corrupt`` (:func:`quarantine`) and computed
again by the resumed chain; an unreadable ``sweep_spec.json`` is refused with its name (without
it nobody can tell which sweep the stored points belong to). :func:`prepare_sweep_folder` is the
command line's policy for a folder that holds a sweep: refused unless resumed or overwritten.
"""

from __future__ import annotations

import collections
import csv
import json
import os
import shutil
import zipfile
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.analysis.measures import PeriodResult, classify
from gearcosim.files import write_atomic
from gearcosim.netcdf import netcdf_bytes
from gearcosim.study.spec import AnalysisSettings, SweepError, SweepSpec

__all__ = [
    "CorruptPoint",
    "check_folder",
    "collect",
    "contact_summary",
    "failure_summary",
    "point_path",
    "prepare_sweep_folder",
    "quarantine",
    "read_point",
    "reclassify",
    "stored_points",
    "write_dataset",
    "write_index",
    "write_point",
]


class CorruptPoint(SweepError):
    """A point file that cannot be read whole; the message names it."""


#: What reading a damaged ``.npz`` can raise (a cut zip, a bad CRC, a member or the scalars missing).
_DAMAGE = (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zipfile.LargeZipFile)


def point_path(out: Path, chain: str, i: int) -> Path:
    return out / "points" / chain / f"{i:05d}.npz"


def write_point(path: Path, res: Mapping[str, Any], meta: Mapping[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + f".tmp{os.getpid()}.npz")
    # Any: numpy's stubs check every ** keyword against savez's own allow_pickle (a bool) too
    arrays: dict[str, Any] = {k: np.asarray(v) for k, v in res.items() if k != "scalars"}
    scalars = dict(res.get("scalars", {}))
    scalars.update(meta)
    with open(tmp, "wb") as fh:
        np.savez(fh, scalars=np.array(json.dumps(scalars)), **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def read_point(path: Path) -> dict[str, Any]:
    """Load one stored point whole: arrays plus ``scalars`` (dict).

    Raises
    ------
    CorruptPoint
        The file cannot be read whole (every member is read, so a bad CRC is found), naming it.
    """
    try:
        with np.load(path) as z:
            out = {k: z[k] for k in z.files if k != "scalars"}
            out["scalars"] = json.loads(str(z["scalars"]))
        if "y_final" not in out:  # every point has its continuation state
            raise KeyError("y_final")
    except _DAMAGE as exc:
        raise CorruptPoint(f"{path}: damaged point file ({type(exc).__name__}: {exc})") from None
    if not isinstance(out["scalars"], dict):
        raise CorruptPoint(f"{path}: damaged point file (scalars are not a table)")
    return out


def quarantine(path: Path) -> Path:
    """Move a damaged file aside (``NAME.corrupt``, numbered if taken); returns where it went."""
    target = path.with_name(path.name + ".corrupt")
    n = 1
    while target.exists():
        n += 1
        target = path.with_name(f"{path.name}.corrupt{n}")
    os.replace(path, target)
    return target


def _scalars(path: Path) -> dict[str, Any]:
    try:
        with np.load(path) as z:
            s = json.loads(str(z["scalars"]))
    except _DAMAGE as exc:
        raise CorruptPoint(
            f"{path}: damaged point file ({type(exc).__name__}: {exc}); resume the sweep to move it aside "
            "and compute the point again"
        ) from None
    if not isinstance(s, dict):
        raise CorruptPoint(f"{path}: damaged point file (scalars are not a table)")
    return s


def stored_points(out: Path) -> int:
    """Finished point files in a sweep folder (temporary files of points being written excluded)."""
    return sum(1 for p in (out / "points").glob("*/*.npz") if p.stem.isdigit())


#: ``[sweep]`` keys that say how a sweep runs or is reported, not what its points are: a stored folder
#: resumes under any value of them (a point's result does not depend on them).
_EXECUTION_KEYS = ("workers", "scheduler", "report", "fmu_check_points", "fmu_check_mesh_periods")


def fingerprint(spec: SweepSpec) -> dict[str, Any]:
    """What decides the stored points: axis, values, cases, point function, analysis and the scenario
    without the sweep's execution and report settings (:data:`_EXECUTION_KEYS`)."""
    base = dict(spec.base)
    if isinstance(base.get("sweep"), Mapping):
        base["sweep"] = {k: v for k, v in base["sweep"].items() if k not in _EXECUTION_KEYS}
    return json.loads(
        json.dumps(
            {
                "parameter": spec.parameter,
                "values": list(spec.values),
                "cases": [dict(c) for c in spec.cases],
                "point": spec.point,
                "analysis": asdict(spec.analysis),
                "base": base,
            },
            default=str,
        )
    )


def check_folder(spec: SweepSpec, out: Path) -> None:
    """Refuse to resume into a folder written by a different sweep (the stored points would mix)."""
    fp_path = out / "sweep_spec.json"
    fp = fingerprint(spec)
    if fp_path.exists():
        try:
            old = json.loads(fp_path.read_text())
            if not isinstance(old, dict):
                raise ValueError("not a JSON object")
        except (OSError, ValueError) as exc:
            raise SweepError(
                f"{fp_path}: unreadable ({type(exc).__name__}: {exc}); it records which sweep the stored "
                f"points belong to: delete it only if {out} holds this same sweep (the run then resumes), "
                "or start again with --overwrite"
            ) from None
        sw = old.get("base", {}).get("sweep") if isinstance(old.get("base"), dict) else None
        if isinstance(sw, dict):  # folders written before the execution keys were left out
            old["base"]["sweep"] = {k: v for k, v in sw.items() if k not in _EXECUTION_KEYS}
        if old != fp:
            diff = sorted(k for k in fp if fp.get(k) != old.get(k))
            raise SweepError(
                f"{out}: holds a different sweep (differs in {diff}); use a new folder or delete it"
            )
    else:
        text = json.dumps(fp, indent=2)
        write_atomic(fp_path, lambda p: p.write_text(text))


def prepare_sweep_folder(out: Path, resume: bool, overwrite: bool) -> None:
    """The command line's policy for a sweep folder (the library's :func:`run_sweep` always resumes).

    A missing or empty folder is used; one that holds a sweep (``sweep_spec.json`` or points) needs
    ``resume`` (continue it) or ``overwrite`` (its contents are removed first); one that holds
    anything else is refused. Call it holding the folder's lock.

    Raises
    ------
    SweepError
        With one line: the folder, what it holds, what to do.
    """
    if not out.exists():
        return
    if not out.is_dir():
        raise SweepError(f"sweep folder {out} is a file, not a folder: choose another --out")
    entries = [p for p in out.iterdir()]
    if not entries:
        return
    is_sweep = (out / "sweep_spec.json").exists() or (out / "points").is_dir()
    if not is_sweep:
        raise SweepError(
            f"sweep folder {out} is not empty and holds no sweep (no sweep_spec.json): it is not used, "
            "even with --overwrite; choose a new or empty folder"
        )
    if overwrite:
        for p in entries:
            shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
        return
    if not resume:
        raise SweepError(
            f"sweep folder {out} holds a sweep ({stored_points(out)} points stored); give --resume to "
            "continue it (stored points are kept, nothing is recomputed) or --overwrite to start again"
        )


def contact_summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Points whose motion reached a damper's contact limit (``contact_samples`` or
    ``contact_samples_transient`` > 0, stored by the native point function): how many, how many of them
    in the recorded motion, and the first few as ``case direction value (eps)``."""
    hit = [r for r in rows if (r.get("contact_samples") or 0) + (r.get("contact_samples_transient") or 0)]
    listed = [
        f"{r.get('case_label') or r.get('case')} {r.get('direction')} {r.get('value'):g} "
        f"(eps {max(r.get('eps_max_p') or 0.0, r.get('eps_max_g') or 0.0):.3f})"
        for r in hit[:5]
    ]
    recorded = sum(1 for r in hit if r.get("contact_samples"))
    return {"points": len(hit), "in_record": recorded, "first": listed}


def failure_summary(rows: list[dict[str, Any]]) -> tuple[int, dict[str, int]]:
    """How many stored points failed, and how often each reason occurred (most frequent first)."""
    reasons = collections.Counter(str(r.get("reason")) for r in rows if r.get("label") == "failed")
    return sum(reasons.values()), dict(reasons.most_common())


# ----------------------------------------------------------------------------------------------------
# index and combined dataset
# ----------------------------------------------------------------------------------------------------
def reclassify(scalars: dict[str, Any], analysis: AnalysisSettings) -> dict[str, Any]:
    """Class of a stored point recomputed from its stored measures with the current rules.

    The index, dataset and report always apply :func:`gearcosim.analysis.measures.classify` as it
    is now, so a rule refined after points were computed (thresholds, the forced-torus case) needs
    no recomputation; the stored ``label`` is kept as ``label_at_run``.

    Parameters
    ----------
    scalars : dict
        The point's stored scalars.
    analysis : AnalysisSettings
        The sweep's analysis settings (k_max, period tolerance).
    """
    s = scalars
    if s.get("label") == "failed" or s.get("period_residual_min") is None:
        return s
    pk = PeriodResult(
        k=s.get("period"),
        residuals=np.full(analysis.k_max, float(s["period_residual_min"])),
        rel_tol=analysis.period_rel_tol,
    )
    nan = float("nan")
    lam = nan if s.get("lam_T") is None else s["lam_T"]
    err = nan if s.get("lam_err_T") is None else s["lam_err_T"]
    cls = classify(pk, lam, err, nan if s.get("K") is None else s["K"])
    return {**s, "label_at_run": s["label"], "label": cls.label, "family": cls.family, "reason": cls.reason}


def collect(spec: SweepSpec, out: Path) -> list[dict[str, Any]]:
    """Scalars of every stored point (sorted by case, direction, value)."""
    rows = []
    for c, d in spec.chains():
        for i, _v in enumerate(spec.values):
            p = point_path(out, spec.chain_name(c, d), i)
            if p.exists():
                s = reclassify(_scalars(p), spec.analysis)
                s["file"] = str(p.relative_to(out))
                rows.append(s)
    return rows


def write_index(spec: SweepSpec, out: Path) -> Path:
    """Rebuild ``index.csv`` and ``sweep.nc`` from the point files; returns the NetCDF path."""
    rows = collect(spec, out)
    cols = [
        "case",
        "case_label",
        "direction",
        "index",
        "value",
        "label",
        "family",
        "period",
        "lam_T",
        "lam_err_T",
        "K",
        "settled",
        "transient_periods",
        "ptp0",
        "eps_max_p",
        "eps_max_g",
        "contact_samples",
        "contact_samples_transient",
        "seconds_point",
        "file",
        "reason",
    ]

    def write(path: Path) -> None:
        with open(path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
            w.writeheader()
            for r in rows:
                w.writerow({**r, "ptp0": r["ptp"][0] if r.get("ptp") else None})

    write_atomic(out / "index.csv", write)
    return write_dataset(spec, out)


def write_dataset(spec: SweepSpec, out: Path) -> Path:
    """Combined xarray dataset of the sweep (``sweep.nc``): scalars and Poincaré points of the observable."""
    nc, nd, nv = len(spec.cases), len(spec.directions), len(spec.values)
    npc = spec.analysis.record_periods
    ncoord = len(spec.analysis.poincare_coords)
    shape = (nc, nd, nv)
    lam = np.full(shape, np.nan)
    err = np.full(shape, np.nan)
    K = np.full(shape, np.nan)
    ptp = np.full((*shape, ncoord), np.nan)
    settled = np.zeros(shape, bool)
    done = np.zeros(shape, bool)
    label = np.full(shape, "", dtype=object)
    pc = np.full((*shape, npc), np.nan, dtype=np.float32)
    obs_col = (
        spec.analysis.poincare_coords.index(spec.analysis.observable)
        if spec.analysis.observable in spec.analysis.poincare_coords
        else 0
    )
    for c in range(nc):
        for di, d in enumerate(spec.directions):
            for i in range(nv):
                p = point_path(out, spec.chain_name(c, d), i)
                if not p.exists():
                    continue
                z = read_point(p)
                s = reclassify(z["scalars"], spec.analysis)
                done[c, di, i] = True
                label[c, di, i] = s["label"]
                lam[c, di, i] = np.nan if s["lam_T"] is None else s["lam_T"]
                err[c, di, i] = np.nan if s["lam_err_T"] is None else s["lam_err_T"]
                K[c, di, i] = np.nan if s["K"] is None else s["K"]
                settled[c, di, i] = s["settled"]
                if s.get("ptp") is None:  # a failed point
                    continue
                ptp[c, di, i] = s["ptp"]
                pts = z["poincare"][:, obs_col]
                pc[c, di, i, : min(npc, pts.size)] = pts[:npc]
    data = netcdf_bytes(  # in memory first: HDF5 on a full disk can crash (gearcosim.files)
        {
            "label": (("case", "direction", "value"), label.astype(str)),
            "lam_T": (("case", "direction", "value"), lam, {"long_name": "largest Lyapunov exponent x T"}),
            "lam_err_T": (("case", "direction", "value"), err),
            "K": (("case", "direction", "value"), K, {"long_name": "0-1 test K"}),
            "ptp": (("case", "direction", "value", "coord"), ptp, {"long_name": "peak-to-peak"}),
            "settled": (("case", "direction", "value"), settled),
            "done": (("case", "direction", "value"), done),
            "poincare": (("case", "direction", "value", "n"), pc, {"long_name": "Poincaré observable"}),
        },
        coords={
            "case": [SweepSpec.case_label(cs) for cs in spec.cases],
            "direction": list(spec.directions),
            "value": np.asarray(spec.values),
            "coord": list(spec.analysis.poincare_coords),
        },
        attrs={"parameter": spec.parameter, "observable": spec.analysis.observable},
    )
    return write_atomic(out / "sweep.nc", lambda p: p.write_bytes(data))
