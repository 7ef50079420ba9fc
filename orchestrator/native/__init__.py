"""The native engine: the gear pair and its dampers as one ODE, compiled RK4, no file output.

The reference the co-simulation converges to, and the sweep's point engine. Modules: ``system``
(:class:`CoupledSystem`), ``kernels`` (the compiled RK4, Benettin and monodromy loops, cached on
disk), ``kernel_cache`` (the cache keyed by their sources), ``loops`` (their Python side), ``engine``
(:func:`simulate`, :func:`coupled_lyapunov`, :class:`NativeEngine`), ``outputs`` (recorded
variables from states).
"""

from gearcosim.native.engine import NativeEngine, NativeResult, coupled_lyapunov, rigid_projector, simulate
from gearcosim.native.loops import integrate_system
from gearcosim.native.outputs import recorded_values
from gearcosim.native.system import GEAR, PINION, CoupledSystem

__all__ = [
    "GEAR",
    "PINION",
    "CoupledSystem",
    "NativeEngine",
    "NativeResult",
    "coupled_lyapunov",
    "integrate_system",
    "recorded_values",
    "rigid_projector",
    "simulate",
]
