"""A forced hardening Duffing oscillator as a cheap sweep point function (tests and benchmarks only).

``point = "duffing_standin:duffing_point"`` in a ``[sweep]`` table (this folder is on ``sys.path``
and ``PYTHONPATH`` during the tests, see tests/conftest.py). It has a known jump: the defaults
d = 0.1, a = 1, b = 0.3, g = 0.4 give a hysteresis band of the primary resonance for w in about
(1.25, 1.6) rad/s; the up sweep stays on the large branch, the down sweep on the small one.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from gearcosim.analysis.measures import largest_lyapunov, rk4_orbit
from gearcosim.study import PointEngine, SweepError, SweepSpec, steady_point
from gearcosim.study.continuation import OrbitFlow, OrbitModel


def _duffing_rhs(t, y, p):  # x'' + d x' + a x + b x^3 = g cos(w t); p = (d, a, b, g, w, delay)
    return np.array([y[1], -p[0] * y[1] - p[1] * y[0] - p[2] * y[0] ** 3 + p[3] * np.cos(p[4] * t)])


def _duffing_jac(t, y, p):
    return np.array([[0.0, 1.0], [-p[1] - 3.0 * p[2] * y[0] ** 2, -p[0]]])


_duffing_jit: tuple[Callable, Callable] | None = None


def _duffing_kernels() -> tuple[Callable, Callable]:
    global _duffing_jit
    if _duffing_jit is None:
        import numba

        _duffing_jit = (numba.njit(_duffing_rhs), numba.njit(_duffing_jac))
    return _duffing_jit


class DuffingEngine(PointEngine):
    """Forced hardening Duffing oscillator ``x'' + d x' + a x + b x^3 = g cos(w t)``, the stand-in model.

    Defaults d = 0.1, a = 1, b = 0.3, g = 0.4 give a hysteresis band of the primary resonance for
    w in about (1.25, 1.6) rad/s: the up sweep stays on the large branch, the down sweep on the small
    one (a jump both ways).
    """

    def __init__(self, w: float, d: float = 0.1, a: float = 1.0, b: float = 0.3, g: float = 0.4):
        if not w > 0:
            raise SweepError(f"duffing: forcing frequency w must be > 0 rad/s, got {w}")
        self.p = np.array([d, a, b, g, w])
        self.period = 2 * np.pi / w
        self.rhs, self.jac = _duffing_kernels()

    def advance(self, y0, n_periods, steps_per_period, record_every, t0=0.0):
        dt = self.period / steps_per_period
        t, Y = rk4_orbit(self.rhs, y0, t0, dt, n_periods * steps_per_period, record_every, self.p)
        return t, Y, Y[:: steps_per_period // record_every]

    def lyapunov(self, y0, n_periods, steps_per_period, t0=0.0):
        dt = self.period / steps_per_period
        return largest_lyapunov(
            self.rhs, self.jac, y0, t0, dt, n_periods * steps_per_period, steps_per_period, params=self.p
        )


def duffing_point(spec: SweepSpec, case: Mapping[str, Any], value: float, state: np.ndarray | None):
    """Stand-in point function: the continuation parameter is the forcing frequency w (rad/s).

    Case keys ``d, a, b, g`` override the oscillator's coefficients; ``delay_s`` adds a sleep per point
    (tests of kill/resume and of parallel throughput use it to make points cost wall time).
    """
    kw = {k: float(case[k]) for k in ("d", "a", "b", "g") if k in case}
    eng = DuffingEngine(float(value), **kw)
    y0 = np.array([0.0, 0.0]) if state is None else np.asarray(state, float)
    out = steady_point(eng, y0, spec.analysis)
    if case.get("delay_s"):
        time.sleep(float(case["delay_s"]))
    return out


# ----------------------------------------------------------------------------------------------------
# the same family of oscillators as a continuation model (gearcosim.study.continuation.OrbitModel)
# ----------------------------------------------------------------------------------------------------
def _oscillator_rhs(t, y, p):  # x'' + d x' + (a + h cos(w t)) x + b x^3 = g cos(w t); p = (d, a, b, g, w, h)
    return np.array(
        [
            y[1],
            -p[0] * y[1]
            - (p[1] + p[5] * np.cos(p[4] * t)) * y[0]
            - p[2] * y[0] ** 3
            + p[3] * np.cos(p[4] * t),
        ]
    )


def _oscillator_jac(t, y, p):
    return np.array([[0.0, 1.0], [-(p[1] + p[5] * np.cos(p[4] * t)) - 3.0 * p[2] * y[0] ** 2, -p[0]]])


_oscillator_jit: tuple[Callable, Callable] | None = None


def _oscillator_kernels() -> tuple[Callable, Callable]:
    global _oscillator_jit
    if _oscillator_jit is None:
        import numba

        _oscillator_jit = (numba.njit(_oscillator_rhs), numba.njit(_oscillator_jac))
    return _oscillator_jit


class OscillatorOrbitModel(OrbitModel):
    """``x'' + d x' + (a + h cos(w t)) x + b x^3 = g cos(w t)`` as a continuation model.

    The forced Duffing oscillator (h = 0), the damped Mathieu-Duffing oscillator (g = 0: the trivial
    orbit loses stability by period-doubling at the principal parametric resonance w ~ 2 sqrt(a)) and
    the forced linear oscillator (b = 0; a complex pair of multipliers crosses the unit circle where
    the damping d changes sign). ``parameter`` names the continued coefficient (``w``, ``g``, ``d``,
    ``h``, ...); the forcing period is 2 pi / w. RK4 with the variational matrix
    (``gearcosim.analysis.floquet.rk4_monodromy``), ``steps_per_period`` steps per period.
    """

    n = 2
    observable = 0
    NAMES = ("d", "a", "b", "g", "w", "h")

    def __init__(self, parameter: str = "w", steps_per_period: int = 128, scale: float = 1.0, **coef: float):
        self.parameter = parameter
        self.coef = {"d": 0.1, "a": 1.0, "b": 0.3, "g": 0.4, "w": 1.0, "h": 0.0, **coef}
        self.steps_per_period = steps_per_period
        self.scales = np.array([scale, scale])
        self.rhs, self.jac = _oscillator_kernels()

    def params(self, mu: float) -> np.ndarray:
        c = {**self.coef, self.parameter: float(mu)}
        return np.array([c[k] for k in self.NAMES])

    def period(self, mu: float) -> float:
        return 2 * np.pi / self.params(mu)[4]

    def flow(self, y0, mu, n_periods, tangents):
        from gearcosim.analysis.floquet import rk4_monodromy

        p = self.params(mu)
        spp = self.steps_per_period
        dt = self.period(mu) / spp
        ys, Phi = rk4_monodromy(self.rhs, self.jac, np.asarray(y0, float), 0.0, dt, n_periods * spp, p)
        return OrbitFlow(
            y=ys[-1].copy(), sections=ys[::spp].copy(), samples=ys[:, 0].copy(), Phi=Phi if tangents else None
        )

    def advance(self, y0, mu, n_periods):
        p = self.params(mu)
        dt = self.period(mu) / self.steps_per_period
        n = n_periods * self.steps_per_period
        return rk4_orbit(self.rhs, np.asarray(y0, float), 0.0, dt, n, max(n, 1), p)[1][-1].copy()

    def start_state(self, mu):
        return np.zeros(2)

    def symmetry(self, mu):
        return np.zeros((2, 0)), np.zeros((0, 2))

    def describe(self):
        return {"model": "oscillator stand-in", "parameter": self.parameter, **self.coef}
