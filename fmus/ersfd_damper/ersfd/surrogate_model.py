"""The trained surrogate of the ERSFD film forces (:class:`ERSFDSurrogate`: evaluation, the packed
array of the compiled paths, its file), its training settings (:class:`TrainSpec`) and identity
(:func:`identity_hash`). What it learns and how: :mod:`ersfd.surrogate`; training:
:mod:`ersfd.surrogate_train`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .params import ERSFDParams, Grid
from .result import ContactError, DamperResult, check_state, check_states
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
from .surrogate_rbf import Axis, TensorRBF, angle_axis

__all__ = [
    "LINEAR_FILMS",
    "V_REF",
    "ERSFDSurrogate",
    "SurrogateMismatch",
    "TrainSpec",
    "block_from_arrays",
    "identity_hash",
]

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


def block_from_arrays(meta: dict, weights: np.ndarray) -> TensorRBF:
    """The RBF block of a file's ``meta`` block entry and stored ``weights`` (the inverse of the
    storage in :meth:`ERSFDSurrogate.save`)."""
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
