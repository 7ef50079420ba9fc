"""Helpers of the FMU tests: the fmpy driver of the Python FMUs (names instead of value references, captured
log messages: :mod:`fmpy_driver`), in-process slaves started like a host, fresh Python hosts."""

from __future__ import annotations

import os
import site
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

from fmpy_driver import STATUS, FmuDriver


def start(slave: Any, start_time: float = 0.0) -> Any:
    """Initialise an in-process slave the way an FMI host does (setup, enter, exit); returns it."""
    slave.setup_experiment(start_time, None, None)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    return slave


def fresh_host_env(numba_cache: Path, **extra: str) -> dict[str, str]:
    """Environment of a Python host that has the dependencies but not the project: site-packages only
    (no ``.pth`` files with ``-S``: no editable install), the compile cache in ``numba_cache``."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "GEARCOSIM", "NUMBA"))}
    env["PYTHONPATH"] = os.pathsep.join(site.getsitepackages())
    env["GEARCOSIM_NUMBA_CACHE"] = str(numba_cache)
    env.update(extra)
    return env


def run_fresh_python(
    script: str, env: dict[str, str], cwd: Path, timeout: float = 600, args: list[str] | None = None
) -> subprocess.CompletedProcess:
    """Run ``script`` (dedented) in a fresh interpreter (``python -S``) with ``env``; ``args`` are
    ``sys.argv[1:]``."""
    return subprocess.run(
        [sys.executable, "-S", "-c", textwrap.dedent(script), *(args or [])],
        env=env,
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
    )


class FmpySlave(FmuDriver):
    """One FMU instance driven through fmpy (the tests' one driver, :mod:`fmpy_driver`) with fmpy's own
    rule (a discard or worse raises ``FMICallException``), its log messages in ``self.messages`` as
    ``(status, text)``."""

    def __init__(self, unzipdir: Path, instance_name: str) -> None:
        super().__init__(unzipdir, instance_name, raise_from=2)

    def _entry(self, status: str, category: str, text: str) -> tuple:
        return (status, text)

    def step(self, h: float) -> None:
        super().step(h)

    def free(self) -> None:
        """Terminate and free the instance, but keep the shared library loaded (no ``dlclose``:
        unloading pythonfmu's library occasionally corrupts the heap, seen as an abort at process exit;
        docs/fmus.md, known issues)."""
        super().free(terminate=True)


__all__ = ["STATUS", "FmpySlave", "fresh_host_env", "run_fresh_python", "start"]
