"""RBF surrogate of the ERSFD film forces, exact in kind for any journal motion (docs/design.md section 4).

What is learnt. The film outputs are homogeneous of degree 1 in the journal velocity, so
``F(x, y, v) = |v| f(eps, b, phi)`` in the eccentricity frame (:mod:`ersfd.surrogate_fold`: ``b`` is the
attitude angle folded by the ring layout's rotation + mirror symmetry into ``[0, gamma]``, ``phi`` the
velocity direction relative to the eccentricity). For the ``"pi"`` (and ``"reynolds"``) film the
surrogate learns ``f = (f_r, f_t)`` of the inner film, the same for the outer film and the peak
pressures per unit speed, on ``(eps, b, phi)``; for the ``"2pi"`` film the forces are linear,
``F = -C(eps, b) v``, and it learns the 2 x 2 damping matrices ``C`` (inner, outer) on ``(eps, b)``
(peak pressures stay on ``(eps, b, phi)``: they are homogeneous, not linear). ``v = 0`` gives ``F = 0``
exactly. ``eps``, ``beta``, the ring force (closed form of the full model) and ``h_min`` (the full
model's grid, :func:`ersfd.surrogate_nb.h_min_nb`) are computed exactly, not learnt.

How. Tensor-product Gaussian RBF (:mod:`ersfd.surrogate_rbf`): centres on a structured grid, uniform
in cosine-mapped coordinates, i.e. Chebyshev-Lobatto points in ``x_eps = atanh(eps) / atanh(eps_max)``
(clustered at high ``eps``, where the forces grow fastest, and at 0) and in ``b / gamma``, uniform in
``phi``; targets normalised by ``(1 - eps^2)^q`` with ``q`` fitted to the training data (so all targets
are O(1)); weights by Tikhonov-regularised least squares solved exactly by per-axis SVDs (condition
numbers reported, effective condition number bounded by ``1/tau^2``); Gaussian widths (one per axis)
and ``tau`` chosen by hold-out validation on random ``(eps, b)`` positions and velocity directions
evaluated by the full model (not used for fitting); the evaluation window then narrowed while the
truncation error stays below ``trunc_tol``.

Local force scale (accuracy figure). ``S(x, y, v) = |v| max_phi |f_inner(eps, b, phi)|``: the largest
film force any velocity direction of the same speed gives at that position, estimated by the full
model on ``n_dirs`` directions (a lower bound, so the relative error is conservative).

Decisions where the design is silent: ``eps_max`` (0.9) bounds the training domain; beyond it the
surrogate refuses (``contact="error"``, :class:`ersfd.ContactError`) or scales the position back onto
``eps_max`` (``contact="saturate"``, ``saturated=True``; the compiled path always does that). At
exactly ``eps = 0`` (and ``b = 0``) the surrogate returns the one-sided limit ``eps -> 0+``
(``b -> 0+``): the full model's boss contact switches there (``delta_k = max(0, .)``), so the force
is discontinuous on those measure-zero sets. The identity hash covers the damper parameters, film,
grid and file format.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from .params import ERSFDParams, Grid
from .result import ContactError, DamperResult, check_state, check_states
from .surrogate_fold import state_from_reduced
from .surrogate_nb import (
    _TAIL,
    AXIS,
    BLOCK,
    FORMAT,
    H_ATANH,
    H_C1,
    H_EPSMAX,
    H_FBLK,
    H_FORMAT,
    H_GAMMA,
    H_KIND,
    H_NBOSS,
    H_PBLK,
    H_Q,
    H_RINGK,
    H_THETA0,
    H_TOTAL,
    HEADER,
    KIND_HOMOGENEOUS,
    KIND_LINEAR,
    eval_all_nb,
    eval_forces_nb,
    eval_many_nb,
    forces_many_nb,
    h_min_many_nb,
    h_min_nb,
)
from .surrogate_rbf import Axis, TensorRBF, angle_axis, choose_window, even_axis, fit_tensor_rbf, to_even

__all__ = [
    "DATA_DIR",
    "ERSFDSurrogate",
    "SurrogateMismatch",
    "TrainSpec",
    "default_cache_dir",
    "differences",
    "eval_forces_nb",
    "for_params",
    "identity_hash",
    "load",
    "shipped",
    "shipped_path",
    "train",
]

#: Folder of the surrogates shipped in the package.
DATA_DIR = Path(__file__).with_name("data")
#: Films the surrogate supports and what it learns for them.
LINEAR_FILMS = ("2pi",)
#: Reference speed of the training states, m/s (any value: the outputs are homogeneous).
V_REF = 0.01


class SurrogateMismatch(ValueError):
    """A surrogate file was trained for other damper parameters, film or grid than requested."""


@dataclass(frozen=True)
class TrainSpec:
    """Training settings of one surrogate.

    Parameters
    ----------
    eps_max : float
        Largest eccentricity ratio of the training domain (and of the surrogate's validity).
    n_eps, n_b, n_phi : int
        Training nodes (= centres on the half periods): Chebyshev-Lobatto in ``eps`` and ``b``,
        uniform in ``phi``.
    n_val_pos, n_val_dir : int
        Hold-out validation set for the widths: random positions x velocity directions.
    widths : tuple of float
        Candidate Gaussian widths (in centre spacings), searched per axis.
    taus : tuple of float
        Candidate relative regularisations.
    trunc_tol : float
        Evaluation-window truncation tolerance, relative to the largest normalised target.
    seed : int
        Seed of the validation set.
    """

    eps_max: float = 0.9
    n_eps: int = 16
    n_b: int = 16
    n_phi: int = 48
    n_val_pos: int = 60
    n_val_dir: int = 12
    widths: tuple[float, ...] = (0.8, 1.0, 1.3)
    taus: tuple[float, ...] = (1e-11, 1e-9)
    trunc_tol: float = 2e-4
    seed: int = 20261213

    def __post_init__(self) -> None:
        if not 0 < self.eps_max < 1:
            raise ValueError(f"eps_max must lie in (0, 1); got {self.eps_max!r}")
        for name, lo in (("n_eps", 3), ("n_b", 3), ("n_phi", 8), ("n_val_pos", 1), ("n_val_dir", 2)):
            if int(getattr(self, name)) < lo:
                raise ValueError(f"TrainSpec.{name} must be >= {lo}; got {getattr(self, name)!r}")


def identity_hash(params: ERSFDParams, film: str, grid: Grid) -> str:
    """SHA-256 of (damper parameters, film, grid, file format): the identity a surrogate is trained for."""
    ident = {"format": FORMAT, "params": asdict(params), "film": film, "grid": [grid.n_theta, grid.n_z]}
    return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()


def _full_model(params: ERSFDParams, grid: Grid | None, film: str):
    from .ersfd_model import ERSFD

    return ERSFD(params, grid=grid, film=film, journal_force="inner", contact="error")


# ------------------------------------------------------------------------------------------------
# reduced coordinates of the training domain
# ------------------------------------------------------------------------------------------------
_EPS_FLOOR = 1e-7  # the eps -> 0+ node (the full model switches boss contact at exactly 0)
_B_FLOOR = 1e-9  # the b -> 0+ node (rad)


def _eps_from_x(x: np.ndarray, eps_max: float) -> np.ndarray:
    return np.tanh(np.asarray(x) * math.atanh(eps_max))


def _x_from_eps(eps: np.ndarray, eps_max: float) -> np.ndarray:
    return np.arctanh(np.asarray(eps)) / math.atanh(eps_max)


def _lobatto01(n: int) -> np.ndarray:
    return 0.5 * (1.0 - np.cos(np.pi * np.linspace(0.0, 1.0, n)))


def _targets(full, eps, b, phi) -> np.ndarray:
    """Folded-frame outputs per unit speed ``[fr, ft, fo_r, fo_t, p_in, p_out]`` at reduced points."""
    p = full.params
    x, y, vx, vy = state_from_reduced(eps, b, phi, V_REF, p.c1, p.theta0)
    r = full.evaluate_many(np.column_stack([x.ravel(), y.ravel(), vx.ravel(), vy.ravel()]))
    beta = p.theta0 + np.ravel(b)
    c, s = np.cos(beta), np.sin(beta)
    out = (
        np.stack(
            [
                r.Fx * c + r.Fy * s,
                -r.Fx * s + r.Fy * c,
                r.Fx_outer * c + r.Fy_outer * s,
                -r.Fx_outer * s + r.Fy_outer * c,
                r.p_max_inner,
                r.p_max_outer,
            ],
            axis=-1,
        )
        / V_REF
    )
    return out.reshape(*np.shape(x), 6)


def _fit_q(eps: np.ndarray, y: np.ndarray) -> float:
    """Exponent ``q`` of the scale ``(1 - eps^2)^q`` of targets ``y`` (eps first axis), least squares."""
    scale = np.abs(y).reshape(y.shape[0], -1).max(axis=1)
    ok = scale > 0
    if ok.sum() < 2:
        return 0.0
    return float(np.polyfit(np.log1p(-(eps[ok] ** 2)), np.log(scale[ok]), 1)[0])


@dataclass
class _Fit:
    rbf: TensorRBF
    val_max: float
    val_p99: float


def _search(
    axes_for, y, coords, val_y, val_scale, widths, taus, trunc_tol, use=slice(0, 2), log=None, what="RBF"
) -> _Fit:
    """Widths and tau minimising the max hold-out error of outputs ``use`` (relative to ``val_scale``);
    ``log`` is told each phase (the candidates are fits of the whole training set, seconds each)."""
    say = log or (lambda msg: None)
    best = None
    nd = len(coords)
    say(
        f"fitting the {what}: {len(widths) * len(taus)} isotropic width/tau candidates, then up to "
        f"{nd * len(widths)} per-axis refinements"
    )
    grid = [(w,) * nd for w in widths]  # isotropic first, then per-axis refinement around the best
    tried = {}

    def score(ws, tau):
        key = (ws, tau)
        if key not in tried:
            rbf = fit_tensor_rbf(axes_for(ws), y[..., use], tau=tau)
            pred = rbf.evaluate(*coords, full=True)
            err = np.linalg.norm(pred - val_y[:, use], axis=-1) / val_scale
            tried[key] = (float(err.max()), rbf)
        return tried[key][0]

    for ws in grid:
        for tau in taus:
            s = score(ws, tau)
            if best is None or s < best[0]:
                best = (s, ws, tau)
    say(
        f"fitting the {what}: best isotropic width {best[1][0]:g}, tau {best[2]:g} "
        f"(max error {best[0]:.2e}); refining per axis"
    )
    for d in range(nd):  # coordinate refinement
        for w in widths:
            ws = tuple(w if i == d else best[1][i] for i in range(nd))
            s = score(ws, best[2])
            if s < best[0]:
                best = (s, ws, best[2])
        say(f"fitting the {what}: axis {d + 1}/{nd} refined (max error {best[0]:.2e})")
    # evaluation cost: among the candidates within 10 % of the best error, the narrowest Gaussians
    # (the window grows with the width); the error floor of the kinked full-model data is reached
    # by several widths alike
    ok = [(float(np.prod(k[0])), v[0], k) for k, v in tried.items() if v[0] <= 1.1 * best[0]]
    _, _, (ws, tau) = min(ok)
    rbf = fit_tensor_rbf(axes_for(ws), y, tau=tau)
    rbf = choose_window(rbf, coords, trunc_tol * float(np.abs(y).max()))
    pred = rbf.evaluate(*coords)
    err = np.linalg.norm(pred[:, use] - val_y[:, use], axis=-1) / val_scale
    return _Fit(rbf, float(err.max()), float(np.percentile(err, 99)))


def train(
    params: ERSFDParams | None = None,
    grid: Grid | None = None,
    film: str = "pi",
    spec: TrainSpec | None = None,
    full=None,
    log=None,
) -> ERSFDSurrogate:
    """Train a surrogate on the full ERSFD model.

    Parameters
    ----------
    params : ERSFDParams, optional
        Damper (default: docs/design.md section 3 defaults).
    grid : Grid, optional
        Full-model grid (default: the model's default grid).
    film : {"pi", "2pi", "reynolds"}
        Cavitation rule.
    spec : TrainSpec, optional
        Training settings.
    full : object, optional
        A full model to train on instead of ``ERSFD(params, grid, film)`` (must have ``params``,
        ``grid``, ``film`` and ``evaluate_many``; tests pass an analytic stand-in).
    log : callable, optional
        Called with progress messages.

    Returns
    -------
    ERSFDSurrogate
    """
    spec = spec or TrainSpec()
    t0 = time.perf_counter()
    if full is None:
        full = _full_model(params if params is not None else ERSFDParams(), grid, film)
    p, film = full.params, full.film
    if spec.eps_max * p.c1 >= p.eps_limit * min(p.c1, p.c2):
        raise ValueError(
            f"eps_max = {spec.eps_max} reaches the full model's contact limit "
            f"(eps_limit = {p.eps_limit}, c1 = {p.c1}, c2 = {p.c2}); lower eps_max"
        )
    say = log or (lambda msg: None)
    gamma = p.gamma
    if p.n_boss % 2:
        # boss contact switches (force discontinuities) at beta = theta_k +- pi/2: on the fold's edges
        # only for an even n_boss; otherwise inside the folded domain, where the RBF smears them
        say(
            f"warning: n_boss = {p.n_boss} is odd: boss contact switches fall inside the folded "
            "domain; expect a larger surrogate error near them (check it with `gearcosim surrogate check`)"
        )
    xe = _lobatto01(spec.n_eps)
    eps_n = np.maximum(_eps_from_x(xe, spec.eps_max), _EPS_FLOOR)
    b_n = np.maximum(gamma * _lobatto01(spec.n_b), _B_FLOOR)
    phi_n = angle_axis(spec.n_phi, 1.0).centres
    E, B, P = np.meshgrid(eps_n, b_n, phi_n, indexing="ij")
    say(f"training data: {E.size} full-model states")
    Y = _targets(full, E, B, P)  # (ne, nb, nphi, 6)
    rng = np.random.default_rng(spec.seed)
    ve = rng.uniform(0.0, spec.eps_max, spec.n_val_pos)
    vb = rng.uniform(0.0, gamma, spec.n_val_pos)
    vphi = (
        rng.uniform(0, 2 * np.pi, spec.n_val_pos)[:, None]
        + 2 * np.pi * np.arange(spec.n_val_dir)[None, :] / spec.n_val_dir
    )
    vphi = (vphi + np.pi) % (2 * np.pi) - np.pi
    ve2, vb2 = np.repeat(ve, spec.n_val_dir), np.repeat(vb, spec.n_val_dir)
    say(f"validation data: {ve2.size} full-model states")
    VY = _targets(full, ve2, vb2, vphi.ravel())
    vscale = np.repeat(
        np.linalg.norm(VY[:, :2], axis=1).reshape(spec.n_val_pos, -1).max(axis=1), spec.n_val_dir
    )
    q = [
        _fit_q(eps_n, Y[..., 0:2]),
        _fit_q(eps_n, Y[..., 2:4]),
        _fit_q(eps_n, Y[..., 4]),
        _fit_q(eps_n, Y[..., 5]),
    ]
    g = 1.0 - eps_n**2
    norm = np.stack([g ** q[0], g ** q[0], g ** q[1], g ** q[1], g ** q[2], g ** q[3]], axis=-1)
    gv = 1.0 - ve2**2
    normv = np.stack([gv ** q[0], gv ** q[0], gv ** q[1], gv ** q[1], gv ** q[2], gv ** q[3]], axis=-1)
    Yn = Y / norm[:, None, None, :]
    VYn = VY / normv
    vscale_n = vscale / gv ** q[0]
    s_e = to_even(_x_from_eps(ve2, spec.eps_max))
    s_b = to_even(vb2 / gamma)

    def axes3(ws):
        return (even_axis(spec.n_eps, ws[0]), even_axis(spec.n_b, ws[1]), angle_axis(spec.n_phi, ws[2]))

    stats: dict = {}
    if film in LINEAR_FILMS:
        # C from the phi = 0 and phi = pi/2 columns: f(0) = -C[:, 0], f(pi/2) = -C[:, 1]
        i0 = int(np.argmin(np.abs(phi_n - 0.0)))
        i90 = int(np.argmin(np.abs(phi_n - np.pi / 2)))
        if not (np.isclose(phi_n[i0], 0.0) and np.isclose(phi_n[i90], np.pi / 2)):
            raise ValueError(f"TrainSpec.n_phi must be a multiple of 4 for the 2pi film; got {spec.n_phi}")
        f0, f90 = Yn[:, :, i0, :4], Yn[:, :, i90, :4]
        C = np.stack(
            [
                -f0[..., 0],
                -f90[..., 0],
                -f0[..., 1],
                -f90[..., 1],
                -f0[..., 2],
                -f90[..., 2],
                -f0[..., 3],
                -f90[..., 3],
            ],
            axis=-1,
        )
        cp, sp = np.cos(vphi.ravel()), np.sin(vphi.ravel())

        def axes2(ws):
            return (even_axis(spec.n_eps, ws[0]), even_axis(spec.n_b, ws[1]))

        # validation targets of C-model: the forces it predicts at phi; search on C directly via forces
        best = None
        say(f"fitting the damping RBF: {len(spec.widths) ** 2 * len(spec.taus)} width/tau candidates")
        for ws in [(a, b) for a in spec.widths for b in spec.widths]:
            for tau in spec.taus:
                rbf = fit_tensor_rbf(axes2(ws), C, tau=tau)
                c = rbf.evaluate(s_e, s_b, full=True)
                fr = -(c[:, 0] * cp + c[:, 1] * sp)
                ft = -(c[:, 2] * cp + c[:, 3] * sp)
                err = np.hypot(fr - VYn[:, 0], ft - VYn[:, 1]) / vscale_n
                if best is None or err.max() < best[0]:
                    best = (float(err.max()), ws, tau)
        frbf = fit_tensor_rbf(axes2(best[1]), C, tau=best[2])
        frbf = choose_window(frbf, (s_e, s_b), spec.trunc_tol * float(np.abs(C).max()))
        c = frbf.evaluate(s_e, s_b)
        err = np.hypot(-(c[:, 0] * cp + c[:, 1] * sp) - VYn[:, 0], -(c[:, 2] * cp + c[:, 3] * sp) - VYn[:, 1])
        stats["val_max_rel_error"] = float((err / vscale_n).max())
        stats["val_p99_rel_error"] = float(np.percentile(err / vscale_n, 99))
        pscale = np.abs(VYn[:, 4]).reshape(spec.n_val_pos, -1).max(axis=1).repeat(spec.n_val_dir)
        pfit = _search(
            axes3,
            Yn[..., 4:6],
            (s_e, s_b, vphi.ravel()),
            VYn[:, 4:6],
            pscale,
            spec.widths,
            spec.taus,
            spec.trunc_tol,
            use=slice(0, 1),
            log=say,
            what="p_max RBF",
        )
        prbf = pfit.rbf
    else:
        fit = _search(
            axes3,
            Yn,
            (s_e, s_b, vphi.ravel()),
            VYn,
            vscale_n,
            spec.widths,
            spec.taus,
            spec.trunc_tol,
            use=slice(0, 2),
            log=say,
            what="force RBF",
        )
        stats["val_max_rel_error"] = fit.val_max
        stats["val_p99_rel_error"] = fit.val_p99
        w = fit.rbf.weights
        frbf = TensorRBF(
            fit.rbf.axes,
            w[..., :4],
            fit.rbf.window,
            fit.rbf.cond,
            fit.rbf.cond_eff,
            fit.rbf.tau,
            fit.rbf.train_rms,
        )
        prbf = TensorRBF(
            fit.rbf.axes,
            w[..., 4:6],
            fit.rbf.window,
            fit.rbf.cond,
            fit.rbf.cond_eff,
            fit.rbf.tau,
            fit.rbf.train_rms,
        )
    stats.update(
        n_train=int(E.size),
        n_val=int(ve2.size),
        train_seconds=time.perf_counter() - t0,
        force_cond=frbf.cond,
        force_cond_eff=frbf.cond_eff,
        force_tau=frbf.tau,
        force_widths=[a.width for a in frbf.axes],
        force_window=list(frbf.window),
        force_train_rms_rel=frbf.train_rms / float(np.abs(frbf.weights).max() or 1.0),
        pmax_cond=prbf.cond,
        pmax_widths=[a.width for a in prbf.axes],
        pmax_window=list(prbf.window),
    )
    say(f"trained in {stats['train_seconds']:.1f} s: validation max error {stats['val_max_rel_error']:.2e}")
    return ERSFDSurrogate(
        params=p,
        grid=full.grid,
        film=film,
        eps_max=spec.eps_max,
        q=tuple(q),
        force_rbf=frbf,
        pmax_rbf=prbf,
        spec=spec,
        stats=stats,
    )


# ------------------------------------------------------------------------------------------------
# the surrogate
# ------------------------------------------------------------------------------------------------
def _block_arrays(rbf: TensorRBF) -> dict:
    """Compact storage of an RBF block: even axes keep only their half period ``s = 0 .. 1``."""
    w = rbf.weights
    for d, a in enumerate(rbf.axes):
        if a.even:
            w = np.take(w, np.arange(a.n // 2 - 0, a.n + 1) % a.n, axis=d)
    return {
        "weights": w,
        "n": [a.n for a in rbf.axes],
        "width": [a.width for a in rbf.axes],
        "even": [a.even for a in rbf.axes],
        "window": list(rbf.window),
        "cond": rbf.cond,
        "cond_eff": rbf.cond_eff,
        "tau": rbf.tau,
        "train_rms": rbf.train_rms,
    }


def _block_from_arrays(meta: dict, weights: np.ndarray) -> TensorRBF:
    axes = []
    w = weights
    for d, (n, width, even) in enumerate(zip(meta["n"], meta["width"], meta["even"], strict=True)):
        if even:
            a = Axis(start=-1.0, n=n, period=2.0, width=width, even=True)
            half = n // 2  # stored: centres n/2 .. n (s = 0 .. 1); rebuild s = -1 .. 1 - h
            idx = np.abs(np.arange(n) - half)  # |s| -> stored index
            w = np.take(w, idx, axis=d)
        else:
            a = angle_axis(n, width)
        axes.append(a)
    return TensorRBF(
        tuple(axes),
        np.ascontiguousarray(w),
        tuple(meta["window"]),
        meta["cond"],
        meta["cond_eff"],
        meta["tau"],
        meta["train_rms"],
    )


@dataclass
class ERSFDSurrogate:
    """A trained surrogate implementing the damper protocol :class:`ersfd.DamperModel` (``evaluate``,
    ``forces``, ``evaluate_many``; plus ``forces_many``).

    It satisfies the protocol structurally, with its own compiled paths (a cheap scalar ``forces``, a
    batched ``evaluate_many``), not through :class:`ersfd.damper_protocol.ReynoldsDamper`, whose
    methods go through a film solve per state.

    Build with :func:`train`, :func:`load`, :func:`shipped` or :func:`for_params`; choose the
    evaluation options with :meth:`configured`.
    """

    params: ERSFDParams
    grid: Grid
    film: str
    eps_max: float
    q: tuple[float, ...]
    force_rbf: TensorRBF
    pmax_rbf: TensorRBF
    spec: TrainSpec = field(default_factory=TrainSpec)
    stats: dict = field(default_factory=dict)
    journal_force: str = "inner"
    contact: str = "error"

    def __post_init__(self) -> None:
        if self.journal_force not in ("inner", "total"):
            raise ValueError(f"journal_force must be 'inner' or 'total'; got {self.journal_force!r}")
        if self.contact not in ("error", "saturate"):
            raise ValueError(f"contact must be 'error' or 'saturate'; got {self.contact!r}")
        self._packed = self._pack()
        self._geom = None

    # -- identity -----------------------------------------------------------------------------
    @property
    def hash(self) -> str:
        """:func:`identity_hash` of what this surrogate was trained for."""
        return identity_hash(self.params, self.film, self.grid)

    @property
    def n_centres(self) -> int:
        """Number of RBF centres of the force model."""
        return self.force_rbf.n_centres

    def configured(self, journal_force: str = "inner", contact: str = "error") -> ERSFDSurrogate:
        """The same trained surrogate with other evaluation options (no retraining)."""
        return ERSFDSurrogate(
            self.params,
            self.grid,
            self.film,
            self.eps_max,
            self.q,
            self.force_rbf,
            self.pmax_rbf,
            self.spec,
            self.stats,
            journal_force,
            contact,
        )

    def describe(self) -> dict:
        """JSON-able identity (parameters, grid, options, hash) for manifests."""
        return {
            "model": "ersfd-surrogate",
            "params": asdict(self.params),
            "grid": [self.grid.n_theta, self.grid.n_z],
            "film": self.film,
            "eps_max": self.eps_max,
            "journal_force": self.journal_force,
            "contact": self.contact,
            "hash": self.hash,
            "n_centres": self.n_centres,
        }

    # -- packed array for compiled code ------------------------------------------------------
    def _pack(self) -> np.ndarray:
        p = self.params
        blocks = [self.force_rbf, self.pmax_rbf]
        head = np.zeros(HEADER)
        head[H_FORMAT] = FORMAT
        head[H_KIND] = KIND_LINEAR if self.film in LINEAR_FILMS else KIND_HOMOGENEOUS
        head[H_C1], head[H_GAMMA], head[H_THETA0] = p.c1, p.gamma, p.theta0
        head[H_EPSMAX], head[H_ATANH] = self.eps_max, math.atanh(self.eps_max)
        head[H_Q : H_Q + 4] = self.q
        head[H_TOTAL] = 1.0 if self.journal_force == "total" else 0.0
        head[H_RINGK], head[H_NBOSS] = p.ring_stiffness, p.n_boss
        parts = [head]
        offset = HEADER
        for blk, rbf in zip((H_FBLK, H_PBLK), blocks, strict=True):
            axes = list(rbf.axes) + ([] if len(rbf.axes) == 3 else [None])
            for d, a in enumerate(axes):
                sl = slice(blk + AXIS * d, blk + AXIS * (d + 1))
                if a is None:
                    head[sl] = [1, 0.0, 1.0, 0.0, 0, 1.0]
                    continue
                winv = 1.0 / a.width**2
                m = rbf.window[d]
                if (m + 0.5) ** 2 * winv > 600.0:
                    raise ValueError(f"evaluation window {m} too wide for width {a.width} (underflow)")
                head[sl] = [a.n, a.start, a.step, winv, m, math.exp(-2.0 * winv)]
            w = np.moveaxis(np.asarray(rbf.weights, dtype=float), -1, 0)  # (n_out, n0, n1[, n2])
            if len(rbf.axes) == 3:
                m2, n2 = rbf.window[2], rbf.axes[2].n
                w = np.take(w, (np.arange(-m2, n2 + m2 + 1)) % n2, axis=3)
            else:
                w = w[..., None]
            head[blk + 3 * AXIS] = w.shape[0]
            head[blk + 3 * AXIS + 1] = offset
            w = np.ascontiguousarray(w).ravel()
            parts.append(w)
            offset += w.size
        assert BLOCK == 3 * AXIS + 2
        parts.append(np.zeros(_TAIL))
        return np.concatenate(parts)

    def packed(self) -> np.ndarray:
        """The 1-D float64 array that :func:`ersfd.surrogate_nb.eval_forces_nb` evaluates (a copy)."""
        return self._packed.copy()

    # -- evaluation --------------------------------------------------------------------------
    def geometry_array(self) -> np.ndarray:
        """The float64 array of the full model's film geometry that :func:`ersfd.surrogate_nb.h_min_nb`
        evaluates (``h_min``, exactly: the nodes and half nodes of both films), built once (the same
        object on every call: do not modify it)."""
        return self._geometry()

    def _geometry(self):
        if self._geom is None:
            from .geometry import ERSFDGeometry

            p = self.params
            g = ERSFDGeometry(p, self.grid.n_theta)
            inner = [
                (g.inner.theta_node, g.inner.boss_node, g.inner.alpha_node),
                (g.inner.theta_mid, g.inner.boss_mid, g.inner.alpha_mid),
            ]
            outer = [(g.outer.boss_node, g.outer.alpha_node), (g.outer.boss_mid, g.outer.alpha_mid)]
            th_in = np.concatenate([t.ravel() for t, _, _ in inner])
            th_b = p.theta0 + 2 * p.gamma * np.arange(p.n_boss)
            in_boss = np.concatenate([b.ravel() for _, b, _ in inner])
            in_alpha = np.concatenate([a.ravel() for _, _, a in inner])
            out_boss = np.concatenate([b.ravel() for b, _ in outer])
            out_alpha = np.concatenate([a.ravel() for _, a in outer])
            self._geom = np.concatenate(
                [
                    [p.c1, p.c2, p.R, math.cos(p.gamma), p.n_boss, th_in.size, out_boss.size],
                    np.cos(th_b),
                    np.sin(th_b),
                    np.cos(th_in),
                    np.sin(th_in),
                    in_boss,
                    np.cos(in_alpha),
                    out_boss,
                    np.cos(out_alpha),
                ]
            ).astype(np.float64)
        return self._geom

    def h_min(self, x: float, y: float) -> float:
        """Smallest film thickness over the full model's grid at position ``(x, y)`` (exact), m."""
        return float(h_min_nb(x, y, self._geometry()))

    def _refuse(self, x: float, y: float) -> None:
        eps = math.hypot(x, y) / self.params.c1
        if eps > self.eps_max and self.contact == "error":
            raise ContactError(
                f"journal at eps = e/c1 = {eps:.6g} is outside the surrogate's training range "
                f"eps <= eps_max = {self.eps_max} (x = {x!r}, y = {y!r} m). Use contact='saturate' to "
                "clamp onto eps_max, the full model (backend 'full'), or retrain with a larger eps_max."
            )

    def evaluate(self, x: float, y: float, vx: float, vy: float) -> DamperResult:
        """Film forces and measures at ``(x, y)`` (m), velocity ``(vx, vy)`` (m/s), as the full model."""
        x, y, vx, vy = check_state(x, y, vx, vy)
        self._refuse(x, y)
        r = eval_all_nb(x, y, vx, vy, self._packed)
        return DamperResult(
            Fx=r[0],
            Fy=r[1],
            eps=r[2],
            beta=r[3],
            h_min=self.h_min(r[11], r[12]),
            p_max_inner=r[4],
            p_max_outer=r[5],
            Fx_outer=r[6],
            Fy_outer=r[7],
            Fx_ring=r[8],
            Fy_ring=r[9],
            saturated=bool(r[10]),
        )

    def forces(self, x: float, y: float, vx: float, vy: float) -> tuple[float, float]:
        """Force on the journal ``(Fx, Fy)``, N (the cheap scalar path)."""
        if self.contact == "error":
            self._refuse(x, y)
        return eval_forces_nb(float(x), float(y), float(vx), float(vy), self._packed)

    def evaluate_many(self, X) -> DamperResult:
        """Evaluate an ``(n, 4)`` array of states ``[x, y, vx, vy]``; a result of arrays ``(n,)``."""
        X = check_states(X)
        if self.contact == "error" and X.shape[0]:
            eps = np.hypot(X[:, 0], X[:, 1]) / self.params.c1
            i = int(np.argmax(eps))
            if eps[i] > self.eps_max:
                self._refuse(X[i, 0], X[i, 1])
        R = eval_many_nb(X, self._packed)
        hmin = h_min_many_nb(np.ascontiguousarray(R[:, 11]), np.ascontiguousarray(R[:, 12]), self._geometry())
        return DamperResult(
            Fx=R[:, 0],
            Fy=R[:, 1],
            eps=R[:, 2],
            beta=R[:, 3],
            h_min=hmin,
            p_max_inner=R[:, 4],
            p_max_outer=R[:, 5],
            Fx_outer=R[:, 6],
            Fy_outer=R[:, 7],
            Fx_ring=R[:, 8],
            Fy_ring=R[:, 9],
            saturated=R[:, 10].astype(bool),
        )

    def forces_many(self, X) -> np.ndarray:
        """Forces on the journal of an ``(n, 4)`` array of states, shape ``(n, 2)``, N."""
        X = check_states(X)
        return forces_many_nb(X, self._packed)

    # -- persistence -------------------------------------------------------------------------
    def save(self, path: str | os.PathLike) -> Path:
        """Write the surrogate to an ``.npz`` file (parameters, film, grid, errors, hash, weights)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fb, pb = _block_arrays(self.force_rbf), _block_arrays(self.pmax_rbf)
        meta = {
            "format": FORMAT,
            "hash": self.hash,
            "params": asdict(self.params),
            "film": self.film,
            "grid": [self.grid.n_theta, self.grid.n_z],
            "eps_max": self.eps_max,
            "q": list(self.q),
            "spec": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self.spec).items()},
            "stats": self.stats,
            "n_centres": self.n_centres,
            "force_block": {k: v for k, v in fb.items() if k != "weights"},
            "pmax_block": {k: v for k, v in pb.items() if k != "weights"},
        }
        np.savez_compressed(
            path,
            meta=np.array(json.dumps(meta)),
            force_weights=fb["weights"],
            pmax_weights=pb["weights"],
            training_error=np.array(
                [self.stats.get("val_max_rel_error", np.nan), self.stats.get("val_p99_rel_error", np.nan)]
            ),
            n_centres=np.array(self.n_centres),
            hash=np.array(self.hash),
        )
        return path


#: Relative difference below which two float parameters are the same in :func:`load` (the rounding of
#: one value written two ways: ``h_boss_mm = 0.18`` gives 0.18 / 1e3 = 0.00017999999999999998 m,
#: ``h_boss = 0.00018`` gives 0.00018 m). The identity hash stays exact.
PARAM_RTOL = 1e-12


def _same(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or math.isclose(a, b, rel_tol=PARAM_RTOL, abs_tol=0.0)
    return a == b


def _params_diff(a: ERSFDParams, b: ERSFDParams) -> list[str]:
    """``name: file A, requested B`` for every parameter that differs by more than the rounding
    :data:`PARAM_RTOL` (SI; numbers to 6 digits, so 0.18 mm reads 0.00018, not 0.00017999999999999998)."""

    def text(v: object) -> str:
        return f"{v:.6g}" if isinstance(v, float) else repr(v)

    return [
        f"{f.name}: file {text(getattr(a, f.name))}, requested {text(getattr(b, f.name))}"
        for f in fields(a)
        if not _same(getattr(a, f.name), getattr(b, f.name))
    ]


def differences(
    trained: ERSFDParams,
    trained_film: str,
    trained_grid: Grid,
    params: ERSFDParams | None = None,
    film: str | None = None,
    grid: Grid | None = None,
) -> list[str]:
    """What differs between the settings a surrogate was trained for and requested ones.

    Parameters
    ----------
    trained, trained_film, trained_grid : ERSFDParams, str, Grid
        The surrogate's (``sur.params``, ``sur.film``, ``sur.grid``).
    params, film, grid : optional
        The requested settings; None: not compared.

    Returns
    -------
    list of str
        ``"name: file A, requested B"`` per differing parameter (floats within :data:`PARAM_RTOL` are
        equal), then film and grid; empty when the surrogate fits.
    """
    diffs = _params_diff(trained, params) if params is not None else []
    if film is not None and film != trained_film:
        diffs.append(f"film: file {trained_film!r}, requested {film!r}")
    if grid is not None and grid != trained_grid:
        diffs.append(f"grid: file {trained_grid}, requested {grid}")
    return diffs


def load(
    path: str | os.PathLike,
    params: ERSFDParams | None = None,
    film: str | None = None,
    grid: Grid | None = None,
) -> ERSFDSurrogate:
    """Load a surrogate file; refuse it if it was trained for other ``params``, ``film`` or ``grid``.

    Raises
    ------
    SurrogateMismatch
        Naming every differing parameter (file value, requested value).
    """
    path = Path(path)
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        fw, pw = z["force_weights"], z["pmax_weights"]
    if meta.get("format") != FORMAT:
        raise SurrogateMismatch(
            f"{path}: file format {meta.get('format')!r}, this code reads {FORMAT}; "
            "retrain it (gearcosim surrogate train)"
        )
    fp = ERSFDParams(**meta["params"])
    fg = Grid(*meta["grid"])
    if identity_hash(fp, meta["film"], fg) != meta["hash"]:
        raise SurrogateMismatch(f"{path}: stored hash does not match its parameters (corrupt file)")
    diffs = differences(fp, meta["film"], fg, params, film, grid)
    if diffs:
        raise SurrogateMismatch(
            f"{path} was trained for other damper settings; differing: "
            + "; ".join(diffs)
            + ". Retrain (for_params(..., retrain=True) or "
            "`gearcosim surrogate train --set KEY=VALUE`)."
        )
    spec_d = meta.get("spec", {})
    spec = TrainSpec(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in spec_d.items()})
    return ERSFDSurrogate(
        params=fp,
        grid=fg,
        film=meta["film"],
        eps_max=meta["eps_max"],
        q=tuple(meta["q"]),
        force_rbf=_block_from_arrays(meta["force_block"], fw),
        pmax_rbf=_block_from_arrays(meta["pmax_block"], pw),
        spec=spec,
        stats=meta["stats"],
    )


# ------------------------------------------------------------------------------------------------
# shipped files and the cache
# ------------------------------------------------------------------------------------------------
def shipped_path(h_boss: float, film: str = "pi") -> Path:
    """Path of the shipped surrogate for boss thickness ``h_boss`` (m), default other parameters."""
    return DATA_DIR / f"ersfd_{film}_hboss{h_boss * 1e3:.2f}mm.npz"


def shipped(h_boss: float = 0.20e-3, film: str = "pi") -> ERSFDSurrogate:
    """The shipped surrogate for ``h_boss`` (m; 0.15, 0.20 or 0.25 mm) with the default other parameters."""
    path = shipped_path(h_boss, film)
    if not path.exists():
        have = sorted(p.name for p in DATA_DIR.glob("*.npz"))
        raise FileNotFoundError(
            f"no shipped surrogate for h_boss = {h_boss!r} m, film {film!r} "
            f"({path.name}); shipped: {have}. Use for_params(params, retrain=True)."
        )
    return load(path, params=ERSFDParams(h_boss=h_boss), film=film)


def default_cache_dir() -> Path:
    """``<cache>/surrogates``: ``<cache>`` is ``$GEARCOSIM_CACHE``, else ``$XDG_CACHE_HOME/gearcosim``,
    else ``~/.cache/gearcosim`` (empty variables count as unset; the rule of gearcosim's FMU cache,
    ``gearcosim.builtin.build.cache_root``, which this kernel package cannot import)."""
    root = os.environ.get("GEARCOSIM_CACHE")
    if not root:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = os.path.join(xdg or os.path.join(os.path.expanduser("~"), ".cache"), "gearcosim")
    return Path(root).expanduser() / "surrogates"


def for_params(
    params: ERSFDParams | None = None,
    film: str = "pi",
    grid: Grid | None = None,
    cache_dir: str | os.PathLike | None = None,
    retrain: bool = False,
    spec: TrainSpec | None = None,
    log=None,
    shipped_dirs: Sequence[str | os.PathLike] | None = None,
) -> ERSFDSurrogate:
    """The surrogate for ``params``: a shipped file, else one in the cache, else trained when ``retrain``.

    ``shipped_dirs`` are the folders searched for shipped files (default: :data:`DATA_DIR`). An FMU
    passes its own ``resources/ersfd/data`` first: in a host that loaded an FMU before, ``ersfd``
    may have been imported from an extraction folder that is gone.

    Raises
    ------
    SurrogateMismatch
        No stored surrogate matches and ``retrain`` is false (the message names the differences
        from the closest shipped file).
    """
    from .ersfd_model import ERSFD

    params = params if params is not None else ERSFDParams()
    grid = grid if grid is not None else ERSFD.default_grid
    h = identity_hash(params, film, grid)
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    dirs = [Path(d) for d in shipped_dirs] if shipped_dirs is not None else [DATA_DIR]
    shipped_files = [f for d in dirs for f in sorted(d.glob("*.npz"))]
    candidates = [*shipped_files, cache / f"ersfd_{film}_{h[:16]}.npz"]
    for path in candidates:
        if not path.exists():
            continue
        with np.load(path, allow_pickle=False) as z:
            if str(z["hash"]) == h:
                return load(path, params=params, film=film, grid=grid)
    if retrain:
        sur = train(params, grid, film, spec=spec, log=log)
        sur.save(cache / f"ersfd_{film}_{h[:16]}.npz")
        return sur
    nearest = shipped_path(params.h_boss if params.h_boss in (0.15e-3, 0.20e-3, 0.25e-3) else 0.20e-3)
    nearest = next((d / nearest.name for d in dirs if (d / nearest.name).exists()), nearest)
    detail = ""
    if nearest.exists():
        with np.load(nearest, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
        d = _params_diff(ERSFDParams(**meta["params"]), params)
        if meta["film"] != film:
            d.append(f"film: file {meta['film']!r}, requested {film!r}")
        if Grid(*meta["grid"]) != grid:
            d.append(f"grid: file {Grid(*meta['grid'])}, requested {grid}")
        detail = f" Closest shipped file {nearest.name} differs in: " + "; ".join(d) + "."
    raise SurrogateMismatch(
        f"no trained surrogate for these damper settings (hash {h[:16]}) in the package "
        f"({', '.join(str(d) for d in dirs)}) or in {cache}.{detail} Pass retrain=True (or run "
        "`gearcosim surrogate train`)."
    )
