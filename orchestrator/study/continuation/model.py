"""What a continuation needs from a model: the flow over whole forcing periods, with its derivative.

:class:`OrbitModel` is the interface (the tests' Duffing stand-in implements it too);
:class:`GearOrbitModel` is the coupled gear-damper system of a validated scenario, built through the
same slave classes as every other path (``NativeSetup.point_parameters``), one system per parameter
value, the dampers shared between values that do not change them.
"""

from __future__ import annotations

import json
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from gearcosim.builtin import load_slave_class
from gearcosim.cosim.inprocess_unit import InProcessUnit
from gearcosim.native import CoupledSystem
from gearcosim.native.loops import integrate_with_forces, tangent_flow
from gearcosim.study.spec import NativeSetup, SweepError

__all__ = ["RING_REFUSALS", "GearOrbitModel", "OrbitFlow", "OrbitModel", "ring_problem", "unbalance_problem"]

#: Central-difference step of the finite-difference monodromy (fallback), relative to each state scale.
FD_MONODROMY_STEP = 1e-6

#: Difference scheme of the monodromy of a system with elastic rings (finite differences of the return
#: map, the compiled ring loop: docs/analysis.md "Continuation with the elastic ring").
RING_FD_SCHEME = "forward"

#: Step of that scheme, relative to each state scale.
RING_FD_STEP = 1e-6


@dataclass
class OrbitFlow:
    """The flow of a model over whole forcing periods from the Poincaré section (phase 0).

    Attributes
    ----------
    y : ndarray (n,)
        State after the span.
    sections : ndarray (n_periods + 1, n)
        State at every section crossing, the start first.
    samples : ndarray (N,)
        The observable at every integration step, the start first (for the peak-to-peak).
    Phi : ndarray (n, n) or None
        Derivative of the map over the span (the monodromy matrix over a period of the orbit).
    """

    y: np.ndarray
    sections: np.ndarray
    samples: np.ndarray
    Phi: np.ndarray | None


class OrbitModel:
    """Interface of a periodically forced model for :mod:`gearcosim.study.continuation`.

    Attributes
    ----------
    n : int
        State dimension.
    scales : ndarray (n,)
        Typical size of each state component (SI): the continuation works in ``z = y / scales``.
    observable : int
        State index whose peak-to-peak and Poincaré values are reported.
    """

    n: int
    scales: np.ndarray
    observable: int = 0

    def period(self, mu: float) -> float:
        """Forcing period (s) at parameter value ``mu``."""
        raise NotImplementedError

    def flow(self, y0: np.ndarray, mu: float, n_periods: int, tangents: bool) -> OrbitFlow:
        """Integrate ``n_periods`` forcing periods from ``y0`` at phase 0 (time 0)."""
        raise NotImplementedError

    def advance(self, y0: np.ndarray, mu: float, n_periods: int) -> np.ndarray:
        """State after ``n_periods`` (a transient); default :meth:`flow` without tangents."""
        return self.flow(y0, mu, n_periods, tangents=False).y

    def start_state(self, mu: float) -> np.ndarray:
        """Where the transient before the first orbit starts (default: zeros)."""
        return np.zeros(self.n)

    def symmetry(self, mu: float) -> tuple[np.ndarray, np.ndarray]:
        """Continuous symmetries to remove: right basis ``R`` (n, r) and left rows ``L`` (r, n).

        ``R`` spans directions the flow carries along unchanged or linearly (neutral multipliers
        of the symmetry, e.g. the gear pair's rigid rotation), ``L`` the coordinates that fix them
        (``L R`` invertible; ``L y`` constant along the flow). Default: none (r = 0).
        """
        return np.zeros((self.n, 0)), np.zeros((0, self.n))

    def describe(self) -> dict[str, Any]:
        """JSON-able description (recorded in ``branch.json``)."""
        return {"model": type(self).__name__}


def unbalance_problem(gear_parameters: Mapping[str, Any]) -> str | None:
    """Why a gear unit's parameters have no orbit of period k mesh periods that the continuation can
    follow, or None (the series support is refused too: its state has 24 entries).

    The mass eccentricities force at the shaft orders 1/z_p and 1/z_g of the mesh frequency, so with
    either non-zero the forced system is periodic only over lcm(z_p, z_g) mesh periods
    (docs/analysis.md, "Continuation": the decision).
    """
    if str(gear_parameters.get("support", "parallel")) != "parallel":
        return (
            "support = 'series' is not continued: the shooting and the monodromy are written for the "
            "16 states of the parallel support (the series support has 24); continue with "
            "gear.support = 'parallel', or run the series case as a [sweep]"
        )
    e = {k: float(gear_parameters.get(k, 0.0) or 0.0) for k in ("e_p", "e_g")}
    if any(v != 0.0 for v in e.values()):
        zp, zg = gear_parameters.get("n_teeth_p", 47), gear_parameters.get("n_teeth_g", 53)
        return (
            f"the mass eccentricity (e_p = {e['e_p'] * 1e6:g} um, e_g = {e['e_g'] * 1e6:g} um) forces at the "
            f"shaft orders 1/{zp} and 1/{zg} of the mesh frequency, so there is no orbit of a few mesh "
            f"periods to continue; set gear.e_p_um = 0 and gear.e_g_um = 0 (the mesh-periodic backbone, "
            "docs/analysis.md 'Continuation')"
        )
    return None


#: Why the continuation refuses a system's rings (:func:`ring_problem`, and scenario validation).
RING_REFUSALS = {
    "massless": (
        "ring_inertia = false (the massless elastic ring) is not continued: its rate is the films' "
        "balance (a linear solve at every stage, which the compiled ring loop does not carry) and it "
        "is stiff (explicit RK4 steps would have to resolve the films' damping over the ring's "
        "stiffness, far above the mesh frequency); continue with ring_inertia = true (the default), or "
        "run the massless ring as a [sweep] on the inprocess backend, whose damper steps it implicitly"
    ),
    "one-sided": (
        "an elastic ring on one journal only is not continued: the flow map of dampers with state is the "
        "compiled loop of the gear pair and two elastic rings; give both dampers ring = 'elastic', or "
        "both ring = 'kinematic'"
    ),
}


def ring_problem(system: CoupledSystem) -> str | None:
    """Why the continuation cannot carry the dampers' own states of ``system``, or None.

    The flow map of a system with state is the compiled loop of the gear pair and both elastic rings
    (:func:`gearcosim.native.kernels.ring_state_loop`): both dampers elastic rings with their mass.
    """
    if not system.has_state or system.compiled_rings() is not None:
        return None
    massless = [d for d in (system.damper_p, system.damper_g) if getattr(d, "M_inv", 0) is None]
    return RING_REFUSALS["massless" if massless else "one-sided"]


def _ring_scales(system: CoupledSystem, length: float, frequency: float) -> np.ndarray:
    """Scales of the dampers' own states (the elastic rings: node displacements by ``length`` m, node
    velocities by ``length * frequency`` m/s), in the order of the state; empty without state."""
    parts: list[np.ndarray] = []
    for ring in (system.ring_p, system.ring_g):
        if ring is not None:
            nodes = (ring.stop - ring.start) // 2  # the ring with its mass: d, then ddot
            parts += [np.full(nodes, length), np.full(nodes, length * frequency)]
    return np.concatenate(parts) if parts else np.zeros(0)


class GearOrbitModel(OrbitModel):
    """The coupled gear-damper system of a scenario as a function of one unit parameter.

    Parameters
    ----------
    setup : NativeSetup
        The validated units of the scenario.
    parameter : str
        The continued key, scenario spelling (``gear.speed_rpm``, ``damper_p.h_boss_mm``).
    steps_per_period : int
        RK4 steps per mesh period.
    observable : int
        State index reported (0 = pinion x).
    state_scale : float
        Length scale of the continuation's state norm (m); rotations are scaled by it over the
        rotation radius, velocities by it times ``reference_frequency``.
    reference_value : float
        Parameter value whose mesh frequency scales the velocities.
    locate_switches : bool
        Split the RK4 steps where the teeth separate or close (:func:`gearcosim.native.loops.tangent_flow`);
        False: plain RK4, as the brute-force sweeps integrate.
    parameter_range : tuple of float, optional
        The continuation's bounds: with elastic rings, the RK4 sub-steps per step are fixed for the
        whole range from the systems there (:attr:`ring_substeps`), so the flow map is one smooth
        function of the parameter.

    Attributes
    ----------
    n : int
        16, plus the dampers' own states (``CoupledSystem.n_state``: 2 x 2 ``n_nodes`` with elastic
        rings).
    ring_substeps : int
        RK4 sub-steps per step of the flow with elastic rings (1 without).
    """

    n = 16

    def __init__(
        self,
        setup: NativeSetup,
        parameter: str,
        steps_per_period: int = 128,
        observable: int = 0,
        state_scale: float = 1e-6,
        reference_value: float | None = None,
        locate_switches: bool = True,
        *,
        parameter_range: tuple[float, float] | None = None,
    ) -> None:
        self.setup = setup
        self.locate_switches = bool(locate_switches)
        self.parameter = parameter
        self.steps_per_period = int(steps_per_period)
        self.observable = int(observable)
        self._dampers: OrderedDict[str, Any] = OrderedDict()
        self._pairs: OrderedDict[tuple[int, int], tuple[Any, Any, CoupledSystem]] = OrderedDict()
        self._gear_unit: InProcessUnit | None = None
        self._gear_params: dict[str, Any] = {}
        self._systems: OrderedDict[float, CoupledSystem] = OrderedDict()
        ref = self.system(float(reference_value)) if reference_value is not None else self._base_system()
        packed = ref.pair.packed
        from gearpair.layout import P_G, P_WM

        lp, lg, wm = packed[P_G + 3], packed[P_G + 7], packed[P_WM]
        pos = np.array([1.0, 1.0, 1.0, 1.0 / lp, 1.0, 1.0, 1.0, 1.0 / lg]) * state_scale
        self.n = int(ref.n_state)
        self.scales = np.concatenate([pos, pos * wm, _ring_scales(ref, state_scale, wm)])
        self.state_scale = float(state_scale)
        self.reference_frequency = float(wm)
        self.ring_substeps = self._ring_substeps(ref, parameter_range)

    def _ring_substeps(self, ref: CoupledSystem, parameter_range: tuple[float, float] | None) -> int:
        """The RK4 sub-steps the rings need at the reference system and the range's ends (each at its
        static equilibrium: :meth:`CoupledSystem.ring_substeps`, its margin 1.5); 1 without rings."""
        if not ref.has_state:
            return 1
        systems = [ref, *(self.system(float(v)) for v in parameter_range or ())]
        return max(s.ring_substeps(s.mesh_period / self.steps_per_period, s.equilibrium()) for s in systems)

    # -- systems ---------------------------------------------------------------------------------
    def _damper(self, params: Mapping[str, Any]) -> Any:
        """The damper kernel of these parameters, through its slave (kept while they do not change)."""
        key = json.dumps(params, sort_keys=True, default=str)
        if key not in self._dampers:
            unit = InProcessUnit("continuation", load_slave_class("ersfd_damper"))
            unit.initialize(0.0, None, dict(params))
            self._dampers[key] = unit.slave.kernel()
            while len(self._dampers) > 4:
                self._dampers.popitem(last=False)
        return self._dampers[key]

    def _gear(self, params: Mapping[str, Any]) -> Any:
        """The gear kernel of these parameters, through the gear slave.

        A change of tunable parameters only (``speed_rpm``, ``T_p``) is set on the initialised unit, as
        a host sets tunable parameters between steps (FMI 2.0); any other change initialises a new one.
        """
        unit = self._gear_unit
        if unit is not None:
            changed = {k: v for k, v in params.items() if self._gear_params.get(k) != v}
            if set(params) == set(self._gear_params) and all(
                unit.variables[k].variability == "tunable" for k in changed
            ):
                for k, v in changed.items():
                    unit.set_value(k, v)
                self._gear_params = dict(params)
                return unit.slave.kernel()
        unit = InProcessUnit("continuation", load_slave_class("gear_8dof"))
        unit.initialize(0.0, None, dict(params))
        self._gear_unit, self._gear_params = unit, dict(params)
        return unit.slave.kernel()

    def _build(self, settings: Mapping[str, Any]) -> CoupledSystem:
        gear, damper_p, damper_g = self.setup.point_parameters(settings)
        problem = unbalance_problem(gear)
        if problem:
            raise SweepError(f"continuation: {problem}")
        dp, dg = self._damper(damper_p), self._damper(damper_g)
        pair = self._gear(gear)
        base = self._pairs.get((id(dp), id(dg)))
        if base is None or base[0] is not dp or base[1] is not dg:
            system = CoupledSystem(pair, dp, dg)
            problem = ring_problem(system)
            if problem:
                raise SweepError(f"continuation: {problem}")
            self._pairs[(id(dp), id(dg))] = (dp, dg, system)
            while len(self._pairs) > 4:
                self._pairs.popitem(last=False)
            return system
        return base[2].with_gear(pair)

    def _base_system(self) -> CoupledSystem:
        return self._build({})

    def system(self, mu: float) -> CoupledSystem:
        """The coupled system at ``parameter = mu`` (a few recent ones are kept)."""
        mu = float(mu)
        if mu not in self._systems:
            self._systems[mu] = self._build({self.parameter: mu})
            while len(self._systems) > 4:
                self._systems.popitem(last=False)
        return self._systems[mu]

    # -- the interface ---------------------------------------------------------------------------
    def period(self, mu: float) -> float:
        return float(self.system(mu).mesh_period)

    def start_state(self, mu: float) -> np.ndarray:
        return self.system(mu).equilibrium()

    def advance(self, y0: np.ndarray, mu: float, n_periods: int) -> np.ndarray:
        s = self.system(mu)
        spp = self.steps_per_period
        dt = s.mesh_period / spp
        if s.has_state:  # the rings' sub-steps (the shooting's flow map: :meth:`flow`)
            return integrate_with_forces(s, 0.0, y0, dt, n_periods * spp, spp, self.ring_substeps)[1][
                -1
            ].copy()
        _, y, _, _ = integrate_with_forces(s, 0.0, y0, s.mesh_period / spp, n_periods * spp, spp)
        return y[-1].copy()

    def flow(self, y0: np.ndarray, mu: float, n_periods: int, tangents: bool) -> OrbitFlow:
        s = self.system(mu)
        spp = self.steps_per_period
        dt = s.mesh_period / spp
        n_steps = n_periods * spp
        y0 = np.ascontiguousarray(y0, dtype=float)
        Phi = None
        if s.has_state:
            return self._ring_flow(s, y0, mu, n_periods, tangents)
        if s.compiled_dampers() is not None:
            V0 = np.eye(16) if tangents else np.zeros((0, 16))
            ys, V, _ = tangent_flow(s, 0.0, y0, V0, dt, n_steps, locate_switches=self.locate_switches)
            Phi = V.T.copy() if tangents else None
        else:
            _, ys, _, _ = integrate_with_forces(s, 0.0, y0, dt, n_steps, 1)
            if tangents:
                Phi = self.fd_monodromy(y0, mu, n_periods)
        return OrbitFlow(y=ys[-1].copy(), sections=ys[::spp].copy(), samples=ys[:, self.observable], Phi=Phi)

    def _ring_flow(
        self, s: CoupledSystem, y0: np.ndarray, mu: float, n_periods: int, tangents: bool
    ) -> OrbitFlow:
        """:meth:`flow` of a system with elastic rings: the compiled ring loop (gear pair and rings as one
        ODE, :attr:`ring_substeps` RK4 sub-steps per step), the monodromy by :data:`RING_FD_SCHEME`
        differences of the return map (:meth:`fd_monodromy`, step :data:`RING_FD_STEP` of each scale).

        A state a ring refuses (a film closing: :class:`ersfd.ContactError`) gives a flow of NaN, which
        the Newton iteration and the corrector take as a failed step.
        """
        from ersfd import ContactError

        spp = self.steps_per_period
        dt = s.mesh_period / spp
        try:
            _, ys, _, _ = integrate_with_forces(s, 0.0, y0, dt, n_periods * spp, 1, self.ring_substeps)
        except ContactError:
            ys = np.full((n_periods * spp + 1, self.n), np.nan)
            ys[0] = y0
        Phi = None
        if tangents:
            Phi = self.fd_monodromy(y0, mu, n_periods, RING_FD_STEP, RING_FD_SCHEME, base=ys[-1])
        return OrbitFlow(y=ys[-1].copy(), sections=ys[::spp].copy(), samples=ys[:, self.observable], Phi=Phi)

    def fd_monodromy(
        self,
        y0: np.ndarray,
        mu: float,
        n_periods: int,
        step: float = FD_MONODROMY_STEP,
        scheme: str = "central",
        base: np.ndarray | None = None,
    ) -> np.ndarray:
        """Monodromy (n, n) by finite differences of the return map: the fallback without compiled
        dampers, the monodromy with elastic rings, and the check of the tangent integration.

        Parameters
        ----------
        y0 : ndarray (n,)
            State at the section (SI).
        mu : float
            Parameter value.
        n_periods : int
            Forcing periods of the map.
        step : float
            Step, relative to each state's scale (:attr:`scales`: m, rad, m/s, rad/s).
        scheme : {"central", "forward"}
            Central: 2 n maps, error ~step^2; forward: n maps (and ``base``), error ~step.
        base : ndarray (n,), optional
            The map of ``y0`` itself (forward; computed when not given).
        """
        if scheme not in ("central", "forward"):
            raise ValueError(f"fd_monodromy: scheme 'central' or 'forward', got {scheme!r}")
        n = self.n
        if scheme == "forward" and base is None:
            base = self.flow(y0, mu, n_periods, tangents=False).y
        Phi = np.empty((n, n))
        for j in range(n):
            e = np.zeros(n)
            e[j] = step * self.scales[j]
            yp = self.flow(y0 + e, mu, n_periods, tangents=False).y
            if base is not None and scheme == "forward":
                Phi[:, j] = (yp - base) / e[j]
                continue
            ym = self.flow(y0 - e, mu, n_periods, tangents=False).y
            Phi[:, j] = (yp - ym) / (2.0 * e[j])
        return Phi

    def symmetry(self, mu: float) -> tuple[np.ndarray, np.ndarray]:
        """The pair's rigid rotation (theta_p ~ lambda_g, theta_g ~ -lambda_p) in positions and velocities.

        ``L`` = the mass-weighted rigid coordinates (angle and rate); the rate is conserved exactly by
        the model (the mean torques balance and nothing restrains the rotation), so the angle moves by
        ``rate x time``; with rate 0 both stay fixed (docs/analysis.md, Lyapunov exponent).
        """
        from gearpair.linear import rigid_mode

        packed = self.system(mu).pair.packed
        phi = rigid_mode(packed)
        m = packed[:8]
        R = np.zeros((self.n, 2))  # the rings' states (after the pair's 16) do not see the rotation
        R[:8, 0] = phi
        R[8:16, 1] = phi
        L = np.zeros((2, self.n))
        L[0, :8] = m * phi
        L[1, 8:16] = m * phi
        return R, L

    def describe(self) -> dict[str, Any]:
        if self.n != 16:
            return self._ring_describe()
        return {
            "model": "coupled gear pair + 2 dampers (native engine)",
            "parameter": self.parameter,
            "steps_per_period": self.steps_per_period,
            "observable": self.observable,
            "state_scale_m": self.state_scale,
            "velocity_scale_frequency_rad_s": self.reference_frequency,
            "monodromy": "tangent integration (compiled: J_gear v analytic, damper Jacobian by forward "
            "differences at every RK4 stage)",
            "backlash_switching": "located inside the RK4 steps" if self.locate_switches else "plain RK4",
        }

    def _ring_describe(self) -> dict[str, Any]:
        """:meth:`describe` with elastic rings (their states in the unknowns and the monodromy)."""
        return {
            "model": "coupled gear pair + 2 elastic-ring dampers (native engine, the rings' states carried)",
            "parameter": self.parameter,
            "steps_per_period": self.steps_per_period,
            "ring_substeps": self.ring_substeps,
            "n_state": self.n,
            "observable": self.observable,
            "state_scale_m": self.state_scale,
            "velocity_scale_frequency_rad_s": self.reference_frequency,
            "monodromy": f"{RING_FD_SCHEME} differences of the return map (compiled ring loop), step "
            f"{RING_FD_STEP:g} of each state scale",
            "backlash_switching": "plain RK4",
        }
