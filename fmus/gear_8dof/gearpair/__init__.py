"""gearpair: 8-DOF spiral bevel gear pair dynamics (SI), RK4 and modal analysis.

Public API (see ``docs/gearpair.md``): :class:`GearParams`, :class:`GearPair`, the compiled kernels
:func:`rhs`, :func:`jac`, :func:`rk4_step`, :func:`step_interpolated`, :func:`simulate`, the Python-level
:func:`integrate` with a force callback, the normalised form, and the modal analysis.
"""

from .dynamics import FORCE_DOF, jac, rhs, rk4_step, simulate, step_interpolated
from .geometry import BevelGeometry
from .integrate import integrate
from .layout import (
    GEAR_SPIN_SENSE,
    JOURNAL_INDEX,
    JOURNAL_NAMES,
    N_PARALLEL,
    N_SERIES,
    P_LEN,
    SERIES_STATE_NAMES,
    STATE_NAMES,
)
from .mesh import backlash, excitation, mesh_state
from .modal import CriticalSpeed, ModalResult, campbell, critical_speeds, modal_analysis
from .normalised import from_normalised, normalised_parameters, rhs_normalised, to_normalised
from .pair import GearPair
from .params import MAX_HARMONICS, SUPPORTS, GearParams
from .series import jac_series, rhs_series, step_interpolated_series

__all__ = [
    "FORCE_DOF",
    "GEAR_SPIN_SENSE",
    "JOURNAL_INDEX",
    "JOURNAL_NAMES",
    "MAX_HARMONICS",
    "N_PARALLEL",
    "N_SERIES",
    "P_LEN",
    "SERIES_STATE_NAMES",
    "STATE_NAMES",
    "SUPPORTS",
    "BevelGeometry",
    "CriticalSpeed",
    "GearPair",
    "GearParams",
    "ModalResult",
    "backlash",
    "campbell",
    "critical_speeds",
    "excitation",
    "from_normalised",
    "integrate",
    "jac",
    "jac_series",
    "mesh_state",
    "modal_analysis",
    "normalised_parameters",
    "rhs",
    "rhs_normalised",
    "rhs_series",
    "rk4_step",
    "simulate",
    "step_interpolated",
    "step_interpolated_series",
    "to_normalised",
]
