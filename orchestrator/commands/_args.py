"""Arguments shared by the subcommands: numbers that must be finite (argparse names the option), and
``--log-level``."""

from __future__ import annotations

import argparse
import math

__all__ = ["LOG_LEVELS", "add_log_level", "finite_float", "positive_int"]

#: ``--log-level`` choices, most verbose first: :data:`gearcosim.cosim.unit_log.LEVELS` (not imported:
#: the command modules stay light to import; a test checks they agree).
LOG_LEVELS = ("debug", "info", "warning", "error")


def finite_float(text: str) -> float:
    """An ``argparse`` type: a finite number (``nan`` and ``inf`` are refused with the option's name)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An ``argparse`` type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


def add_log_level(parser: argparse.ArgumentParser) -> None:
    """Add ``--log-level`` (the units' log messages shown: :mod:`gearcosim.cosim.unit_log`)."""
    parser.add_argument(
        "--log-level",
        choices=LOG_LEVELS,
        default="warning",
        help="the units' log messages shown and kept (FMI statuses: error = error and fatal; warning "
        "adds warning, discard and pending; info adds ok; debug adds ok messages of a debug category); "
        "default warning",
    )
