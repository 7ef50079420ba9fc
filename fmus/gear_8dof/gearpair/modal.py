"""Linearised modal analysis: natural frequencies, damping ratios, mode shapes, Campbell, criticals.

The model is linearised in drive contact with the mesh at its mean stiffness k_m (docs/design.md section
5); film
stiffness and damping of the dampers may be added as linear matrices (4 x 4 on [x_p, y_p, x_g, y_g], or
8 x 8). The rigid rotation mode (zero frequency: the pair turning as a whole, mesh undeformed) is
decoupled exactly (K phi_r = C phi_r = 0, also with film matrices, which act on translations only): it is
reported apart (``ModalResult.rigid_mode``) and the 7 flexible modes are found in the M-orthogonal
complement, by a complex state-space eigenproblem (damped frequencies ``|s|/2pi``, damping ratios
``-Re s/|s|``) and by the real undamped problem for real mode shapes.

The linear model has no gyroscopic or speed-dependent terms (the source's equations have none), so on a
Campbell diagram the modes are horizontal lines; with speed-dependent film matrices pass a callable.
A critical speed is where an excitation order ``k`` of the mesh frequency (``k z_p rpm / 60``) crosses
a mode: ``rpm = 60 f / (k z_p)``.

With ``support = "series"`` the model has 12 coordinates (``SERIES_DOF_NAMES``: the 8 of the bodies,
then the journals ``xj_p, yj_p, xj_g, yj_g``) and 11 flexible modes; the 4 x 4 film matrices then act
on the journals (where the dampers are), 12 x 12 matrices on everything.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .linear import matrices, rigid_mode

FilmMatrices = Callable[[float], tuple[np.ndarray | None, np.ndarray | None]]

DOF_NAMES = ("x_p", "y_p", "z_p", "theta_p", "x_g", "y_g", "z_g", "theta_g")
SERIES_DOF_NAMES = (*DOF_NAMES, "xj_p", "yj_p", "xj_g", "yj_g")


@dataclass(frozen=True)
class ModalResult:
    """Modes of the linearised pair, sorted by frequency (rigid mode excluded).

    n = 8 coordinates and 7 flexible modes in parallel, 12 and 11 in series.

    Attributes
    ----------
    f_hz : ndarray (n - 1,)
        Damped natural frequencies ``|s| / 2 pi`` (Hz).
    zeta : ndarray (n - 1,)
        Damping ratios ``-Re(s) / |s|`` (-).
    f_undamped_hz : ndarray (n - 1,)
        Undamped natural frequencies (Hz).
    shapes : ndarray (n, n - 1)
        Real undamped mode shapes (mass-normalised columns), coordinates as ``dof_names``.
    rigid_mode : ndarray (n,)
        The zero-frequency rigid rotation mode (mass-normalised).
    mesh_energy : ndarray (n - 1,)
        Share of each undamped mode's strain energy stored in the mesh, ``k (g.phi)^2 / omega^2``
        (0: a support mode the mesh cannot excite; the mesh excitation drives ``g.phi`` modes only).
    masses : ndarray (n,), optional
        The diagonal of the mass matrix (kg, kg m^2), for the kinetic-energy shares; without it the
        shares are of ``phi**2`` alone.
    damped_shapes : ndarray (n, n - 1) complex, optional
        The damped (state-space) mode shapes, column k paired with ``f_hz[k]`` and ``zeta[k]``
        (displacement part of the eigenvector, unit mass-weighted norm; arbitrary complex phase).
        Where undamped frequencies coincide, ``shapes`` is one arbitrary basis of the degenerate
        group (the eigensolver's, which differs between CPUs) and its order need not match the
        damped modes; ``damped_shapes`` are unique wherever the damped eigenvalues are distinct, so
        properties *of a damped mode* (its lateral share, say) are read from them.
    """

    f_hz: np.ndarray
    zeta: np.ndarray
    f_undamped_hz: np.ndarray
    shapes: np.ndarray
    rigid_mode: np.ndarray
    mesh_energy: np.ndarray
    masses: np.ndarray | None = None
    damped_shapes: np.ndarray | None = None

    def damped_energy_share(self) -> np.ndarray:
        """Kinetic-energy share ``m_i |phi_i|^2 / sum m |phi|^2`` of every coordinate (rows) in every
        damped mode (columns), from ``damped_shapes`` (those of ``shapes`` if absent)."""
        phi = np.abs(self.shapes if self.damped_shapes is None else self.damped_shapes) ** 2
        energy = phi if self.masses is None else self.masses[:, None] * phi
        return energy / energy.sum(axis=0)

    @property
    def dof_names(self) -> tuple[str, ...]:
        """Names of the coordinates of ``shapes`` (``DOF_NAMES`` or ``SERIES_DOF_NAMES``)."""
        return DOF_NAMES if self.shapes.shape[0] == 8 else SERIES_DOF_NAMES

    def dominant_dof(self, k: int) -> str:
        """Name of the coordinate with the largest kinetic-energy share in mode k."""
        return self.dof_names[int(np.argmax(self._energy_share(k)))]

    def _energy_share(self, k: int) -> np.ndarray:
        phi = self.shapes[:, k]
        energy = phi**2 if self.masses is None else self.masses * phi**2  # metres and radians weighed
        return energy / np.sum(energy)


def _expand(film: np.ndarray | None, n: int = 8) -> np.ndarray:
    out = np.zeros((n, n))
    if film is None:
        return out
    film = np.asarray(film, dtype=float)
    if film.shape == (n, n):
        return film.copy()
    if film.shape != (4, 4):
        where = "[x_p, y_p, x_g, y_g]" if n == 8 else "the journals [xj_p, yj_p, xj_g, yj_g]"
        raise ValueError(f"film matrix has shape {film.shape}; expected (4, 4) on {where} or ({n}, {n})")
    idx = [0, 1, 4, 5] if n == 8 else [8, 9, 10, 11]
    out[np.ix_(idx, idx)] = film
    return out


def modal_analysis(
    pair, film_K: np.ndarray | None = None, film_C: np.ndarray | None = None, k_mesh: float | None = None
) -> ModalResult:
    """Linearised modes of the pair (mesh at k_m, optional linear film stiffness/damping matrices).

    Parameters
    ----------
    pair : GearPair
    film_K, film_C : ndarray (4, 4) or (n, n), optional
        Linear film stiffness (N/m) and damping (N s/m) on the dampers' journals: [x_p, y_p, x_g, y_g]
        in parallel, [xj_p, yj_p, xj_g, yj_g] in series (or on all n = 8 / 12 coordinates).
    k_mesh : float, optional
        Mesh stiffness (N/m) of the linearisation (default k_m).
    """
    lin = matrices(pair.packed, k_mesh)
    M = lin["M"]
    n_q = M.shape[0]
    K = lin["K"] + _expand(film_K, n_q)
    C = lin["C"] + _expand(film_C, n_q)
    phi_r = np.zeros(n_q)
    phi_r[:8] = rigid_mode(pair.packed)
    # M-orthonormal basis of the complement of the rigid mode.
    L = np.sqrt(np.diag(M))
    u = L * phi_r  # unit vector in mass-weighted coordinates
    import scipy.linalg  # here: a run that never asks for modes does not import it (start-up time)

    Q = scipy.linalg.null_space(u[None, :])  # (n, n - 1), orthonormal
    T = Q / L[:, None]  # q = T r, T^T M T = I
    Kr, Cr = T.T @ K @ T, T.T @ C @ T
    Kr, Cr = 0.5 * (Kr + Kr.T), 0.5 * (Cr + Cr.T)
    w2, V = np.linalg.eigh(Kr)
    if np.any(w2 <= 0):
        raise RuntimeError("modal_analysis: a flexible mode has non-positive stiffness")
    shapes = T @ V
    n = Kr.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kr, -Cr]])
    s_all, vec = np.linalg.eig(A)
    if np.count_nonzero(s_all.imag > 0) == n:
        pick = np.flatnonzero(s_all.imag > 0)
        s = s_all[pick]
    else:
        s, pick = _pair_overdamped(s_all, n)
    # Order by frequency; exact ties (to rounding) broken by damping, so the order is the same on
    # every CPU wherever the modes differ at all.
    order = np.lexsort((-s.real / np.abs(s), np.round(np.abs(s) / np.abs(s).max(), 10)))
    s, pick = s[order], pick[order]
    damped = T @ vec[:n, pick]  # displacement part of each eigenvector, back in q
    damped = damped / np.sqrt(np.sum(np.diag(M)[:, None] * np.abs(damped) ** 2, axis=0))
    mesh_energy = lin["k_mesh"] * (lin["g"] @ shapes) ** 2 / w2
    return ModalResult(
        f_hz=np.abs(s) / (2 * np.pi),
        zeta=-s.real / np.abs(s),
        f_undamped_hz=np.sqrt(w2) / (2 * np.pi),
        shapes=shapes,
        rigid_mode=phi_r,
        mesh_energy=np.clip(mesh_energy, 0.0, 1.0),
        masses=np.diag(M).copy(),
        damped_shapes=damped,
    )


def _pair_overdamped(s: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Overdamped modes (real pairs): report one per mode (|s| = geometric mean of the pair).

    Returns the n eigenvalues and, for each, the index into ``s`` of the eigenvector that stands for
    it (for a real pair, the slower root's: the shape that persists)."""
    tol = 1e-12 * np.abs(s).max()
    osc = np.flatnonzero(s.imag > tol)
    real_idx = np.flatnonzero(np.abs(s.imag) <= tol)
    real_idx = real_idx[np.argsort(s[real_idx].real)]
    real = s[real_idx].real
    pairs = [complex(-np.sqrt(real[2 * i] * real[2 * i + 1]), 0.0) for i in range(len(real) // 2)]
    out = np.concatenate([s[osc], np.array(pairs, dtype=complex)])
    pick = np.concatenate([osc, real_idx[1 : 2 * len(pairs) : 2]]).astype(int)
    if len(out) != n:
        raise RuntimeError("modal_analysis: could not pair the state-space eigenvalues")
    return out, pick


@dataclass(frozen=True)
class CriticalSpeed:
    """A crossing of mesh order ``order`` with mode ``mode`` (0-based, by frequency) at ``rpm``."""

    rpm: float
    mode: int
    order: float
    f_hz: float
    zeta: float
    dominant_dof: str
    mesh_energy: float

    @property
    def mesh_coupled(self) -> bool:
        """True if the mesh stores a non-negligible share (> 1e-6) of the mode's strain energy."""
        return self.mesh_energy > 1e-6


def campbell(
    pair, rpm: np.ndarray, orders: Sequence[float] = (1.0, 2.0, 3.0), film: FilmMatrices | None = None
) -> dict[str, np.ndarray]:
    """Campbell diagram data: mode frequencies and mesh-order lines against pinion speed.

    Returns ``rpm`` (n,), ``modes_hz`` (n, 7 or 11) and ``orders_hz`` (n_orders, n) (= k z_p rpm / 60).
    ``film(rpm) -> (K, C)`` may give speed-dependent film matrices.
    """
    rpm = np.asarray(rpm, dtype=float)
    z_p = pair.params.z_p
    if film is None:
        modes = np.tile(modal_analysis(pair).f_hz, (len(rpm), 1))
    else:
        modes = np.array([modal_analysis(pair, *film(r)).f_hz for r in rpm])
    orders_hz = np.array([k * z_p * rpm / 60.0 for k in orders])
    return {"rpm": rpm, "modes_hz": modes, "orders_hz": orders_hz, "orders": np.asarray(orders, float)}


def critical_speeds(
    pair,
    rpm_range: tuple[float, float] = (1000.0, 10000.0),
    orders: Sequence[float] = (1.0, 2.0, 3.0),
    film_K: np.ndarray | None = None,
    film_C: np.ndarray | None = None,
) -> list[CriticalSpeed]:
    """Critical speeds (rpm) in ``rpm_range`` where ``order * f_mesh`` equals a natural frequency.

    Uses the damped frequencies (speed-independent linear model): ``rpm = 60 f / (order z_p)``.
    Sorted by speed.
    """
    res = modal_analysis(pair, film_K, film_C)
    lo, hi = rpm_range
    out = []
    for k in orders:
        if not k > 0:
            raise ValueError(f"critical_speeds: order {k!r} must be > 0")
        for i, f in enumerate(res.f_hz):
            rpm = 60.0 * f / (k * pair.params.z_p)
            if lo <= rpm <= hi:
                out.append(
                    CriticalSpeed(
                        float(rpm),
                        i,
                        float(k),
                        float(f),
                        float(res.zeta[i]),
                        res.dominant_dof(i),
                        float(res.mesh_energy[i]),
                    )
                )
    return sorted(out, key=lambda c: c.rpm)
