"""Finite-difference Reynolds solver for squeeze films: DST-I in z, batched Thomas sweeps in theta.

Normalised equation (film radius ``R``, length ``L``, reference clearance ``c``)::

    d/dtheta(H^3 dP/dtheta) + Lam d/dzeta(H^3 dP/dzeta) = g,
    H = h / c,  zeta = z / L in [-1/2, 1/2],  Lam = (R / L)^2,
    P = p c^3 / (12 mu R^2)  (m/s),  g = dh/dt  (m/s).

Discretisation: central differences on a uniform grid, ``H^3`` at the theta half nodes taken from the
exact film thickness there (flux form), ``p = 0`` on every cavity edge and at ``z = +-L/2``. Because
``H`` and ``g`` depend on theta only, the axial 3-point operator is the same constant tridiagonal
matrix at every theta node; it is diagonalised by the discrete sine transform (DST-I):
``phi_k(j) = sin(pi k j / n_z)``, eigenvalue ``-4 n_z^2 sin^2(pi k / (2 n_z))``. A z-independent right-hand
side (and a mid-plane point source) excites only the odd modes, so ``n_z / 2`` modes are solved.
Each mode is one tridiagonal system in theta; all cavities of a film are concatenated into one
system (no coupling across a boss, Dirichlet there) and all modes are solved in one batched Thomas
sweep (numba). Periodic films (the FLSFD) use the cyclic variant (Sherman-Morrison). The result is
identical (to round-off) to solving the assembled 5-point matrix.

Cavitation rules: ``"2pi"`` keeps the linear solution; ``"pi"`` (half-Sommerfeld) clips its negative
part; ``"reynolds"`` solves the complementarity problem ``P >= 0``, ``-(A P - g) >= 0``,
``P (A P - g) = 0`` on the same 5-point grid by projected SOR (Christopherson), started from the pi
solution and iterated until the largest update is below ``PSOR_TOL`` times the largest pressure.
Since ``-A`` is an M-matrix, the complementarity solution is pointwise >= the pi solution (tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

__all__ = [
    "AxialModes",
    "FilmSolution",
    "film_core",
    "film_operator",
    "modes_to_field",
    "psor",
    "solve_film",
    "solve_modes",
]

#: Projected SOR of the "reynolds" film: relative update tolerance and iteration cap.
PSOR_TOL = 1e-12
PSOR_MAX_ITER = 20000


@dataclass(frozen=True)
class AxialModes:
    """The odd DST-I modes of the axial operator on ``n_z`` intervals (or the no-axial-flow limit).

    Attributes
    ----------
    n_z : int
        Axial intervals (0 for the long-bearing limit: axial term dropped, p independent of z).
    phi : ndarray (n_modes, n_nodes)
        Mode shapes at the interior axial nodes.
    src : ndarray (n_modes,)
        Mode coefficients of a unit z-independent source (``1 = sum_k src_k phi_k``).
    point : ndarray (n_modes,)
        Mode coefficients of a unit mid-plane point source (discrete delta at ``j = n_z / 2``).
    wint : ndarray (n_modes,)
        Trapezoid z-integral of ``phi_k`` over ``zeta in [-1/2, 1/2]``.
    wz : ndarray (n_nodes,)
        Trapezoid weights of the interior nodes (boundary values are zero).
    eig : ndarray (n_modes,)
        Minus the eigenvalues of the discrete ``d^2/dzeta^2``.
    zeta : ndarray (n_nodes,)
        Interior node positions.
    """

    n_z: int
    phi: np.ndarray
    src: np.ndarray
    point: np.ndarray
    wint: np.ndarray
    wz: np.ndarray
    eig: np.ndarray
    zeta: np.ndarray

    @classmethod
    def build(cls, n_z: int) -> AxialModes:
        """Modes for ``n_z`` (even) axial intervals; ``n_z = 0`` gives the long-bearing limit."""
        if n_z == 0:
            one = np.ones(1)
            return cls(0, np.ones((1, 1)), one, one, one, one, np.zeros(1), np.zeros(1))
        k = np.arange(1, n_z, 2, dtype=float)
        j = np.arange(1, n_z, dtype=float)
        phi = np.sin(np.pi * np.outer(k, j) / n_z)
        src = (2.0 / n_z) / np.tan(np.pi * k / (2 * n_z))
        point = (2.0 / n_z) * phi[:, n_z // 2 - 1]
        wz = np.full(n_z - 1, 1.0 / n_z)
        wint = phi @ wz
        eig = 4.0 * n_z**2 * np.sin(np.pi * k / (2 * n_z)) ** 2
        return cls(n_z, phi, src, point, wint, wz, eig, -0.5 + j / n_z)


@numba.njit(cache=True)
def _thomas(lo, up, dg, rhs, cp, dp, out):  # pragma: no cover - compiled
    n = rhs.shape[0]
    inv = 1.0 / dg[0]
    cp[0] = up[0] * inv
    dp[0] = rhs[0] * inv
    for i in range(1, n):
        inv = 1.0 / (dg[i] - lo[i] * cp[i - 1])
        cp[i] = up[i] * inv
        dp[i] = (rhs[i] - lo[i] * dp[i - 1]) * inv
    out[n - 1] = dp[n - 1]
    for i in range(n - 2, -1, -1):
        out[i] = dp[i] - cp[i] * out[i + 1]


@numba.njit(cache=True)
def solve_modes(lo, up, dg0, h3, lam, rhs, periodic):  # pragma: no cover - compiled
    """Solve ``(T0 - lam_k diag(h3)) x_k = rhs_k`` for every mode ``k`` (batched Thomas).

    Parameters
    ----------
    lo, up : ndarray (N,)
        Sub- and super-diagonal (``lo[i]`` multiplies ``x[i-1]``, ``up[i]`` multiplies ``x[i+1]``);
        zero across cavity edges. For ``periodic``, ``lo[0]`` couples to ``x[N-1]`` and ``up[N-1]``
        to ``x[0]`` (cyclic system, Sherman-Morrison).
    dg0 : ndarray (N,)
        Diagonal of the theta operator.
    h3 : ndarray (N,)
        ``H^3`` at the nodes.
    lam : ndarray (M,)
        Mode eigenvalue times ``Lam`` (>= 0).
    rhs : ndarray (M, N)
        Right-hand sides.
    periodic : bool
        Cyclic system.

    Returns
    -------
    ndarray (M, N)
    """
    m, n = rhs.shape
    out = np.empty((m, n))
    cp = np.empty(n)
    dp = np.empty(n)
    dg = np.empty(n)
    lo_ = lo.copy()
    up_ = up.copy()
    if periodic:
        lo_[0] = 0.0
        up_[n - 1] = 0.0
    z = np.empty(n)
    u = np.zeros(n)
    for k in range(m):
        for i in range(n):
            dg[i] = dg0[i] - lam[k] * h3[i]
        if not periodic:
            _thomas(lo_, up_, dg, rhs[k], cp, dp, out[k])
            continue
        beta = lo[0]
        alpha = up[n - 1]
        gam = -dg[0]
        dg[0] = dg[0] - gam
        dg[n - 1] = dg[n - 1] - alpha * beta / gam
        _thomas(lo_, up_, dg, rhs[k], cp, dp, out[k])
        u[0] = gam
        u[n - 1] = alpha
        _thomas(lo_, up_, dg, u, cp, dp, z)
        fact = (out[k, 0] + beta * out[k, n - 1] / gam) / (1.0 + z[0] + beta * z[n - 1] / gam)
        for i in range(n):
            out[k, i] -= fact * z[i]
    return out


@numba.njit(cache=True)
def film_operator(h3_mid, inv_dth2, periodic):  # pragma: no cover - compiled
    """Theta operator of a film: sub/super-diagonal ``lo, up`` and diagonal ``dg0`` (flattened).

    ``h3_mid`` (n_cav, n_i + 1) half-node ``H^3`` (periodic: (1, n_i), entry i between nodes i and
    i+1); couplings across cavity edges are zero (Dirichlet), periodic films wrap.
    """
    n_cav = h3_mid.shape[0]
    n_i = h3_mid.shape[1] if periodic else h3_mid.shape[1] - 1
    n = n_cav * n_i
    lo = np.empty(n)
    up = np.empty(n)
    dg0 = np.empty(n)
    for c in range(n_cav):
        for i in range(n_i):
            if periodic:
                left = h3_mid[c, i - 1] * inv_dth2 if i > 0 else h3_mid[c, n_i - 1] * inv_dth2
                right = h3_mid[c, i] * inv_dth2
            else:
                left = h3_mid[c, i] * inv_dth2
                right = h3_mid[c, i + 1] * inv_dth2
            k = c * n_i + i
            dg0[k] = -(left + right)
            lo[k] = left if (periodic or i > 0) else 0.0
            up[k] = right if (periodic or i < n_i - 1) else 0.0
    return lo, up, dg0


@numba.njit(cache=True)
def cubed_ratio(h, inv_c):  # pragma: no cover - compiled
    """``(h / c)^3`` elementwise of a 2-D thickness array ``h`` (m), ``inv_c = 1 / c``."""
    out = np.empty(h.shape)
    for a in range(h.shape[0]):
        for b in range(h.shape[1]):
            t = h[a, b] * inv_c
            out[a, b] = t * t * t
    return out


@numba.njit(cache=True)
def film_core(h_node, h_mid, g, c, inv_dth2, lam_k, src, phi, wz, wint, clip, periodic, cosv, sinv):
    """One film, linear solve + optional clip, in one compiled call (the hot path).

    ``h_node, g`` (n_cav, n_i), ``h_mid`` as for :func:`film_operator` (all SI), ``c`` the
    reference clearance, ``lam_k`` = Lam times the mode eigenvalues, ``src, phi, wz, wint`` from
    :class:`AxialModes`, ``clip`` True for the pi film. Returns ``(sum zint cos, sum zint sin,
    max P, P)`` in normalised units.
    """  # pragma: no cover - compiled
    n_cav, n_i = g.shape
    n = n_cav * n_i
    inv_c = 1.0 / c
    lo, up, dg0 = film_operator(cubed_ratio(h_mid, inv_c), inv_dth2, periodic)
    m = src.shape[0]
    h3 = np.empty(n)
    rhs = np.empty((m, n))
    for a in range(n_cav):
        for b in range(n_i):
            i = a * n_i + b
            t = h_node[a, b] * inv_c
            h3[i] = t * t * t
            for k in range(m):
                rhs[k, i] = src[k] * g[a, b]
    x = solve_modes(lo, up, dg0, h3, lam_k, rhs, periodic)
    P = modes_to_field(x, phi)
    sx = 0.0
    sy = 0.0
    pmax = 0.0
    nz = P.shape[1]
    for i in range(n):
        zi = 0.0
        if clip:
            for j in range(nz):
                if P[i, j] < 0.0:
                    P[i, j] = 0.0
                zi += P[i, j] * wz[j]
        else:
            for k in range(m):
                zi += x[k, i] * wint[k]
        for j in range(nz):
            if P[i, j] > pmax:
                pmax = P[i, j]
        sx += zi * cosv[i]
        sy += zi * sinv[i]
    return sx, sy, pmax, P


@numba.njit(cache=True)
def modes_to_field(x, phi):  # pragma: no cover - compiled
    """Field ``P[i, j] = sum_k x[k, i] phi[k, j]`` of odd (z-symmetric) modes, half computed, mirrored.

    A compiled loop rather than BLAS: the product is small and a threaded BLAS call costs more than
    it saves on a shared machine.
    """
    m_modes, n = x.shape
    m = phi.shape[1]
    half = m // 2 + 1 if m % 2 else m // 2
    P = np.zeros((n, m))
    for k in range(m_modes):
        for i in range(n):
            xi = x[k, i]
            for j in range(half):
                P[i, j] += xi * phi[k, j]
    for i in range(n):
        for j in range(half):
            P[i, m - 1 - j] = P[i, j]
    return P


@numba.njit(cache=True)
def psor(lo, up, dg0, aS, g, P, fixed, periodic, omega, tol, max_iter):  # pragma: no cover - compiled
    """Projected SOR for ``P >= 0`` complementarity on the 5-point grid, in place.

    Row ``i`` (theta node) and column ``j`` (interior axial node) of ``P`` (N, m); ``aS[i]`` the
    axial coupling ``Lam H_i^3 n_z^2``; ``lo, up, dg0`` the theta operator as in :func:`solve_modes`;
    ``fixed`` marks nodes held at 0 (mid-plane and lower half are read). Sweeps the half
    ``j <= m // 2`` (``m`` odd) and mirrors it. Returns the number of sweeps (``max_iter`` if not
    converged).
    """
    n, m = P.shape
    jc = m // 2  # mid-plane column: the problem and its solution are symmetric about z = 0
    sweeps = max_iter
    for it in range(1, max_iter + 1):
        dmax = 0.0
        pmax = 0.0
        for i in range(n):
            im = i - 1 if i > 0 else (n - 1 if periodic else 0)
            ip = i + 1 if i < n - 1 else (0 if periodic else n - 1)
            d = dg0[i] - 2.0 * aS[i]
            for j in range(jc + 1):
                if fixed[i, j]:
                    continue
                s = g[i] - lo[i] * P[im, j] - up[i] * P[ip, j]
                if j > 0:
                    s -= aS[i] * P[i, j - 1]
                if j < jc:
                    s -= aS[i] * P[i, j + 1]
                elif j > 0:
                    s -= aS[i] * P[i, j - 1]  # mirror neighbour across the mid-plane
                new = P[i, j] + omega * (s / d - P[i, j])
                if new < 0.0:
                    new = 0.0
                diff = abs(new - P[i, j])
                if diff > dmax:
                    dmax = diff
                if new > pmax:
                    pmax = new
                P[i, j] = new
        if dmax <= tol * pmax or pmax == 0.0:
            sweeps = it
            break
    for i in range(n):
        for j in range(jc):
            P[i, m - 1 - j] = P[i, j]
    return sweeps


def _sor_omega(inv_dth2: float, az: float, n_theta: int, n_z: int) -> float:
    """SOR factor from the Jacobi spectral radius of the constant-coefficient 5-point operator."""
    rho = (inv_dth2 * np.cos(np.pi / n_theta) + az * np.cos(np.pi / n_z)) / (inv_dth2 + az)
    return float(2.0 / (1.0 + np.sqrt(max(1.0 - rho * rho, 0.0))))


@dataclass
class FilmSolution:
    """Normalised solution of one film.

    Attributes
    ----------
    P : ndarray (N, n_nodes)
        Normalised pressure at the interior nodes (after the cavitation rule).
    zint : ndarray (N,) or None
        Its z-integral over ``zeta in [-1/2, 1/2]`` at every theta node (None from the compiled
        hot path :func:`film_core`, which integrates the force itself).
    """

    P: np.ndarray
    zint: np.ndarray | None


def solve_film(
    h3_node: np.ndarray,
    h3_mid: np.ndarray,
    g: np.ndarray,
    inv_dth2: float,
    lam: float,
    modes: AxialModes,
    film: str,
    *,
    periodic: bool = False,
    pins: np.ndarray | None = None,
) -> FilmSolution:
    """Solve one film (all its cavities at once) and apply the cavitation rule.

    Parameters
    ----------
    h3_node : ndarray (n_cav, n_i)
        ``H^3`` at the interior theta nodes of each cavity (``n_i = n_theta - 1``; periodic films:
        one "cavity" of ``n_theta`` nodes).
    h3_mid : ndarray (n_cav, n_i + 1)
        ``H^3`` at the half nodes (the first between the cavity edge and node 1).
    g : ndarray (n_cav, n_i)
        Squeeze velocity ``dh/dt`` at the nodes, m/s.
    inv_dth2 : float
        ``1 / dtheta^2`` (0 drops the circumferential term: the short-bearing limit).
    lam : float
        ``(R / L)^2``.
    modes : AxialModes
        Axial modes.
    film : {"pi", "2pi", "reynolds"}
        Half-Sommerfeld (negative pressure clipped), uncavitated, or complementarity (PSOR).
    periodic : bool
        Periodic in theta (one cavity closing on itself; ``h3_mid`` then has ``n_i`` entries).
    pins : ndarray of int, optional
        Flat node indices, one per cavity in cavity order, where ``P = 0`` at the mid-plane node
        (ambient feed holes); the correction is exact for the linear (uncavitated) problem and the
        cavitation rule is applied afterwards.
    """
    _, n_i = g.shape
    lo, up, dg0 = film_operator(h3_mid, inv_dth2, periodic)
    h3 = h3_node.ravel()
    lam_k = lam * modes.eig
    rhs = np.outer(modes.src, g.ravel())
    x = solve_modes(lo, up, dg0, h3, lam_k, rhs, periodic)
    if pins is not None and len(pins):
        rhs2 = np.zeros_like(rhs)
        rhs2[:, pins] = modes.point[:, None]
        x2 = solve_modes(lo, up, dg0, h3, lam_k, rhs2, periodic)
        jc = modes.phi.shape[1] // 2
        p0 = modes.phi[:, jc] @ x[:, pins]
        g0 = modes.phi[:, jc] @ x2[:, pins]
        coef = np.repeat(p0 / g0, n_i)
        x = x - coef[None, :] * x2
    P = modes_to_field(x, modes.phi)
    if film == "pi":
        P = np.maximum(P, 0.0)
        zint = P @ modes.wz
    elif film == "reynolds":
        P = np.maximum(P, 0.0)
        fixed = np.zeros(P.shape, dtype=np.bool_)
        if pins is not None and len(pins):
            fixed[pins, P.shape[1] // 2] = True
        n_z = max(modes.n_z, 2)
        aS = lam * h3 * n_z**2 if modes.n_z else np.zeros_like(h3)
        n_cyc = n_i if periodic else n_i + 1
        omega = _sor_omega(inv_dth2, lam * n_z**2, n_cyc // (2 if periodic else 1), n_z)
        it = psor(lo, up, dg0, aS, g.ravel(), P, fixed, periodic, omega, PSOR_TOL, PSOR_MAX_ITER)
        if it >= PSOR_MAX_ITER:
            raise RuntimeError(f"projected SOR of the reynolds film did not converge in {it} sweeps")
        zint = P @ modes.wz
    elif film == "2pi":
        zint = x.T @ modes.wint
    else:  # pragma: no cover - validated by the models
        raise ValueError(f"film must be 'pi' or '2pi'; got {film!r}")
    return FilmSolution(P, zint)
