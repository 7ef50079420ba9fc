"""The master's settings (the scenario's ``[master]`` table): :class:`MasterSettings`, with the allowed
values and ranges stated once (:data:`SETTING_CHOICES`, :data:`SETTING_RANGES`: also the scenario JSON
Schema's)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from gearcosim.intervals import Interval

__all__ = ["SETTING_CHOICES", "SETTING_RANGES", "MasterSettings", "SettingError"]


@dataclass(frozen=True)
class MasterSettings:
    """Master algorithm settings (scenario ``[master]`` table).

    Attributes
    ----------
    mode : {"iterative", "explicit"}
    max_iterations : int
        Sweeps per step before the non-convergence policy applies (>= 2 in iterative mode).
    rtol : float
        Relative tolerance on forces and displacements (-).
    atol_force : float
        Absolute tolerance on the tear variables (N).
    atol_displacement : float
        Absolute tolerance on the leader's coupled outputs, each in its SI unit (m, m/s).
    relaxation : {"aitken", "iqn-ils", "constant"}
    omega0 : float
        First (Aitken, IQN-ILS) or constant relaxation factor, in (0, 1].
    iqn_reuse : int
        Number of previous steps whose IQN-ILS columns are reused (0: none).
    predictor : {"constant", "linear", "quadratic"}
        Tear guess at the start of a step: the last step's values, or extrapolated through the last
        two or three steps' values.
    on_nonconvergence : {"error", "warn"}
    displacement_residual : {"change", "estimate"}
        What the displacement check of an iteration compares with its tolerance: ``"change"`` the
        change of the leader's coupled outputs since the last iteration; ``"estimate"`` that change
        scaled by the contraction of the force residual over the last update (``res_f / |du|``, where
        below 1): an estimate of their distance to the converged values, which lets a step end at its
        second iteration after a large first correction (a poor predictor).
    """

    mode: Literal["iterative", "explicit"] = "iterative"
    max_iterations: int = 30
    rtol: float = 1e-6
    atol_force: float = 1e-6
    atol_displacement: float = 1e-12
    relaxation: Literal["aitken", "iqn-ils", "constant"] = "aitken"
    omega0: float = 0.5
    iqn_reuse: int = 0
    predictor: Literal["constant", "linear", "quadratic"] = "constant"
    on_nonconvergence: Literal["error", "warn"] = "error"
    displacement_residual: Literal["change", "estimate"] = "change"

    def __post_init__(self) -> None:
        for key, choices in SETTING_CHOICES.items():
            if getattr(self, key) not in choices:
                raise SettingError(
                    f"master.{key}", f"{getattr(self, key)!r} out of range: allowed {_either(choices)}"
                )
        for key, interval in SETTING_RANGES.items():
            if key == "max_iterations" and self.mode == "explicit":
                continue  # one pass per step: the count does not apply
            if not interval.contains(getattr(self, key)):
                raise SettingError(
                    f"master.{key}", f"{getattr(self, key)!r} out of range: allowed {interval.text()}"
                )


class SettingError(ValueError):
    """A master setting out of its allowed values, with the key (``master.rtol``) and the reason as
    data (``str()`` is ``"KEY = REASON"``)."""

    def __init__(self, key: str, reason: str) -> None:
        super().__init__(f"{key} = {reason}")
        self.key = key
        self.reason = reason


#: The allowed values of the string settings (``[master]`` keys; also the scenario JSON Schema's enums).
SETTING_CHOICES: dict[str, tuple[str, ...]] = {
    "mode": ("iterative", "explicit"),
    "relaxation": ("aitken", "iqn-ils", "constant"),
    "predictor": ("constant", "linear", "quadratic"),
    "on_nonconvergence": ("error", "warn"),
    "displacement_residual": ("change", "estimate"),
}
#: The allowed ranges of the numeric settings (``max_iterations``: iterative mode only).
SETTING_RANGES: dict[str, Interval] = {
    "max_iterations": Interval(2, 10000, integer=True),
    "rtol": Interval(0.0, 1.0, lo_open=True, hi_open=True),
    "atol_force": Interval(0.0, unit="N"),
    "atol_displacement": Interval(0.0),
    "omega0": Interval(0.0, 1.0, lo_open=True),
    "iqn_reuse": Interval(0, 100, integer=True),
}


def _either(choices: Sequence[str]) -> str:
    """``'a' or 'b'``, ``'a', 'b' or 'c'``."""
    quoted = [repr(c) for c in choices]
    return ", ".join(quoted[:-1]) + f" or {quoted[-1]}"
