"""A thin fmpy FMI 2.0 driver for the tests: names instead of value references, captured log messages."""

from __future__ import annotations

import os
import site
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

STATUS = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}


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


class FmpySlave:
    """One FMU instance driven through fmpy, its log messages in ``self.messages``."""

    def __init__(self, unzipdir: Path, instance_name: str) -> None:
        self.md = read_model_description(str(unzipdir))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=str(unzipdir),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.messages: list[tuple[str, str]] = []

        def logger(env, name, status, category, message):
            self.messages.append((STATUS.get(status, str(status)), message.decode(errors="replace")))

        self._logger = fmi2CallbackLoggerTYPE(logger)  # keep a reference: ctypes callback
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = self._logger
        callbacks.allocateMemory = defaultCallbacks.allocateMemory
        callbacks.freeMemory = defaultCallbacks.freeMemory
        self._callbacks = callbacks
        self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        self._freed = False
        self.time = 0.0

    def set(self, **values: Any) -> None:
        """Set variables by name (Real, Integer or String)."""
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "String":
                self.fmu.setString([v.valueReference], [str(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:  # pragma: no cover
                raise TypeError(f"{name}: unsupported type {v.type}")

    def get(self, *names: str) -> list[float]:
        """Real values by name."""
        return self.fmu.getReal([self.vars[n].valueReference for n in names])

    def errors(self) -> list[str]:
        """The messages logged with status error so far."""
        return [m for s, m in self.messages if s == "error"]

    def initialize(self, start_time: float = 0.0, **start: Any) -> None:
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.set(**start)
        self.fmu.exitInitializationMode()
        self.time = start_time

    def step(self, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def free(self) -> None:
        """Terminate and free the instance, but keep the shared library loaded (no ``dlclose``):
        unloading pythonfmu's library occasionally corrupts the heap, seen as an abort at process exit
        (docs/fmus.md, known issues)."""
        if not self._freed:
            self._freed = True
            try:
                self.fmu.terminate()
            except Exception:
                pass
            self.fmu.fmi2FreeInstance(self.fmu.component)


__all__ = ["STATUS", "FmpySlave", "fresh_host_env", "run_fresh_python", "start"]
