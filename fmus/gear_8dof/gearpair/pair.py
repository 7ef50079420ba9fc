"""`GearPair`: parameters + derived geometry + packed kernel array, outputs and static equilibrium."""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from .dynamics import jac, rhs, step_interpolated
from .geometry import BevelGeometry
from .layout import (
    JOURNAL_BODY_DOF,
    JOURNAL_INDEX,
    N_PARALLEL,
    N_SERIES,
    P_BC,
    P_FJ,
    P_K,
    P_KM,
    P_SER,
    P_WM,
    SERIES_STATE_NAMES,
    STATE_NAMES,
    journal_gravity,
    pack,
    torque_gear,
)
from .linear import matrices, rigid_mode
from .mesh import mesh_state
from .params import GearParams
from .series import jac_series, rhs_series, step_interpolated_series

#: RK4 steps longer than ``STABLE_OMEGA_H / omega_max`` are refused (RK4's stability limit on the
#: imaginary axis is 2 sqrt(2) = 2.83; the margin covers the stiffness ripple above k_m). The one
#: definition of the limit: the gear FMU and the native engine both ask :meth:`GearPair.substep_refusal`.
STABLE_OMEGA_H = 2.5


class GearPair:
    """The spiral bevel gear pair for one parameter set.

    Parameters
    ----------
    params : GearParams, optional
        Validated parameters (defaults of docs/design.md section 5).

    Attributes
    ----------
    params : GearParams
    geometry : BevelGeometry
    packed : ndarray (float64)
        Everything the compiled kernels need (:mod:`gearpair.layout`).
    T_g : float
        Gear torque about +z_g balancing T_p in the mean (N m), ``T_p lambda_g / lambda_p``.
    series : bool
        True with ``support = "series"`` (24 states: the 16 body states, then the journals').
    n_state : int
        16 (parallel) or 24 (series).
    state_names : tuple of str
        Names of the state entries (``STATE_NAMES``, then ``SERIES_STATE_NAMES`` in series).
    journal_index : dict
        ``{"p": (ix, iy, ivx, ivy), "g": ...}``: where each damper's journal motion is in the state
        (the body centre in parallel, the journal DOFs in series).
    static_offset_force : ndarray (4,)
        Series with ``static_offset``: the centring springs' offset force on ``[xj_p, yj_p, xj_g, yj_g]``
        (N) that cancels the static journal load (mean mesh force at ``T_p`` and the weights); zeros
        otherwise.
    """

    def __init__(self, params: GearParams | None = None) -> None:
        self.params = params if params is not None else GearParams()
        self.geometry = BevelGeometry.from_params(self.params)
        self.packed = pack(self.params, self.geometry)
        self.series = self.packed[P_SER] == 1.0
        self.n_state = N_SERIES if self.series else N_PARALLEL
        self.state_names = STATE_NAMES + SERIES_STATE_NAMES if self.series else STATE_NAMES
        self.journal_index = JOURNAL_INDEX["series" if self.series else "parallel"]
        self.static_offset_force = np.zeros(4)
        if self.series and self.params.static_offset:
            # The journal centred under the static load: the bodies then sit as on a rigidly held
            # journal (the parallel statics with the bearing as the support), and the offset takes
            # what the bearing and the weight put on the journal.
            body = self.packed.copy()
            body[P_SER] = 0.0
            q = _static_q(body, self.params.T_p, None)
            k_b = self.packed[[P_K + d for d in JOURNAL_BODY_DOF]]
            loads = -k_b * q[list(JOURNAL_BODY_DOF)]
            self.packed[P_FJ : P_FJ + 4] = loads
            self.static_offset_force = loads - np.asarray(journal_gravity(self.params))
        self.packed.setflags(write=False)
        self.T_g = torque_gear(self.params, self.geometry)

    # ---- derived scales -------------------------------------------------------------------------
    @property
    def equivalent_mass(self) -> float:
        """m_e = (lambda_p^2 / I_p + lambda_g^2 / I_g)^-1 (kg)."""
        g, p = self.geometry, self.params
        return 1.0 / (g.lambda_p**2 / p.I_p + g.lambda_g**2 / p.I_g)

    @property
    def omega_n(self) -> float:
        """Torsional mesh natural frequency sqrt(k_m / m_e) (rad/s), the normalising frequency."""
        return math.sqrt(self.params.k_m / self.equivalent_mass)

    @property
    def mesh_frequency(self) -> float:
        """Mesh frequency z_p * rpm / 60 (Hz)."""
        return self.packed[P_WM] / (2.0 * math.pi)

    @property
    def mesh_period(self) -> float:
        """Mesh period (s); inf at zero speed."""
        f = self.mesh_frequency
        return math.inf if f == 0 else 1.0 / f

    def recommended_step(self, steps_per_mesh_period: int = 128, steps_per_mode_period: int = 20) -> float:
        """RK4 step (s): a fraction of the mesh period and of the fastest linearised mode's period.

        ``min(T_mesh / steps_per_mesh_period, T_fastest / steps_per_mode_period)`` (docs/design.md section
        5: >= 128
        steps per mesh period by default, and resolve the fastest mode). At zero speed only the mode
        criterion applies.
        """
        if steps_per_mesh_period < 1 or steps_per_mode_period < 1:
            raise ValueError("recommended_step: steps_per_mesh_period and steps_per_mode_period must be >= 1")
        from .modal import modal_analysis

        f_max = float(modal_analysis(self).f_hz.max())
        return min(self.mesh_period / steps_per_mesh_period, 1.0 / (f_max * steps_per_mode_period))

    def rk4_step_limits(self) -> tuple[float, float]:
        """``(stable, recommended)`` RK4 step (s), computed once per pair (a modal analysis).

        ``stable`` is RK4's stability limit on the fastest linearised mode, ``STABLE_OMEGA_H /
        omega_max``; ``recommended`` is :meth:`recommended_step`. Both are inf when the modal analysis
        fails (advice only: a step is never refused for it) and ``stable`` is inf without a mode.
        """
        limits = self.__dict__.get("_rk4_limits")
        if limits is None:
            try:
                from .modal import modal_analysis

                recommended = float(self.recommended_step())
                f_max = float(modal_analysis(self).f_hz.max())
                stable = STABLE_OMEGA_H / (2.0 * math.pi * f_max) if f_max > 0 else math.inf
            except Exception:
                recommended = stable = math.inf
            limits = self.__dict__["_rk4_limits"] = (stable, recommended)
        return limits

    def substep_refusal(self, h: float, n_substeps: int) -> str | None:
        """Why RK4 sub-steps of ``h / n_substeps`` (s) would diverge, with the ``n_substeps`` needed;
        None within the stability limit (:meth:`rk4_step_limits`)."""
        stable, recommended = self.rk4_step_limits()
        h_sub = h / n_substeps
        if not h_sub > stable:
            return None
        need = math.ceil(h / recommended) if math.isfinite(recommended) else math.ceil(h / stable)
        return (
            f"RK4 sub-step h/n_substeps = {h_sub:.3g} s is beyond the stability limit "
            f"{stable:.3g} s of the fastest mode ({STABLE_OMEGA_H} / omega_max): the state "
            f"would diverge; raise n_substeps to at least {need} "
            "(the recommended sub-step) or shorten the communication step"
        )

    def substep_advice(self, h: float, n_substeps: int) -> str | None:
        """The warning for RK4 sub-steps of ``h / n_substeps`` (s) longer than the recommended one
        (:meth:`rk4_step_limits`), with the ``n_substeps`` that meets it; None within it. The gear FMU
        logs it once per model, the native engine reports it at the start."""
        recommended = self.rk4_step_limits()[1]
        h_sub = h / n_substeps
        if not h_sub > recommended * (1 + 1e-9):
            return None
        return (
            f"RK4 sub-step h/n_substeps = {h_sub:.3g} s exceeds the recommended {recommended:.3g} s "
            f"(1/128 mesh period, 1/20 fastest mode period); raise n_substeps to at least "
            f"{math.ceil(h / recommended)} for accurate results"
        )

    # ---- kernels at Python level ----------------------------------------------------------------
    def rhs(self, t: float, y: np.ndarray, F: np.ndarray | None = None) -> np.ndarray:
        """dy/dt (n_state,) at time t (s) with damper forces F (4,) (N; zero if omitted)."""
        F = np.zeros(4) if F is None else np.asarray(F, dtype=float)
        kernel = rhs_series if self.series else rhs
        return kernel(float(t), np.asarray(y, dtype=float), F, self.packed)

    def jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """Analytic d(dy/dt)/dy (n_state, n_state), damper force derivatives excluded."""
        kernel = jac_series if self.series else jac
        return kernel(float(t), np.asarray(y, dtype=float), self.packed)

    def step_interpolated(
        self, t: float, y: np.ndarray, dt: float, n_sub: int, F0: np.ndarray, F1: np.ndarray
    ) -> np.ndarray:
        """Co-simulation step over [t, t + dt] (s): n_sub RK4 sub-steps, the damper force (N) linear
        from F0 to F1 (``gearpair.dynamics.step_interpolated``, or its series form)."""
        kernel = step_interpolated_series if self.series else step_interpolated
        return kernel(t, y, dt, n_sub, F0, F1, self.packed)

    def outputs(self, t: float, y: np.ndarray) -> dict[str, float]:
        """Mesh outputs of a state: ``dte`` (m), ``lambda_n`` (m), ``mesh_force`` (N)."""
        dte, lam, _, _, fn = mesh_state(float(t), np.asarray(y, dtype=float), self.packed)
        return {"dte": dte, "lambda_n": lam, "mesh_force": fn}

    # ---- linear analysis ------------------------------------------------------------------------
    @cached_property
    def rigid_mode(self) -> np.ndarray:
        """Mass-normalised rigid rotation mode (8,) (zero frequency, decoupled)."""
        return rigid_mode(self.packed)

    def static_equilibrium(self, F: np.ndarray | None = None) -> np.ndarray:
        """Static equilibrium state (n_state,) under the mean loads, zero velocities.

        Mean torque, mean mesh stiffness k_m, zero-mean excitations (STE, stiffness ripple, unbalance)
        dropped, gravity and optional constant damper forces F (4,) included (on the body centres in
        parallel, on the journals in series; in series the centring springs, the offset and the
        journals' weight too). Solved piecewise for drive contact (T_p > 0, lambda_n > b_c), coast
        contact (T_p < 0) or free play (T_p = 0; the rotations are then put at the backlash centre
        lambda_n = 0). The rigid rotation, which the statics leave undetermined, is fixed by
        ``phi_r^T M q = 0`` (the motion from rest keeps it so).
        """
        q = _static_q(self.packed, self.params.T_p, F)
        if not self.series:
            return np.concatenate([q, np.zeros(8)])
        return np.concatenate([q[:8], np.zeros(8), q[8:], np.zeros(4)])


def _static_q(p: np.ndarray, T_p: float, F: np.ndarray | None) -> np.ndarray:
    """Static coordinates q (8 parallel, 12 series) of the packed model ``p`` under the input torque
    T_p (N m) and constant damper forces F (4,) (N); see :meth:`GearPair.static_equilibrium`."""
    lin = matrices(p)
    n = len(lin["f0"])
    f = lin["f0"].copy()
    if F is not None:
        f[[0, 1, 4, 5] if n == 8 else [8, 9, 10, 11]] += np.asarray(F, dtype=float)
    phi = np.zeros(n)
    phi[:8] = rigid_mode(p)
    Mphi = lin["M"] @ phi
    g, b_c, k = lin["g"], p[P_BC], p[P_KM]

    def bordered(K: np.ndarray, rhs_vec: np.ndarray) -> np.ndarray:
        A = np.zeros((n + 1, n + 1))
        A[:n, :n], A[:n, n], A[n, :n] = K, Mphi, Mphi
        return np.linalg.solve(A, np.append(rhs_vec, 0.0))[:n]

    # The rotational equations fix the static mesh force F_n = T_p / lambda_p, so the sign of T_p
    # decides the branch: drive contact (> 0), coast contact (< 0), free play (0).
    if T_p != 0.0:
        sign = 1.0 if T_p > 0 else -1.0
        return bordered(lin["K"], f + sign * k * b_c * g)
    # Free play: translations from the supports alone.
    q = np.zeros(n)
    tr = [0, 1, 2, 4, 5, 6]
    if n == 8:
        q[tr] = f[tr] / np.diag(lin["K_s"])[tr]
    else:
        tr = [*tr, 8, 9, 10, 11]
        q[tr] = np.linalg.solve(lin["K_s"][np.ix_(tr, tr)], f[tr])
    # Rotations: lambda_n = 0 and phi^T M q = 0 (2 x 2 system).
    A2 = np.array([[g[3], g[7]], [Mphi[3], Mphi[7]]])
    q[[3, 7]] = np.linalg.solve(A2, [-(g[tr] @ q[tr]), -(Mphi[tr] @ q[tr])])
    return q
