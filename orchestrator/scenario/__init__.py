"""Scenario files (TOML) -> a validated :class:`Scenario`; this layer knows units, not sweeps.

Modules: ``schema`` (tables, keys, types, SI key suffixes), ``values`` (typed values of FMU
variables, messages naming type and causality), ``input_table`` (``[units.NAME.input_table]``),
``overrides`` (``--set KEY=VALUE``), ``validator`` (every check, all problems at once), ``model``
(:class:`Scenario`, :class:`UnitSpec`, :class:`ScenarioError`), ``load`` (:func:`load_scenario`,
:func:`scenario_from_data`). Tables that other layers own (``[sweep]``) are checked through
``table_checks`` hooks.
"""

from gearcosim.scenario.input_table import InputTable, read_input_table
from gearcosim.scenario.load import load_scenario, scenario_from_data
from gearcosim.scenario.model import Scenario, ScenarioError, UnitSpec, scenario_summary
from gearcosim.scenario.overrides import apply_overrides, parse_value
from gearcosim.scenario.schema import (
    BACKENDS,
    SI_SUFFIXES,
    UnknownParameter,
    fmi_parameter_name,
    parameter_value,
)
from gearcosim.scenario.validator import TableCheck

__all__ = [
    "BACKENDS",
    "SI_SUFFIXES",
    "InputTable",
    "Scenario",
    "ScenarioError",
    "TableCheck",
    "UnitSpec",
    "UnknownParameter",
    "apply_overrides",
    "fmi_parameter_name",
    "load_scenario",
    "parameter_value",
    "parse_value",
    "read_input_table",
    "scenario_from_data",
    "scenario_summary",
]
