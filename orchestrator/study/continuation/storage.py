"""The continuation folder: segment files (resume), the fingerprint, ``branch.json`` and ``branch.nc``.

Layout (docs/analysis.md, "Continuation")::

    continuation_spec.json   what decides the results (refused on resume when it differs)
    start.json               the first orbit (at ``start``) and the reference state of the symmetry
    segments/<name>.jsonl    one branch segment each, a line appended (and synced) per accepted point:
                             the point (with its section state and tangent, exact floats), the next
                             step and the bifurcations found before it; a header line first and a
                             ``done`` line last
    branch.json, branch.nc   every point and bifurcation of every segment (rebuilt at the end)
    branch.png               the figure (over a brute-force sweep with ``--over``)

A killed run loses at most the point being computed (a line cut short by the kill is dropped on
reading); a rerun continues each unfinished segment from its last stored point, tangent and step,
which is all the stepping carries from one point to the next, so the resumed branch equals the
uninterrupted one (tested).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.files import write_atomic
from gearcosim.netcdf import netcdf_bytes
from gearcosim.run.outdir import read_run_manifest
from gearcosim.study.continuation.spec import ContinuationError, ContinuationSpec

__all__ = [
    "append_record",
    "check_folder",
    "check_folder_kind",
    "fingerprint",
    "load_segment",
    "read_json",
    "segment_path",
    "write_branch",
    "write_json",
]


def write_json(path: Path, data: Mapping[str, Any]) -> Path:
    """Write JSON atomically (floats as their shortest exact repr)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(data, indent=1, allow_nan=True)
    return write_atomic(path, lambda p: p.write_text(text))


def read_json(path: Path) -> dict[str, Any] | None:
    """A stored JSON file, or None when it does not exist."""
    return json.loads(path.read_text()) if path.exists() else None


def segment_path(out: Path, name: str) -> Path:
    return out / "segments" / f"{name}.jsonl"


def append_record(path: Path, record: Mapping[str, Any]) -> None:
    """Append one JSON line to a segment log (handed to the OS at once: a killed process loses nothing
    written; no fsync per point, which would cost more than a point on a slow disk)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as fh:
        fh.write(json.dumps(record, allow_nan=True) + "\n")


def load_segment(path: Path) -> dict[str, Any] | None:
    """A segment from its log: header fields, ``points``, ``bifurcations``, ``next_ds``, ``status``.

    A last line cut short (a kill while writing) is dropped and the file truncated to the lines
    before it, so the next append starts on a clean line. None when there is no log (or no header).
    """
    if not path.exists():
        return None
    raw = path.read_bytes()
    lines = raw.split(b"\n")
    records, good = [], 0
    for line in lines:
        if not line.strip():
            good += len(line) + 1
            continue
        try:
            records.append(json.loads(line))
        except ValueError:
            break
        good += len(line) + 1
    good = min(good, len(raw))
    if good < len(raw):
        with open(path, "r+b") as fh:
            fh.truncate(good)
    if not records or "header" not in records[0]:
        return None
    seg: dict[str, Any] = {**records[0]["header"], "status": "running", "points": [], "bifurcations": []}
    for r in records[1:]:
        if "point" in r:
            seg["points"].append(r["point"])
            seg["bifurcations"].extend(r.get("bifurcations", []))
            seg["next_ds"] = r["next_ds"]
        if "done" in r:
            seg["status"], seg["stop_reason"] = "done", r["done"]
    return seg


def fingerprint(spec: ContinuationSpec, base: Mapping[str, Any] | None, model: Mapping[str, Any]) -> dict:
    """What decides the stored results: the table, the model and the scenario without its ``[sweep]``."""
    data = {k: v for k, v in (base or {}).items() if k not in ("sweep", "continuation")}
    return json.loads(
        json.dumps({"continuation": spec.to_json(), "model": dict(model), "scenario": data}, default=str)
    )


def check_folder_kind(out: Path) -> None:
    """Refuse a folder that is not (missing, empty, or) a continuation folder: a file, a folder holding
    a run (``manifest.json`` of ``gearcosim run``) or a sweep (``sweep_spec.json``, ``points/``), or
    one holding anything else but no ``continuation_spec.json``; ``branch.json`` would be written
    among files no continuation wrote."""
    if not out.exists():
        return
    if not out.is_dir():
        raise ContinuationError(f"continuation folder {out} is a file, not a folder: choose another --out")
    m = read_run_manifest(out)
    if m is not None:
        raise ContinuationError(
            f"continuation folder {out} holds a run (manifest.json of 'gearcosim run', status "
            f"{m.get('status')}): a continuation is not written into it; choose a new or empty folder"
        )
    if (out / "sweep_spec.json").exists() or (out / "points").is_dir():
        raise ContinuationError(
            f"continuation folder {out} holds a sweep (sweep_spec.json): a continuation is not written "
            "into it; choose a new or empty folder (draw over the sweep with --over)"
        )
    if (out / "continuation_spec.json").exists() or not any(out.iterdir()):
        return
    raise ContinuationError(
        f"continuation folder {out} is not empty and holds no continuation (no continuation_spec.json): "
        "it is not used; choose a new or empty folder"
    )


def check_folder(out: Path, fp: Mapping[str, Any]) -> None:
    """Refuse a folder that holds something else (:func:`check_folder_kind`) or a different
    continuation (its segments would mix)."""
    check_folder_kind(out)
    path = out / "continuation_spec.json"
    if path.exists():
        old = json.loads(path.read_text())
        if old != fp:
            diff = sorted(k for k in set(fp) | set(old) if fp.get(k) != old.get(k))
            inner = [
                f"{k}.{j}"
                for k in diff
                if isinstance(fp.get(k), dict) and isinstance(old.get(k), dict)
                for j in sorted(set(fp[k]) | set(old[k]))
                if fp[k].get(j) != old[k].get(j)
            ]
            raise ContinuationError(
                f"{out}: holds a different continuation (differs in {inner or diff}); use a new folder "
                "or delete it"
            )
    else:
        write_json(path, fp)


def _point_row(p: Mapping[str, Any], seg: Mapping[str, Any]) -> dict[str, Any]:
    keep = (
        "value",
        "stable",
        "n_unstable",
        "max_abs_multiplier",
        "multipliers",
        "ptp",
        "poincare",
        "iterations",
    )
    return {"segment": seg["name"], "period": seg["period"], **{k: p[k] for k in keep if k in p}}


def coverage(segments: list[Mapping[str, Any]], lo: float, hi: float) -> float:
    """Fraction of ``[lo, hi]`` covered by the union of the segments' parameter spans."""
    spans = sorted(
        (max(lo, min(v)), min(hi, max(v)))
        for s in segments
        if (v := [p["value"] for p in s.get("points", [])])
    )
    total, end = 0.0, lo
    for a, b in spans:
        a = max(a, end)
        if b > a:
            total += b - a
            end = b
    return total / (hi - lo)


def write_branch(out: Path, summary: dict[str, Any], segments: list[dict[str, Any]]) -> Path:
    """``branch.json`` and ``branch.nc`` from the segments; returns the JSON path."""
    points = [_point_row(p, s) for s in segments for p in s.get("points", [])]
    bifs = [b for s in segments for b in s.get("bifurcations", [])]
    lo, hi = summary["range"]
    data = {
        **summary,
        "coverage": coverage([s for s in segments if s["period"] == summary["period"]], lo, hi),
        "n_points": len(points),
        "points": points,
        "bifurcations": [
            {
                "ptp": b["point"]["ptp"],
                "poincare": b["point"]["poincare"],
                **{k: v for k, v in b.items() if k != "point"},
            }
            for b in bifs
        ],
        "segments": [
            {
                "name": s["name"],
                "period": s["period"],
                "origin": s["origin"],
                "status": s["status"],
                "stop_reason": s.get("stop_reason"),
                "n_points": len(s.get("points", [])),
                "values": [min(v), max(v)] if (v := [p["value"] for p in s.get("points", [])]) else None,
            }
            for s in segments
        ],
    }
    path = write_json(out / "branch.json", data)
    _write_netcdf(out / "branch.nc", data)
    return path


def _write_netcdf(path: Path, data: Mapping[str, Any]) -> None:
    """The NetCDF copy: dimension ``point`` (multipliers over ``multiplier``, Poincaré values over
    ``section``) and dimension ``bifurcation``."""
    pts = data["points"]
    n_mult = max((len(p["multipliers"]) for p in pts), default=0)
    n_sec = max((len(p["poincare"]) for p in pts), default=0)
    mre = np.full((len(pts), n_mult), np.nan)
    mim = np.full((len(pts), n_mult), np.nan)
    pc = np.full((len(pts), n_sec), np.nan)
    for i, p in enumerate(pts):
        m = np.asarray(p["multipliers"], float).reshape(-1, 2)
        mre[i, : len(m)], mim[i, : len(m)] = m[:, 0], m[:, 1]
        pc[i, : len(p["poincare"])] = p["poincare"]
    bifs = data["bifurcations"]
    nc = netcdf_bytes(  # in memory first (gearcosim.files), without xarray (gearcosim.netcdf)
        {
            "segment": ("point", np.array([p["segment"] for p in pts], dtype=str)),
            "period": ("point", np.array([p["period"] for p in pts], dtype=np.int64)),
            "value": ("point", np.array([p["value"] for p in pts], float), {"long_name": data["parameter"]}),
            "stable": ("point", np.array([p["stable"] for p in pts], bool)),
            "ptp": (
                "point",
                np.array([p["ptp"] for p in pts], float),
                {"long_name": "peak-to-peak", "units": "SI"},
            ),
            "multiplier_re": (("point", "multiplier"), mre),
            "multiplier_im": (("point", "multiplier"), mim),
            "poincare": (("point", "section"), pc, {"long_name": "observable at the sections"}),
            "bifurcation_type": ("bifurcation", np.array([b["type"] for b in bifs], dtype=str)),
            "bifurcation_value": ("bifurcation", np.array([b["value"] for b in bifs], float)),
            "bifurcation_multiplier_re": ("bifurcation", np.array([b["multiplier"][0] for b in bifs], float)),
            "bifurcation_multiplier_im": ("bifurcation", np.array([b["multiplier"][1] for b in bifs], float)),
            "bifurcation_segment": ("bifurcation", np.array([b["segment"] for b in bifs], dtype=str)),
            "bifurcation_smooth": ("bifurcation", np.array([b["smooth"] for b in bifs], bool)),
        },
        attrs={
            "parameter": data["parameter"],
            "observable": int(data.get("observable", 0)),
            "coverage": float(data["coverage"]),
        },
    )
    write_atomic(path, lambda p: p.write_bytes(nc))


def load_segments(out: Path) -> dict[str, dict[str, Any]]:
    """Every stored segment by name."""
    segs = {p.stem: load_segment(p) for p in sorted((out / "segments").glob("*.jsonl"))}
    return {k: v for k, v in segs.items() if v is not None}


def require_branch(out: Path) -> dict[str, Any]:
    """``branch.json`` of a continuation folder, or a :class:`ContinuationError` saying what is missing."""
    path = Path(out) / "branch.json"
    if not path.exists():
        raise ContinuationError(
            f"{out}: no branch.json (run 'gearcosim continue SCENARIO --out {out}' first)"
        )
    return json.loads(path.read_text())
