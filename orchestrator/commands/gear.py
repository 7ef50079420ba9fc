"""`gearcosim gear`: linearised modes and critical speeds, and the derived bevel geometry.

- ``gearcosim gear modes [--set KEY=VALUE ...] [--damper auto|none|ersfd|flsfd] [--damper-set KEY=VALUE]
  [--format table|json] [--plot FILE]``: natural frequencies (Hz), damping ratios, critical speeds (rpm)
  with the mesh order exciting each, compared with the source's ~2200 and ~4200 rpm; ``--plot`` draws
  the Campbell diagram. With a damper (``auto``: the ERSFD with ``support=series``, none in parallel,
  as the source's modal analysis) the dampers are linearised about the static journal positions
  (:mod:`gearcosim.native.modes`) and every mode's damping ratio includes theirs.
- ``gearcosim gear geometry [--set KEY=VALUE ...] [--format table|json]``: cone angles, radii, lines of
  action, directional rotation radii.

KEY is any field of :class:`gearpair.GearParams` (SI; angles ``*_deg``; ``speed_rpm``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np
from gearcosim.commands._args import finite_float

#: Critical speeds the source reports for its first two criticals (rpm).
SOURCE_CRITICALS_RPM = (2200.0, 4200.0)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``gear`` subcommand and its ``modes`` / ``geometry`` actions."""
    p = sub.add_parser(
        "gear",
        help="gear pair: linearised modes, Campbell diagram, critical speeds; derived geometry",
        description="The 8-DOF spiral bevel gear pair (package gearpair). Parameters are the fields of "
        "gearpair.GearParams (SI; angles in *_deg; speed_rpm), changed with --set KEY=VALUE.",
    )
    actions = p.add_subparsers(dest="gear_action", metavar="ACTION")
    m = actions.add_parser(
        "modes",
        help="natural frequencies, damping ratios and critical speeds (mesh orders)",
        description="Linearised 8-DOF modes (mesh at its mean stiffness k_m, drive contact). The rigid "
        "rotation of the pair (zero frequency) is reported apart. Critical speed: where order x mesh "
        "frequency (z_p rpm / 60) equals a natural frequency. Modes the mesh cannot excite (no mesh "
        "strain energy: support modes orthogonal to the line of action) are flagged.",
    )
    _common(m)
    m.add_argument("--orders", default="1,2,3", help="mesh-frequency orders, comma-separated (default 1,2,3)")
    m.add_argument(
        "--rpm-range",
        nargs=2,
        type=finite_float,
        default=(1000.0, 10000.0),
        metavar=("MIN", "MAX"),
        help="speed range for critical speeds and the plot (rpm; default 1000 10000)",
    )
    m.add_argument(
        "--film-k",
        type=finite_float,
        default=0.0,
        help="isotropic linear film stiffness on both journals, x and y (N/m; default 0)",
    )
    m.add_argument(
        "--film-c",
        type=finite_float,
        default=0.0,
        help="isotropic linear film damping on both journals, x and y (N s/m; default 0)",
    )
    m.add_argument(
        "--damper",
        choices=("auto", "none", "ersfd", "flsfd"),
        default="auto",
        help="damper on both journals, linearised about the static journal position (K and C from "
        "ersfd.coefficients.linearise): auto = the ERSFD (journal_force total) with support=series, "
        "none with support=parallel (default auto)",
    )
    m.add_argument(
        "--damper-set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change a damper parameter (ERSFDParams / FLSFDParams field, SI), e.g. --damper-set "
        "h_boss=1.5e-4 (repeatable)",
    )
    m.add_argument("--plot", metavar="FILE", help="write the Campbell diagram to FILE (.png, .pdf, .svg)")
    m.set_defaults(func=_modes)
    g = actions.add_parser(
        "geometry", help="derived bevel geometry (cone angles, radii, LOA vectors, lambda)"
    )
    _common(g)
    g.set_defaults(func=_geometry)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change a GearParams field, e.g. --set k_m=2.5e8 --set kh_cos=0.1,0.02 (repeatable)",
    )
    p.add_argument("--format", choices=("table", "json"), default="table", help="output format")


def _pair(args: argparse.Namespace):
    from gearpair import GearPair, GearParams

    changes = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise SystemExit(f"gearcosim gear: --set {item!r}: expected KEY=VALUE, e.g. --set k_m=2.5e8")
        changes[key.strip()] = value
    try:
        return GearPair(GearParams.from_mapping(changes))
    except (KeyError, ValueError) as exc:
        raise SystemExit(f"gearcosim gear: {exc.args[0] if exc.args else exc}") from None


def _modes(args: argparse.Namespace) -> int:
    from gearpair import campbell, critical_speeds, modal_analysis

    pair = _pair(args)
    try:
        orders = tuple(float(o) for o in args.orders.split(",") if o.strip())
    except ValueError:
        raise SystemExit(
            f"gearcosim gear modes: --orders {args.orders!r}: expected numbers like 1,2,3"
        ) from None
    if not orders or any(not o > 0 for o in orders):
        raise SystemExit(f"gearcosim gear modes: --orders {args.orders!r}: each order must be > 0")
    lo, hi = args.rpm_range
    if not 0 <= lo < hi:
        raise SystemExit(f"gearcosim gear modes: --rpm-range {lo} {hi}: need 0 <= MIN < MAX")
    film_K = args.film_k * np.eye(4) if args.film_k else None
    film_C = args.film_c * np.eye(4) if args.film_c else None
    damper = _damper(args, pair)
    dm = None
    if damper is not None:
        from gearcosim.native.modes import damper_modes

        try:
            dm = damper_modes(pair, damper, damper, film_K, film_C)
        except Exception as exc:  # ContactError: the static journal position is beyond the clearance
            raise SystemExit(f"gearcosim gear modes: cannot linearise the damper: {exc}") from None
        film_K, film_C = dm.K, dm.C
        res = dm.modes
    else:
        res = modal_analysis(pair, film_K, film_C)
    from gearcosim.native.modes import lateral_share, lowest_lateral

    lateral = dm.lateral if dm is not None else lateral_share(res, pair)
    crits = critical_speeds(pair, (lo, hi), orders, film_K, film_C)
    coupled = [c for c in crits if c.mesh_coupled]
    coupled1 = [c for c in coupled if c.order == 1.0]
    comparison = []
    for r in SOURCE_CRITICALS_RPM:
        near = min(coupled1, key=lambda c: abs(c.rpm - r), default=None)
        any_order = min(coupled, key=lambda c: abs(c.rpm - r), default=None)
        comparison.append(
            {
                "source_rpm": r,
                "nearest_mesh_coupled_order1_rpm": None if near is None else near.rpm,
                "mode": None if near is None else near.mode,
                "rel_diff": None if near is None else (near.rpm - r) / r,
                "nearest_mesh_coupled_any_order": None
                if any_order is None
                else {"rpm": any_order.rpm, "mode": any_order.mode, "order": any_order.order},
            }
        )
    low = lowest_lateral(res.f_hz, res.zeta, lateral)
    out = {
        "support": pair.params.support,
        "damper": _damper_json(args, damper, dm),
        "lowest_lateral_mode": None if low is None else {"mode": low, "f_hz": float(res.f_hz[low])},
        "omega_n_hz": pair.omega_n / (2 * math.pi),
        "rigid_mode": {
            "f_hz": 0.0,
            "shape": res.rigid_mode.tolist(),
            "note": "rigid rotation of the pair (mesh undeformed); decoupled, excluded below",
        },
        "modes": [
            {
                "f_hz": float(res.f_hz[i]),
                "zeta": float(res.zeta[i]),
                "f_undamped_hz": float(res.f_undamped_hz[i]),
                "dominant_dof": res.dominant_dof(i),
                "mesh_energy": float(res.mesh_energy[i]),
                "lateral_share": float(lateral[i]),
                "support_mode": bool(lateral[i] > 0.5),
            }
            for i in range(len(res.f_hz))
        ],
        "critical_speeds": [
            {"rpm": c.rpm, "mode": c.mode, "order": c.order, "f_hz": c.f_hz, "mesh_coupled": c.mesh_coupled}
            for c in crits
        ],
        "rpm_range": [lo, hi],
        "orders": list(orders),
        "source_comparison": comparison,
    }
    if args.plot:
        from gearcosim.plots.gear import plot_campbell

        fixed = (film_K, film_C)
        data = campbell(pair, np.linspace(lo, hi, 200), orders, film=None if dm is None else lambda r: fixed)
        out["plot"] = str(plot_campbell(data, res, crits, args.plot, SOURCE_CRITICALS_RPM))
    if args.format == "json":
        json.dump(out, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    w = sys.stdout.write
    w(
        f"8-DOF spiral bevel pair ({pair.params.support} support): omega_n = sqrt(k_m/m_e) = "
        f"{out['omega_n_hz']:.1f} Hz; rigid rotation mode at 0 Hz excluded\n"
    )
    if dm is not None:
        d = out["damper"]
        w(f"dampers ({d['model']}, {d['force']} force) linearised about the static journal positions:\n")
        for body, j in d["journals"].items():
            at = f"({1e6 * j['x0']:.1f}, {1e6 * j['y0']:.1f}) um"
            w(f"  {body}: at {at}, Kxx {j['stiffness'][0][0]:.4g} N/m, Cxx {j['damping'][0][0]:.4g} N s/m\n")
    w(f"\n{'mode':>4} {'f (Hz)':>10} {'zeta':>8} {'mesh energy':>12} {'lateral':>8}  dominant\n")
    for i, md in enumerate(out["modes"]):
        w(
            f"{i:>4} {md['f_hz']:>10.1f} {md['zeta']:>8.4f} {md['mesh_energy']:>12.3g} "
            f"{md['lateral_share']:>8.2f}  {md['dominant_dof']}"
            f"{'  (support mode)' if md['support_mode'] else ''}\n"
        )
    w(f"\ncritical speeds {lo:g}-{hi:g} rpm (order x mesh frequency = mode; * = mesh cannot excite it)\n")
    w(f"{'rpm':>8} {'order':>6} {'mode':>5} {'f (Hz)':>9}\n")
    for c in crits:
        w(f"{c.rpm:>8.0f} {c.order:>6g} {c.mode:>5} {c.f_hz:>9.1f}{'' if c.mesh_coupled else '  *'}\n")
    w("\nsource criticals vs nearest mesh-coupled order-1 critical:\n")
    for cmp in comparison:
        if cmp["mode"] is None:
            w(f"  source ~{cmp['source_rpm']:.0f} rpm: no mesh-coupled order-1 critical in range\n")
        else:
            w(
                f"  source ~{cmp['source_rpm']:.0f} rpm: "
                f"ours {cmp['nearest_mesh_coupled_order1_rpm']:.0f} rpm "
                f"(mode {cmp['mode']}, {100 * cmp['rel_diff']:+.1f} %)"
            )
            a = cmp["nearest_mesh_coupled_any_order"]
            if a["order"] != 1.0:
                w(f"; nearest of any order: {a['rpm']:.0f} rpm (mode {a['mode']}, order {a['order']:g})")
            w("\n")
    if args.plot:
        w(f"\nCampbell diagram: {out['plot']}\n")
    return 0


def _damper(args: argparse.Namespace, pair: Any) -> Any:
    """The damper model of ``--damper`` / ``--damper-set`` (full Reynolds model), or None."""
    kind = args.damper
    if kind == "auto":
        kind = "ersfd" if pair.params.support == "series" else "none"
    if kind == "none":
        if args.damper_set:
            raise SystemExit("gearcosim gear modes: --damper-set needs a damper (--damper ersfd or flsfd)")
        return None
    from ersfd import ERSFD, FLSFD, ERSFDParams, FLSFDParams

    changes: dict[str, float] = {}
    for item in args.damper_set:
        key, sep, value = item.partition("=")
        try:
            if not sep or not key.strip():
                raise ValueError
            changes[key.strip()] = float(value)
        except ValueError:
            raise SystemExit(
                f"gearcosim gear modes: --damper-set {item!r}: expected KEY=NUMBER, "
                "e.g. --damper-set h_boss=1.5e-4"
            ) from None
    try:
        if kind == "ersfd":
            force = "total" if pair.params.support == "series" else "inner"
            return ERSFD(ERSFDParams().replace(**changes), journal_force=force)
        return FLSFD(FLSFDParams().replace(**changes))
    except (KeyError, TypeError, ValueError) as exc:
        raise SystemExit(f"gearcosim gear modes: --damper-set: {exc.args[0] if exc.args else exc}") from None


def _damper_json(args: argparse.Namespace, damper: Any, dm: Any) -> dict[str, Any] | None:
    if damper is None:
        return None
    from dataclasses import asdict

    return {
        "model": "ersfd" if type(damper).__name__ == "ERSFD" else "flsfd",
        "params": asdict(damper.params),
        "force": dm.force,
        "method": "K = -dF/dq, C = -dF/dv by finite differences of the full model about the static journal "
        "position at rest (ersfd.coefficients.linearise); modes from the complex eigenvalues s of the "
        "damped linear system: f = |s|/2pi, zeta = -Re(s)/|s|",
        "journals": {
            b: {
                "x0": j["x0"],
                "y0": j["y0"],
                "stiffness": np.asarray(j["stiffness"]).tolist(),
                "damping": np.asarray(j["damping"]).tolist(),
            }
            for b, j in dm.journals.items()
        },
    }


def _geometry(args: argparse.Namespace) -> int:
    pair = _pair(args)
    geo = pair.geometry.as_dict()
    geo["T_g_Nm"] = pair.T_g
    geo["equivalent_mass_kg"] = pair.equivalent_mass
    geo["omega_n_hz"] = pair.omega_n / (2 * math.pi)
    geo["mesh_frequency_hz"] = pair.mesh_frequency
    if args.format == "json":
        json.dump(geo, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    for k, v in geo.items():
        text = "[" + ", ".join(f"{x:+.6f}" for x in v) + "]" if isinstance(v, list) else f"{v:.6g}"
        sys.stdout.write(f"{k:>20}  {text}\n")
    return 0
