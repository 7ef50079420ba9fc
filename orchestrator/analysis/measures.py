"""Measures that classify a steady response: period-k test, largest Lyapunov exponent, 0-1 test.

docs/design.md section 8: each operating point is classified *by measures, not by eye*. Three independent
measures are computed and a point is given a class only when they agree; otherwise it is
``"unclassified"`` with the reason.

Model decisions (the design is silent on these; also in ``docs/analysis.md``):

- **Period-k test.** On Poincaré points ``P_n`` (one per forcing/mesh period) the residual of period k is
  ``r_k = max_n ||P_{n+k} - P_n||_inf / scale`` over the recorded window, where ``scale`` is the size of
  the attractor (peak-to-peak of the *continuous* orbit, per coordinate; the Poincaré cloud of a
  period-1 orbit has zero size and cannot be its own scale). The smallest ``k <= k_max`` with
  ``r_k <= rel_tol`` (default 1e-3) is the period.
- **Largest Lyapunov exponent.** Benettin's method with one tangent vector: the variational equation
  ``dv/dt = J(t, y) v`` is integrated with the *same* fixed-step RK4 as the state (the tangent vector's
  stages use the Jacobian at the state's stages), renormalised every ``renorm_every`` steps. The exponent
  is the mean log-growth rate after the first tenth of the blocks (discarded: the tangent vector is
  still turning from its arbitrary start); its error estimate is half the difference between the
  exponents of the two halves of the averaged run. The loop is one Python function, compiled with
  numba when ``rhs``/``jac`` are numba functions (``f(t, y, p)``), run as plain Python otherwise.
- **0-1 test** (Gottwald & Melbourne, SIAM J. Appl. Dyn. Syst. 8 (2009) 129-145): correlation method
  with the oscillatory term removed, ``n_cut = N/10``, K = median of K_c over ``n_c = 100`` frequencies
  c drawn uniformly in (pi/5, 4 pi/5) with a fixed seed (results reproduce). Applied to Poincaré samples
  (one per mesh period), which avoids the oversampling failure of the test on flows.
- **Classification thresholds.** The exponent is judged per forcing period, ``lambda T``:
  positive if ``lambda T > max(lam_tol, 3 err T)``, zero if ``|lambda T| <= max(lam_tol, 3 err T)``,
  negative otherwise (``lam_tol = 0.01``). 0-1: chaotic if ``K >= 0.8``, regular if ``K <= 0.2``.
  period-k = period found, exponent not positive, K not chaotic; quasi-periodic = no period, K
  regular, exponent zero (a self-excited torus, e.g. after a Neimark-Sacker bifurcation) or negative
  (a *forced* torus: the gear pair is forced at the mesh frequency and at both shaft frequencies
  through the unbalance, so a stable motion need not repeat within k_max mesh periods; the reason
  says which); chaotic = no period, exponent positive, K chaotic; anything else: unclassified.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

__all__ = [
    "CLASSES",
    "Classification",
    "LyapunovResult",
    "PeriodResult",
    "ZeroOneResult",
    "classify",
    "default_tangent",
    "largest_lyapunov",
    "largest_lyapunov_map",
    "lyapunov_result",
    "period_k_test",
    "rk4_orbit",
    "rk4_tangent_step",
    "rk4_tangent_step_jit",
    "zero_one_test",
]

#: The class labels a point can get, in the order figures colour them.
CLASSES = ("period-1", "period-k", "quasi-periodic", "chaotic", "unclassified")


# ----------------------------------------------------------------------------------------------------
# period-k test
# ----------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PeriodResult:
    """Outcome of :func:`period_k_test`.

    Attributes
    ----------
    k : int or None
        Smallest period (in forcing periods) whose residual is within tolerance; None if none <= k_max.
    residuals : ndarray (k_max,)
        ``r_k`` for k = 1..k_max, relative to the attractor scale (-).
    rel_tol : float
        Tolerance used (-).
    """

    k: int | None
    residuals: np.ndarray
    rel_tol: float


def period_k_test(
    points: np.ndarray,
    scale: float | np.ndarray | None = None,
    k_max: int = 16,
    rel_tol: float = 1e-3,
) -> PeriodResult:
    """Find the period of a sequence of Poincaré points.

    Parameters
    ----------
    points : array (m,) or (m, d)
        Poincaré points, one per forcing period, after the transient (any unit).
    scale : float or array (d,), optional
        Size of the attractor in the same unit, e.g. the peak-to-peak of the continuous orbit per
        coordinate. Default: peak-to-peak of ``points`` (only meaningful when the caller has nothing
        better; a period-1 orbit then needs an exact repeat).
    k_max : int
        Largest period tested; needs ``m > 2 k_max``.
    rel_tol : float
        Residual ``max_n ||P_{n+k} - P_n||_inf / scale`` below which period k is accepted (-).

    Returns
    -------
    PeriodResult
    """
    p = np.asarray(points, dtype=float)
    if p.ndim == 1:
        p = p[:, None]
    m = p.shape[0]
    if k_max < 1:
        raise ValueError(f"k_max must be >= 1, got {k_max}")
    if m <= 2 * k_max:
        raise ValueError(f"period_k_test needs more than 2*k_max = {2 * k_max} points, got {m}")
    if not rel_tol > 0:
        raise ValueError(f"rel_tol must be > 0, got {rel_tol}")
    s = np.ptp(p, axis=0) if scale is None else np.broadcast_to(np.asarray(scale, float), p.shape[1:])
    s = np.where(s > 0, s, np.finfo(float).tiny)
    res = np.empty(k_max)
    for k in range(1, k_max + 1):
        res[k - 1] = np.max(np.abs(p[k:] - p[:-k]) / s)
    ok = np.nonzero(res <= rel_tol)[0]
    return PeriodResult(k=int(ok[0]) + 1 if ok.size else None, residuals=res, rel_tol=rel_tol)


# ----------------------------------------------------------------------------------------------------
# largest Lyapunov exponent (Benettin, variational equations, RK4)
# ----------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LyapunovResult:
    """Outcome of :func:`largest_lyapunov` / :func:`largest_lyapunov_map`.

    Attributes
    ----------
    lam : float
        Largest Lyapunov exponent (1/s for a flow, per iterate for a map).
    err : float
        Error estimate: half the difference between the exponents of the two halves of the run.
    lam_halves : tuple of float
        Exponents of the first and second half.
    duration : float
        Averaging time (s) or number of iterates.
    y_final : ndarray
        State at the end of the run.
    running : ndarray
        Running estimate after each renormalisation (to show convergence).
    """

    lam: float
    err: float
    lam_halves: tuple[float, float]
    duration: float
    y_final: np.ndarray
    running: np.ndarray = field(repr=False)


def rk4_tangent_step(rhs, jac, t, y, V, dt, p):
    """One RK4 step of ``dy/dt = rhs(t, y, p)`` and of the tangents ``dV/dt = jac(t, y, p) V``.

    ``V`` is one tangent vector (n,) or a matrix of tangent columns (n, m); the tangent stages use the
    Jacobian at the state's own stages, so ``V`` follows the exact linearisation of the discrete RK4
    map of the state. Returns ``(y, V)`` after the step. Plain Python; :data:`rk4_tangent_step_jit` is
    the compiled twin the compiled loops take.
    """
    h2 = 0.5 * dt
    k1 = rhs(t, y, p)
    L1 = jac(t, y, p) @ V
    y2 = y + h2 * k1
    V2 = V + h2 * L1
    k2 = rhs(t + h2, y2, p)
    L2 = jac(t + h2, y2, p) @ V2
    y3 = y + h2 * k2
    V3 = V + h2 * L2
    k3 = rhs(t + h2, y3, p)
    L3 = jac(t + h2, y3, p) @ V3
    y4 = y + dt * k3
    V4 = V + dt * L3
    k4 = rhs(t + dt, y4, p)
    L4 = jac(t + dt, y4, p) @ V4
    y = y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    V = V + (dt / 6.0) * (L1 + 2.0 * L2 + 2.0 * L3 + L4)
    return y, V


rk4_tangent_step_jit = numba.njit(cache=False)(rk4_tangent_step)


def _benettin_loop(step, rhs, jac, y0, v0, p, proj, clock):
    """RK4 on the state and one tangent vector; returns (y, t, log-growth per renormalisation block).

    ``step`` is :func:`rk4_tangent_step` (or its compiled twin): the tangent integration is the exact
    linearisation of the discrete RK4 map of the state. ``clock`` is ``(t0, dt, n_steps,
    renorm_every)``: start time and step (s), the steps, and the steps between renormalisations.
    """
    t0, dt, n_steps, renorm_every = clock
    y = y0.copy()
    v = proj @ v0
    nv = np.sqrt(np.sum(v * v))
    v = v / nv
    n_blocks = n_steps // renorm_every
    logs = np.zeros(n_blocks)
    t = t0
    for b in range(n_blocks):
        for _ in range(renorm_every):
            y, v = step(rhs, jac, t, y, v, dt, p)
            t = t + dt
        v = proj @ v
        nv = np.sqrt(np.sum(v * v))
        logs[b] = np.log(nv)
        v = v / nv
    return y, t, logs


_benettin_loop_jit = numba.njit(cache=False)(_benettin_loop)


def _rk4_loop(rhs, y0, t0, dt, n_steps, record_every, p):
    """Fixed-step RK4; returns the state every ``record_every`` steps (first row: ``y0``)."""
    n_rec = n_steps // record_every
    out = np.empty((n_rec + 1, y0.size))
    out[0] = y0
    y = y0.copy()
    t = t0
    h2 = 0.5 * dt
    for r in range(n_rec):
        for _ in range(record_every):
            k1 = rhs(t, y, p)
            k2 = rhs(t + h2, y + h2 * k1, p)
            k3 = rhs(t + h2, y + h2 * k2, p)
            k4 = rhs(t + dt, y + dt * k3, p)
            y = y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            t = t + dt
        out[r + 1] = y
    return out


_rk4_loop_jit = numba.njit(cache=False)(_rk4_loop)


def rk4_orbit(
    rhs: Callable,
    y0: np.ndarray,
    t0: float,
    dt: float,
    n_steps: int,
    record_every: int = 1,
    params: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Integrate ``dy/dt = rhs(t, y, p)`` with fixed-step RK4 (the integrator of :func:`largest_lyapunov`).

    Used for the test systems and the sweep's stand-in model; the coupled gear system has its own
    compiled engine (``gearcosim.native``).

    Parameters
    ----------
    rhs : callable
        ``rhs(t, y, p)``; compiled loop when it is a numba function.
    y0 : array (n,)
        Initial state.
    t0, dt : float
        Start time and step (s).
    n_steps : int
        Number of steps (a multiple of ``record_every``).
    record_every : int
        Store one state every this many steps (steps per forcing period gives Poincaré points).
    params : array, optional
        Passed as ``p``.

    Returns
    -------
    t : array (n_steps // record_every + 1,)
    y : array (len(t), n)
    """
    y0 = np.ascontiguousarray(y0, dtype=float)
    p = np.zeros(0) if params is None else np.ascontiguousarray(params, dtype=float)
    loop = _rk4_loop_jit if _is_numba_function(rhs) else _rk4_loop
    y = loop(rhs, y0, float(t0), float(dt), int(n_steps), int(record_every), p)
    t = t0 + dt * record_every * np.arange(y.shape[0])
    return t, y


def _is_numba_function(f: object) -> bool:
    return isinstance(f, numba.core.registry.CPUDispatcher)


def largest_lyapunov(
    rhs: Callable,
    jac: Callable,
    y0: np.ndarray,
    t0: float,
    dt: float,
    n_steps: int,
    renorm_every: int = 1,
    *,
    params: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    projector: np.ndarray | None = None,
    discard_blocks: int | None = None,
) -> LyapunovResult:
    """Largest Lyapunov exponent of ``dy/dt = rhs(t, y)`` by Benettin with the variational equations.

    Parameters
    ----------
    rhs, jac : callable
        ``rhs(t, y, p) -> dy/dt`` and ``jac(t, y, p) -> d rhs / dy`` (n, n). If both are numba
        functions the loop is compiled; otherwise it runs in Python (same code). Wrap methods without
        ``p`` as ``lambda t, y, p: f(t, y)``.
    y0 : array (n,)
        State on (or near) the attractor at ``t0``; discard the transient before calling.
    t0, dt : float
        Start time and RK4 step (s).
    n_steps : int
        Number of RK4 steps; ``n_steps // renorm_every`` blocks, at least 2 (two halves).
    renorm_every : int
        Steps between renormalisations of the tangent vector.
    params : array or tuple, optional
        Passed as ``p`` to ``rhs`` and ``jac`` (float64 array, empty by default; a tuple is passed as
        is, e.g. several arrays for compiled kernels).
    v0 : array (n,), optional
        Initial tangent vector (default: a fixed pseudo-random unit vector, seed 12345).
    projector : array (n, n), optional
        Applied to the tangent vector at the start and at every renormalisation. Use it to remove a
        neutral direction that is a symmetry of the model and carries no dynamics, e.g. the gear
        pair's rigid rotation (a zero exponent with linear growth, which would otherwise mask every
        negative exponent): ``P = I - R (L R)^-1 L`` with R the right basis of that invariant subspace
        and L its left (adjoint) basis, so P commutes with the tangent dynamics.
    discard_blocks : int, optional
        Renormalisation blocks left out of the average at the start, while the tangent vector turns
        from its arbitrary start into the most unstable direction (its first growth factors reflect the
        start, e.g. position vs velocity scales, and bias the mean by O(1/t)). Default: a tenth of the
        blocks, at least 1 when there are more than 2.

    Returns
    -------
    LyapunovResult
    """
    y0 = np.ascontiguousarray(y0, dtype=float)
    n = y0.size
    if n_steps // renorm_every < 2:
        raise ValueError(
            f"need at least 2 renormalisation blocks: n_steps={n_steps}, renorm_every={renorm_every}"
        )
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    v0, p, P = _tangent_inputs(n, v0, params, projector)
    jit = _is_numba_function(rhs) and _is_numba_function(jac)
    loop, step = (_benettin_loop_jit, rk4_tangent_step_jit) if jit else (_benettin_loop, rk4_tangent_step)
    clock = (float(t0), float(dt), int(n_steps), int(renorm_every))
    y, _t, logs = loop(step, rhs, jac, y0, v0, p, P, clock)
    return lyapunov_result(logs, renorm_every * dt, y, discard_blocks)


def _tangent_inputs(
    n: int, v0: np.ndarray | None, params: np.ndarray | tuple | None, projector: np.ndarray | None
) -> tuple[np.ndarray, Any, np.ndarray]:
    """The initial tangent vector, the ``p`` of ``rhs`` and ``jac`` and the projector (n, n) of
    :func:`largest_lyapunov` from its arguments (ValueError for a projector of another shape)."""
    if v0 is None:
        v0 = default_tangent(n)
    v0 = np.ascontiguousarray(v0, dtype=float)
    p: Any
    if params is None:
        p = np.zeros(0)
    elif isinstance(params, tuple):  # structured data for compiled kernels, passed as is
        p = params
    else:
        p = np.ascontiguousarray(params, dtype=float)
    P = np.eye(n) if projector is None else np.ascontiguousarray(projector, dtype=float)
    if P.shape != (n, n):
        raise ValueError(f"projector must be ({n}, {n}), got {P.shape}")
    return v0, p, P


def default_tangent(n: int) -> np.ndarray:
    """The initial tangent vector of :func:`largest_lyapunov`: a fixed pseudo-random vector (seed 12345)."""
    return np.random.default_rng(12345).standard_normal(n)


def lyapunov_result(
    logs: np.ndarray, block: float, y: np.ndarray, discard_blocks: int | None = None
) -> LyapunovResult:
    """:class:`LyapunovResult` from the log-growth factors of the renormalisation blocks.

    Parameters
    ----------
    logs : array (n_blocks,)
        ``log`` of the tangent vector's growth over each block (any Benettin loop).
    block : float
        Block duration (s).
    y : array
        Final state.
    discard_blocks : int, optional
        Leading blocks left out (see :func:`largest_lyapunov`; default a tenth, >= 1 when > 2 blocks).
    """
    nb = logs.size
    skip = (nb // 10 if nb > 2 else 0) if discard_blocks is None else int(discard_blocks)
    if not 0 <= skip <= nb - 2:
        raise ValueError(f"discard_blocks must be in [0, {nb - 2}] for {nb} blocks, got {discard_blocks}")
    return _result_from_logs(logs[skip:], block, y)


def _result_from_logs(logs: np.ndarray, block: float, y: np.ndarray) -> LyapunovResult:
    nb = logs.size
    h = nb // 2
    lam1 = float(np.sum(logs[:h]) / (h * block))
    lam2 = float(np.sum(logs[h:]) / ((nb - h) * block))
    lam = float(np.sum(logs) / (nb * block))
    running = np.cumsum(logs) / (block * np.arange(1, nb + 1))
    return LyapunovResult(
        lam=lam,
        err=0.5 * abs(lam2 - lam1),
        lam_halves=(lam1, lam2),
        duration=nb * block,
        y_final=np.asarray(y),
        running=running,
    )


def largest_lyapunov_map(
    f: Callable[[np.ndarray], np.ndarray],
    df: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray | float,
    n_iter: int,
    n_discard: int = 100,
) -> LyapunovResult:
    """Largest Lyapunov exponent of a map ``x -> f(x)`` (per iterate), tangent map ``df(x)`` (n, n).

    Parameters
    ----------
    f, df : callable
        The map and its Jacobian (a scalar map may return scalars).
    x0 : array or float
        Start point.
    n_iter : int
        Iterates averaged (>= 2), after ``n_discard`` discarded ones.
    """
    if n_iter < 2:
        raise ValueError(f"n_iter must be >= 2, got {n_iter}")
    x = np.atleast_1d(np.asarray(x0, dtype=float))
    for _ in range(n_discard):
        x = np.atleast_1d(f(x))
    v = np.random.default_rng(12345).standard_normal(x.size)
    v /= np.linalg.norm(v)
    logs = np.empty(n_iter)
    for i in range(n_iter):
        v = np.atleast_2d(df(x)) @ v
        x = np.atleast_1d(f(x))
        nv = np.linalg.norm(v)
        logs[i] = np.log(nv)
        v /= nv
    return _result_from_logs(logs, 1.0, x)


# ----------------------------------------------------------------------------------------------------
# 0-1 test for chaos
# ----------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ZeroOneResult:
    """Outcome of :func:`zero_one_test`.

    Attributes
    ----------
    K : float
        Median of K_c: ~0 regular, ~1 chaotic (-).
    K_c : ndarray
        Values for each frequency c.
    c : ndarray
        The frequencies (rad per sample).
    """

    K: float
    K_c: np.ndarray = field(repr=False)
    c: np.ndarray = field(repr=False)


def zero_one_test(
    phi: np.ndarray,
    n_c: int = 100,
    seed: int = 1,
    n_cut: int | None = None,
    scale: float | None = None,
    fixed_point_tol: float = 1e-6,
) -> ZeroOneResult:
    """0-1 test for chaos of a scalar observable, correlation method (Gottwald & Melbourne 2009).

    Parameters
    ----------
    phi : array (N,)
        Observable sampled once per forcing period (Poincaré samples), N >= 100.
    n_c : int
        Number of random frequencies c in (pi/5, 4 pi/5).
    seed : int
        Seed of the frequency draw (results reproduce).
    n_cut : int, optional
        Largest lag of the mean square displacement (default N // 10).
    scale : float, optional
        Attractor size of the observable (e.g. peak-to-peak of the continuous orbit). A sequence whose
        spread is below ``fixed_point_tol * scale`` is a fixed point of the Poincaré map (period-1)
        and gets K = 0: what is left in it is round-off, and the test would read noise as chaos.
        Default scale: max |phi|.
    fixed_point_tol : float
        See ``scale`` (-).

    Returns
    -------
    ZeroOneResult
    """
    x = np.asarray(phi, dtype=float).ravel()
    N = x.size
    if N < 100:
        raise ValueError(f"zero_one_test needs at least 100 samples, got {N}")
    if not np.all(np.isfinite(x)):
        raise ValueError("zero_one_test: the observable contains non-finite values")
    ncut = N // 10 if n_cut is None else int(n_cut)
    if not 2 <= ncut < N // 2:
        raise ValueError(f"n_cut must be in [2, N/2) = [2, {N // 2}), got {ncut}")
    c = np.random.default_rng(seed).uniform(np.pi / 5, 4 * np.pi / 5, n_c)
    spread = np.ptp(x)
    ref = float(np.abs(x).max()) if scale is None else float(scale)
    if spread == 0.0 or spread <= fixed_point_tol * ref:
        # A constant observable (a fixed point of the Poincaré map) is regular; K_c is 0/0 otherwise.
        return ZeroOneResult(K=0.0, K_c=np.zeros(n_c), c=c)
    j = np.arange(1, N + 1)
    ph = np.outer(c, j)  # (n_c, N)
    p = np.cumsum(x * np.cos(ph), axis=1)
    q = np.cumsum(x * np.sin(ph), axis=1)
    n = np.arange(1, ncut + 1)
    M = np.empty((n_c, ncut))
    for i, lag in enumerate(n):
        dp = p[:, lag:] - p[:, :-lag]
        dq = q[:, lag:] - q[:, :-lag]
        M[:, i] = np.mean(dp * dp + dq * dq, axis=1)
    mean2 = np.mean(x) ** 2
    V = mean2 * (1.0 - np.cos(np.outer(c, n))) / (1.0 - np.cos(c))[:, None]
    D = M - V
    nn = n - n.mean()
    Dc = D - D.mean(axis=1, keepdims=True)
    den = np.sqrt(np.sum(nn * nn) * np.sum(Dc * Dc, axis=1))
    Kc = np.where(den > 0, (Dc @ nn) / np.where(den > 0, den, 1.0), 0.0)
    return ZeroOneResult(K=float(np.median(Kc)), K_c=Kc, c=c)


# ----------------------------------------------------------------------------------------------------
# classification
# ----------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Classification:
    """Class of one operating point and the measures behind it.

    Attributes
    ----------
    label : str
        One of :data:`CLASSES` (``"period-k"`` is written with its k, e.g. ``"period-3"``).
    period : int or None
        Period in forcing periods.
    lam_T : float
        Largest Lyapunov exponent times the forcing period (-); NaN if not computed.
    lam_err_T : float
        Its error estimate times the forcing period (-).
    K : float
        0-1 test value.
    reason : str
        Why the measures disagree (empty when they agree).
    """

    label: str
    period: int | None
    lam_T: float
    lam_err_T: float
    K: float
    reason: str = ""

    @property
    def family(self) -> str:
        """Label with every period-k (k > 1) folded into ``"period-k"`` (for colour bands)."""
        return "period-k" if self.label.startswith("period-") and self.label != "period-1" else self.label


def lyapunov_sign(lam_T: float, err_T: float, lam_tol: float = 0.01) -> str:
    """``"positive"``, ``"zero"`` or ``"negative"`` for an exponent per forcing period with error."""
    band = max(lam_tol, 3.0 * abs(err_T))
    if not np.isfinite(lam_T):
        return "unknown"
    if lam_T > band:
        return "positive"
    if lam_T >= -band:
        return "zero"
    return "negative"


def classify(
    period: PeriodResult,
    lam_T: float,
    lam_err_T: float,
    K: float,
    lam_tol: float = 0.01,
    K_chaos: float = 0.8,
    K_regular: float = 0.2,
) -> Classification:
    """Combine the three measures into one class; disagreement gives ``"unclassified"``.

    Parameters
    ----------
    period : PeriodResult
        From :func:`period_k_test`.
    lam_T, lam_err_T : float
        Largest Lyapunov exponent and its error, times the forcing period (-). NaN: not computed,
        the class then rests on the other two measures and the reason says so.
    K : float
        0-1 test value.
    lam_tol, K_chaos, K_regular : float
        Thresholds (see the module docstring).
    """
    sign = lyapunov_sign(lam_T, lam_err_T, lam_tol)
    zo = "chaotic" if K >= K_chaos else ("regular" if K <= K_regular else "ambiguous")
    k = period.k
    note = "" if sign != "unknown" else "no Lyapunov exponent; "
    lam_ok_periodic = sign in ("negative", "zero", "unknown")
    if k is not None:
        if lam_ok_periodic and zo != "chaotic":
            return Classification(f"period-{k}", k, lam_T, lam_err_T, K, note.rstrip("; "))
        reason = f"period-{k} found but Lyapunov {sign} (lambda T = {lam_T:.3g}) and 0-1 {zo} (K = {K:.2f})"
        return Classification("unclassified", k, lam_T, lam_err_T, K, reason)
    if sign in ("zero", "unknown") and zo == "regular":
        return Classification("quasi-periodic", None, lam_T, lam_err_T, K, note.rstrip("; "))
    if sign == "negative" and zo == "regular":
        # stable and regular but not periodic within k_max: a forced torus (incommensurate or very long
        # forcing periods, e.g. shaft-rate unbalance beside the mesh excitation) or a long period
        why = f"stable (lambda T = {lam_T:.3g}): forced torus or period > {period.residuals.size}"
        return Classification("quasi-periodic", None, lam_T, lam_err_T, K, why)
    if sign in ("positive", "unknown") and zo == "chaotic":
        return Classification("chaotic", None, lam_T, lam_err_T, K, note.rstrip("; "))
    reason = (
        f"no period <= {period.residuals.size} (min residual {period.residuals.min():.2g}), "
        f"Lyapunov {sign} (lambda T = {lam_T:.3g} +- {lam_err_T:.2g}), 0-1 {zo} (K = {K:.2f})"
    )
    return Classification("unclassified", None, lam_T, lam_err_T, K, reason)
