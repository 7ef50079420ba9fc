"""A JSON Schema (draft 2020-12) of scenario files, generated from the validator's own definitions.

For editors (taplo / Even Better TOML: completion, hover text, checks as you type) and for tools that
write scenarios. Everything in it comes from the definitions the validator applies:

- tables, keys and their types: :data:`gearcosim.scenario.schema.SCHEMA`, ``UNIT_KEYS``,
  :data:`gearcosim.scenario.input_table.TABLE_KEYS`; unknown keys are refused
  (``additionalProperties: false``) wherever the validator refuses them;
- enums: :data:`~gearcosim.scenario.schema.BACKENDS`, :data:`gearcosim.cosim.master.SETTING_CHOICES`,
  :data:`~gearcosim.scenario.input_table.INTERPOLATIONS`;
- ranges: :data:`~gearcosim.scenario.schema.KEY_RANGES`, :data:`gearcosim.cosim.master.SETTING_RANGES`;
- the parameters of each built-in unit (names, SI suffix forms, types, defaults, units, ranges,
  allowed values): :func:`gearcosim.scenario.parameters.parameters`, chosen by the unit's ``fmu``
  (``if``/``then``); a unit of an FMU file takes any parameter (the validator reads its model
  description).

The validator stays the authority: cross-key checks (the wiring, ``support = "series"``, the run's
size, what a unit refuses at initialisation) and its messages are not in the schema. Tables other
layers own (``[sweep]``, ``[continuation]``) are passed in as ``tables``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import fields
from typing import Any

from gearcosim import __version__
from gearcosim.builtin import BUILTIN_UNITS
from gearcosim.cosim.master import SETTING_CHOICES, SETTING_RANGES, MasterSettings
from gearcosim.scenario.input_table import INTERPOLATIONS, TABLE_KEYS
from gearcosim.scenario.parameters import Parameter, parameters
from gearcosim.scenario.schema import BACKENDS, KEY_RANGES, SCHEMA, SI_SUFFIXES, UNIT_KEYS
from gearcosim.scenario.surrogate_file import DAMPERS

__all__ = ["DRAFT", "KEY_TEXT", "scenario_json_schema"]

DRAFT = "https://json-schema.org/draft/2020-12/schema"

_JSON_TYPES = {str: "string", float: "number", int: "integer", bool: "boolean", list: "array", dict: "object"}

#: What each key is (hover text; the unit in brackets). The types, ranges and enums are not here:
#: they come from the validator's definitions.
KEY_TEXT: dict[str, str] = {
    "scenario": "name, description and backend of the run",
    "scenario.name": "run name (default folder results/<name>-<stamp>); default: the file stem",
    "scenario.description": "free text, copied to the manifest",
    "scenario.backend": "fmu: the FMUs through fmpy; inprocess: the slave classes in this process; "
    "native: the monolithic compiled engine (built-in gear + dampers only)",
    "time": "time span and communication step: exactly one of stop / n_mesh_periods and one of "
    "step / steps_per_mesh_period",
    "time.start": "start time [s], default 0",
    "time.stop": "end time [s]",
    "time.n_mesh_periods": "span in mesh periods 60 / (speed_rpm n_teeth_p) (needs a gear_8dof unit) [1]",
    "time.step": "communication step [s]",
    "time.steps_per_mesh_period": "communication steps per mesh period (needs a gear_8dof unit) [1]",
    "time.record_every": "record every k-th step (the last step is always recorded) [1]",
    "master": "the co-simulation master's settings",
    "master.mode": "block iteration per step, or one Gauss-Seidel pass",
    "master.order": "sweep order of the units (every unit once); the first is the leader",
    "master.max_iterations": "iterations per step before on_nonconvergence applies [1]",
    "master.rtol": "relative tolerance on forces and displacements [1]",
    "master.atol_force": "absolute tolerance on the tear variables [N]",
    "master.atol_displacement": "absolute tolerance on the leader's coupled outputs [m, m/s]",
    "master.relaxation": "relaxation of the forces",
    "master.omega0": "first (Aitken, IQN-ILS) or constant relaxation factor [1]",
    "master.iqn_reuse": "IQN-ILS: steps whose columns are reused [1]",
    "master.predictor": "tear guess at the start of a step",
    "master.on_nonconvergence": "stop and say where, or accept, warn and count",
    "master.displacement_residual": "the displacement check: the change since the last iteration, or "
    "that change scaled by the force residual's contraction (an estimate of the distance to convergence)",
    "units": "the units of the co-simulation by name (names without '.')",
    "unit.fmu": "a built-in (built on demand into the per-user cache) or the path of an FMI 2.0 "
    "co-simulation FMU, relative to the scenario file",
    "unit.memoryless": "outputs depend only on the current inputs (the master does not save and restore "
    "the unit's state); default true for the built-in dampers, false otherwise",
    "unit.parameters": "parameter values; `gearcosim params UNIT` lists a unit's parameters",
    "unit.inputs": "constant values of inputs that are not connected, of the input's type",
    "unit.input_table": "inputs as a table of time from a CSV file",
    "unit.surrogate": "built-in dampers only: a trained surrogate file (.npz, `gearcosim surrogate train "
    "--out FILE`), relative to the scenario file, trained for exactly the unit's damper parameters, film "
    "and grid; used instead of the shipped/cached one on every backend (docs/surrogate.md)",
    "input_table.file": "the CSV file (time first, one input per column), relative to the scenario file",
    "input_table.interpolation": "linear: Reals of continuous variability interpolated between rows; "
    "hold: the last row's value",
    "coupling": "the wiring",
    "coupling.connections": 'connections "unit.output -> unit.input"; every input is given exactly once',
    "coupling.linear": 'linear transformations of connections by input, "unit.input" = { factor = F, '
    "offset = O }: the input is F * output + O",
    "outputs": "what is recorded and written",
    "outputs.variables": 'recorded variables "unit.variable" (default: every output)',
    "outputs.csv": "also write timeseries.csv and convergence.csv",
    "outputs.figures": "write the figures",
    "outputs.transient_fraction": "share of the run left out of orbits and spectrum [1]",
    "sweep": "a bifurcation sweep (gearcosim run); keys in docs/analysis.md",
    "continuation": "continuation of periodic orbits (gearcosim continue); keys in docs/analysis.md",
}

_CONNECTION = r"^[^.>]+\.[^>]+->[^>]+\.[^>]+$"
_VARIABLE = r"^[^.]+\..+$"


def _round(x: float) -> float:
    """A bound converted to a suffix form's unit, without the conversion's last-digit noise."""
    return float(f"{x:.12g}")


def _json_value(v: Any) -> Any:
    return v if isinstance(v, bool | int | float | str) else None


def _number_schema(kind: str, lo: float | None, hi: float | None, zero: bool) -> dict[str, Any]:
    out: dict[str, Any] = {"type": kind}
    if lo is not None:
        out["minimum"] = lo
    if hi is not None:
        out["maximum"] = hi
    if zero and (lo is not None and lo > 0):
        return {"anyOf": [{"const": 0}, out]}
    return out


def parameter_schema(p: Parameter, factor: float = 1.0, suffix: str = "") -> dict[str, Any]:
    """The JSON Schema of one parameter key (``factor``: SI value of 1 in a suffix form's unit)."""
    unit = {"_mm": "mm", "_um": "um", "_deg": "deg"}.get(suffix, p.unit)
    text = f"{p.name} in {unit}: {p.description}" if suffix else f"{p.description} [{unit or '-'}]"
    if p.range:
        text += f"; allowed (SI): {p.range}"
    if p.type == "Real":

        def conv(v: Any) -> Any:
            return None if v is None else _round(v / factor)

        out = _number_schema("number", conv(p.minimum), conv(p.maximum), p.zero_allowed)
        default = conv(p.default) if isinstance(p.default, int | float) else None
    elif p.type in ("Integer", "Enumeration"):
        out = (
            {"type": "integer", "enum": list(p.allowed)}
            if p.allowed
            else _number_schema("integer", p.minimum, p.maximum, p.zero_allowed)
        )
        default = p.default
    elif p.type == "Boolean":
        out, default = {"type": "boolean"}, p.default
    else:
        out = {"type": "string", "enum": list(p.allowed)} if p.allowed else {"type": "string"}
        default = p.default
    out["description"] = text
    if _json_value(default) is not None:
        out["default"] = default
    return out


def parameters_schema(entries: Sequence[Parameter]) -> dict[str, Any]:
    """The ``[units.NAME.parameters]`` table of a built-in: its names and SI suffix forms, no other key."""
    props: dict[str, Any] = {}
    for p in entries:
        props[p.name] = parameter_schema(p)
        for form in p.forms:
            suffix = form[len(p.name) :]
            props[form] = parameter_schema(p, SI_SUFFIXES[suffix](1.0), suffix)
    return {"type": "object", "properties": props, "additionalProperties": False}


def _table(name: str, spec: Mapping[str, type], extra: Mapping[str, dict[str, Any]]) -> dict[str, Any]:
    props = {}
    for key, kind in spec.items():
        entry: dict[str, Any] = {"type": _JSON_TYPES[kind]}
        text = KEY_TEXT.get(f"{name}.{key}")
        if text:
            entry["description"] = text
        entry.update(extra.get(key, {}))
        props[key] = entry
    out: dict[str, Any] = {"type": "object", "properties": props, "additionalProperties": False}
    if name in KEY_TEXT:
        out["description"] = KEY_TEXT[name]
    return out


def _ranged(table: str) -> dict[str, dict[str, Any]]:
    return {k.split(".", 1)[1]: r.json_schema() for k, r in KEY_RANGES.items() if k.startswith(f"{table}.")}


def _master() -> dict[str, Any]:
    defaults = MasterSettings()
    extra: dict[str, dict[str, Any]] = {k: {"enum": list(v)} for k, v in SETTING_CHOICES.items()}
    for k, r in SETTING_RANGES.items():
        extra.setdefault(k, {}).update(r.json_schema())
    for f in fields(MasterSettings):
        extra.setdefault(f.name, {})["default"] = getattr(defaults, f.name)
    extra["order"] = {"items": {"type": "string"}, "uniqueItems": True}
    return _table("master", SCHEMA["master"], extra)


def _unit(builtin_parameters: Mapping[str, Sequence[Parameter]]) -> dict[str, Any]:
    extra: dict[str, dict[str, Any]] = {
        "fmu": {"anyOf": [{"enum": list(BUILTIN_UNITS)}, {"type": "string", "pattern": r"\S"}]},
        "input_table": {
            "properties": {
                "file": {"type": "string", "description": KEY_TEXT["input_table.file"]},
                "interpolation": {
                    "enum": list(INTERPOLATIONS),
                    "default": INTERPOLATIONS[0],
                    "description": KEY_TEXT["input_table.interpolation"],
                },
            },
            "required": ["file"],
            "additionalProperties": False,
        },
        "inputs": {"additionalProperties": {"type": ["number", "boolean", "string"]}},
        "surrogate": {"pattern": r"\S"},
    }
    assert set(extra["input_table"]["properties"]) == set(TABLE_KEYS)
    out = _table("unit", UNIT_KEYS, extra)
    out["required"] = ["fmu"]
    out["allOf"] = [
        {
            "if": {"properties": {"fmu": {"const": name}}, "required": ["fmu"]},
            "then": {"properties": {"parameters": {"$ref": f"#/$defs/parameters_{name}"}}},
        }
        for name in builtin_parameters
    ]
    out["allOf"].append(  # the validator's rule (gearcosim.scenario.surrogate_file.read_surrogate)
        {"if": {"required": ["surrogate"]}, "then": {"properties": {"fmu": {"enum": list(DAMPERS)}}}}
    )
    return out


def scenario_json_schema(
    tables: Mapping[str, dict[str, Any]] | None = None,
    builtin_parameters: Mapping[str, Sequence[Parameter]] | None = None,
) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a scenario file.

    Parameters
    ----------
    tables : mapping, optional
        Schemas of the top-level tables another layer validates (``sweep``, ``continuation``), merged
        into the plain ``object`` the scenario layer gives them.
    builtin_parameters : mapping, optional
        Built-in unit -> its parameters (default: :func:`~gearcosim.scenario.parameters.parameters` of
        every built-in; this loads the slave classes, about 2 s).

    Returns
    -------
    dict
        The schema, JSON-able.
    """
    if builtin_parameters is None:
        builtin_parameters = {name: parameters(name) for name in BUILTIN_UNITS}
    props = _top_level_tables(tables)
    return {
        "$schema": DRAFT,
        "$id": f"urn:gearcosim:scenario:{__version__}",
        "title": "gearcosim scenario",
        "description": f"A gearcosim {__version__} scenario file (TOML; docs/scenarios.md). Generated by "
        "`gearcosim schema`; `gearcosim validate FILE` is the authority (cross-key checks, FMU contents).",
        "type": "object",
        "properties": props,
        "required": ["units", "time"],
        "additionalProperties": False,
        "$defs": {
            "unit": _unit(builtin_parameters),
            **{f"parameters_{n}": parameters_schema(e) for n, e in builtin_parameters.items()},
        },
    }


def _top_level_tables(tables: Mapping[str, dict[str, Any]] | None) -> dict[str, Any]:
    """The schemas of the scenario's top-level tables (those of other layers from ``tables``)."""
    time = _table("time", SCHEMA["time"], _ranged("time"))
    time["allOf"] = [
        {"oneOf": [{"required": ["stop"]}, {"required": ["n_mesh_periods"]}]},
        {"oneOf": [{"required": ["step"]}, {"required": ["steps_per_mesh_period"]}]},
    ]
    scenario = _table(
        "scenario", SCHEMA["scenario"], {"backend": {"enum": list(BACKENDS), "default": BACKENDS[0]}}
    )
    props: dict[str, Any] = {
        "scenario": scenario,
        "time": time,
        "master": _master(),
        "units": {
            "type": "object",
            "description": KEY_TEXT["units"],
            "minProperties": 1,
            "propertyNames": {"pattern": r"^[^.]+$"},
            "additionalProperties": {"$ref": "#/$defs/unit"},
        },
        "coupling": _coupling_table(),
        "outputs": _outputs_table(),
    }
    for name in SCHEMA:
        if name not in props:  # the tables other layers check
            props[name] = {
                "type": "object",
                "description": KEY_TEXT.get(name, ""),
                **(tables or {}).get(name, {}),
            }
    assert set(props) == set(SCHEMA)
    return props


def _outputs_table() -> dict[str, Any]:
    """The schema of ``[outputs]``."""
    return _table(
        "outputs",
        SCHEMA["outputs"],
        {
            **_ranged("outputs"),
            "variables": {"items": {"type": "string", "pattern": _VARIABLE}},
            "csv": {"default": True},
            "figures": {"default": True},
            "transient_fraction": {**_ranged("outputs")["transient_fraction"], "default": 0.5},
        },
    )


def _coupling_table() -> dict[str, Any]:
    """The schema of ``[coupling]``: connections and their linear transformations."""
    return _table(
        "coupling",
        SCHEMA["coupling"],
        {
            "connections": {"items": {"type": "string", "pattern": _CONNECTION}},
            "linear": {
                "propertyNames": {"pattern": _VARIABLE},
                "additionalProperties": {
                    "type": "object",
                    "properties": {"factor": {"type": "number"}, "offset": {"type": "number"}},
                    "additionalProperties": False,
                },
            },
        },
    )
