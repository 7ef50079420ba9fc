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
        full = full_model(params if params is not None else ERSFDParams(), grid, film)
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
