"""A validated scenario: :class:`Scenario`, its :class:`UnitSpec` entries, and :class:`ScenarioError`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gearcosim.cosim.interface import Interface, physical_unit
from gearcosim.cosim.master import Connection, MasterSettings
from gearcosim.cosim.unit_log import UnitLog
from gearcosim.scenario.input_table import InputTable
from gearcosim.scenario.surrogate_file import SurrogateFile
from gearcosim.status import value_text

__all__ = ["Scenario", "ScenarioError", "UnitSpec", "scenario_summary"]


class ScenarioError(ValueError):
    """A scenario was refused; ``issues`` lists ``(key_path, reason)``; the message names the file."""

    def __init__(self, path: str | Path, issues: Sequence[tuple[str, str]]) -> None:
        self.path = str(path)
        self.issues = list(issues)
        lines = [
            f"{self.path}: {key}: {reason}" if key else f"{self.path}: {reason}"
            for key, reason in self.issues
        ]
        super().__init__(f"scenario refused ({len(self.issues)} problem(s)):\n  " + "\n  ".join(lines))


@dataclass
class UnitSpec:
    """One unit of a scenario, resolved.

    Attributes
    ----------
    name : str
    fmu : str
        As written: a built-in name or a path.
    builtin : str or None
        Built-in name, or None for a user FMU.
    path : Path or None
        The FMU file (built-ins: after building; None when only in-process).
    memoryless : bool
    parameters : dict
        As written (keys may carry unit suffixes).
    fmi_parameters : dict
        Converted to the unit's variable names and SI.
    inputs : dict
        Constant inputs (variable -> value of the variable's type).
    interface : Interface or None
    param_keys : dict
        FMU parameter name -> the key as written.
    input_table : InputTable or None
        Inputs given as a table of time (``[units.NAME.input_table]``).
    surrogate : SurrogateFile or None
        The trained surrogate file a damper unit names (``surrogate = "s.npz"``), read and checked.
    """

    name: str
    fmu: str
    builtin: str | None
    path: Path | None
    memoryless: bool
    parameters: dict[str, Any]
    fmi_parameters: dict[str, Any] = field(default_factory=dict)
    inputs: dict[str, Any] = field(default_factory=dict)
    interface: Interface | None = None
    param_keys: dict[str, str] = field(default_factory=dict)
    input_table: InputTable | None = None
    surrogate: SurrogateFile | None = None

    def value(self, name: str) -> Any:
        """A parameter's value in SI under the unit's variable name: the scenario's (converted), else
        the one written (before conversion), else the unit's start value (its default); None when the
        unit has no such variable."""
        if name in self.fmi_parameters:
            return self.fmi_parameters[name]
        if name in self.parameters:
            return self.parameters[name]
        var = self.interface.variables.get(name) if self.interface is not None else None
        return var.start if var is not None else None

    @property
    def elastic_ring(self) -> bool:
        """A built-in ERSFD damper (the Python or the standalone C FMU) whose ring is the elastic one
        (given, or the default; the plain SFD, ``model = "flsfd"``, has no ring)."""
        damper = (
            self.builtin in ("ersfd_damper", "ersfd_damper_standalone") and self.value("model") != "flsfd"
        )
        return damper and self.value("ring") == "elastic"


@dataclass
class Scenario:
    """A validated scenario, ready to run."""

    path: Path
    text: str
    data: dict[str, Any]
    name: str
    description: str
    backend: str
    units: dict[str, UnitSpec]
    order: list[str]
    connections: list[Connection]
    master: MasterSettings
    start: float
    stop: float
    step: float
    n_steps: int
    record_every: int
    mesh_period: float | None
    outputs: list[str]
    csv: bool
    figures: bool
    transient_fraction: float
    sweep: dict[str, Any] | None
    overrides: list[str] = field(default_factory=list)
    #: What each unit logged in the validator's dry initialisation (``gearcosim validate --log-level``).
    unit_logs: list[UnitLog] = field(default_factory=list)

    def fixed_inputs(self) -> dict[str, Any]:
        """Constant inputs as ``{"unit.variable": value}``."""
        return {f"{u}.{k}": v for u, spec in self.units.items() for k, v in spec.inputs.items()}

    def input_tables(self) -> dict[str, InputTable]:
        """Input tables by unit name."""
        return {u: spec.input_table for u, spec in self.units.items() if spec.input_table is not None}


def _parameters_text(spec: UnitSpec) -> str:
    """``name = value unit`` of a unit's FMU parameters (SI; the unit from the variable's description)."""
    variables = spec.interface.variables if spec.interface is not None else {}

    def unit(name: str) -> str:
        v = variables.get(name)
        u = (physical_unit(v.description) or v.unit) if v is not None else ""
        return f" {u}" if u and u != "1" and not u.startswith(("[", "a |")) and "|" not in u else ""

    return ", ".join(f"{k} = {value_text(v)}{unit(k)}" for k, v in spec.fmi_parameters.items())


def scenario_summary(s: Scenario) -> str:
    """A few lines describing a validated scenario (``gearcosim validate``)."""
    lines = [f"{s.path}: OK", f"  name: {s.name}   backend: {s.backend}   mode: {s.master.mode}"]
    lines.append(
        f"  time: {s.start:g} .. {s.stop:.6g} s, step {s.step:.4g} s, {s.n_steps} steps"
        + (f" ({s.step and s.mesh_period / s.step:.0f} per mesh period)" if s.mesh_period else "")
    )
    for u in s.order:
        spec = s.units[u]
        lines.append(
            f"  unit {u}: {spec.fmu}"
            + (" (memoryless)" if spec.memoryless else "")
            + (f" {{{_parameters_text(spec)}}}" if spec.fmi_parameters else "")
            + (
                f"; inputs {', '.join(spec.input_table.names)} from {spec.input_table.path.name} "
                f"({spec.input_table.interpolation})"
                if spec.input_table
                else ""
            )
            + (
                f"; surrogate {spec.surrogate.path} (sha256 {spec.surrogate.sha256[:16]}, trained for "
                f"h_boss = {spec.surrogate.params.h_boss * 1e3:.6g} mm, {spec.surrogate.film} film)"
                if spec.surrogate
                else ""
            )
        )
    lines.append(
        f"  {len(s.connections)} connections"
        + (f" ({n} with a linear transformation)" if (n := sum(c.linear for c in s.connections)) else "")
        + f", {len(s.outputs)} recorded variables"
        + (f", sweep over {s.sweep.get('parameter')}" if s.sweep else "")
    )
    return "\n".join(lines)
