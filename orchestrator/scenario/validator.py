"""Scenario files (TOML): schema, loading, ``--set`` overrides and validation before any run.

A scenario names its units (built-in FMUs ``gear_8dof`` / ``ersfd_damper`` or a path to any FMI 2.0
co-simulation FMU), their parameters, the connections, the master settings, the backend, the time span
and step, the outputs and an optional sweep. The full key reference is docs/scenarios.md; the shipped
files in ``scenarios/`` (``gearcosim examples``) are commented examples.

Validation refuses, with the file, the key path and the reason (all problems at once):
unknown keys (with the closest allowed key), wrong types, out-of-range values, missing or incompatible
FMUs (not FMI 2.0 co-simulation, no state save where the iteration needs one), unknown variables,
values and connections of the wrong causality or type (the message names both), input tables that
are malformed or do not cover the run, inputs given twice or not at all, and parameters that the
unit itself refuses (a dry initialisation of each unit with its parameters).

Decisions where the design is silent (also in docs/scenarios.md):

- Parameter units: a parameter key is passed to the unit as is when the unit has a variable of that
  name (``speed_rpm``, ``alpha_n_deg`` are the gear's own names). Otherwise a key ending in ``_mm``,
  ``_um`` or ``_deg`` is converted to SI (m, m, rad) and passed as its stem (``h_boss_mm = 0.2`` sets
  ``h_boss = 2e-4``).
- Time: exactly one of ``time.stop`` (s) / ``time.n_mesh_periods``, and one of ``time.step`` (s) /
  ``time.steps_per_mesh_period``; mesh-period forms need a ``gear_8dof`` unit (mesh period
  60 / (speed_rpm * n_teeth_p)).
- The first unit of ``master.order`` (default: the first unit in the file) is the leader, the only unit
  that may be fed by later units (the tear variables of the iteration).
- ``--set KEY=VALUE``: KEY is a dotted path in the file (``units.gear.parameters.speed_rpm``), the
  shorthand ``UNIT.PARAMETER`` (``gear.speed_rpm``), or ``BUILTIN.PARAMETER`` for every unit of a
  built-in type (``ersfd_damper.h_boss_mm=0.15`` sets both dampers); VALUE is read as a TOML value (a
  bare word is a string). The same keys serve as sweep parameters and cases.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from gearcosim.builtin import BUILTIN_UNITS, BuiltinError, builtin_fmu_path, is_fmu_only, load_slave_class
from gearcosim.cosim.interface import UnitError, describe_fmu, describe_slave
from gearcosim.cosim.master import Connection, MasterSettings
from gearcosim.cosim.settings import SettingError
from gearcosim.cosim.signals import connection_problem
from gearcosim.cosim.unit_log import UnitLog
from gearcosim.files import file_problem, unpacked_size_problem
from gearcosim.scenario.dependents import root_causes_once
from gearcosim.scenario.dry_init import dry_initialize
from gearcosim.scenario.elastic_checks import elastic_ring_problems, elastic_ring_timing
from gearcosim.scenario.fmufile import binary_problem
from gearcosim.scenario.input_table import input_table_problems, span_problem
from gearcosim.scenario.linear import linear_connections
from gearcosim.scenario.model import Scenario, ScenarioError, UnitSpec
from gearcosim.scenario.ranges import number_problems, parameter_problem, record_size_problem
from gearcosim.scenario.schema import (
    BACKENDS,
    KEY_RANGES,
    SCHEMA,
    UNIT_KEYS,
    UnknownParameter,
    parameter_value,
    type_problem,
)
from gearcosim.scenario.support import gear_support, journal_sources, support_problems
from gearcosim.scenario.surrogate_file import read_surrogate, surrogate_problems
from gearcosim.scenario.values import causality_problem, checked_value, describe

__all__ = ["TableCheck", "Validator"]

#: A check of one top-level table that the scenario layer does not know (e.g. ``[sweep]``):
#: ``check(table, data, units) -> [(key path, reason), ...]``.
TableCheck = Callable[[Any, Mapping[str, Any], Mapping[str, UnitSpec]], list[tuple[str, str]]]

_MASTER_DEFAULTS = MasterSettings()


class Validator:
    """Checks scenario data and builds the :class:`Scenario` (every problem collected, then raised).

    Parameters
    ----------
    path : Path
        The file (for messages, and the folder relative FMU paths start from).
    text : str
        The file's text (kept in the scenario for the manifest).
    data : dict
        The parsed (and overridden) TOML.
    overrides : list of str
        The ``--set`` items applied.
    check_units : bool
        Dry-initialise every unit with its parameters.
    table_checks : mapping, optional
        Top-level table name -> :data:`TableCheck`, for tables another layer owns (``sweep``).
    """

    def __init__(
        self,
        path: Path,
        text: str,
        data: dict[str, Any],
        overrides: list[str],
        check_units: bool,
        table_checks: Mapping[str, TableCheck] | None = None,
    ) -> None:
        self.path, self.text, self.data, self.overrides = path, text, data, overrides
        self.check_units = check_units
        self.table_checks = dict(table_checks or {})
        self.issues: list[tuple[str, str]] = []
        self.unit_logs: list[UnitLog] = []

    def fail(self, key: str, reason: str) -> None:
        self.issues.append((key, reason))

    def unknown(self, key: str, name: str, allowed: Iterable[str]) -> None:
        close = difflib.get_close_matches(name, list(allowed), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        home = next((t for t, spec in SCHEMA.items() if isinstance(spec, dict) and name in spec), None)
        if "." in key and (name in SCHEMA or home is not None):
            where = f"[{name}] is a top-level table" if name in SCHEMA else f"{name!r} belongs in [{home}]"
            hint += f"; {where}: in TOML a key written after a [table] header belongs to that table"
        self.fail(key, f"unknown key {name!r}{hint} (allowed: {', '.join(sorted(allowed))})")

    def typed(self, key: str, value: Any, kind: type) -> bool:
        problem = type_problem(value, kind)
        if problem:
            self.fail(key, problem)
        return problem is None

    def table(self, name: str) -> dict[str, Any]:
        value = self.data.get(name, {})
        if not isinstance(value, dict):
            self.fail(name, f"expected a table, got {type(value).__name__}")
            return {}
        spec = SCHEMA[name]
        if isinstance(spec, dict):
            for k, v in value.items():
                if k not in spec:
                    self.unknown(f"{name}.{k}", k, spec)
                else:
                    self.typed(f"{name}.{k}", v, spec[k])
        return value

    def run(self) -> Scenario:
        for k in self.data:
            if k not in SCHEMA:
                self.unknown(k, k, SCHEMA)
        self.issues += number_problems(self.data)  # nan / inf anywhere (scenario.ranges)
        sc = self.table("scenario")
        time_t = self.table("time")
        master_t = self.table("master")
        outputs_t = self.table("outputs")
        sweep_t = self.data.get("sweep")
        if sweep_t is not None:
            sweep_t = self.table("sweep")
        backend = sc.get("backend", "fmu")
        if backend not in BACKENDS:
            self.fail("scenario.backend", f"{backend!r} is not one of {', '.join(BACKENDS)}")
            backend = "fmu"
        name = sc.get("name", self.path.stem)
        units = self.units(backend)
        order = self.order(master_t, units)
        connections = self.connections(units, order)
        connections, linear = linear_connections(self.data.get("coupling"), connections, units, backend)
        self.issues += linear
        settings = self.master(master_t)
        self.inputs_connected(units, connections)
        elastic_ring_timing(units, connections)
        for key, reason in support_problems(units, connections):
            self.fail(key, reason)
        self.state_capability(units, settings)
        mesh_period = self.mesh_period(units)
        start, stop, step, n_steps, record_every = self.time(time_t, mesh_period)
        self.table_spans(units, start, stop, step, backend)
        outputs = self.outputs(outputs_t, units)
        size = record_size_problem(n_steps, record_every, len(outputs), backend != "native")
        if size:
            self.fail("time", size)
        frac = outputs_t.get("transient_fraction", 0.5)
        r = KEY_RANGES["outputs.transient_fraction"]
        if isinstance(frac, (int, float)) and not r.contains(frac):
            self.fail("outputs.transient_fraction", f"{frac!r} out of range: allowed {r.text()}")
        for table, check in self.table_checks.items():
            if self.data.get(table) is not None:
                for key, reason in check(self.data[table], self.data, units):
                    self.fail(key, reason)
        if backend == "native":
            self.native_topology(units, connections)
        if self.check_units:
            clean = {
                n: u
                for n, u in units.items()
                if not any(k.startswith(f"units.{n}.") or k == f"units.{n}" for k, _ in self.issues)
            }
            self.unit_logs = dry_initialize(clean, self.fail)
        if self.issues:
            raise ScenarioError(self.path, root_causes_once(self.issues, self.data, units))
        return Scenario(
            path=self.path,
            text=self.text,
            data=self.data,
            name=str(name),
            description=str(sc.get("description", "")),
            backend=backend,
            units=units,
            order=order,
            connections=connections,
            master=settings,
            start=start,
            stop=stop,
            step=step,
            n_steps=n_steps,
            record_every=record_every,
            mesh_period=mesh_period,
            outputs=outputs,
            csv=bool(outputs_t.get("csv", True)),
            figures=bool(outputs_t.get("figures", True)),
            transient_fraction=float(frac),
            sweep=sweep_t,
            overrides=self.overrides,
            unit_logs=self.unit_logs,
        )

    # -- units -----------------------------------------------------------------------------------
    def units(self, backend: str) -> dict[str, UnitSpec]:
        raw = self.data.get("units")
        if not isinstance(raw, dict) or not raw:
            self.fail("units", 'at least one unit is needed, e.g. [units.gear] fmu = "gear_8dof"')
            return {}
        out: dict[str, UnitSpec] = {}
        for uname, u in raw.items():
            key = f"units.{uname}"
            if not isinstance(u, dict):
                self.fail(key, f"expected a table, got {type(u).__name__}")
                continue
            if "." in uname:
                self.fail(key, "unit names may not contain '.'")
            for k, v in u.items():
                if k not in UNIT_KEYS:
                    self.unknown(f"{key}.{k}", k, UNIT_KEYS)
                else:
                    self.typed(f"{key}.{k}", v, UNIT_KEYS[k])
            fmu = u.get("fmu")
            if not isinstance(fmu, str):
                if fmu is None:
                    self.fail(
                        f"{key}.fmu",
                        f"missing: a built-in ({', '.join(BUILTIN_UNITS)}) or a path to an .fmu file",
                    )
                continue
            builtin = fmu if fmu in BUILTIN_UNITS else None
            sur, problems = read_surrogate(u.get("surrogate"), f"{key}.surrogate", self.path.parent, builtin)
            self.issues += problems
            spec = UnitSpec(
                name=uname,
                fmu=fmu,
                builtin=builtin,
                path=None,
                memoryless=bool(u.get("memoryless", BUILTIN_UNITS[fmu][1] if builtin else False)),
                parameters=dict(u.get("parameters", {})) if isinstance(u.get("parameters"), dict) else {},
                inputs=dict(u.get("inputs", {})) if isinstance(u.get("inputs"), dict) else {},
                surrogate=sur,
            )
            try:
                if builtin is None:
                    p = Path(fmu).expanduser()
                    if not p.is_absolute():
                        p = (self.path.parent / p).resolve()
                    problem = file_problem(p, "an .fmu file")
                    if problem is not None:
                        self.fail(
                            f"{key}.fmu",
                            f"{'FMU ' if problem.startswith('file not found') else ''}{problem} (paths "
                            f"are relative to the scenario file; built-ins: {', '.join(BUILTIN_UNITS)})",
                        )
                        continue
                    if problem := unpacked_size_problem(p):  # a zip bomb: not even its XML is read
                        self.fail(f"{key}.fmu", problem)
                        continue
                    spec.path = p
                    spec.interface = describe_fmu(p)
                    if problem := binary_problem(p):  # the unit is kept: its wiring is still checked
                        self.fail(f"{key}.fmu", problem)
                elif backend == "fmu" or is_fmu_only(builtin):  # no slave class: its FMU in any backend
                    spec.path = builtin_fmu_path(builtin, sur.path if sur else None)  # the FMU that runs it
                    spec.interface = describe_fmu(spec.path)
                else:
                    spec.interface = describe_slave(load_slave_class(builtin)(instance_name=uname))
            except BuiltinError as exc:
                self.fail(f"{key}.fmu", str(exc))
                continue
            except (UnitError, OSError, FileNotFoundError) as exc:
                self.fail(f"{key}.fmu", f"incompatible or unreadable FMU: {exc}")
                continue
            self.parameters(spec)
            self.issues += surrogate_problems(spec)  # when it fits: passed on to the unit
            self.issues += elastic_ring_problems(spec, u.get("memoryless"))
            self.input_table(spec, u.get("input_table"))
            out[uname] = spec
        return out

    def parameters(self, spec: UnitSpec) -> None:
        iface = spec.interface
        assert iface is not None
        params = {v.name: v for v in iface.variables.values() if v.causality == "parameter"}
        for pname, value in spec.parameters.items():
            key = f"units.{spec.name}.parameters.{pname}"
            try:
                target, value = parameter_value(params, pname, value)
            except UnknownParameter:
                other = iface.variables.get(pname)
                if other is not None:  # it exists, as an input, output, local...
                    self.fail(key, causality_problem(spec.name, other, "parameter", list(params)))
                else:
                    self.unknown(key, pname, params)
                continue
            except ValueError as exc:
                self.fail(key, str(exc))
                continue
            problem = parameter_problem(spec.builtin, target, value)  # physical range (scenario.ranges)
            if problem:
                self.fail(key, problem)
                continue
            spec.fmi_parameters[target] = value
            spec.param_keys[target] = pname
        for iname, value in spec.inputs.items():
            key = f"units.{spec.name}.inputs.{iname}"
            var = iface.variables.get(iname)
            if var is None:
                self.unknown(key, iname, iface.names("input"))
            elif var.causality != "input":
                self.fail(key, causality_problem(spec.name, var, "input", iface.names("input")))
            else:
                try:
                    spec.inputs[iname] = checked_value(var, value)
                except ValueError as exc:
                    self.fail(key, str(exc))

    def input_table(self, spec: UnitSpec, raw: Any) -> None:
        """``[units.NAME.input_table]``: keys, file, columns and cells (the span: :meth:`table_spans`)."""
        if isinstance(raw, dict) and spec.interface is not None:
            spec.input_table, problems = input_table_problems(
                raw, spec.name, spec.interface, self.path.parent
            )
            for key, reason in problems:
                self.fail(key, reason)

    def table_spans(
        self, units: dict[str, UnitSpec], start: float, stop: float, step: float, backend: str
    ) -> None:
        """Every input table covers the run, and the backend can feed it."""
        for uname, spec in units.items():
            if spec.input_table is None:
                continue
            if backend == "native":
                self.fail(
                    f"units.{uname}.input_table",
                    'input tables are fed by the master: use backend = "fmu" or "inprocess"',
                )
            problem = span_problem(spec.input_table, start, stop, step)
            if problem:
                self.fail(f"units.{uname}.input_table.file", problem)

    def order(self, master_t: dict[str, Any], units: dict[str, UnitSpec]) -> list[str]:
        order = master_t.get("order")
        if order is None:
            return list(units)
        if not isinstance(order, list) or not all(isinstance(o, str) for o in order):
            return list(units)
        missing = [u for u in units if u not in order]
        extra = [o for o in order if o not in units]
        if missing or extra or len(set(order)) != len(order):
            self.fail(
                "master.order", f"must list every unit exactly once: missing {missing}, unknown {extra}"
            )
            return list(units)
        return list(order)

    def connections(self, units: dict[str, UnitSpec], order: list[str]) -> list[Connection]:
        raw = self.table("coupling").get("connections", [])
        if not isinstance(raw, list):
            return []
        rank = {u: i for i, u in enumerate(order)}
        out: list[Connection] = []
        seen: dict[str, int] = {}
        for i, item in enumerate(raw):
            key = f"coupling.connections[{i}]"
            if not isinstance(item, str) or item.count("->") != 1:
                self.fail(key, f'expected "unit.output -> unit.input", got {item!r}')
                continue
            src, dst = (s.strip() for s in item.split("->"))
            ends = []
            for end, causality in ((src, "output"), (dst, "input")):
                if end.count(".") < 1:
                    self.fail(key, f"{end!r}: expected unit.variable")
                    break
                uname, var = end.split(".", 1)
                spec = units.get(uname)
                if spec is None:
                    self.fail(key, f"{end!r}: unknown unit {uname!r} (units: {', '.join(units)})")
                    break
                v = spec.interface.variables.get(var) if spec.interface else None
                if v is None or v.causality != causality:
                    allowed = spec.interface.names(causality) if spec.interface else []
                    close = difflib.get_close_matches(var, allowed, n=1)
                    hint = f"; did you mean {close[0]!r}?" if close else ""
                    what = (
                        f"unit {uname!r} has no variable {var!r}"
                        if v is None
                        else f"{var!r} of unit {uname!r} is {describe(v)}, not an {causality}"
                    )
                    self.fail(key, f"{end!r}: {what}{hint} ({causality}s: {', '.join(allowed)})")
                    break
                ends.append((uname, v))
            else:
                (su, sv), (du, dv) = ends
                if su == du:
                    self.fail(key, f"{item!r} connects a unit to itself")
                    continue
                problem = connection_problem(sv, dv)
                if problem:
                    self.fail(key, f"{item!r}: {problem}")
                    continue
                if rank[su] >= rank[du] and du != order[0]:
                    self.fail(
                        key,
                        f"{item!r}: only the first unit in master.order ({order[0]!r}) may be fed "
                        "by a unit after it; reorder master.order",
                    )
                    continue
                if dst in seen:
                    self.fail(key, f"input {dst!r} is already connected by coupling.connections[{seen[dst]}]")
                    continue
                seen[dst] = i
                out.append(Connection(src, dst))
        return out

    def inputs_connected(self, units: dict[str, UnitSpec], connections: list[Connection]) -> None:
        targets = {c.target for c in connections}
        for uname, spec in units.items():
            if spec.interface is None:
                continue
            tabled = set(spec.input_table.names) if spec.input_table else set()
            broken = any(k.startswith(f"units.{uname}.input_table") for k, _ in self.issues)
            for iname in spec.interface.names("input"):
                full = f"{uname}.{iname}"
                given = [
                    where
                    for where, yes in (
                        ("coupling.connections", full in targets),
                        (f"[units.{uname}.inputs]", iname in spec.inputs),
                        (f"[units.{uname}.input_table]", iname in tabled),
                    )
                    if yes
                ]
                if len(given) > 1:
                    key = (
                        f"units.{uname}.inputs.{iname}"
                        if iname in spec.inputs
                        else f"units.{uname}.input_table"
                    )
                    self.fail(key, f"input {full!r} is given by {' and '.join(given)}; give it once")
                elif not given and not broken:  # a refused table's inputs are not "unconnected" too
                    self.fail(
                        "coupling.connections",
                        f"input {full!r} is not connected (connect it, or give a "
                        f"constant in [units.{uname}.inputs] or a column of [units.{uname}.input_table])",
                    )

    def master(self, master_t: dict[str, Any]) -> MasterSettings:
        kwargs = {k: v for k, v in master_t.items() if k != "order" and k in SCHEMA["master"]}
        try:
            return MasterSettings(**kwargs)
        except SettingError as exc:  # the key as data
            self.fail(exc.key, exc.reason)
        except (ValueError, TypeError) as exc:
            self.fail("master", str(exc))
        return _MASTER_DEFAULTS

    def state_capability(self, units: dict[str, UnitSpec], settings: MasterSettings) -> None:
        if settings.mode != "iterative":
            return
        for uname, spec in units.items():
            if (
                spec.interface is not None
                and not spec.memoryless
                and not spec.interface.can_get_and_set_state
            ):
                flag = (
                    "canGetAndSetFMUState"
                    if spec.interface.fmi_version.startswith("3.")
                    else "canGetAndSetFMUstate"
                )
                self.fail(
                    f"units.{uname}.fmu",
                    (
                        f"incompatible FMU {spec.fmu!r}: it cannot save its state ({flag} is "
                        "false) but takes part in the block iteration; set memoryless = true if its outputs "
                        'depend only on its current inputs, or master.mode = "explicit"'
                    ),
                )

    def mesh_period(self, units: dict[str, UnitSpec]) -> float | None:
        gears = [s for s in units.values() if s.builtin == "gear_8dof" and s.interface is not None]
        if not gears:
            return None
        g = gears[0]
        assert g.interface is not None  # the gears kept above have one
        rpm = g.fmi_parameters.get("speed_rpm", g.interface.variables["speed_rpm"].start)
        teeth = g.fmi_parameters.get("n_teeth_p", g.interface.variables["n_teeth_p"].start)
        if (
            not isinstance(rpm, (int, float))
            or not 0 < rpm < math.inf
            or not isinstance(teeth, int)
            or teeth < 1
        ):
            return None
        return 60.0 / (float(rpm) * int(teeth))

    def time(self, t: dict[str, Any], mesh_period: float | None) -> tuple[float, float, float, int, int]:
        start = float(t.get("start", 0.0)) if isinstance(t.get("start", 0.0), (int, float)) else 0.0
        stop = step = math.nan
        if ("stop" in t) == ("n_mesh_periods" in t):
            self.fail("time", "give exactly one of time.stop (s) and time.n_mesh_periods")
        elif "stop" in t:
            stop = float(t["stop"])
        elif mesh_period is None:
            self.fail("time.n_mesh_periods", "needs a gear_8dof unit with speed_rpm > 0; use time.stop (s)")
        else:
            if not (r := KEY_RANGES["time.n_mesh_periods"]).contains(t["n_mesh_periods"]):
                self.fail("time.n_mesh_periods", f"{t['n_mesh_periods']!r} out of range: allowed {r.text()}")
            stop = start + float(t["n_mesh_periods"]) * mesh_period
        if ("step" in t) == ("steps_per_mesh_period" in t):
            self.fail("time", "give exactly one of time.step (s) and time.steps_per_mesh_period")
        elif "step" in t:
            step = float(t["step"])
            if not (r := KEY_RANGES["time.step"]).contains(step):
                self.fail("time.step", f"{step!r} out of range: allowed {r.text()}")
        elif mesh_period is None:
            self.fail(
                "time.steps_per_mesh_period", "needs a gear_8dof unit with speed_rpm > 0; use time.step"
            )
        else:
            n = t["steps_per_mesh_period"]
            if not (r := KEY_RANGES["time.steps_per_mesh_period"]).contains(n):
                self.fail("time.steps_per_mesh_period", f"{n!r} out of range: allowed {r.text()}")
            else:
                step = mesh_period / n
        if math.isfinite(stop) and not stop > start:
            self.fail("time.stop", f"{stop!r} s must be > time.start = {start!r} s")
        n_steps = 0
        if math.isfinite(stop) and math.isfinite(step) and step > 0 and stop > start:
            ratio = (stop - start) / step  # inf for a start of -inf or -1e308 (refused below)
            n_steps = round(ratio) if ratio < 1e12 else 10**12
            if n_steps < 1 or n_steps > 50_000_000:
                self.fail("time", f"{n_steps} communication steps: allowed 1..5e7")
            stop = start + n_steps * step
        every = t.get("record_every", 1)
        if isinstance(every, int) and not (r := KEY_RANGES["time.record_every"]).contains(every):
            self.fail("time.record_every", f"{every!r} out of range: allowed {r.text()}")
        return start, stop, step, n_steps, int(every) if isinstance(every, int) else 1

    def outputs(self, o: dict[str, Any], units: dict[str, UnitSpec]) -> list[str]:
        names = o.get("variables")
        if names is None:
            return [
                f"{u}.{v.name}"
                for u, s in units.items()
                if s.interface
                for v in s.interface.variables.values()
                if v.causality == "output"
            ]
        out: list[str] = []
        if not isinstance(names, list):
            return out
        for i, n in enumerate(names):
            key = f"outputs.variables[{i}]"
            if not isinstance(n, str) or "." not in n:
                self.fail(key, f'expected "unit.variable", got {n!r}')
                continue
            uname, var = n.split(".", 1)
            spec = units.get(uname)
            if spec is None or spec.interface is None:
                self.fail(key, f"unknown unit {uname!r}")
                continue
            if var not in spec.interface.variables:  # any type, any causality: FMI can get every variable
                self.unknown(key, var, list(spec.interface.variables))
                continue
            out.append(n)
        return out

    def native_topology(self, units: dict[str, UnitSpec], connections: list[Connection]) -> None:
        gears = [u for u, s in units.items() if s.builtin == "gear_8dof"]
        dampers = [u for u, s in units.items() if s.builtin == "ersfd_damper"]
        if len(gears) != 1 or len(units) != len(gears) + len(dampers):
            self.fail(
                "scenario.backend",
                "native needs exactly one gear_8dof unit and ersfd_damper units "
                'only (user FMUs and ersfd_damper_standalone run with backend = "fmu" or "inprocess")',
            )
            return
        g = gears[0]
        if any(k == "coupling.connections" for k, _ in self.issues):
            return  # the wiring is refused already (the support topology): one root cause once
        feeds = {c.target: c.source for c in connections}
        for body in ("p", "g"):
            for comp in ("x", "y"):
                src = feeds.get(f"{g}.F{body}{comp}")
                if src is None:
                    continue
                d = src.split(".", 1)[0]
                allowed = journal_sources(g, body, gear_support(units[g]))
                if src != f"{d}.F{comp}" or any(feeds.get(f"{d}.{v}") not in a for v, a in allowed.items()):
                    names = " or ".join(
                        ", ".join(a[i] for a in allowed.values()) for i in range(len(allowed["x"]))
                    )
                    self.fail(
                        "coupling.connections",
                        f"native backend: {g}.F{body}{comp} must come from a damper fed by {names} "
                        "(the standard wiring)",
                    )
                    return
