"""Helpers of the ``gearcosim damper`` actions: the ``--film``/``--grid`` options, ``--set`` and
``--grid`` values, the one-line refusal."""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["add_film_and_grid", "fail", "parse_grid", "parse_sets"]


def add_film_and_grid(q: argparse.ArgumentParser) -> None:
    """The ``--film`` (cavitation rule) and ``--grid`` (FD grid) options every damper action takes."""
    q.add_argument(
        "--film",
        choices=("pi", "2pi", "reynolds"),
        default="pi",
        help="cavitation rule: pi (half-Sommerfeld, default), 2pi, reynolds (p >= 0 LCP)",
    )
    q.add_argument(
        "--grid",
        default=None,
        metavar="NT,NZ",
        help="FD grid: theta intervals per cavity (ERSFD) or per 360 deg (FLSFD), axial intervals "
        "(default: the model's measured 1%% grid)",
    )


def _value(text: str):
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def parse_sets(sets: list[str]) -> dict:
    """``KEY=VALUE`` strings to a dict (ints, floats, else strings)."""
    out = {}
    for s in sets:
        key, sep, val = s.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set expects KEY=VALUE (SI units), got {s!r}")
        out[key.strip()] = _value(val.strip())
    return out


def parse_grid(text: str | None) -> Any:
    """``"NT,NZ"`` to a :class:`ersfd.Grid` (None: the model's default)."""
    from ersfd import Grid

    if text is None:
        return None
    try:
        nt, nz = (int(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--grid expects two integers NT,NZ, got {text!r}") from None
    return Grid(nt, nz)


def fail(exc: Exception) -> int:
    """Print a user error in one line (no traceback); exit code 2."""
    print(f"gearcosim damper: {exc}", file=sys.stderr)
    return 2
