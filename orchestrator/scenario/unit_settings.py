"""A built-in unit's parameters for the analysis commands (``gear``, ``damper``, ``surrogate``), in the
scenario's names: from ``--set`` values, from a validated scenario's unit, or both (``--set`` on top).

The keys are checked and converted exactly as the validator does it
(:func:`gearcosim.scenario.parameters.unit_parameter_values`: names, SI suffixes, types, physical
ranges); the gear pair is then built by the gear slave, as the native engine builds it
(:meth:`gearcosim.native.system.CoupledSystem.from_units`), so a command and a run see the same model.

Documented aliases (the names the commands took before they took the scenario's): for the gear, the
:class:`gearpair.GearParams` field names that differ from the unit's (``z_p``, ``z_g`` for
``n_teeth_p``, ``n_teeth_g``; a Fourier tuple ``kh_cos=0.1,0.02`` for ``kh_cos_1``, ``kh_cos_2`` and
zeros above); for the damper, :data:`DAMPER_ALIASES`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import fields
from typing import Any

from gearcosim.builtin import load_slave_class
from gearcosim.cosim.inprocess_unit import InProcessUnit
from gearcosim.scenario.model import Scenario, UnitSpec
from gearcosim.scenario.overrides import parse_value
from gearcosim.scenario.parameters import ParameterError, slave_module, unit_interface, unit_parameter_values

__all__ = [
    "DAMPER_ALIASES",
    "builtin_parameters",
    "gear_aliases",
    "gear_pair",
    "parse_sets",
    "scenario_unit",
]

#: Damper ``--set`` keys that are not the unit's names: old name -> the unit's name.
DAMPER_ALIASES = {"inertia": "ring_inertia"}


def parse_sets(items: Sequence[str], option: str = "--set") -> dict[str, Any]:
    """``KEY=VALUE`` strings -> ``{key: value}``, each value read as a TOML value (a bare word is a
    string), as ``gearcosim run --set`` reads it.

    Raises
    ------
    ValueError
        An item without ``=`` or without a key.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"{option} {item!r}: expected KEY=VALUE, e.g. {option} h_boss_mm=0.15")
        out[key.strip()] = parse_value(value.strip())
    return out


def gear_aliases(sets: Mapping[str, Any]) -> dict[str, Any]:
    """The gear's ``--set`` keys with the :class:`gearpair.GearParams` aliases turned into the unit's
    names: ``z_p`` -> ``n_teeth_p``; a tuple field (``kh_cos = "0.1,0.02"`` or a list) -> its harmonics
    ``kh_cos_1 ... kh_cos_8`` (zeros after the last given)."""
    from gearpair import GearParams  # the kernel's fields, as the slave registers them

    slave = slave_module("gear_8dof")
    renamed = dict(slave.FMI_NAMES)
    defaults = GearParams()
    tuples = {f.name for f in fields(GearParams) if isinstance(getattr(defaults, f.name), tuple)}
    out: dict[str, Any] = {}
    for key, value in sets.items():
        if key in tuples:
            coeffs = value if isinstance(value, list) else [c for c in str(value).split(",") if c.strip()]
            names = slave.harmonic_names(key)
            if len(coeffs) > len(names):
                raise ParameterError(key, f"{len(coeffs)} coefficients: allowed at most {len(names)}")
            for name, c in zip(names, [*coeffs, *[0.0] * (len(names) - len(coeffs))], strict=False):
                out[name] = parse_value(c.strip()) if isinstance(c, str) else c
        else:
            out[renamed.get(key, key)] = value
    return out


def builtin_parameters(
    builtin: str, sets: Mapping[str, Any], base: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """The unit's parameters (its variable names, SI): ``base`` (already converted, e.g. a validated
    scenario unit's ``fmi_parameters``) with ``sets`` (scenario names) on top.

    Raises
    ------
    ParameterError
        A key or value the validator would refuse (the message names the key and what is allowed).
    """
    _, interface = unit_interface(builtin)
    values, _ = unit_parameter_values(builtin, interface, sets, unit_name=builtin)
    return {**(base or {}), **values}


def scenario_unit(scenario: Scenario, builtin: str | tuple[str, ...], name: str | None = None) -> UnitSpec:
    """The unit of a validated scenario a command works on: ``name``, or the scenario's only unit of
    the built-in ``builtin`` (or of one of several built-ins with the same parameters).

    Raises
    ------
    ValueError
        No such unit, a unit of another kind, or several candidates without ``name`` (the message
        lists them).
    """
    units = scenario.units
    kinds = (builtin,) if isinstance(builtin, str) else builtin
    if name is not None:
        spec = units.get(name)
        if spec is None:
            raise ValueError(f"{scenario.path}: no unit {name!r} (units: {', '.join(units)})")
        if spec.builtin not in kinds:
            raise ValueError(
                f"{scenario.path}: unit {name!r} is {spec.fmu!r}; this command takes "
                f"{' or '.join(kinds)} units ({', '.join(u for u, s in units.items() if s.builtin in kinds)})"
            )
        return spec
    matching = [u for u, s in units.items() if s.builtin in kinds]
    if len(matching) != 1:
        which = f"several ({', '.join(matching)}): choose one with --unit" if matching else "none"
        raise ValueError(f"{scenario.path}: {' or '.join(kinds)} units: {which}")
    return units[matching[0]]


def gear_pair(parameters: Mapping[str, Any]) -> Any:
    """The :class:`gearpair.GearPair` of gear unit parameters (its variable names, SI), built by the
    gear slave from them, as for a run.

    Raises
    ------
    ValueError
        The slave refuses the parameters (its message names the parameter).
    """
    unit = InProcessUnit("gear", load_slave_class("gear_8dof"))
    try:
        unit.initialize(0.0, None, dict(parameters))
    except Exception as exc:  # UnitError with the slave's message
        raise ValueError(str(exc)) from None
    return unit.slave.kernel()
