"""Helpers of the rigid-rotor tests: the example's build script, an fmpy driver of the C FMU with the
host's logger captured, and the independent integration of the rotor equations with the damper forces of
the ersfd surrogate's Python evaluation."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from ersfd.surrogate import shipped
from fmpy_driver import STATUS, FmuDriver, call_status
from gearcosim.builtin.catalog import REPO_ROOT
from scipy.integrate import solve_ivp

SCENARIO = REPO_ROOT / "scenarios" / "rigid_rotor.toml"
BUILD_SCRIPT = REPO_ROOT / "scenarios" / "user_fmus" / "build_rigid_rotor.py"
#: The coupling variables of Gear8Dof that the rotor has too (docs/contracts.md), in the rotor's order.
INPUTS = ("Fpx", "Fpy", "Fgx", "Fgy")
STATE = ("x_p", "y_p", "vx_p", "vy_p", "x_g", "y_g", "vx_g", "vy_g")
#: The scenario's rotor (scenarios/rigid_rotor.toml), SI.
ROTOR = dict(
    m_p=0.8,
    m_g=1.5,
    e_p=20e-6,
    e_g=20e-6,
    k_px=2e6,
    k_py=2e6,
    k_gx=2e6,
    k_gy=2e6,
    zeta_support=0.02,
    gravity=9.81,
    speed_rpm=12000.0,
    n_teeth_p=47,
    n_teeth_g=53,
)


def build_script() -> ModuleType:
    """``scenarios/user_fmus/build_rigid_rotor.py`` as a module (it is an example, not a package)."""
    spec = importlib.util.spec_from_file_location("build_rigid_rotor", BUILD_SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def call(function, *args) -> str:
    """Call one of fmpy's FMI functions; its status as a word (fmpy raises on discard and worse)."""
    return STATUS[call_status(function, *args, raise_from=99)]


class Rotor(FmuDriver):
    """The C FMU through the tests' one fmpy driver (:mod:`fmpy_driver`), by variable names, the logged
    messages kept; every call's status as a word, nothing raised."""

    def __init__(
        self,
        unzipdir: Path,
        name: str = "rotor",
        logging_on: bool = True,
        guid: str | None = None,
        messages: list | None = None,
    ):
        super().__init__(unzipdir, name, logging=logging_on, guid=guid, messages=messages, raise_from=99)

    def set(self, **values: float) -> str:
        return STATUS[super().set(**values)]

    def get(self, *names: str) -> np.ndarray:
        return np.array(super().get(*names))

    def initialize(self, start_time: float = 0.0, **start: float) -> None:
        """Start values set before initialization mode (the rotor's parameters are fixed)."""
        self.fmu.setupExperiment(startTime=start_time)
        assert self.set(**start) == "ok", self.messages
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.time = start_time

    def step(self, h: float) -> str:
        return STATUS[super().step(h)]

    def free(self) -> None:
        """Free the instance and unload the library (fmpy's ``freeInstance``)."""
        self.fmu.freeInstance()


def rotor_rhs(p: dict, force) -> Any:
    """The rotor's equations (rigid_rotor.c's header) as ``f(t, y)`` for ``y`` in :data:`STATE` order,
    with the journal forces ``force(t, y) -> (Fpx, Fpy, Fgx, Fgy)`` (N)."""
    w_p = 2.0 * math.pi * p["speed_rpm"] / 60.0
    bodies = []
    for b, (s, sense) in enumerate((("p", 1.0), ("g", -1.0))):
        m, e = p[f"m_{s}"], p[f"e_{s}"]
        kx, ky = p[f"k_{s}x"], p[f"k_{s}y"]
        w = w_p if b == 0 else w_p * p["n_teeth_p"] / p["n_teeth_g"]
        cx, cy = (2.0 * p["zeta_support"] * math.sqrt(k * m) for k in (kx, ky))
        bodies.append((m, m * e * w * w, w, kx, ky, cx, cy, sense))
    g = p["gravity"]

    def f(t: float, y: np.ndarray) -> np.ndarray:
        F = force(t, y)
        dy = np.empty(8)
        for b, (m, u, w, kx, ky, cx, cy, sense) in enumerate(bodies):
            x, yy, vx, vy = y[4 * b : 4 * b + 4]
            dy[4 * b : 4 * b + 2] = vx, vy
            dy[4 * b + 2] = (F[2 * b] - cx * vx - kx * x + u * math.cos(w * t)) / m
            dy[4 * b + 3] = (F[2 * b + 1] - cy * vy - ky * yy + sense * (m * g + u * math.sin(w * t))) / m
        return dy

    return f


def equilibrium(p: dict) -> np.ndarray:
    """The static equilibrium under gravity with no journal force (velocities 0)."""
    return np.array(
        [0.0, p["m_p"] * p["gravity"] / p["k_py"], 0, 0, 0, -p["m_g"] * p["gravity"] / p["k_gy"], 0, 0]
    )


def surrogate_forces(film: str = "pi"):
    """Journal forces of the shipped surrogate for h_boss = 0.20 mm (the scenario's dampers), evaluated by
    ``ERSFDSurrogate.forces`` in Python: ``(t, y) -> (Fpx, Fpy, Fgx, Fgy)``."""
    model = shipped(0.20e-3, film=film)

    def force(t: float, y: np.ndarray) -> tuple[float, float, float, float]:
        return (*model.forces(*y[0:4]), *model.forces(*y[4:8]))

    return force


def reference(times: np.ndarray, film: str = "pi", p: dict = ROTOR) -> np.ndarray:
    """The rotor on the two dampers as one ODE (the damper force at every evaluation: no coupling error),
    by scipy's DOP853 at rtol 1e-11, at ``times`` (s, from 0): ``(len(times), 8)`` in :data:`STATE` order."""
    r = solve_ivp(
        rotor_rhs(p, surrogate_forces(film)),
        (0.0, float(times[-1])),
        equilibrium(p),
        method="DOP853",
        rtol=1e-11,
        atol=1e-15,
        t_eval=times,
    )
    assert r.success, r.message
    return r.y.T
