"""Loading a scenario for a command: its own checks, and those of ``[sweep]`` and ``[continuation]``."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from gearcosim.scenario import Scenario

__all__ = ["load_for_command"]


def load_for_command(path: Path, overrides: Sequence[str], backend: str | None) -> Scenario | None:
    """The validated scenario, or None after printing every problem to stderr (exit code 2): one
    problem as one line ``FILE: key: reason``, several under a header line. An ``.ssp`` or ``.ssd``
    file is read as an SSP system (:func:`gearcosim.ssp.load_ssp`), a TOML file as a scenario.

    The scenario and study layers are imported here, not at the top, so that the command modules
    stay light to import (``gearcosim --help``: docs/architecture.md)."""
    from gearcosim.scenario import ScenarioError, load_scenario
    from gearcosim.study.checks import TABLE_CHECKS

    try:
        if path.suffix.lower() in (".ssp", ".ssd"):
            from gearcosim.ssp import load_ssp

            return load_ssp(path, overrides, backend=backend, table_checks=TABLE_CHECKS)
        return load_scenario(path, overrides, backend=backend, table_checks=TABLE_CHECKS)
    except ScenarioError as exc:
        if len(exc.issues) == 1:
            key, reason = exc.issues[0]
            print(f"{exc.path}: {key}: {reason}" if key else f"{exc.path}: {reason}", file=sys.stderr)
        else:
            print(exc, file=sys.stderr)
        return None
