"""Periodic orbits by continuation, with Floquet stability (docs/analysis.md, "Continuation").

Modules: ``model`` (what a continuation needs from a model; the coupled gear system), ``shooting``
(Newton on the Poincaré-section state, the monodromy, the multipliers), ``arclength``
(pseudo-arclength predictor-corrector with step control), ``bifurcations`` (fold, period-doubling,
Neimark-Sacker: detection, refinement, branch switching), ``spec`` (the ``[continuation]`` table),
``storage`` (the folder, resume, ``branch.json`` / ``branch.nc``), ``driver``
(:func:`run_continuation`), ``figures`` (the branch over a brute-force diagram).
"""

from gearcosim.study.continuation.arclength import BranchPoint, Continuation, StepSettings
from gearcosim.study.continuation.bifurcations import Bifurcation
from gearcosim.study.continuation.driver import UNBALANCE_DECISION, continue_orbits, run_continuation
from gearcosim.study.continuation.model import GearOrbitModel, OrbitFlow, OrbitModel
from gearcosim.study.continuation.shooting import ConvergenceError, Shooting
from gearcosim.study.continuation.spec import (
    ContinuationError,
    ContinuationSpec,
    continuation_problems,
    load_continuation,
)

__all__ = [
    "UNBALANCE_DECISION",
    "Bifurcation",
    "BranchPoint",
    "Continuation",
    "ContinuationError",
    "ContinuationSpec",
    "ConvergenceError",
    "GearOrbitModel",
    "OrbitFlow",
    "OrbitModel",
    "Shooting",
    "StepSettings",
    "continuation_problems",
    "continue_orbits",
    "load_continuation",
    "run_continuation",
]
