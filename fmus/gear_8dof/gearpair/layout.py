"""Layout of the packed float64 parameter array that the compiled kernels read (index constants).

The kernels see the model as ``M q'' + C q' + K q = f0 + f_unb(t) + B F - g F_n`` with diagonal M, C, K
over the 8 coordinates ``q = [x_p, y_p, z_p, theta_p, x_g, y_g, z_g, theta_g]``, the mesh direction
``g = [n_p, lambda_p, n_g, lambda_g]`` (so that DTE = g . q), constant loads ``f0`` (gravity, torques),
the unbalance forces and the damper forces ``F = [Fpx, Fpy, Fgx, Fgy]``.

With ``support = "series"`` (``p[P_SER] = 1``) four journal coordinates follow
(``[xj_p, yj_p, xj_g, yj_g]``, :mod:`gearpair.series`): their masses, centring-spring stiffnesses and
constant loads (gravity, or gravity plus the static-load offset) are the ``P_MJ``, ``P_KC`` and ``P_FJ``
entries; the bearing joining each journal to its body centre is that body's support entry of ``P_K``
and ``P_C``. The parallel kernels never read these entries.

The state layout (which entry of the state vector is which DOF) is described once, below the
parameter layout (``N_PARALLEL``, ``N_SERIES``, ``STATE_NAMES``, ``JOURNAL_INDEX``): the kernels,
:class:`gearpair.GearPair` and gearcosim's native engine read it from here.
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import BevelGeometry
from .params import MAX_HARMONICS, GearParams

P_M = 0  # 8 diagonal masses / inertias (kg, kg m^2)
P_K = 8  # 8 support stiffnesses (N/m; 0 for the rotations)
P_C = 16  # 8 support dampings (N s/m)
P_G = 24  # 8 mesh direction entries (-, m)
P_F0 = 32  # 8 constant generalised loads (N, N m)
P_KM = 40  # mean mesh stiffness (N/m)
P_XIH = 41  # mesh damping (N s/m)
P_BC = 42  # half backlash (m)
P_WP = 43  # pinion spin about +z_p (rad/s)
P_WG = 44  # gear spin magnitude (rad/s); its sense about +z_g is P_SG
P_WM = 45  # mesh frequency (rad/s)
P_UP = 46  # pinion unbalance force amplitude m_p e_p w_p^2 (N)
P_UG = 47  # gear unbalance force amplitude (N)
P_SG = 48  # sense of the gear spin about +z_g (-1)
P_NH = 49  # number of harmonics in use (max of the kh and STE series)
P_KH = 50  # MAX_HARMONICS pairs (cos, sin) of relative mesh stiffness coefficients
P_STE = P_KH + 2 * MAX_HARMONICS  # MAX_HARMONICS pairs (cos, sin) of STE coefficients (m)
P_MINV = P_STE + 2 * MAX_HARMONICS  # 8 inverse masses / inertias (1/kg, 1/(kg m^2))
P_SER = P_MINV + 8  # 1.0 with support = "series", 0.0 with "parallel"
P_MJ = P_SER + 1  # 4 journal masses (kg) of [xj_p, yj_p, xj_g, yj_g]
P_MJINV = P_MJ + 4  # 4 inverse journal masses (1/kg)
P_KC = P_MJINV + 4  # 4 centring-spring stiffnesses (N/m)
P_FJ = P_KC + 4  # 4 constant journal loads (N): gravity, plus the static-load offset when it is on
P_LEN = P_FJ + 4

#: Body coordinate (index into q) that each journal coordinate [xj_p, yj_p, xj_g, yj_g] is joined to.
JOURNAL_BODY_DOF = (0, 1, 4, 5)

# ----------------------------------------------------------------------------------- state layout
# The state is ``[q (8), q' (8)]`` with the parallel support, and ``[q (8), q' (8), journal
# coordinates (4), their velocities (4)]`` with the series support (gearpair.series): the first 16
# entries mean the same in both, so every index into them (Poincare coordinates, observables, the
# rigid rotation) is shared.
N_DOF = 8  # body coordinates q = [x_p, y_p, z_p, theta_p, x_g, y_g, z_g, theta_g]
N_PARALLEL = 2 * N_DOF  # states with support = "parallel": q, then q'
N_JOURNAL = 4  # journal coordinates [xj_p, yj_p, xj_g, yj_g] with support = "series"
SERIES_Q = N_PARALLEL  # index of the first journal coordinate in the series state (16)
SERIES_QDOT = SERIES_Q + N_JOURNAL  # index of the first journal velocity (20)
N_SERIES = SERIES_QDOT + N_JOURNAL  # states with support = "series" (24)

#: Names of the 16 state entries (the FMU/contract names), SI.
STATE_NAMES = (
    "x_p",
    "y_p",
    "z_p",
    "theta_p",
    "x_g",
    "y_g",
    "z_g",
    "theta_g",
    "vx_p",
    "vy_p",
    "vz_p",
    "dtheta_p",
    "vx_g",
    "vy_g",
    "vz_g",
    "dtheta_g",
)
#: Names of the journal states that follow the 16 body states with ``support = "series"`` (m, m/s).
SERIES_STATE_NAMES = ("xj_p", "yj_p", "xj_g", "yj_g", "vxj_p", "vyj_p", "vxj_g", "vyj_g")
#: The motion each damper sees, by journal: the FMU output names, in (x, y, vx, vy) order.
JOURNAL_NAMES = {"p": ("xj_p", "yj_p", "vxj_p", "vyj_p"), "g": ("xj_g", "yj_g", "vxj_g", "vyj_g")}
#: The body centre's motion, by body, in (x, y, vx, vy) order: the journal in parallel.
BODY_NAMES = {"p": ("x_p", "y_p", "vx_p", "vy_p"), "g": ("x_g", "y_g", "vx_g", "vy_g")}


def _indices(names: tuple[str, ...], state: tuple[str, ...]) -> tuple[int, int, int, int]:
    x, y, vx, vy = (state.index(n) for n in names)
    return x, y, vx, vy


#: Indices of each journal's (x, y, vx, vy) in the state, by topology: in parallel the journal is the
#: body centre ((0, 1, 8, 9) and (4, 5, 12, 13)), in series the journal DOFs ((16, 17, 20, 21) and
#: (18, 19, 22, 23)).
JOURNAL_INDEX = {
    "parallel": {b: _indices(BODY_NAMES[b], STATE_NAMES) for b in ("p", "g")},
    "series": {b: _indices(JOURNAL_NAMES[b], STATE_NAMES + SERIES_STATE_NAMES) for b in ("p", "g")},
}

#: Sense of the gear's nominal spin about its +z axis (it turns opposite to the pinion's sense).
GEAR_SPIN_SENSE = -1.0


def torque_gear(params: GearParams, geo: BevelGeometry) -> float:
    """Gear torque about +z_g balancing T_p in the mean (N m): ``T_g = T_p lambda_g / lambda_p``.

    From the mean of the rotational equations (``T_p = lambda_p F_n``, ``T_g = lambda_g F_n``); with our
    frames both radii are positive, so T_g > 0 for T_p > 0: it opposes the gear's nominal (negative) spin.
    """
    return params.T_p * geo.lambda_g / geo.lambda_p


def pack(params: GearParams, geo: BevelGeometry) -> np.ndarray:
    """Pack everything the kernels need into one float64 array (see the ``P_*`` indices)."""
    p = np.zeros(P_LEN)
    p[P_M : P_M + 8] = [params.m_p] * 3 + [params.I_p] + [params.m_g] * 3 + [params.I_g]
    p[P_MINV : P_MINV + 8] = 1.0 / p[P_M : P_M + 8]
    k = [params.k_px, params.k_py, params.k_pz, 0.0, params.k_gx, params.k_gy, params.k_gz, 0.0]
    p[P_K : P_K + 8] = k
    m = p[P_M : P_M + 8]
    p[P_C : P_C + 8] = [2.0 * params.zeta_support * math.sqrt(ki * mi) for ki, mi in zip(k, m, strict=True)]
    p[P_G : P_G + 8] = [*geo.n_p, geo.lambda_p, *geo.n_g, geo.lambda_g]
    p[P_F0 : P_F0 + 8] = [
        0.0,
        params.m_p * params.gravity,
        0.0,
        params.T_p,
        0.0,
        -params.m_g * params.gravity,
        0.0,
        torque_gear(params, geo),
    ]
    w_p = 2.0 * math.pi * params.speed_rpm / 60.0
    w_g = w_p * params.z_p / params.z_g
    p[P_KM], p[P_XIH], p[P_BC] = params.k_m, params.xi_h, params.b_c
    p[P_WP], p[P_WG], p[P_WM] = w_p, w_g, params.z_p * w_p
    p[P_UP] = params.m_p * params.e_p * w_p**2
    p[P_UG] = params.m_g * params.e_g * w_g**2
    p[P_SG] = GEAR_SPIN_SENSE
    p[P_NH] = max(len(params.kh_cos), len(params.kh_sin), len(params.ste_cos), len(params.ste_sin))
    for j, c in enumerate(params.kh_cos):
        p[P_KH + 2 * j] = c
    for j, c in enumerate(params.kh_sin):
        p[P_KH + 2 * j + 1] = c
    for j, c in enumerate(params.ste_cos):
        p[P_STE + 2 * j] = c
    for j, c in enumerate(params.ste_sin):
        p[P_STE + 2 * j + 1] = c
    if params.support == "series":
        p[P_SER] = 1.0
        p[P_MJ : P_MJ + 4] = [params.m_jp, params.m_jp, params.m_jg, params.m_jg]
        p[P_MJINV : P_MJINV + 4] = 1.0 / p[P_MJ : P_MJ + 4]
        p[P_KC : P_KC + 4] = [params.k_cp, params.k_cp, params.k_cg, params.k_cg]
        p[P_FJ : P_FJ + 4] = journal_gravity(params)
    return p


def journal_gravity(params: GearParams) -> list[float]:
    """Weight of the journals (N) on ``[xj_p, yj_p, xj_g, yj_g]``: ``+m_jp g`` on y_p, ``-m_jg g`` on y_g
    (the bodies' signs: one global direction)."""
    return [0.0, params.m_jp * params.gravity, 0.0, -params.m_jg * params.gravity]
