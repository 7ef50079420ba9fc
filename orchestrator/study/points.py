"""Point functions: ``point(spec, case, value, state) -> dict`` for one sweep point.

``state`` is the continuation state (None for the first point of a chain); the returned dict holds
``y_final`` (the next point's state), array entries and ``scalars`` (JSON-able). Built in:
``"native"`` (:func:`native_point`, the coupled gear-damper system); ``"module:function"`` names
any other (the tests' Duffing stand-in is one).
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from gearcosim.native import CoupledSystem, NativeEngine
from gearcosim.run.contact import beyond_limit, eccentricity_ratio
from gearcosim.scenario import scenario_from_data
from gearcosim.study.spec import NativeSetup, SweepError, SweepSpec
from gearcosim.study.steady import steady_point

__all__ = [
    "journal_contact",
    "native_engine",
    "native_point",
    "native_setup",
    "resolve_point",
    "setup_from_data",
]

#: Native set-ups validated from ``spec.base`` in this process (specs loaded without one).
_SETUPS: dict[str, NativeSetup] = {}


def setup_from_data(base: Mapping[str, Any]) -> NativeSetup:
    """The :class:`NativeSetup` of scenario data, validated once per process (cached by content)."""
    key = json.dumps(base, sort_keys=True, default=str)
    if key not in _SETUPS:
        scenario = scenario_from_data(base, backend="native")
        _SETUPS[key] = NativeSetup.from_units(scenario.units, CoupledSystem.wiring(scenario))
    return _SETUPS[key]


def native_setup(spec: SweepSpec) -> NativeSetup:
    """The spec's :class:`NativeSetup`, or one validated once from ``spec.base``."""
    return spec.native if spec.native is not None else setup_from_data(spec.base)


def native_engine(source: NativeSetup | Mapping[str, Any], settings: Mapping[str, Any]) -> NativeEngine:
    """The native engine of one operating point.

    Parameters
    ----------
    source : NativeSetup or mapping
        Validated units, or scenario data (validated once, :func:`setup_from_data`).
    settings : mapping
        Dotted key (``gear.speed_rpm``, ``damper_p.h_boss_mm``) -> value, set on the base.
    """
    setup = source if isinstance(source, NativeSetup) else setup_from_data(source)
    return NativeEngine.from_parameters(*setup.point_parameters(settings))


def native_point(
    spec: SweepSpec, case: Mapping[str, Any], value: float, state: np.ndarray | None
) -> dict[str, Any]:
    """The coupled gear-damper system through :mod:`gearcosim.native` (the default point function).

    The case's parameters and ``parameter = value`` are set on the validated units
    (:meth:`NativeSetup.point_parameters`); the first point of a chain starts from the static
    equilibrium, the others from the previous point's final state. The Lyapunov exponent is computed
    by :func:`gearcosim.native.coupled_lyapunov` (compiled when the dampers offer numba evaluators;
    the rigid rotation projected out).
    """
    settings = {**SweepSpec.case_parameters(case), spec.parameter: float(value)}
    eng = native_engine(native_setup(spec), settings)
    y0 = eng.system.equilibrium() if state is None else np.asarray(state, float)
    return steady_point(eng, y0, spec.analysis, check=journal_contact(eng.system))


#: The journals in the native state vector: (scalar suffix, damper attribute, x and y indices).
_JOURNALS = (("p", "damper_p", 0, 1), ("g", "damper_g", 4, 5))


def journal_contact(system: CoupledSystem) -> Callable[[np.ndarray, np.ndarray], dict[str, Any]]:
    """The contact check of a native point (the ``check`` of :func:`steady_point`).

    The compiled native loop clamps a surrogate beyond its training range without a word (the
    co-simulation's damper FMUs refuse such a step, a native run fails there), so every point stores
    each journal's largest eccentricity ratio over its recorded motion, ``eps_max_p`` / ``eps_max_g``
    (of ``c1``), and the samples beyond either damper's contact limit
    (:func:`gearcosim.run.contact.beyond_limit`, the runs' rule) in the recorded motion,
    ``contact_samples``, and in the transient before it, ``contact_samples_transient`` (both at the
    record's rate). Such a point keeps its class; the sweep's summary counts the points and the command
    line warns (decision: flagged, not failed, so that a class never depends on a limit the motion
    grazes; the user sees which points and how far).
    """

    def check(Y: np.ndarray, Y_transient: np.ndarray) -> dict[str, Any]:
        out: dict[str, Any] = {"contact_samples": 0, "contact_samples_transient": 0}
        for suffix, attr, ix, iy in _JOURNALS:
            kernel = getattr(system, attr)
            X = Y[:, [ix, iy]]
            out[f"eps_max_{suffix}"] = float(np.max(eccentricity_ratio(kernel, X), initial=0.0))
            out["contact_samples"] += int(np.count_nonzero(beyond_limit(kernel, X)))
            Xt = Y_transient[:, [ix, iy]]
            out["contact_samples_transient"] += int(np.count_nonzero(beyond_limit(kernel, Xt)))
        return out

    return check


_BUILTIN: dict[str, Callable] = {"native": native_point}


def resolve_point(name: str) -> Callable:
    """The point function of ``spec.point``: a built-in name or ``"module:function"``."""
    if name in _BUILTIN:
        return _BUILTIN[name]
    mod, _, fn = name.partition(":")
    try:
        return getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError) as exc:
        raise SweepError(f"sweep.point: cannot import {name!r}: {exc}") from None
