"""The boss-thickness study in both support topologies side by side (``topologies.md``).

:func:`write_topology_report` sets the source's claims (docs/design.md section 9) against the parallel
study (the source's topology; its verdict table is read from its ``report.md``, the study kept as it
is) and the series study (a sweep folder, judged here by :func:`gearcosim.report.claims.study_claims`),
with the modal damping of each case in each topology (:func:`case_modes`: the dampers linearised about
the static journal positions, ``gearcosim.native.modes``), and says what the series support changes
and why.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.native import CoupledSystem
from gearcosim.native.modes import damper_modes
from gearcosim.report.claims import Claim, _load, study_claims
from gearcosim.report.damper_claims import damper_claims
from gearcosim.study import sweep_spec
from gearcosim.study.spec import SweepSpec

__all__ = ["case_modes", "read_report_claims", "write_topology_report"]

#: Support modes reported per case: the lowest lateral modes below this frequency (Hz), or the lowest
#: two lateral modes when none is below it.
SUPPORT_BAND_HZ = 1000.0

#: A verdict row: the claim is the first cell; the result runs up to the last bold verdict cell (a
#: result may itself contain "|", e.g. "|F|(0.9)").
_ROW = re.compile(r"^\|\s*(\d+)\s*\|([^|]*)\|(.*)\|\s*\*\*([^*|]+)\*\*\s*\|(.*)\|\s*$")


def read_report_claims(report: str | Path) -> list[Claim]:
    """The verdict table of a study ``report.md`` (rows ``| # | claim | ours | **verdict** | reason |``)."""
    text = Path(report).read_text()
    out = []
    for line in text.splitlines():
        m = _ROW.match(line)
        if m:
            out.append(Claim(m[2].strip(), m[3].strip(), m[4].strip(), m[5].strip()))
    if not out:
        raise ValueError(f"{report}: no verdict table (rows '| # | claim | ours | **verdict** | reason |')")
    return out


def case_modes(scenario: Any, speed_rpm: float | None = None) -> list[dict[str, Any]]:
    """Modes with the linearised dampers for every case of a validated study scenario.

    Returns, per case: ``label``, ``support`` (topology), ``damping`` (the damper's C_xx on the
    pinion journal, N s/m), ``lowest_lateral`` (f_hz, zeta) and ``support_modes`` (list of (f_hz,
    zeta) of the lateral modes below :data:`SUPPORT_BAND_HZ`, or the lowest two lateral modes).
    """
    spec: SweepSpec = sweep_spec(scenario)
    assert spec.native is not None, "case_modes: a study with the native point function"
    rows = []
    for case in spec.cases:
        settings = dict(SweepSpec.case_parameters(case))
        if speed_rpm is not None:
            settings[spec.parameter] = speed_rpm
        system = CoupledSystem.from_units(*spec.native.point_parameters(settings))
        dm = damper_modes(system.pair, system.damper_p, system.damper_g)
        f, z = dm.modes.f_hz, dm.modes.zeta
        lateral = np.flatnonzero(dm.lateral > 0.5)
        low = [i for i in lateral if f[i] < SUPPORT_BAND_HZ] or list(lateral[:2])
        lo = dm.lowest_lateral()
        rows.append(
            {
                "label": SweepSpec.case_label(case),
                "support": system.pair.params.support,
                "damping": float(dm.journals["p"]["damping"][0, 0]),
                "stiffness": float(dm.journals["p"]["stiffness"][0, 0]),
                "lowest_lateral": None if lo is None else (float(f[lo]), float(z[lo])),
                "support_modes": [(float(f[i]), float(z[i])) for i in low],
            }
        )
    return rows


def _modes_table(par: list[dict], ser: list[dict]) -> list[str]:
    lines = [
        "| case | parallel: film C (N s/m) | parallel: lateral modes f (Hz), zeta | series: damper C (N s/m) "
        "| series: support modes f (Hz), zeta |",
        "|---|---|---|---|---|",
    ]
    for p, s in zip(par, ser, strict=True):

        def modes(r: dict) -> str:
            return ", ".join(f"{f:.0f} ({z:.3f})" for f, z in r["support_modes"])

        lines.append(f"| {p['label']} | {p['damping']:.4g} | {modes(p)} | {s['damping']:.4g} | {modes(s)} |")
    return lines


def _amplitudes(sweep_dir: Path, speeds: tuple[float, ...]) -> dict[str, list[float]]:
    ds = _load(sweep_dir)
    v = ds["value"].values
    out = {}
    for c, name in enumerate(ds["case"].values):
        out[str(name)] = [float(ds["ptp"].values[c, 0, int(np.argmin(np.abs(v - s))), 0]) for s in speeds]
    return out


def write_topology_report(
    series_dir: str | Path,
    series_scenario: Any,
    parallel_report: str | Path,
    parallel_scenario: Any,
    out: str | Path | None = None,
    speeds: tuple[float, ...] = (2200.0, 5800.0, 7600.0),
) -> Path:
    """Write the side-by-side report of both topologies; returns its path.

    Parameters
    ----------
    series_dir : path
        The series study's sweep folder (``sweep.nc``).
    series_scenario, parallel_scenario : Scenario
        The two validated study scenarios (their cases give the modal damping).
    parallel_report : path
        The parallel study's ``report.md`` (its verdict table; docs/study/report.md).
    out : path, optional
        Default ``<series_dir>/topologies.md``.
    speeds : tuple of float
        Speeds (rpm) of the amplitude table (the study's panel speeds).
    """
    series_dir = Path(series_dir)
    out = Path(out) if out is not None else series_dir / "topologies.md"
    par_claims = read_report_claims(parallel_report)
    ser_study, caveats = study_claims(series_dir)
    ser_claims = damper_claims() + ser_study
    if len(par_claims) != len(ser_claims):
        raise ValueError(
            f"{parallel_report}: {len(par_claims)} claims, the series study has {len(ser_claims)}: "
            "not the same study"
        )
    par_modes, ser_modes = case_modes(parallel_scenario), case_modes(series_scenario)
    amps = _amplitudes(series_dir, speeds)
    counts = {name: _count(c) for name, c in (("parallel", par_claims), ("series", ser_claims))}
    lines = [
        "# The boss-thickness study in both support topologies",
        "",
        "Parallel: the source's model, the damper force on the body centre beside the 3.0e8 N/m bearing "
        f"(`{parallel_report}`, the study as it is). Series: the damper on the bearing's outer race with a "
        'centring spring offset against the static load (`support = "series"`, docs/gearpair.md '
        f'"Support topology"; sweep `{series_dir}`). Same speeds, cases, directions and measures.',
        "",
        f"Verdicts: parallel {counts['parallel']}; series {counts['series']}.",
        "",
    ]
    if caveats:
        lines += ["Series caveats: " + "; ".join(caveats) + ".", ""]
    lines += [
        "| # | source claim | parallel: ours | verdict | series: ours | verdict |",
        "|---|---|---|---|---|---|",
    ]
    for i, (p, s) in enumerate(zip(par_claims, ser_claims, strict=True), 1):
        lines.append(f"| {i} | {s.claim} | {p.ours} | **{p.verdict}** | {s.ours} | **{s.verdict}** |")
    lines += [
        "",
        "## Modal damping of each case",
        "",
        "Dampers linearised about the static journal positions (`ersfd.coefficients.linearise`: the inner "
        "film in parallel, the total force in series), modes from the complex eigenvalues of the damped "
        "linear system (`gearcosim gear modes`); lateral modes: more than half of the kinetic energy in "
        f"lateral translations; listed below {SUPPORT_BAND_HZ:g} Hz, or the lowest two.",
        "",
        *_modes_table(par_modes, ser_modes),
        "",
        "Series, pinion peak-to-peak x at "
        + ", ".join(f"{s:g}" for s in speeds)
        + " rpm (um, up chains): "
        + "; ".join(f"{k}: " + ", ".join(f"{1e6 * a:.3g}" for a in v) for k, v in amps.items())
        + ".",
        "",
        "## What the series support changes, and why",
        "",
        _WHY,
        "",
    ]
    out.write_text("\n".join(lines))
    return out


def _count(claims: list[Claim]) -> str:
    counts: dict[str, int] = {}
    for c in claims:
        counts[c.verdict] = counts.get(c.verdict, 0) + 1
    return ", ".join(f"{n} {k}" for k, n in counts.items())


_WHY = (
    "In parallel the film sits beside a 3.0e8 N/m bearing: its damping (a few hundred to a few thousand "
    "N s/m) is 0.7-3 % of critical on top of the assumed 2 %, and boss thickness changes the amplitudes "
    "by about 1 %. In series the bearing is stiff and the ring (2.2e6 N/m) with the centring spring "
    "(3.5e6 N/m) is the support: the pair's lateral modes fall from above 2 kHz to 250-370 Hz, and the "
    "film's damping becomes 7-47 % of critical, ordered by boss thickness (a thinner boss, a smaller "
    "clearance, more damping: the damping scales roughly as h_boss^-3). Those support modes lie below "
    "the mesh frequencies of the swept range (783-7833 Hz at 1000-10000 rpm): the mesh excites the "
    "pair above its support resonances, where the response is mass-controlled, so the journal orbits "
    "stay small (eps < 0.07) and the mesh-coupled modes above 2 kHz, which set the criticals, hardly "
    "move. The static load no longer deflects the films: the offset centres the journal, which then "
    "orbits the centre, where the source's ring kinematics switch bosses on and off (the force jumps; "
    "docs/gearpair.md). On a support 50 times softer the shaft-rate unbalance forces move the pair "
    "enough to be seen at the once-per-mesh-period Poincare section: pinion and gear rates are "
    "incommensurate with it (lcm(47, 53) mesh periods, longer than the record), so a stable orbit "
    "that the period test called period-1 in parallel (its shaft-rate part below 1e-3 of the orbit) is "
    "a forced torus, quasi-periodic, in series (without the mass eccentricities the same points are "
    "period-1). Boss thickness now orders the amplitudes near the resonances the way the source says, "
    "because the film damping is a real share of the support's."
)
