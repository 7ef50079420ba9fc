"""Training of the ERSFD film-force surrogate on the full model (:func:`train`); what is learnt and
how: :mod:`ersfd.surrogate`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .params import ERSFDParams, Grid
from .surrogate_fold import state_from_reduced
from .surrogate_model import LINEAR_FILMS, V_REF, ERSFDSurrogate, TrainSpec
from .surrogate_rbf import TensorRBF, angle_axis, choose_window, even_axis, fit_tensor_rbf, to_even

__all__ = ["full_model", "train"]


def full_model(params: ERSFDParams, grid: Grid | None, film: str):
    """The full ERSFD model a surrogate of ``params`` (on ``grid``, ``film``) is trained on: the inner
    film's force on the journal, contact refused."""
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
    axes_for,
    y: np.ndarray,
    coords: tuple[np.ndarray, ...],
    val_y: np.ndarray,
    val_scale: np.ndarray,
    *,
    widths: tuple[float, ...],
    taus: tuple[float, ...],
    trunc_tol: float,
    use: slice = slice(0, 2),
    log=None,
    what: str = "RBF",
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


@dataclass
class _Samples:
    """Training and hold-out data of a surrogate, normalised by ``(1 - eps^2)^q`` (per unit speed).

    Attributes
    ----------
    q : list of float
        Exponents of the normalisation of ``[fr, ft]``, ``[fo_r, fo_t]``, ``p_in``, ``p_out``.
    phi_n : ndarray (n_phi,)
        Training nodes of the velocity direction, rad.
    y : ndarray (n_eps, n_b, n_phi, 6)
        Normalised training targets (N s/m, Pa s/m).
    coords : (s_e, s_b, phi)
        Hold-out points in the RBF coordinates (``phi`` in rad).
    val_y : ndarray (n_val, 6)
        Normalised hold-out targets.
    val_scale : ndarray (n_val,)
        Normalised force scale of each hold-out point (its position's largest force), N s/m.
    n_train, n_val : int
        Full-model states of the training and of the hold-out set.
    """

    q: list[float]
    phi_n: np.ndarray
    y: np.ndarray
    coords: tuple[np.ndarray, np.ndarray, np.ndarray]
    val_y: np.ndarray
    val_scale: np.ndarray
    n_train: int
    n_val: int


def _check_trainable(p: ERSFDParams, spec: TrainSpec, say) -> None:
    """Refuse a training domain reaching the contact limit; warn of an odd ``n_boss``."""
    if spec.eps_max * p.c1 >= p.eps_limit * min(p.c1, p.c2):
        raise ValueError(
            f"eps_max = {spec.eps_max} reaches the full model's contact limit "
            f"(eps_limit = {p.eps_limit}, c1 = {p.c1}, c2 = {p.c2}); lower eps_max"
        )
    if p.n_boss % 2:
        # boss contact switches (force discontinuities) at beta = theta_k +- pi/2: on the fold's edges
        # only for an even n_boss; otherwise inside the folded domain, where the RBF smears them
        say(
            f"warning: n_boss = {p.n_boss} is odd: boss contact switches fall inside the folded "
            "domain; expect a larger surrogate error near them (check it with `gearcosim surrogate check`)"
        )


def _training_states(full, spec: TrainSpec, say) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The training nodes ``eps_n``, ``phi_n`` (rad) and the targets ``(n_eps, n_b, n_phi, 6)``."""
    xe = _lobatto01(spec.n_eps)
    eps_n = np.maximum(_eps_from_x(xe, spec.eps_max), _EPS_FLOOR)
    b_n = np.maximum(full.params.gamma * _lobatto01(spec.n_b), _B_FLOOR)
    phi_n = angle_axis(spec.n_phi, 1.0).centres
    E, B, P = np.meshgrid(eps_n, b_n, phi_n, indexing="ij")
    say(f"training data: {E.size} full-model states")
    return eps_n, phi_n, _targets(full, E, B, P)


def _validation_states(full, spec: TrainSpec, say) -> tuple[np.ndarray, ...]:
    """The hold-out states ``eps``, ``b`` (rad), ``phi`` (rad), their targets and force scales."""
    gamma = full.params.gamma
    rng = np.random.default_rng(spec.seed)
    ve = rng.uniform(0.0, spec.eps_max, spec.n_val_pos)
    vb = rng.uniform(0.0, gamma, spec.n_val_pos)
    vphi = (
        rng.uniform(0, 2 * np.pi, spec.n_val_pos)[:, None]
        + 2 * np.pi * np.arange(spec.n_val_dir)[None, :] / spec.n_val_dir
    )
    vphi = ((vphi + np.pi) % (2 * np.pi) - np.pi).ravel()
    ve2, vb2 = np.repeat(ve, spec.n_val_dir), np.repeat(vb, spec.n_val_dir)
    say(f"validation data: {ve2.size} full-model states")
    VY = _targets(full, ve2, vb2, vphi)
    vscale = np.repeat(
        np.linalg.norm(VY[:, :2], axis=1).reshape(spec.n_val_pos, -1).max(axis=1), spec.n_val_dir
    )
    return ve2, vb2, vphi, VY, vscale


def _norm(g: np.ndarray, q: list[float]) -> np.ndarray:
    """The scales ``g^q`` of the six outputs, ``g = 1 - eps^2``."""
    return np.stack([g ** q[0], g ** q[0], g ** q[1], g ** q[1], g ** q[2], g ** q[3]], axis=-1)


def _samples(full, spec: TrainSpec, say) -> _Samples:
    """The full model's training and hold-out data, normalised (:class:`_Samples`)."""
    eps_n, phi_n, Y = _training_states(full, spec, say)
    ve2, vb2, vphi, VY, vscale = _validation_states(full, spec, say)
    q = [
        _fit_q(eps_n, Y[..., 0:2]),
        _fit_q(eps_n, Y[..., 2:4]),
        _fit_q(eps_n, Y[..., 4]),
        _fit_q(eps_n, Y[..., 5]),
    ]
    norm = _norm(1.0 - eps_n**2, q)
    gv = 1.0 - ve2**2
    normv = _norm(gv, q)
    s_e = to_even(_x_from_eps(ve2, spec.eps_max))
    s_b = to_even(vb2 / full.params.gamma)
    return _Samples(
        q=q,
        phi_n=phi_n,
        y=Y / norm[:, None, None, :],
        coords=(s_e, s_b, vphi),
        val_y=VY / normv,
        val_scale=vscale / gv ** q[0],
        n_train=int(Y[..., 0].size),
        n_val=int(ve2.size),
    )


def _axes_for(spec: TrainSpec, angle: bool):
    """The centre axes of widths ``ws``: ``(eps, b)``, and ``phi`` if ``angle``."""

    def axes(ws):
        ab = (even_axis(spec.n_eps, ws[0]), even_axis(spec.n_b, ws[1]))
        return (*ab, angle_axis(spec.n_phi, ws[2])) if angle else ab

    return axes


def _damping_targets(s: _Samples, spec: TrainSpec) -> np.ndarray:
    """The damping coefficients ``C`` (n_eps, n_b, 8) of a linear film from the phi = 0 and phi = pi/2
    columns: ``f(0) = -C[:, 0]``, ``f(pi/2) = -C[:, 1]``."""
    i0 = int(np.argmin(np.abs(s.phi_n - 0.0)))
    i90 = int(np.argmin(np.abs(s.phi_n - np.pi / 2)))
    if not (np.isclose(s.phi_n[i0], 0.0) and np.isclose(s.phi_n[i90], np.pi / 2)):
        raise ValueError(f"TrainSpec.n_phi must be a multiple of 4 for the 2pi film; got {spec.n_phi}")
    f0, f90 = s.y[:, :, i0, :4], s.y[:, :, i90, :4]
    return np.stack(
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


def _damping_error(c: np.ndarray, s: _Samples) -> np.ndarray:
    """Hold-out force error (normalised, N s/m) of the damping coefficients ``c`` at the hold-out points."""
    cp, sp = np.cos(s.coords[2]), np.sin(s.coords[2])
    return np.hypot(
        -(c[:, 0] * cp + c[:, 1] * sp) - s.val_y[:, 0], -(c[:, 2] * cp + c[:, 3] * sp) - s.val_y[:, 1]
    )


def _fit_damping(C: np.ndarray, s: _Samples, spec: TrainSpec, say) -> tuple[TensorRBF, dict]:
    """The RBF of the damping coefficients ``C`` over ``(eps, b)`` (widths and tau of the least max
    hold-out force error) and its hold-out errors."""
    axes2 = _axes_for(spec, angle=False)
    s_e, s_b = s.coords[:2]
    # validation targets of C-model: the forces it predicts at phi; search on C directly via forces
    best = None
    say(f"fitting the damping RBF: {len(spec.widths) ** 2 * len(spec.taus)} width/tau candidates")
    for ws in [(a, b) for a in spec.widths for b in spec.widths]:
        for tau in spec.taus:
            rbf = fit_tensor_rbf(axes2(ws), C, tau=tau)
            err = _damping_error(rbf.evaluate(s_e, s_b, full=True), s) / s.val_scale
            if best is None or err.max() < best[0]:
                best = (float(err.max()), ws, tau)
    frbf = fit_tensor_rbf(axes2(best[1]), C, tau=best[2])
    frbf = choose_window(frbf, (s_e, s_b), spec.trunc_tol * float(np.abs(C).max()))
    err = _damping_error(frbf.evaluate(s_e, s_b), s)
    stats = {
        "val_max_rel_error": float((err / s.val_scale).max()),
        "val_p99_rel_error": float(np.percentile(err / s.val_scale, 99)),
    }
    return frbf, stats


def _fit_linear(s: _Samples, spec: TrainSpec, say) -> tuple[TensorRBF, TensorRBF, dict]:
    """A linear film's force RBF (damping coefficients over ``(eps, b)``), ``p_max`` RBF and errors."""
    frbf, stats = _fit_damping(_damping_targets(s, spec), s, spec, say)
    pscale = np.abs(s.val_y[:, 4]).reshape(spec.n_val_pos, -1).max(axis=1).repeat(spec.n_val_dir)
    pfit = _search(
        _axes_for(spec, angle=True),
        s.y[..., 4:6],
        s.coords,
        s.val_y[:, 4:6],
        pscale,
        widths=spec.widths,
        taus=spec.taus,
        trunc_tol=spec.trunc_tol,
        use=slice(0, 1),
        log=say,
        what="p_max RBF",
    )
    return frbf, pfit.rbf, stats


def _columns(rbf: TensorRBF, cols: slice) -> TensorRBF:
    """The outputs ``cols`` of ``rbf``."""
    return TensorRBF(
        rbf.axes, rbf.weights[..., cols], rbf.window, rbf.cond, rbf.cond_eff, rbf.tau, rbf.train_rms
    )


def _fit_nonlinear(s: _Samples, spec: TrainSpec, say) -> tuple[TensorRBF, TensorRBF, dict]:
    """A cavitated film's force and ``p_max`` RBFs over ``(eps, b, phi)`` (one fit) and errors."""
    fit = _search(
        _axes_for(spec, angle=True),
        s.y,
        s.coords,
        s.val_y,
        s.val_scale,
        widths=spec.widths,
        taus=spec.taus,
        trunc_tol=spec.trunc_tol,
        use=slice(0, 2),
        log=say,
        what="force RBF",
    )
    stats = {"val_max_rel_error": fit.val_max, "val_p99_rel_error": fit.val_p99}
    return _columns(fit.rbf, slice(None, 4)), _columns(fit.rbf, slice(4, 6)), stats


def _rbf_stats(frbf: TensorRBF, prbf: TensorRBF) -> dict:
    """Conditioning, widths and windows of the force and ``p_max`` RBFs."""
    return dict(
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
        full = full_model(params if params is not None else ERSFDParams(), grid, film)
    p, film = full.params, full.film
    say = log or (lambda msg: None)
    _check_trainable(p, spec, say)
    s = _samples(full, spec, say)
    frbf, prbf, stats = (_fit_linear if film in LINEAR_FILMS else _fit_nonlinear)(s, spec, say)
    stats.update(
        n_train=s.n_train, n_val=s.n_val, train_seconds=time.perf_counter() - t0, **_rbf_stats(frbf, prbf)
    )
    say(f"trained in {stats['train_seconds']:.1f} s: validation max error {stats['val_max_rel_error']:.2e}")
    return ERSFDSurrogate(
        params=p,
        grid=full.grid,
        film=film,
        eps_max=spec.eps_max,
        q=tuple(s.q),
        force_rbf=frbf,
        pmax_rbf=prbf,
        spec=spec,
        stats=stats,
    )
