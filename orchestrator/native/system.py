"""The gear pair and its two dampers as one ODE: :class:`CoupledSystem`.

The same kernels as the FMUs (``gearpair`` equations of motion, ``ersfd`` damper models) without
the splitting of the master. The damper Jacobian in :meth:`CoupledSystem.jacobian` is by central
differences on the damper's four inputs (relative step 1e-6 of the clearance / of the velocity
scale); the gear part is ``gearpair``'s analytic Jacobian; the force-to-acceleration map is exact
(the equations are linear in F).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from gearcosim.builtin import load_slave_class
from gearcosim.cosim.inprocess_unit import InProcessUnit
from gearpair.layout import JOURNAL_INDEX

__all__ = ["GEAR", "PINION", "CoupledSystem"]

#: Indices of the journal states in the parallel 16-vector: x, y, vx, vy of pinion and gear (the body
#: centres), from the one state layout (``gearpair.layout.JOURNAL_INDEX``); a system's own are
#: ``CoupledSystem.journal_p`` / ``journal_g`` (the journal DOFs in series).
PINION = JOURNAL_INDEX["parallel"]["p"]
GEAR = JOURNAL_INDEX["parallel"]["g"]


class CoupledSystem:
    """Gear pair with one damper on each journal, as one ODE ``dy/dt = f(t, y)``.

    Parameters
    ----------
    gear : gearpair.GearParams or gearpair.GearPair
    damper_p, damper_g : damper
        Objects with ``forces(x, y, vx, vy) -> (Fx, Fy)`` (N, on the journal), e.g. ``ersfd.ERSFD``.
        Each sees its journal's ``x, y, vx, vy`` in the body frame (docs/contracts.md): the body centre
        with ``support = "parallel"``, the journal (bearing outer race) DOFs with ``"series"``.

        A damper with internal state (``has_state``, e.g. ``ersfd.elastic_ring.ElasticERSFD``: the
        elastic ring) offers ``n_state``, ``rate(x, y, vx, vy, state)`` (its state's rate and the
        forces) and ``static_ring(x, y)`` (its state at rest); its state is appended to the pair's.

    Attributes
    ----------
    n_state : int
        16 (parallel) or 24 (series), plus the dampers' own states.
    n_gear : int
        The pair's states (16 or 24): the first entries of the state.
    ring_p, ring_g : slice or None
        Where each damper's own state is in the state (None for a memoryless damper).
    journal_p, journal_g : tuple of int
        Indices of each damper's ``x, y, vx, vy`` in the state.
    """

    def __init__(self, gear: Any, damper_p: Any, damper_g: Any) -> None:
        from gearpair import GearPair

        self.pair = gear if isinstance(gear, GearPair) else GearPair(gear)
        self.damper_p = damper_p
        self.damper_g = damper_g
        self.mesh_period = self.pair.mesh_period
        self.n_gear = self.pair.n_state
        n = self.n_gear
        self.ring_p = self.ring_g = None
        for body, damper in (("p", damper_p), ("g", damper_g)):
            if getattr(damper, "has_state", False):
                setattr(self, f"ring_{body}", slice(n, n + int(damper.n_state)))
                n += int(damper.n_state)
        self.n_state = n
        self.journal_p = self.pair.journal_index["p"]
        self.journal_g = self.pair.journal_index["g"]
        # Force-to-acceleration map: rhs is affine in F.
        y = np.zeros(self.n_gear)
        base = self.pair.rhs(0.0, y, np.zeros(4))
        self._B = np.column_stack([self.pair.rhs(0.0, y, np.eye(4)[k]) - base for k in range(4)])

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state.pop("_hooks", None)  # compiled hooks: rebuilt on first use
        return state

    @property
    def has_state(self) -> bool:
        """Whether a damper carries its own state (then the state is longer than the pair's)."""
        return self.n_state != self.n_gear

    def _dampers(self) -> tuple[tuple[Any, tuple[int, ...], slice | None], ...]:
        return ((self.damper_p, self.journal_p, self.ring_p), (self.damper_g, self.journal_g, self.ring_g))

    def evaluate(self, t: float, y: np.ndarray) -> tuple[np.ndarray, list[Any]]:
        """The damper forces ``[Fpx, Fpy, Fgx, Fgy]`` (N) and, per damper, its result at state ``y``:
        an :class:`ersfd.elastic_ring.RingRate` for a damper with state, else None."""
        F = np.empty(4)
        rates: list[Any] = []
        for k, (damper, idx, ring) in enumerate(self._dampers()):
            u = (y[idx[0]], y[idx[1]], y[idx[2]], y[idx[3]])
            if ring is None:
                F[2 * k : 2 * k + 2] = damper.forces(*u)[:2]
                rates.append(None)
            else:
                r = damper.rate(*u, y[ring], linearise=False)
                F[2 * k], F[2 * k + 1] = r.result.Fx, r.result.Fy
                rates.append(r)
        return F, rates

    def forces(self, t: float, y: np.ndarray) -> np.ndarray:
        """Damper forces ``[Fpx, Fpy, Fgx, Fgy]`` (N) at state ``y``."""
        return self.evaluate(t, np.asarray(y, dtype=float))[0]

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """dy/dt (n_state,) of the coupled system."""
        y = np.asarray(y, dtype=float)
        if not self.has_state:
            return self.pair.rhs(t, y, self.forces(t, y))
        F, rates = self.evaluate(t, y)
        out = np.empty(self.n_state)
        out[: self.n_gear] = self.pair.rhs(t, y[: self.n_gear], F)
        for (_, _, ring), r in zip(self._dampers(), rates, strict=True):
            if ring is not None:
                out[ring] = r.state_rate
        return out

    def jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """d(dy/dt)/dy (n_state, n_state): gear Jacobian + B dF/dy (damper part by central differences)."""
        y = np.asarray(y, dtype=float)
        if self.has_state:
            return self._jacobian_fd(t, y)
        J = np.array(self.pair.jacobian(t, y), dtype=float)
        dF = np.zeros((4, self.n_state))
        journals = (
            (slice(0, 2), self.journal_p, self.damper_p),
            (slice(2, 4), self.journal_g, self.damper_g),
        )
        for rows, idx, damper in journals:
            u = y[list(idx)]
            scale = max(np.hypot(u[0], u[1]), 1e-7)
            vscale = max(np.hypot(u[2], u[3]), 1e-4)
            for k, i in enumerate(idx):
                d = 1e-6 * (scale if k < 2 else vscale)
                up, um = u.copy(), u.copy()
                up[k] += d
                um[k] -= d
                dF[rows, i] = (np.asarray(damper.forces(*up)) - np.asarray(damper.forces(*um))) / (2 * d)
        return J + self._B @ dF

    def _jacobian_fd(self, t: float, y: np.ndarray) -> np.ndarray:
        """The whole Jacobian by central differences of :meth:`rhs` (a damper with state: its rate is
        not differentiated analytically in the journal motion); step 1e-6 of each entry's magnitude, at
        least 1e-12 (the pair's states) or 1e-15 (the dampers' states)."""
        n = self.n_state
        J = np.empty((n, n))
        for i in range(n):
            d = 1e-6 * max(abs(y[i]), 1e-6 if i < self.n_gear else 1e-9)
            yp, ym = y.copy(), y.copy()
            yp[i] += d
            ym[i] -= d
            J[:, i] = (self.rhs(t, yp) - self.rhs(t, ym)) / (2 * d)
        return J

    def equilibrium(self, max_iterations: int = 200, tol: float = 1e-13) -> np.ndarray:
        """Static equilibrium of the gear pair on its dampers (zero velocities: zero squeeze film force).

        At rest the films carry nothing; what a damper does carry at rest (the ERSFD ring's elastic force
        with ``journal_force = "total"``) is found by a relaxed fixed point ``F <- F + 0.5 (F(y(F)) -
        F)`` over the pair's linear statics ``y(F)`` (contraction ``|1 - 0.5 (1 + k_ring / k)|`` with
        the ring stiffness against the journal's other springs). When the dampers give exactly zero
        force at the first static state (the inner film alone), that state is returned as it is.

        Raises
        ------
        RuntimeError
            No fixed point within ``max_iterations`` (position change above ``tol`` m).
        ersfd.ContactError
            A static journal position beyond the damper's contact limit (e.g. ``support = "series"``
            without ``static_offset`` at a high torque: the ring and centring spring cannot carry the
            mesh force inside the clearance).
        """
        F = np.zeros(4)
        y = np.asarray(self.pair.static_equilibrium(F), dtype=float)
        F_new = self._rest_forces(y)
        if not np.any(F_new != 0.0):
            return self._with_rest_rings(y)
        for _ in range(max_iterations):
            F = F + 0.5 * (F_new - F)
            y_next = np.asarray(self.pair.static_equilibrium(F), dtype=float)
            step = float(np.max(np.abs(y_next - y)))
            y = y_next
            if step <= tol:
                return self._with_rest_rings(y)
            F_new = self._rest_forces(y)
        raise RuntimeError(
            f"static equilibrium on the dampers: no fixed point in {max_iterations} iterations "
            f"(last position change {step:.3g} m)"
        )

    #: Largest ``h * rate`` of a damper's own dynamics the native RK4 step takes (RK4's stability
    #: boundary is about 2.8 on the real and the imaginary axis; the margin covers the states the
    #: bound is not taken at).
    RING_RK4_LIMIT = 2.5

    def ring_step_refusal(self, h: float, y: np.ndarray | None = None) -> str | None:
        """Why RK4 steps of ``h`` (s) cannot integrate a damper's own state, or None.

        The bound is the damper's fastest rate at rest with its journal where ``y`` (default: the
        static equilibrium) puts it, every boss contact closed
        (:meth:`ersfd.elastic_ring.ElasticERSFD.fastest_rate`); refused above :attr:`RING_RK4_LIMIT`.
        """
        if not self.has_state:
            return None
        y = self.equilibrium() if y is None else np.asarray(y, dtype=float)
        for body, (damper, idx, ring) in zip(("p", "g"), self._dampers(), strict=True):
            if ring is None:
                continue
            rate = damper.fastest_rate(y[idx[0]], y[idx[1]])
            if h * rate > self.RING_RK4_LIMIT:
                need = math.ceil(h * rate / self.RING_RK4_LIMIT)
                return (
                    f"the elastic ring of the {'pinion' if body == 'p' else 'gear'} journal's damper is "
                    f"too stiff for explicit RK4 steps of {h:.3g} s: its fastest rate is {rate:.3g} 1/s "
                    f"(h * rate = {h * rate:.3g} > {self.RING_RK4_LIMIT}); take {need}x more RK4 steps "
                    "(gear.n_substeps) or run it on the fmu or inprocess backend, whose damper steps its "
                    "ring implicitly (the massless ring, ring_inertia = false, is stiff by nature)"
                )
        return None

    def ring_substeps(self, h: float, y: np.ndarray | None = None, margin: float = 1.5) -> int:
        """RK4 sub-steps per step of ``h`` (s) that keep each damper's own state within
        :attr:`RING_RK4_LIMIT` at ``margin`` times its fastest rate at rest with its journal where ``y``
        (default: the static equilibrium) puts it (:meth:`ring_step_refusal`'s bound); 1 without state.
        The margin covers the rate's growth as the journal moves off that position (1.3x at eps 0.6 from
        the centre, docs/ersfd.md "Elastic ring")."""
        if not self.has_state:
            return 1
        y = self.equilibrium() if y is None else np.asarray(y, dtype=float)
        rate = max(
            damper.fastest_rate(y[idx[0]], y[idx[1]])
            for damper, idx, ring in self._dampers()
            if ring is not None
        )
        return max(1, math.ceil(margin * h * rate / self.RING_RK4_LIMIT))

    def _with_rest_rings(self, y_gear: np.ndarray) -> np.ndarray:
        """The pair's state ``y_gear`` followed by each damper's state at rest with its journal there."""
        if not self.has_state:
            return y_gear
        y = np.zeros(self.n_state)
        y[: self.n_gear] = y_gear
        for damper, idx, ring in self._dampers():
            if ring is not None:
                y[ring] = damper.static_ring(y_gear[idx[0]], y_gear[idx[1]])
        return y

    def _rest_forces(self, y_gear: np.ndarray) -> np.ndarray:
        """The damper forces at the pair's state ``y_gear`` (N), each damper's own state at rest."""
        y = self._with_rest_rings(y_gear)
        return self.forces(0.0, y)

    def compiled_dampers(self) -> tuple[Any, Any, Any, Any] | None:
        """``(fn_p, data_p, fn_g, data_g)`` when both dampers offer a numba evaluator, else None.

        Built once per pair of damper objects (a surrogate's ``packed()`` copies a few MB); when both
        dampers run the same evaluator on equal data (the same surrogate on both journals), one array
        serves both, so the RK4 loop keeps one copy of the weights in cache.
        """
        if self.has_state:
            return None  # a damper with state: the callback path (its rate in Python)
        cached = getattr(self, "_hooks", None)
        if cached is not None and cached[0] is self.damper_p and cached[1] is self.damper_g:
            return cached[2]
        hook_p, hook_g = [_numba_hook(d) for d in (self.damper_p, self.damper_g)]
        out: tuple[Any, Any, Any, Any] | None
        if hook_p is None or hook_g is None:
            out = None
        else:
            (fp, dp), (fg, dg) = hook_p, hook_g
            if fp is fg and _same_array(dp, dg):
                dg = dp
            out = (fp, dp, fg, dg)
        self._hooks = (self.damper_p, self.damper_g, out)
        return out

    def compiled_rings(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Each damper's packed ring (:func:`ersfd.ring_nb.pack`) when both are elastic rings with their
        mass (the compiled ring loop, :func:`gearcosim.native.kernels.ring_state_loop`), else None
        (the callback path: a massless ring, or a ring beside a damper without state)."""
        if self.ring_p is None or self.ring_g is None:
            return None
        cached = getattr(self, "_rings", None)
        if cached is not None and cached[0] is self.damper_p and cached[1] is self.damper_g:
            return cached[2]
        packs = [getattr(d, "packed", None) for d in (self.damper_p, self.damper_g)]
        out = None
        if all(callable(f) for f in packs) and all(
            d.M_inv is not None for d in (self.damper_p, self.damper_g)
        ):
            out = (packs[0](), packs[1]())
        self._rings = (self.damper_p, self.damper_g, out)
        return out

    def with_gear(self, gear: Any) -> CoupledSystem:
        """The same damper objects on another gear pair, sharing their compiled hooks and packed rings
        (no re-packing).

        For hosts that rebuild the system many times with one pair of dampers (the continuation's
        parameter steps); ``gear`` as for the constructor.
        """
        self.compiled_dampers()  # built once here, then shared (with elastic rings: their packed rings)
        self.compiled_rings()
        new = CoupledSystem(gear, self.damper_p, self.damper_g)
        for cached in ("_hooks", "_rings"):
            if hasattr(self, cached):
                setattr(new, cached, getattr(self, cached))
        return new

    # -- construction from a scenario ----------------------------------------------------------------
    @classmethod
    def from_units(
        cls,
        gear_parameters: Mapping[str, Any],
        damper_p_parameters: Mapping[str, Any],
        damper_g_parameters: Mapping[str, Any],
    ) -> CoupledSystem:
        """Build from unit parameters (FMI names, SI), through the slave classes' own conversion.

        The slaves are the one place where FMI parameters become kernel objects (``GearParams``,
        the damper model with its surrogate), so the native engine and the FMUs cannot drift apart.
        """

        def init(builtin: str, params: Mapping[str, Any]) -> Any:
            unit = InProcessUnit("native", load_slave_class(builtin))
            unit.initialize(0.0, None, params)
            return unit.slave

        gear = init("gear_8dof", gear_parameters)
        dp = init("ersfd_damper", damper_p_parameters)
        dg = init("ersfd_damper", damper_g_parameters)
        return cls(gear.kernel(), dp.kernel(), dg.kernel())

    @staticmethod
    def wiring(scenario: Any) -> dict[str, str]:
        """Which units a validated scenario couples: ``{"gear": ..., "p": ..., "g": ...}``.

        ``p`` and ``g`` are the damper units whose force feeds the pinion and the gear journal.
        ``scenario`` is a validated :class:`gearcosim.scenario.Scenario` (read, not imported).
        """
        gear = next(n for n, s in scenario.units.items() if s.builtin == "gear_8dof")
        linear = [c.target for c in scenario.connections if getattr(c, "linear", False)]
        if linear:
            raise ValueError(f"native backend: {linear[0]} has a linear transformation ([coupling.linear])")
        feeds = {c.target: c.source for c in scenario.connections}
        names = {}
        for body in ("p", "g"):
            src = feeds.get(f"{gear}.F{body}x")
            names[body] = src.split(".", 1)[0] if src else None
        missing = [b for b, n in names.items() if n is None]
        if missing:
            raise ValueError(f"native backend: no damper wired to the {'/'.join(missing)} journal(s)")
        return {"gear": gear, **names}

    @classmethod
    def from_scenario(cls, scenario: Any) -> tuple[CoupledSystem, dict[str, str]]:
        """Build from a validated scenario; returns the system and :meth:`wiring`."""
        names = cls.wiring(scenario)
        system = cls.from_units(
            scenario.units[names["gear"]].fmi_parameters,
            scenario.units[names["p"]].fmi_parameters,
            scenario.units[names["g"]].fmi_parameters,
        )
        return system, names


def _same_array(a: Any, b: Any) -> bool:
    """True for two float64 arrays of equal shape and contents (bitwise)."""
    return (
        isinstance(a, np.ndarray)
        and isinstance(b, np.ndarray)
        and a.dtype == b.dtype == np.float64
        and a.shape == b.shape
        and bool(np.array_equal(a, b))
    )


def _numba_hook(damper: Any) -> tuple[Any, Any] | None:
    """A damper's numba evaluator ``(fn, data)``, ``fn(x, y, vx, vy, data) -> (Fx, Fy)``, or None.

    Either the damper says so (``numba_forces()``), or it is an ``ersfd`` surrogate packed into one
    float64 array (``packed()``), evaluated by ``ersfd.surrogate_nb.eval_forces_nb``.
    """
    hook = getattr(damper, "numba_forces", None)
    if hook is not None:
        return hook()
    packed = getattr(damper, "packed", None)
    if packed is not None and type(damper).__module__.startswith("ersfd"):
        try:
            from ersfd.surrogate_nb import eval_forces_nb
        except ImportError:
            return None
        data = packed() if callable(packed) else packed
        return eval_forces_nb, np.ascontiguousarray(data, dtype=np.float64)
    return None
