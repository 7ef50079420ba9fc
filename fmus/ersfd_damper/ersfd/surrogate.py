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

Where. This module is the surrogate's front: the files (:func:`load`, :func:`shipped`, the cache and
:func:`for_params`); the object and its evaluation are :mod:`ersfd.surrogate_model`, the training
:mod:`ersfd.surrogate_train`, the compiled kernels :mod:`ersfd.surrogate_nb` (all re-exported here).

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

import json
import math
import os
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path

import numpy as np

from .params import ERSFDParams, Grid
from .surrogate_model import ERSFDSurrogate, SurrogateMismatch, TrainSpec, block_from_arrays, identity_hash
from .surrogate_nb import FORMAT, eval_forces_nb
from .surrogate_train import full_model, train

__all__ = [
    "DATA_DIR",
    "ERSFDSurrogate",
    "SurrogateMismatch",
    "TrainSpec",
    "default_cache_dir",
    "differences",
    "eval_forces_nb",
    "for_params",
    "full_model",
    "identity_hash",
    "load",
    "shipped",
    "shipped_path",
    "train",
]

#: Folder of the surrogates shipped in the package.
DATA_DIR = Path(__file__).with_name("data")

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
        force_rbf=block_from_arrays(meta["force_block"], fw),
        pmax_rbf=block_from_arrays(meta["pmax_block"], pw),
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
