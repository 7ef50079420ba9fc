"""`gearcosim build-fmus`: build ErsfdDamper.fmu, Gear8Dof.fmu and the standalone C damper FMUs
ErsfdDamperStandalone.fmu (FMI 2.0) and ErsfdDamperStandalone3.fmu (FMI 3.0) (see
:mod:`gearcosim.builtin.build` and :mod:`gearcosim.builtin.standalone`)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from gearcosim.builtin import CACHE_ENV, DEFAULT_OUT_DIR, BuiltinError, build_all
from gearcosim.builtin.c_fmu import CBuildError


def _add_arguments(p: argparse.ArgumentParser, default_out: Path | None) -> None:
    where = (
        f"{default_out}; build output, not committed"
        if default_out is not None
        else f"the per-user cache that runs use, ${CACHE_ENV} or $XDG_CACHE_HOME/gearcosim or "
        "~/.cache/gearcosim, subfolder fmus/<version>-<source hash>"
    )
    p.add_argument(
        "--out", type=Path, default=default_out, help=f"output folder for the .fmu files (default: {where})"
    )
    p.add_argument(
        "--force", action="store_true", help="rebuild even when the FMUs are up to date with their sources"
    )
    p.add_argument(
        "--surrogate",
        type=Path,
        action="append",
        default=[],
        metavar="FILE",
        help=(
            "a trained surrogate (.npz, e.g. from `gearcosim surrogate train`) to ship in the standalone "
            "FMUs besides the shipped ones; repeat for several. Without --out they go to a cache folder "
            "keyed by the files' digest, the one a scenario whose damper unit names the file "
            '(surrogate = "FILE") uses (docs/standalone_fmu.md)'
        ),
    )
    p.add_argument(
        "--ring",
        action="append",
        default=[],
        metavar="KEY=VALUE,...",
        help=(
            "an elastic ring to pack into the standalone FMUs besides one per shipped surrogate geometry: "
            "ERSFDParams fields in SI units, the grid n_theta, n_z and n_per (e.g. h_boss=0.00018,n_per=6); "
            "repeat for several (docs/standalone_fmu.md)"
        ),
    )


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``build-fmus`` subcommand."""
    p = sub.add_parser(
        "build-fmus",
        help="build the co-simulation FMUs (ErsfdDamper, Gear8Dof, ErsfdDamperStandalone, ...Standalone3)",
        description=(
            "Package the damper slave (with the ersfd package and its shipped surrogates) and the gear "
            "slave (with the gearpair package) as FMI 2.0 co-simulation FMUs with pythonfmu. Without "
            "--out they go to the per-user cache, where 'gearcosim run' finds them; with --out an FMU "
            "is rebuilt only when a bundled source file is newer than it. Load them in any FMI 2.0 "
            "master; a C host needs libpython preloaded (docs/fmus.md). Also compiles the standalone damper "
            "FMUs (C over the trained surrogates, no Python on the host; FMI 2.0 and 3.0) with the system "
            "C compiler (docs/standalone_fmu.md)."
        ),
    )
    _add_arguments(p, None)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    try:
        from gearcosim.builtin.standalone import parse_ring_set

        rings = tuple(parse_ring_set(text) for text in args.ring)
        fmus = build_all(args.out, force=args.force, surrogates=tuple(args.surrogate), rings=rings)
    except (
        BuiltinError,
        CBuildError,
        FileNotFoundError,
        ValueError,
    ) as exc:  # no compiler, bad --surrogate, --ring
        print(f"gearcosim build-fmus: {exc}", file=sys.stderr)
        return 2
    for name, path in fmus.items():
        print(f"{name}: {path}")
    print(f"done in {time.perf_counter() - t0:.1f} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``build_fmus.py`` (the options of ``gearcosim build-fmus``; default ``build/fmus``)."""
    p = argparse.ArgumentParser(
        prog="build_fmus.py",
        description="Build ErsfdDamper, Gear8Dof, ErsfdDamperStandalone and ErsfdDamperStandalone3 (.fmu).",
    )
    _add_arguments(p, DEFAULT_OUT_DIR)
    return _run(p.parse_args(argv))
