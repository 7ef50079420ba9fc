"""`gearcosim surrogate train|check`: train the RBF surrogate of the ERSFD film, or check it.

Examples::

    gearcosim surrogate train --set h_boss_mm=0.15 --out my.npz
    gearcosim surrogate check --set h_boss_mm=0.25 --format json
    gearcosim surrogate check --file my.npz --states 400

``--set KEY=VALUE`` takes the damper unit's parameters as a scenario names them (``gearcosim params
ersfd_damper``): the :class:`ersfd.ERSFDParams` geometry in SI or an SI suffix form (``h_boss_mm``,
``c1_um``, ``theta0_deg``), ``film`` and the grid ``n_theta``, ``n_z``. ``check`` uses the shipped /
cached surrogate for those parameters (``--retrain`` trains one into the cache when none matches) or
``--file``.
"""

from __future__ import annotations

import argparse
import json
import sys
import zipfile
from collections.abc import Callable
from dataclasses import fields
from typing import Any

from gearcosim.commands._args import finite_float, positive_int
from gearcosim.status import short

_TRAIN_KEYS = ("eps_max", "n_eps", "n_b", "n_phi")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``surrogate`` subcommand with its ``train`` and ``check`` actions."""
    p = sub.add_parser(
        "surrogate",
        help="train or check the RBF surrogate of the ERSFD film forces",
        description=(
            "RBF surrogate of the ERSFD film forces, valid for any journal motion: it learns the "
            "force per unit speed over (eps, folded attitude angle, velocity direction) and rebuilds "
            "F = |v| f (2pi film: F = -C(eps, beta) v). See docs/surrogate.md."
        ),
    )
    acts = p.add_subparsers(dest="action", metavar="ACTION")
    for name, helptext in (
        ("train", "train a surrogate on the full model and save it (.npz)"),
        ("check", "accuracy (held-out random states) and speed against the full model"),
    ):
        a = acts.add_parser(name, help=helptext, description=helptext)
        a.add_argument(
            "--set",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="damper parameter as a scenario names it (gearcosim params ersfd_damper): the geometry in "
            "SI or an SI suffix form, e.g. h_boss_mm=0.18, c1_um=180; film; n_theta, n_z; repeatable",
        )
        a.add_argument(
            "--film",
            default=None,
            choices=("pi", "2pi", "reynolds"),
            help="cavitation rule (default: --set film=..., else pi)",
        )
        if name == "train":
            a.add_argument("--out", help="output file (default: the cache, ~/.cache/gearcosim/surrogates)")
            a.add_argument(
                "--eps-max", type=finite_float, default=None, help="training range of eps (default 0.9)"
            )
            a.add_argument("--n-eps", type=positive_int, default=None, help="eps nodes (Chebyshev-Lobatto)")
            a.add_argument("--n-b", type=positive_int, default=None, help="folded attitude-angle nodes")
            a.add_argument("--n-phi", type=positive_int, default=None, help="velocity-direction nodes")
        else:
            a.add_argument("--file", help="surrogate file to check (default: shipped/cached for the params)")
            a.add_argument(
                "--retrain", action="store_true", help="train into the cache when no stored surrogate matches"
            )
            a.add_argument("--states", type=positive_int, default=400, help="held-out random states")
            a.add_argument(
                "--dirs", type=positive_int, default=24, help="velocity directions for the force scale"
            )
            a.add_argument(
                "--no-source-form",
                action="store_true",
                help="skip the source's 2-input circular-orbit comparison",
            )
            a.add_argument("--format", choices=("text", "json"), default="text", help="output format")
        a.set_defaults(func=_guarded(_train if name == "train" else _check))
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _guarded(action: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Refusals (bad settings, no surrogate for the parameters, a damaged or missing file) in one line."""

    def run(args: argparse.Namespace) -> int:
        try:
            return action(args)
        except (ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            print(f"gearcosim surrogate {args.action}: {exc}", file=sys.stderr)
            return 2

    return run


#: Damper unit parameters a surrogate is trained for, besides the geometry (ERSFDParams) and the film.
_GRID = ("n_theta", "n_z")


def _params(args: argparse.Namespace) -> tuple[Any, str, Any]:
    """``(ERSFDParams, film, grid)`` of ``--set`` (the damper unit's names, checked and converted as
    the validator does) and ``--film``.

    Raises
    ------
    ValueError
        A key or value refused, or a parameter that does not change the surrogate (model, backend,
        journal_force, contact, the ring's).
    """
    from ersfd import ERSFDParams
    from gearcosim.damper_orbits import grid_of, model_arguments
    from gearcosim.scenario.unit_settings import builtin_parameters, parse_sets

    geometry = [f.name for f in fields(ERSFDParams)]
    try:
        given = builtin_parameters("ersfd_damper", parse_sets(args.set))
    except ValueError as exc:
        raise ValueError(f"--set {exc}") from None
    other = sorted(set(given) - {*geometry, "film", *_GRID})
    if other:
        raise ValueError(
            f"--set {', '.join(other)}: not a parameter of the surrogate (it is trained for the ERSFD "
            f"geometry {', '.join(geometry)}, the film and the grid n_theta, n_z; SI forms such as "
            "h_boss_mm are accepted)"
        )
    m = model_arguments(given)
    film = args.film or m["film"] or "pi"
    if args.film and m["film"] and args.film != m["film"]:
        raise ValueError(f"--film {args.film} and --set film={m['film']} disagree; give one")
    return ERSFDParams().replace(**m["sets"]), film, grid_of("ersfd", *m["grid"])


def _train(args: argparse.Namespace) -> int:
    from ersfd.surrogate import TrainSpec, default_cache_dir, full_model, identity_hash, train
    from gearcosim.status import CountedModel, say, step

    params, film, grid = _params(args)
    spec_kw = {k: getattr(args, k) for k in _TRAIN_KEYS if getattr(args, k, None) is not None}
    spec = TrainSpec(**spec_kw)
    # the full model train() would build itself (ersfd.surrogate.full_model), counting its states
    full = CountedModel(full_model(params, grid, film), "full-model states")
    with step(f"training the {film}-film surrogate for h_boss = {short(params.h_boss * 1e3)} mm", after=0):
        sur = train(params, grid=grid, film=film, spec=spec, full=full, log=say)
    out = args.out
    if out is None:
        h = identity_hash(sur.params, sur.film, sur.grid)
        out = default_cache_dir() / f"ersfd_{sur.film}_{h[:16]}.npz"
    path = sur.save(out)
    st = sur.stats
    print(
        f"saved {path}: n_centres {sur.n_centres}, validation max error {st['val_max_rel_error']:.3e} "
        f"(p99 {st['val_p99_rel_error']:.3e}) of the local force scale, cond {st['force_cond']:.3g}, "
        f"trained in {st['train_seconds']:.1f} s"
    )
    return 0


def _check(args: argparse.Namespace) -> int:
    sur = _check_surrogate(args)
    out = _check_result(args, sur)
    if args.format == "json":
        print(json.dumps(out, indent=2))
        return 0
    _print_check(out)
    return 0


def _check_surrogate(args: argparse.Namespace) -> Any:
    """The surrogate to check (``--file``, or the shipped / cached one for the parameters), its kernels
    compiled."""
    from ersfd.surrogate import SurrogateMismatch, for_params, load
    from gearcosim.status import say, step

    params, film, grid = _params(args)
    if args.file:
        try:
            sur = load(args.file, params=params if args.set else None, film=film, grid=grid)
        except SurrogateMismatch:
            raise
        except (EOFError, KeyError, ValueError, zipfile.BadZipFile) as exc:
            raise ValueError(
                f"--file {args.file}: not a readable surrogate file ({type(exc).__name__}: {exc})"
            ) from None
    else:
        sur = for_params(params, film=film, grid=grid, retrain=args.retrain, log=say)
    with step(f"loading the surrogate {sur.hash[:16]} (the first time: compiling its kernels, cached after)"):
        c1 = sur.params.c1
        assert c1 is not None  # ERSFDParams.__post_init__ fills it in
        sur.evaluate(0.1 * c1, 0.0, 0.0, 1e-3)  # compiles here, not inside the timed checks
    return sur


def _check_result(args: argparse.Namespace, sur: Any) -> dict[str, Any]:
    """The accuracy and speed of the surrogate ``sur`` against the full model (the JSON record)."""
    from ersfd import ERSFD
    from ersfd.surrogate_check import accuracy, source_form_check, speed
    from gearcosim.status import CountedModel, step

    full = ERSFD(sur.params, grid=sur.grid, film=sur.film)
    counted = CountedModel(full, "full-model states")  # a bar over the full model's evaluations
    acc = accuracy(sur, counted, n_states=args.states, n_dirs=args.dirs)
    with step("timing the surrogate against the full model"):
        spd = speed(sur, full)
    out = {
        "max_rel_error": acc["inner"]["max"],
        "p99_rel_error": acc["inner"]["p99"],
        "p50_rel_error": acc["inner"]["p50"],
        "speedup": spd["speedup_compiled"],
        "n_centres": sur.n_centres,
        "hash": sur.hash,
        "film": sur.film,
        "h_boss": sur.params.h_boss,
        "eps_max": sur.eps_max,
        "accuracy": acc,
        "timing": spd,
        "training": {
            k: sur.stats.get(k)
            for k in (
                "val_max_rel_error",
                "val_p99_rel_error",
                "force_cond",
                "force_cond_eff",
                "force_widths",
                "force_window",
                "train_seconds",
            )
        },
    }
    if not args.no_source_form:
        out["source_form"] = source_form_check(sur, counted, n_dirs=args.dirs)
    return out


def _print_check(out: dict[str, Any]) -> None:
    """Print the record of :func:`_check_result` as text."""
    acc, spd = out["accuracy"], out["timing"]
    print(
        f"surrogate {out['film']} h_boss = {out['h_boss'] * 1e3:.3g} mm, hash {out['hash'][:16]}, "
        f"n_centres {out['n_centres']}"
    )
    print(
        f"inner force error / local scale on {acc['n_states']} held-out states: "
        f"max_rel_error {out['max_rel_error']:.3e}  p99_rel_error {out['p99_rel_error']:.3e}  "
        f"p50 {out['p50_rel_error']:.3e}"
    )
    print(
        f"outer force: max {acc['outer']['max']:.3e} p99 {acc['outer']['p99']:.3e}; p_max_inner: max "
        f"{acc['p_max_inner']['max']:.3e} p99 {acc['p_max_inner']['p99']:.3e}"
    )
    print(
        f"speedup {out['speedup']:.0f}x (compiled scalar eval_forces_nb "
        f"{spd['surrogate_compiled_s'] * 1e9:.0f} ns vs full evaluate "
        f"{spd['full_evaluate_s'] * 1e6:.0f} us); "
        "Python forces "
        f"{spd['speedup_forces']:.0f}x, evaluate {spd['speedup_evaluate']:.0f}x, batched "
        f"{spd['speedup_batched']:.0f}x"
    )
    if "source_form" in out:
        sf = out["source_form"]
        print(
            f"source's 2-input (beta, eps) orbit RBF: on its orbit max {sf['source_on_orbit']['max']:.3e}, "
            f"on random motion max {sf['source_on_random']['max']:.3e}; ours on that orbit max "
            f"{sf['ours_on_orbit']['max']:.3e}"
        )
