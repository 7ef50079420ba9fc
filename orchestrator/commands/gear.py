"""`gearcosim gear`: linearised modes and critical speeds, and the derived bevel geometry.

- ``gearcosim gear modes [--set KEY=VALUE ...] [--damper auto|none|ersfd|flsfd] [--damper-set KEY=VALUE]
  [--format table|json] [--plot FILE]``: natural frequencies (Hz), damping ratios, critical speeds (rpm)
  with the mesh order exciting each, compared with the source's ~2200 and ~4200 rpm; ``--plot`` draws
  the Campbell diagram. With a damper (``auto``: the ERSFD with ``support=series``, none in parallel,
  as the source's modal analysis) the dampers are linearised about the static journal positions
  (:mod:`gearcosim.native.modes`) and every mode's damping ratio includes theirs.
- ``gearcosim gear geometry [--set KEY=VALUE ...] [--format table|json]``: cone angles, radii, lines of
  action, directional rotation radii.

KEY is a parameter of the ``gear_8dof`` unit as a scenario names it (``gearcosim params gear_8dof``:
``n_teeth_p``, ``speed_rpm``, ``b_c`` or ``b_c_um``, ``kh_cos_1`` ...); the :class:`gearpair.GearParams`
names ``z_p``, ``z_g`` and the tuples ``kh_cos=0.1,0.02`` ... stay accepted as aliases. ``SCENARIO``
(optional) gives the parameters of its gear unit (validated first; ``--set`` on top). The pair is
built by the gear slave from those parameters, as for a run.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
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
        description="The 8-DOF spiral bevel gear pair (package gearpair). Parameters are those of the "
        "gear_8dof unit as a scenario names them (gearcosim params gear_8dof; SI, SI suffix forms _mm, "
        "_um, _deg), from a SCENARIO's gear unit and/or --set KEY=VALUE; the GearParams names z_p, z_g "
        "and Fourier tuples (kh_cos=0.1,0.02) are accepted as aliases.",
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
        help="change a damper parameter, named as in a scenario's ersfd_damper unit (gearcosim params "
        "ersfd_damper; SI or an SI suffix form), e.g. --damper-set h_boss_mm=0.15 (repeatable)",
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
        "scenario",
        nargs="?",
        type=Path,
        default=None,
        metavar="SCENARIO",
        help="take the parameters of the scenario's gear_8dof unit (validated first)",
    )
    p.add_argument(
        "--unit",
        default=None,
        metavar="NAME",
        help="the scenario's gear unit (default: its only gear_8dof unit)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change a gear parameter as a scenario names it (gearcosim params gear_8dof), e.g. "
        "--set n_teeth_p=47 --set b_c_um=50 --set k_m=2.5e8 (repeatable; on top of SCENARIO's unit)",
    )
    p.add_argument("--format", choices=("table", "json"), default="table", help="output format")


def _refuse(message: str) -> SystemExit:
    """A one-line refusal on stderr; exit code 2."""
    print(f"gearcosim gear: {message}", file=sys.stderr)
    return SystemExit(2)


def _pair(args: argparse.Namespace):
    """The gear pair of SCENARIO's gear unit and ``--set`` (scenario names), built by the gear slave."""
    from gearcosim.scenario.unit_settings import builtin_parameters, gear_aliases, gear_pair, parse_sets

    try:
        sets = gear_aliases(parse_sets(args.set))
        base, scenario, unit = None, None, None
        if args.scenario is not None:
            from gearcosim.commands._scenario import load_for_command
            from gearcosim.scenario.unit_settings import scenario_unit

            scenario = load_for_command(args.scenario, [], backend="inprocess")
            if scenario is None:
                raise SystemExit(2)  # the problems are printed
            spec = scenario_unit(scenario, "gear_8dof", args.unit)
            base, unit = spec.fmi_parameters, spec.name
        elif args.unit is not None:
            raise ValueError(f"--unit {args.unit}: names a unit of a SCENARIO; give the scenario file")
        try:
            parameters = builtin_parameters("gear_8dof", sets, base)
        except ValueError as exc:
            raise ValueError(f"--set {exc}") from None
        return gear_pair(parameters), scenario, unit
    except ValueError as exc:
        raise _refuse(str(exc)) from None


def _modes(args: argparse.Namespace) -> int:
    orders, (lo, hi) = _modes_options(args)
    out = _modes_result(args, orders, lo, hi)
    if args.format == "json":
        json.dump(out, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        _write_modes_text(out)
    return 0


def _modes_options(args: argparse.Namespace) -> tuple[tuple[float, ...], tuple[float, float]]:
    """The mesh orders (``--orders``) and the speed range (``--rpm-range``, rpm), validated."""
    try:
        orders = tuple(float(o) for o in args.orders.split(",") if o.strip())
    except ValueError:
        raise _refuse(f"modes: --orders {args.orders!r}: expected numbers like 1,2,3") from None
    if not orders or any(not o > 0 for o in orders):
        raise _refuse(f"modes: --orders {args.orders!r}: each order must be > 0")
    lo, hi = args.rpm_range
    if not 0 <= lo < hi:
        raise _refuse(f"modes: --rpm-range {lo} {hi}: need 0 <= MIN < MAX")
    return orders, (lo, hi)


def _modes_result(
    args: argparse.Namespace, orders: tuple[float, ...], lo: float, hi: float
) -> dict[str, Any]:
    """The modes, critical speeds between ``lo`` and ``hi`` (rpm) and source comparison of the pair the
    arguments give, as the JSON record of ``--format json`` (with ``plot`` when ``--plot`` drew one)."""
    from gearpair import campbell, critical_speeds, modal_analysis

    pair, scenario, unit = _pair(args)
    film_K = args.film_k * np.eye(4) if args.film_k else None
    film_C = args.film_c * np.eye(4) if args.film_c else None
    dampers = _dampers(args, pair, scenario, unit)
    damper = dampers[0] if dampers else None
    dm = None
    if dampers is not None:
        from gearcosim.native.modes import damper_modes

        try:
            dm = damper_modes(pair, *dampers, film_K, film_C)
        except Exception as exc:  # ContactError: the static journal position is beyond the clearance
            raise _refuse(f"modes: cannot linearise the damper: {exc}") from None
        film_K, film_C = dm.K, dm.C
        res = dm.modes
    else:
        res = modal_analysis(pair, film_K, film_C)
    from gearcosim.native.modes import lateral_share, lowest_lateral

    lateral = dm.lateral if dm is not None else lateral_share(res, pair)
    crits = critical_speeds(pair, (lo, hi), orders, film_K, film_C)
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
        "modes": _modes_json(res, lateral),
        "critical_speeds": [
            {"rpm": c.rpm, "mode": c.mode, "order": c.order, "f_hz": c.f_hz, "mesh_coupled": c.mesh_coupled}
            for c in crits
        ],
        "rpm_range": [lo, hi],
        "orders": list(orders),
        "source_comparison": _source_comparison(crits),
    }
    if args.plot:
        from gearcosim.plots.gear import plot_campbell

        fixed = (film_K, film_C)
        data = campbell(pair, np.linspace(lo, hi, 200), orders, film=None if dm is None else lambda r: fixed)
        out["plot"] = str(plot_campbell(data, res, crits, args.plot, SOURCE_CRITICALS_RPM))
    return out


def _modes_json(res: Any, lateral: Any) -> list[dict[str, Any]]:
    """The JSON records of the modes of the modal analysis ``res``, with their lateral shares."""
    return [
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
    ]


def _source_comparison(crits: list[Any]) -> list[dict[str, Any]]:
    """For each of the source's criticals (rpm), the nearest mesh-coupled critical of order 1 and of
    any order (JSON records)."""
    coupled = [c for c in crits if c.mesh_coupled]
    coupled1 = [c for c in coupled if c.order == 1.0]
    comparison: list[dict[str, Any]] = []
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
    return comparison


def _write_modes_text(out: dict[str, Any]) -> None:
    """Write the record of :func:`_modes_result` as the ``--format table`` text."""
    w = sys.stdout.write
    w(
        f"8-DOF spiral bevel pair ({out['support']} support): omega_n = sqrt(k_m/m_e) = "
        f"{out['omega_n_hz']:.1f} Hz; rigid rotation mode at 0 Hz excluded\n"
    )
    if out["damper"] is not None:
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
    lo, hi = out["rpm_range"]
    w(f"\ncritical speeds {lo:g}-{hi:g} rpm (order x mesh frequency = mode; * = mesh cannot excite it)\n")
    w(f"{'rpm':>8} {'order':>6} {'mode':>5} {'f (Hz)':>9}\n")
    for c in out["critical_speeds"]:
        w(
            f"{c['rpm']:>8.0f} {c['order']:>6g} {c['mode']:>5} {c['f_hz']:>9.1f}"
            f"{'' if c['mesh_coupled'] else '  *'}\n"
        )
    _write_source_comparison(out["source_comparison"])
    if "plot" in out:
        w(f"\nCampbell diagram: {out['plot']}\n")


def _write_source_comparison(comparison: list[dict[str, Any]]) -> None:
    """Write the comparison with the source's criticals (records of :func:`_source_comparison`)."""
    w = sys.stdout.write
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


def _scenario_damper(scenario: Any, gear: str | None, body: str) -> dict[str, Any]:
    """The parameters of the scenario's built-in damper feeding the ``body`` journal of unit ``gear``
    (``{}`` without a scenario)."""
    if scenario is None:
        return {}
    from gearcosim.commands._damper_args import DAMPER_UNITS

    feeds = {c.target: c.source for c in scenario.connections}
    src = feeds.get(f"{gear}.F{body}x")
    spec = scenario.units.get(src.split(".", 1)[0]) if src else None
    if spec is None or spec.builtin not in DAMPER_UNITS:
        what = f"unit {spec.name!r} ({spec.fmu})" if spec is not None else "no unit"
        raise ValueError(
            f"{scenario.path}: {what} feeds the {'pinion' if body == 'p' else 'gear'} journal: no built-in "
            "damper to linearise; --damper none, or --damper ersfd|flsfd for the built-in model"
        )
    return dict(spec.fmi_parameters)


def _dampers(args: argparse.Namespace, pair: Any, scenario: Any, gear: str | None) -> tuple[Any, Any] | None:
    """The damper models on the pinion and gear journals (``--damper``, the scenario's damper units,
    ``--damper-set`` on top; full Reynolds models), or None."""
    kind = args.damper
    if kind == "auto":
        kind = "ersfd" if pair.params.support == "series" else "none"
    if kind == "none":
        if args.damper_set:
            raise _refuse("modes: --damper-set needs a damper (--damper ersfd or flsfd)")
        return None
    from gearcosim.commands._damper_args import COMMAND_KEYS
    from gearcosim.damper_orbits import RING_KEYS, build_model, grid_of, model_arguments
    from gearcosim.scenario.unit_settings import DAMPER_ALIASES, builtin_parameters, parse_sets

    force = "total" if pair.params.support == "series" else "inner"
    try:
        sets = parse_sets(args.damper_set, "--damper-set")
        extra = {k: sets.pop(k) for k in COMMAND_KEYS if k in sets}
        sets = {DAMPER_ALIASES.get(k, k): v for k, v in sets.items()}
        models = []
        for body in ("p", "g"):
            try:
                params = builtin_parameters("ersfd_damper", sets, _scenario_damper(scenario, gear, body))
            except ValueError as exc:
                raise ValueError(f"--damper-set {exc}") from None
            m = model_arguments(params)
            if m["sets"].get("ring", "kinematic") != "kinematic":
                raise ValueError(
                    f"ring = {m['sets']['ring']!r}: gear modes linearises the kinematic ring only"
                )
            model_kind = m["kind"] if args.damper == "auto" else kind
            grid = grid_of(model_kind, *m["grid"])
            geometry = {k: v for k, v in {**m["sets"], **extra}.items() if k not in RING_KEYS}
            models.append(build_model(model_kind, geometry, m["film"] or "pi", grid, journal_force=force))
        return models[0], models[1]
    except (KeyError, TypeError, ValueError) as exc:
        raise _refuse(f"modes: {exc.args[0] if exc.args else exc}") from None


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
    pair = _pair(args)[0]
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
