"""The damper contact limit during a run: refused (``contact = "error"``) or counted (``"saturate"``).

Each built-in damper unit (``ersfd_damper``) has a contact limit: the surrogate's training range
``eps <= eps_max`` (0.9), or for the full models the journal eccentricity ``eps_limit`` and the outer
film closure (docs/design.md section 3). What happens beyond it is the unit's ``contact`` parameter:

- ``"error"``: the FMU refuses the step (the co-simulation backends then fail with its message);
  the native engine's compiled loop clamps silently, so :class:`ContactWatch` checks the state at the
  end of every native step and ends the run at the first one beyond the limit (:class:`ContactLimit`),
  with the data up to the step before;
- ``"saturate"``: the model moves the position back onto the limit and goes on. :class:`ContactWatch`
  counts the steps whose end state lies beyond the limit, per unit, warns once per run
  (``RuntimeWarning``) and the run's manifest records the counts (``contact``).

The check is the model's own rule on the state at the end of each accepted step (the journal
position the damper sees at the communication point), not at the RK4 stages inside a step.
User FMUs are not watched (their limit is theirs).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
from gearcosim.builtin import load_slave_class
from gearcosim.cosim.inprocess_unit import InProcessUnit

__all__ = [
    "ContactLimit",
    "ContactWatch",
    "beyond_limit",
    "damper_kernel",
    "eccentricity_ratio",
    "limit_text",
]


class ContactLimit(RuntimeError):
    """A native step ended beyond a damper's contact limit under ``contact = "error"``."""


def damper_kernel(parameters: Mapping[str, Any]) -> Any:
    """The damper kernel of an ``ersfd_damper`` unit's FMI parameters (SI), through its slave class
    (the one conversion of parameters, as the native engine builds its dampers)."""
    unit = InProcessUnit("contact_watch", load_slave_class("ersfd_damper"))
    unit.initialize(0.0, None, dict(parameters))
    try:
        return unit.slave.kernel()
    finally:
        unit.terminate()


def _model(kernel: Any) -> Any:
    return getattr(kernel, "model", kernel)  # the full model behind a surrogate fallback (backend "auto")


def _clearance(kernel: Any) -> float:
    """The clearance eps is relative to (m): ``c1`` of the ERSFD and its surrogate, ``c`` of the FLSFD."""
    p = _model(kernel).params
    return float(p.c1 if hasattr(p, "c1") else p.c)


def eccentricity_ratio(kernel: Any, X: np.ndarray) -> np.ndarray:
    """``eps = hypot(x, y) / c`` of journal states ``X`` (n, 2+) = ``[x, y, ...]`` (m), relative to
    the clearance the kernel's limit is stated in (``c1``; ``c`` of the FLSFD)."""
    X = np.asarray(X, float)
    return np.hypot(X[:, 0], X[:, 1]) / _clearance(kernel)


def limit_text(kernel: Any) -> str:
    """The contact limit of a damper kernel, in words."""
    k = _model(kernel)
    p = k.params
    if hasattr(k, "eps_max"):
        return f"eps <= eps_max = {k.eps_max:g} (the surrogate's range)"
    if hasattr(p, "c"):
        return f"eps < eps_limit = {p.eps_limit:g}"
    return f"eps < eps_limit = {p.eps_limit:g} and the outer film open (> (1 - eps_limit) c2)"


def beyond_limit(kernel: Any, X: np.ndarray) -> np.ndarray:
    """Which journal states ``X`` (n, 2+) = ``[x, y, ...]`` (m) lie beyond the kernel's contact limit.

    The surrogate: ``hypot(x, y) / c1 > eps_max``. The full models (``ersfd.ERSFD``,
    ``ersfd.FLSFD``): their own admission rule, asked only where contact is possible at all
    (``e >= eps_limit * min(c1, c2)``: below, neither film can close).
    """
    k = _model(kernel)
    X = np.asarray(X, float)
    e = np.hypot(X[:, 0], X[:, 1])
    p = k.params
    if hasattr(k, "eps_max"):
        return e / p.c1 > k.eps_max
    c_min = p.c if hasattr(p, "c") else min(p.c1, p.c2)
    out = np.zeros(len(X), bool)
    for i in np.flatnonzero(e >= p.eps_limit * c_min):
        try:
            out[i] = bool(k.admit(float(X[i, 0]), float(X[i, 1]))[2])  # the model's own rule
        except Exception:  # ContactError under contact = "error"
            out[i] = True
    return out


class ContactWatch:
    """Per damper unit: the contact policy, the steps beyond the limit, the first time and largest eps.

    Parameters
    ----------
    kernels : mapping
        Unit name -> damper kernel (``ersfd`` model or surrogate, with its ``contact`` setting).
    """

    def __init__(self, kernels: Mapping[str, Any]) -> None:
        self.kernels = dict(kernels)
        self.counts = dict.fromkeys(self.kernels, 0)
        self.first_t: dict[str, float | None] = dict.fromkeys(self.kernels)
        self.max_eps = dict.fromkeys(self.kernels, 0.0)
        self._warned = False

    def policy(self, unit: str) -> str:
        return str(getattr(self.kernels[unit], "contact", "error"))

    def first_refused(self, unit: str, X: np.ndarray) -> int | None:
        """Index of the first journal state ``X`` (n, 2) beyond the limit of a unit under
        ``contact = "error"`` (the step the run must end before), else None."""
        if self.policy(unit) != "error":
            return None
        idx = np.flatnonzero(beyond_limit(self.kernels[unit], X))
        return int(idx[0]) if idx.size else None

    def count(self, unit: str, t: np.ndarray, X: np.ndarray) -> None:
        """Count the accepted steps (end times ``t`` (n,) s, journal states ``X`` (n, 2) m) beyond the
        limit of a unit under ``contact = "saturate"``; the first one in the run warns."""
        if self.policy(unit) != "saturate" or not len(t):
            return
        kernel = self.kernels[unit]
        idx = np.flatnonzero(beyond_limit(kernel, X))
        if not idx.size:
            return
        eps = float(np.max(np.hypot(X[idx, 0], X[idx, 1]))) / _clearance(kernel)
        self.counts[unit] += int(idx.size)
        self.max_eps[unit] = max(self.max_eps[unit], eps)
        if self.first_t[unit] is None:
            self.first_t[unit] = float(t[idx[0]])
        if not self._warned:
            self._warned = True
            warnings.warn(
                f"{unit}: journal beyond the contact limit ({limit_text(kernel)}) at t = {t[idx[0]]:.9g} s "
                f'(eps = {eps:.4g}); contact = "saturate" clamps it onto the limit and goes on; the steps '
                "beyond it are counted in the manifest (contact)",
                RuntimeWarning,
                stacklevel=2,
            )

    def get_state(self) -> dict[str, np.ndarray]:
        """The counters as arrays (a run's resume file): per unit in :attr:`kernels`' order, the
        steps beyond the limit, the first such time (s, NaN: none yet) and the largest eps; whether
        the run has warned."""
        units = list(self.kernels)
        first = [np.nan if self.first_t[u] is None else self.first_t[u] for u in units]
        return {
            "counts": np.array([self.counts[u] for u in units], dtype=np.int64),
            "first_t": np.array(first, dtype=np.float64),
            "max_eps": np.array([self.max_eps[u] for u in units], dtype=np.float64),
            "warned": np.array(self._warned),  # 0-d, as the resume file gives it back
        }

    def set_state(self, state: Mapping[str, np.ndarray]) -> None:
        """Restore the counters from :meth:`get_state` of a watch over the same units."""
        units = list(self.kernels)
        if len(state["counts"]) != len(units):
            raise ValueError(
                f"the saved contact counters are for {len(state['counts'])} units, not {len(units)}"
            )
        for i, u in enumerate(units):
            self.counts[u] = int(state["counts"][i])
            t = float(state["first_t"][i])
            self.first_t[u] = None if math.isnan(t) else t
            self.max_eps[u] = float(state["max_eps"][i])
        self._warned = bool(state["warned"])

    def refusal(self, unit: str, t: float, x: float, y: float) -> str:
        """The failure message of a native step that ended beyond the limit under ``contact = "error"``."""
        kernel = self.kernels[unit]
        eps = math.hypot(x, y) / _clearance(kernel)
        return (
            f"t = {t:.9g} s: {unit}: journal beyond the contact limit ({limit_text(kernel)}): eps = e/c1 = "
            f'{eps:.6g} (x = {x:.6g} m, y = {y:.6g} m) under contact = "error"; the data up to the step '
            'before is kept. Reduce the load or unbalance, or set contact = "saturate" to clamp'
        )

    def manifest(self, n_steps: int) -> dict[str, Any]:
        """The manifest's ``contact`` entry: per unit, the policy and the steps beyond the limit."""
        return {
            u: {
                "contact": self.policy(u),
                "limit": limit_text(k),
                "saturated_steps": self.counts[u],
                "of_steps": n_steps,
                "first_saturated_t": self.first_t[u],
                "max_eps_beyond_limit": self.max_eps[u] if self.counts[u] else None,
            }
            for u, k in self.kernels.items()
        }

    def summary(self) -> str | None:
        """One line for the command line when any unit saturated, else None."""
        parts = [
            f"{u} at {n} steps (first at t = {self.first_t[u]:.6g} s, largest eps {self.max_eps[u]:.4g})"
            for u, n in self.counts.items()
            if n
        ]
        if not parts:
            return None
        return 'contact = "saturate": journal clamped onto the contact limit: ' + "; ".join(parts)
