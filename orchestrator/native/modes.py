"""Modes of the gear pair on its dampers: the dampers linearised about the static journal positions.

The damped linear system ``M q'' + (C + C_d) q' + (K + K_d) q = 0`` of ``gearpair.modal`` with the
2 x 2 stiffness ``K_d`` and damping ``C_d`` of each damper (``ersfd.coefficients.linearise``: small-
perturbation finite differences of the full model about the journal's static position, at rest) on
its journal: the body centre with ``support = "parallel"``, the journal DOFs with ``"series"``. Its
complex eigenvalues ``s`` give the damped frequencies ``|s| / 2 pi`` and damping ratios
``-Re(s) / |s|`` of every mode (the state-space eigenproblem of ``gearpair.modal_analysis``).

Which force is linearised: the damper's own ``journal_force`` (the ``"total"`` force, ring and both
films, which series requires; the inner film alone, ``parts["inner_film"]``, for the source's
``"inner"``). A mode is a *lateral* (support) mode when more than half of its kinetic energy (undamped shape,
``m_i phi_i^2``) is in the lateral translations ``x, y`` of the bodies and journals.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "DEGENERATE_REL",
    "LATERAL_SHARE",
    "DamperModes",
    "damper_modes",
    "lateral_share",
    "lowest_lateral",
]

#: Kinetic-energy share in lateral translations above which a mode counts as lateral (support) mode.
LATERAL_SHARE = 0.5


@dataclass(frozen=True)
class DamperModes:
    """Modes of the pair with linearised dampers.

    Attributes
    ----------
    modes : gearpair.ModalResult
        Frequencies (Hz), damping ratios, shapes (rigid rotation apart).
    lateral : ndarray (n_modes,)
        Kinetic-energy share of each mode in the lateral translations (-).
    journals : dict
        Per journal (``"p"``, ``"g"``): ``x0, y0`` (m, the static position linearised about),
        ``stiffness`` and ``damping`` (2 x 2, N/m and N s/m) of the force that acts on the journal.
    force : str
        ``"total"`` or ``"inner_film"``: which part was used.
    K, C : ndarray (4, 4)
        The dampers' stiffness (N/m) and damping (N s/m) on the two journals (``modal_analysis``'s
        ``film_K``, ``film_C``).
    """

    modes: Any
    lateral: np.ndarray
    journals: dict[str, dict[str, Any]]
    force: str
    K: np.ndarray
    C: np.ndarray

    def lowest_lateral(self) -> int | None:
        """Index of the lowest lateral mode (share above :data:`LATERAL_SHARE`), None if none.

        Modes whose damped frequencies agree with the lowest lateral one to :data:`DEGENERATE_REL`
        form one degenerate group (x and y of one journal, say); of the group the least damped is
        reported, the mode that decides the response, so the pick does not depend on the order in
        which rounding puts the group's members."""
        return lowest_lateral(self.modes.f_hz, self.modes.zeta, self.lateral)


#: Relative frequency difference below which two modes count as one degenerate group.
DEGENERATE_REL = 1e-6


def lowest_lateral(f_hz: np.ndarray, zeta: np.ndarray, lateral: np.ndarray) -> int | None:
    """Index of the least damped of the lowest group of lateral modes (``DamperModes.lowest_lateral``).

    Parameters
    ----------
    f_hz, zeta : ndarray (n_modes,)
        Damped frequencies (Hz) and damping ratios (-), sorted by frequency.
    lateral : ndarray (n_modes,)
        Kinetic-energy share of each mode in the lateral translations (-).
    """
    idx = np.flatnonzero(np.asarray(lateral) > LATERAL_SHARE)
    if not len(idx):
        return None
    f0 = f_hz[idx[0]]
    group = [i for i in idx if abs(f_hz[i] - f0) <= DEGENERATE_REL * f0]
    return int(min(group, key=lambda i: (zeta[i], i)))


def lateral_share(result: Any, pair: Any) -> np.ndarray:
    """Kinetic-energy share ``sum_lateral m_i |phi_i|^2 / sum_i m_i |phi_i|^2`` of each damped mode
    (``result.damped_shapes``, the shape that belongs to that mode's frequency and damping; masses
    and inertias of ``pair``) in the lateral translations ``x, y``."""
    names = result.dof_names
    lateral = [i for i, n in enumerate(names) if n.split("_")[0] in ("x", "y", "xj", "yj")]
    return result.damped_energy_share()[lateral].sum(axis=0)


def damper_modes(
    pair: Any,
    damper_p: Any | None,
    damper_g: Any | None,
    extra_K: np.ndarray | None = None,
    extra_C: np.ndarray | None = None,
) -> DamperModes:
    """Modes of ``pair`` (``gearpair.GearPair``) with the two dampers linearised on their journals.

    Parameters
    ----------
    pair : gearpair.GearPair
    damper_p, damper_g : ersfd damper or None
        The dampers on the pinion and gear journals (``ersfd.ERSFD``, ``ersfd.FLSFD`` or a surrogate);
        None for no damper there.
    extra_K, extra_C : ndarray (4, 4), optional
        Linear stiffness (N/m) and damping (N s/m) added on the journals (``gear modes --film-k``).

    Raises
    ------
    ersfd.ContactError
        A static journal position (or its finite-difference neighbours) at or beyond the contact limit.
    """
    from ersfd.coefficients import linearise
    from gearpair import modal_analysis

    y0 = pair.static_equilibrium()
    K = np.zeros((4, 4))
    C = np.zeros((4, 4))
    journals: dict[str, dict[str, Any]] = {}
    force = "total"
    for k, (body, damper) in enumerate((("p", damper_p), ("g", damper_g))):
        if damper is None:
            continue
        ix, iy = pair.journal_index[body][:2]
        x0, y0_ = float(y0[ix]), float(y0[iy])
        coef = linearise(damper, x0, y0_)
        part = "inner_film" if getattr(damper, "journal_force", "total") == "inner" else "total"
        force = part
        Kd, Cd = coef.parts[part] if part in coef.parts else (coef.stiffness, coef.damping)
        K[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = Kd
        C[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = Cd
        journals[body] = {"x0": x0, "y0": y0_, "stiffness": np.asarray(Kd), "damping": np.asarray(Cd)}
    if extra_K is not None:
        K = K + extra_K
    if extra_C is not None:
        C = C + extra_C
    res = modal_analysis(pair, K, C)
    return DamperModes(modes=res, lateral=lateral_share(res, pair), journals=journals, force=force, K=K, C=C)
