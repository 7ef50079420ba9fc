"""The study report (``report.md``): each claim of the source study (docs/design.md section 9) beside our
measured result.

:func:`write_report` reads a sweep folder (``sweep.nc``, point files, ``sweep.json``), the optional
sensitivity sweep beside it (``sensitivity/``) and measures the damper claims directly with the
``ersfd`` models; it writes ``report.md`` with the figures of :mod:`gearcosim.study.figures`.

The verdict rules are in :mod:`gearcosim.report.claims`.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.report.claims import Claim, _family, _load, study_claims
from gearcosim.report.continuation import continuation_section
from gearcosim.report.damper_claims import damper_claims, damper_figures
from gearcosim.status import value_text
from gearcosim.study.spec import SweepSpec

__all__ = ["sensitivity_table", "write_report"]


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


_OURS = (
    "Parameters that are ours, not the source's (docs/design.md sections 3 and 5, marked A): "
    "half backlash b_c = 50 um, "
    "STE amplitude e_n = 5 um (first harmonic), mesh stiffness variation 10 % (k_h = k_m (1 + 0.1 cos)), "
    "module 2.5 mm / face width 20 mm (they place the criticals), support damping 2 % of critical, axial "
    "support stiffness, gear mass eccentricity, ring thickness 1 mm, journal radius 50 mm, boss width 4 deg, "
    "the contact kinematics of the inner bosses, and h_boss setting both clearances."
)


def write_report(
    sweep_dir: str | Path,
    out: str | Path | None = None,
    *,
    figures: dict[str, Path] | None = None,
    sensitivity_dir: str | Path | None = None,
    wall_seconds: float | None = None,
    damper: bool = True,
    continuation_dirs: list[str | Path] | None = None,
) -> Path:
    """Write ``report.md`` for a study sweep; returns its path.

    Parameters
    ----------
    sweep_dir : path
        The sweep folder.
    out : path, optional
        Report file (default ``<sweep_dir>/report.md``).
    figures : dict, optional
        Name -> PNG path (from :func:`gearcosim.study.figures.study_figures`), linked relative to the report.
    sensitivity_dir : path, optional
        Sensitivity sweep folder (default ``<sweep_dir>/sensitivity`` if it exists).
    wall_seconds : float, optional
        Wall time of the study, reported.
    damper : bool
        Measure the damper claims (full Reynolds models, a few seconds); with ``figures``, also
        draw them (:func:`damper_figures`: pressure fields, force against eccentricity).
    continuation_dirs : list of path, optional
        Continuation folders (``gearcosim continue``) for the section "Continuation" (default: the
        folders ``<sweep_dir>/continuation/*`` that hold a ``branch.json``).
    """
    sweep_dir = Path(sweep_dir)
    out = Path(out) if out is not None else sweep_dir / "report.md"
    claims, caveats = study_claims(sweep_dir)
    if damper:
        claims = _damper_claims(sweep_dir) + claims
        if figures is not None:
            figures = {**damper_figures(out.parent / "figures"), **figures}
    info = json.loads((sweep_dir / "sweep.json").read_text()) if (sweep_dir / "sweep.json").exists() else {}
    lines = ["# Boss-thickness study: the source's claims beside our measured results", ""]
    lines += study_identity(info, _base(sweep_dir))
    lines += _sweep_lines(info, wall_seconds)
    lines += _runs_lines(info.get("runs") or [])
    check = info.get("fmu_check")
    if check:
        lines += _fmu_check_lines(check)
    lines += _claim_lines(claims, caveats)
    if continuation_dirs is None:
        continuation_dirs = sorted(p.parent for p in sweep_dir.glob("continuation/*/branch.json"))
    lines += continuation_section(continuation_dirs, sweep_dir)
    lines += ["## Our parameters and sensitivity", "", _OURS, ""]
    sdir = Path(sensitivity_dir) if sensitivity_dir is not None else sweep_dir / "sensitivity"
    lines += _sensitivity_lines(sdir)
    if figures:
        lines += ["## Figures", ""]
        for name, p in figures.items():
            rel = Path(p).resolve().relative_to(out.parent.resolve()) if _inside(p, out.parent) else Path(p)
            lines += [f"![{name}]({rel.as_posix()})", ""]
    out.write_text("\n".join(lines))
    return out


def _damper_claims(sweep_dir: Path) -> list[Claim]:
    """The damper claims measured with the full models (:func:`damper_claims`), each noting the
    kinematic ring's model when the sweep's rings are elastic."""
    measured = damper_claims()
    if "elastic" in _rings(_base(sweep_dir)):  # claims 1-2 are measured on the kinematic ring's model
        measured = [
            dataclasses.replace(c, reason=f"{c.reason} {KINEMATIC_DAMPER_NOTE}".strip()) for c in measured
        ]
    return measured


def _sweep_lines(info: dict[str, Any], wall_seconds: float | None) -> list[str]:
    """The report's paragraphs on the sweep (``sweep.json`` as ``info``) and its wall time (s)."""
    an = info.get("analysis", {})
    lines = [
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
    return lines


def _runs_lines(runs: list[dict[str, Any]]) -> list[str]:
    """The report's list of the runs that produced the sweep folder (``sweep.json``'s ``runs``)."""
    if not runs:
        return []
    computing = [r for r in runs if r.get("computed")]
    total = sum(float(r.get("wall_seconds") or 0.0) for r in computing)
    lines = [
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
    return lines


def _claim_lines(claims: list[Claim], caveats: list[str]) -> list[str]:
    """The report's table of the claims beside our results, with the caveats and the verdict counts."""
    lines = [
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
    return lines


def _sensitivity_lines(sdir: Path) -> list[str]:
    """The report's paragraph and table of the sensitivity sweep in ``sdir``, or the note that none ran."""
    if not (sdir / "sweep.nc").exists():
        return ["Sensitivity: not run for this sweep (set `[sweep.report] sensitivity = true`).", ""]
    table, summary = sensitivity_table(sdir)
    return [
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


def _base(sweep_dir: Path) -> dict[str, Any]:
    """The resolved scenario data of a sweep (``sweep_spec.json``'s ``base``), or ``{}``."""
    try:
        return json.loads((sweep_dir / "sweep_spec.json").read_text()).get("base") or {}
    except (OSError, ValueError):
        return {}


#: Said of the damper claims (1-2) in a study of the elastic ring: they are the kinematic ring's.
KINEMATIC_DAMPER_NOTE = (
    "(Measured on the kinematic ring's full model, pi film: the pressure-field and force claims are not "
    'recomputed with the elastic ring; docs/ersfd.md "Elastic ring" has its forces on driven orbits.)'
)


def _rings(base: dict[str, Any]) -> set[str]:
    """The ring models of the built-in ERSFD dampers of a resolved scenario (their defaults if unset)."""
    raw_units = base.get("units")
    units: dict[str, Any] = raw_units if isinstance(raw_units, dict) else {}
    return {
        str((u.get("parameters") or {}).get("ring", _default("ersfd_damper", "ring")))
        for u in units.values()
        if isinstance(u, dict) and u.get("fmu") == "ersfd_damper"
    }


def study_identity(info: dict[str, Any], base: dict[str, Any]) -> list[str]:
    """The report's opening lines: what was studied (support topology, ring model, load, dampers,
    the case parameters) and the scenario file it came from.

    Parameters
    ----------
    info : dict
        ``sweep.json`` (its ``scenario.path`` and ``cases``).
    base : dict
        The resolved scenario data (``sweep_spec.json``'s ``base``); unset parameters are the units'
        defaults (:func:`gearcosim.scenario.parameters.parameters`).
    """
    raw_units = base.get("units")
    units: dict[str, Any] = raw_units if isinstance(raw_units, dict) else {}
    gears = [
        u.get("parameters") or {}
        for u in units.values()
        if isinstance(u, dict) and u.get("fmu") == "gear_8dof"
    ]
    dampers = {
        n: u.get("parameters") or {}
        for n, u in units.items()
        if isinstance(u, dict) and u.get("fmu") == "ersfd_damper"
    }
    source = (info.get("scenario") or {}).get("path") or "not recorded"
    name = (base.get("scenario") or {}).get("name")
    parts = [f"scenario `{source}`" + (f" ({name})" if name else "")]
    if gears:
        gear = gears[0]
        support = gear.get("support", _default("gear_8dof", "support"))
        parts.append(f'support topology **{support}** (docs/gearpair.md "Support topology")')
    if dampers:
        rings = sorted({str(d.get("ring", _default("ersfd_damper", "ring"))) for d in dampers.values()})
        models = sorted({str(d.get("model", _default("ersfd_damper", "model"))) for d in dampers.values()})
        parts.append(f"ring model **{', '.join(rings)}** ({', '.join(models)} dampers {', '.join(dampers)})")
    if gears:
        torque = gears[0].get("T_p", _default("gear_8dof", "T_p"))
        parts.append(f"load T_p = **{value_text(torque)} N m**")
    if not gears and not dampers:
        parts.append("no built-in gear or damper unit (a point function of its own)")
    varied = sorted({k for c in info.get("cases", []) for k in SweepSpec.case_parameters(c)})
    if varied:
        parts.append(f"varied by case: {', '.join(varied)}")
    return ["**What this is:** " + "; ".join(parts) + ".", ""]


def _default(builtin: str, name: str) -> Any:
    """A built-in unit's default of a parameter (``"?"`` when it has none of that name)."""
    from gearcosim.scenario.parameters import parameters

    return next((p.default for p in parameters(builtin) if p.name == name), "?")


def _case_name(c: dict[str, Any]) -> str:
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
            why = str(pt.get("message") or "no reason recorded (a sweep of an older version)").replace(
                "|", "/"
            )
            out.append(
                f"| {pt.get('case')} | {value_text(pt.get('value'))} | {pt.get('n_mesh_periods', '-')} "
                f"| - | - | {pt.get('status')}: {why} | - |"
            )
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
