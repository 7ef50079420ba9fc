"""Co-simulation master: block iteration per communication step, and explicit Gauss-Seidel.

The coupled system is a list of units in sweep order. The first unit is the *leader* (the gear): it is
the only unit that receives values from units after it (the damper forces, the *tear* variables).
Every other unit (a *follower*: the dampers, a user's bearing) is fed by units before it.

Block iteration, per communication step [t, t + h] (docs/design.md section 6):

1. save the state of every unit that is not memoryless;
2. set the tear guess u_k (damper forces at t + h) into the leader, leader ``do_step`` (the gear
   interpolates its inputs linearly over the step between their value at t and u_k: the master asks
   for that through the unit's Boolean parameter :data:`STEP_END_INPUTS`, see below);
3. read the leader's coupled outputs y_k (journal positions and velocities at t + h), set them into
   the followers, followers ``do_step``, read their outputs: the new forces u~_k;
4. residuals: force r_F = max |u~_k - u_k| against ``atol_force + rtol * max |u~_k|``; displacement
   r_y = max |y_k - y_(k-1)| against ``atol_displacement + rtol * max |y_k|`` (leader outputs in their
   SI units: m and m/s). Both must pass; the displacement residual needs two sweeps, so a converged step
   costs at least two iterations. With ``displacement_residual = "estimate"`` r_y is that change
   times the force residual's contraction over the last update, ``r_F / max |u_k - u_(k-1)|`` where
   below 1 (y follows u through the leader's step, so its distance to the converged values shrinks
   as u's does): after a poor predictor's large first correction a step can end at its second
   iteration instead of a third that only confirms it;
5. if not converged: relax the forces (Aitken's dynamic relaxation or IQN-ILS), restore the saved
   states and repeat from 2, up to ``max_iterations``;
6. accept: free the saved states; the last u~ is the predictor of the next step.

A step that does not converge is never silent: ``on_nonconvergence = "error"`` (default) raises
:class:`NonConvergenceError` saying at which time and by how much, after everything accepted so far
was recorded; ``"warn"`` accepts the last iterate, counts it and warns once per run.

Explicit mode (``mode = "explicit"``): one sweep per step, no rollback; the leader sees the last
computed forces held constant over the step (first-order coupling). Its coupling defect |u~ - u| is
recorded as the force residual.

Typed signals (:mod:`gearcosim.cosim.signals`): a connection joins an output and an input of one
value type (an Enumeration is an Integer) or widens an Integer to a Real. Reals go through the fast
path of one ``get_real`` / ``set_real`` per unit and step, as before; the other types through one
typed call per unit and type, and only when a unit has such connections. In the block iteration,
Integer, Boolean and String values are never relaxed: a non-Real input of the leader takes the value
its source gave in the last pass, and a step has converged only when a pass changes none of the
leader's non-Real inputs and coupled outputs (with the Real residuals within their tolerances).
A connection into a Real input may carry a linear transformation (``Connection.factor``,
``offset``: the input is ``factor * output + offset``, e.g. an SSP ``ssc:LinearTransformation`` or a
unit conversion); the leader's tear values are the transformed inputs.

Timed inputs (input tables, ``input_tables``): FMI semantics. Before ``do_step(t, h)`` each table
input is set to its value at the communication point ``t`` (after a jump listed at ``t``), and the
unit holds it over the step; at initialization the value at the start time (before a jump there).
A unit initialised with ``inputs_at_step_end = true`` (below) reads its inputs as the values at
``t + h``: its table inputs are then set to the table's value at ``t + h`` (before a jump there), so
the unit ramps between the table's values at the two ends of the step instead of a step behind.
A unit with direct feedthrough therefore shows the value set at ``t`` in its outputs read after the
step, recorded at ``t + h``, as in fmpy's ``simulate_fmu``.
Input timing. FMI 2.0 reads an input set before ``doStep(t, h)`` as the value at ``t``; this master
sets the values at ``t + h`` (the followers' outputs after the leader stepped, the tear guess). A unit
that declares the Boolean parameter ``inputs_at_step_end`` (:data:`STEP_END_INPUTS`; the gear FMU
does) is initialised with it set to true, unless the caller's parameters give it: the unit then
interpolates from its previous inputs to the new ones, which makes the iterated coupling second
order. A unit without it gets the standard reading. This is done in both modes, so ``explicit`` runs
as before.

Run state (a run's resume file, :mod:`gearcosim.run.resume`): :meth:`Master.get_run_state` gives
everything the rest of a run depends on as named arrays (the master's state across steps, the
recording so far, every unit's serialized FMU state); :meth:`Master.set_run_state` restores it into a
master built and initialised from the same scenario, and :meth:`Master.run` then continues on the
same times and recorded steps, so the continued run is bit-identical to one that was not stopped.

Decisions where the design is silent: the tear predictor is the last accepted force (``"constant"``)
or its extrapolation through the last two (``"linear"``) or three (``"quadratic"``) steps; Aitken
restarts each step from ``omega0``; IQN-ILS starts each step with one relaxed step of ``omega0`` and
may reuse the difference columns of the last ``iqn_reuse`` steps; its least-squares problem is solved
by LAPACK's SVD-based ``gelsd`` (singular values below ``rcond = 1e-10`` of the largest dropped: the
minimum-norm solution where the columns are dependent).
"""

from __future__ import annotations

import math
import time as _time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gearcosim.cosim.exchange import RealExchange, make_exchange
from gearcosim.cosim.interface import UnitTerminated
from gearcosim.cosim.recording import Recording, StepStats
from gearcosim.cosim.settings import SETTING_CHOICES, SETTING_RANGES, MasterSettings
from gearcosim.cosim.signals import StringTable, TimedInputs, by_type, connection_problem
from gearcosim.cosim.step_size import step_to
from gearcosim.cosim.units import Channel, Unit

__all__ = [
    "SETTING_CHOICES",
    "SETTING_RANGES",
    "STEP_END_INPUTS",
    "Connection",
    "Master",
    "MasterSettings",
    "NonConvergenceError",
    "Recording",
    "StepStats",
    "reads_inputs_at_step_end",
]


#: The Boolean parameter by which a unit offers end-of-step input semantics (module docstring).
STEP_END_INPUTS = "inputs_at_step_end"


def unit_parameters(unit: Unit, given: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters the master initialises ``unit`` with: ``given``, plus ``inputs_at_step_end =
    True`` when the unit declares that Boolean parameter and ``given`` does not set it."""
    out = dict(given)
    var = unit.variables.get(STEP_END_INPUTS)
    if var is not None and var.causality == "parameter" and var.type == "Boolean":
        out.setdefault(STEP_END_INPUTS, True)
    return out


def reads_inputs_at_step_end(unit: Unit, parameters: Mapping[str, Any]) -> bool:
    """Whether ``unit``, initialised with ``parameters`` (:func:`unit_parameters`), reads the inputs
    set before ``do_step(t, h)`` as the values at ``t + h``."""
    return unit_parameters(unit, parameters).get(STEP_END_INPUTS) is True


@dataclass(frozen=True)
class Connection:
    """One coupling: output ``source`` (``"unit.variable"``) feeds input ``target``, a Real input
    taking ``factor * value + offset`` (a linear transformation; default the value itself)."""

    source: str
    target: str
    factor: float = 1.0
    offset: float = 0.0

    @property
    def linear(self) -> bool:
        """Whether the connection transforms the value (factor not 1 or offset not 0)."""
        return self.factor != 1.0 or self.offset != 0.0

    @property
    def source_unit(self) -> str:
        return self.source.split(".", 1)[0]

    @property
    def source_var(self) -> str:
        return self.source.split(".", 1)[1]

    @property
    def target_unit(self) -> str:
        return self.target.split(".", 1)[0]

    @property
    def target_var(self) -> str:
        return self.target.split(".", 1)[1]


class NonConvergenceError(RuntimeError):
    """A communication step did not converge within ``max_iterations`` (policy ``error``)."""

    def __init__(
        self,
        t: float,
        h: float,
        iterations: int,
        *,
        residual_force: float,
        tol_force: float,
        residual_displacement: float,
        tol_displacement: float,
        unsettled: Sequence[str] = (),
    ) -> None:
        self.t, self.h, self.iterations = t, h, iterations
        self.residual_force, self.residual_displacement = residual_force, residual_displacement
        self.unsettled = list(unsettled)
        changing = (
            f"; non-Real values still changed in the last pass: {', '.join(unsettled)}" if unsettled else ""
        )
        super().__init__(
            f"step [{t:.9g}, {t + h:.9g}] s did not converge in {iterations} iterations: "
            f"force residual {residual_force:.3e} N (tolerance {tol_force:.3e} N), "
            f"displacement residual {residual_displacement:.3e} (tolerance {tol_displacement:.3e})"
            f"{changing}; raise master.max_iterations, loosen master.rtol/atol_*, shrink the step, or set "
            "master.on_nonconvergence = 'warn'"
        )


#: Vectors up to this size are reduced in Python floats (numpy's call overhead dominates there).
_SMALL = 64


def _amax(x: np.ndarray) -> float:
    """``max |x|`` (0 for an empty ``x``), NaN where ``x`` holds a NaN (so a residual never passes
    a tolerance by a NaN): the tear vectors are a few forces, where a Python reduction is 3x cheaper
    than numpy's."""
    if x.size > _SMALL:
        return float(np.max(np.abs(x), initial=0.0))
    v = x.tolist()
    return math.nan if math.isnan(sum(v)) else max(map(abs, v), default=0.0)


class _Relaxation:
    """Relaxation of the tear variables within one step."""

    def __init__(self, settings: MasterSettings) -> None:
        self.s = settings
        self._old_V: list[np.ndarray] = []  # IQN-ILS columns of previous steps
        self._old_W: list[np.ndarray] = []

    def start(self) -> None:
        self.k = 0
        self.omega = self.s.omega0
        self.r_prev: np.ndarray | None = None
        self.ut_prev: np.ndarray | None = None
        self.V: list[np.ndarray] = []
        self.W: list[np.ndarray] = []

    def update(self, u: np.ndarray, ut: np.ndarray) -> np.ndarray:
        """Next tear guess from the current guess ``u`` and the computed value ``ut``."""
        r = ut - u
        method = self.s.relaxation
        if method == "constant":
            nxt = u + self.s.omega0 * r
        elif method == "aitken":
            if self.r_prev is not None:
                dr = r - self.r_prev
                denom = float(dr @ dr)
                if denom > 0.0:
                    self.omega = -self.omega * float(self.r_prev @ dr) / denom
            nxt = u + self.omega * r
        else:  # iqn-ils
            if self.r_prev is not None:
                self.V.insert(0, r - self.r_prev)
                self.W.insert(0, ut - self.ut_prev)
            cols_V = self.V + self._old_V
            cols_W = self.W + self._old_W
            if cols_V:  # rows stacked and transposed: no copy before LAPACK's (column-major)
                V = np.array(cols_V).T
                c, *_ = np.linalg.lstsq(V, -r, rcond=1e-10)
                nxt = ut + c @ np.array(cols_W)
            else:
                nxt = u + self.s.omega0 * r
        self.r_prev, self.ut_prev = r, ut
        self.k += 1
        return nxt

    def accept(self) -> None:
        if self.s.relaxation == "iqn-ils" and self.s.iqn_reuse > 0:
            self._old_V = (self.V + self._old_V)[: 4 * self.s.iqn_reuse]
            self._old_W = (self.W + self._old_W)[: 4 * self.s.iqn_reuse]


class Master:
    """Runs units coupled by connections with block iteration or explicit Gauss-Seidel.

    Parameters
    ----------
    units : sequence of Unit
        In sweep order; the first is the leader (see module docstring).
    connections : sequence of Connection
        Every input of every unit must be connected, given in ``fixed_inputs`` or in an input table.
    settings : MasterSettings
    fixed_inputs : mapping, optional
        ``{"unit.variable": value}`` constant inputs (any type), set at initialization.
    record : sequence of str, optional
        Variables to record (``"unit.variable"``, any type); default every output of every unit.
    input_tables : mapping, optional
        ``{unit name: TimedInputs}``: inputs set at every communication point (module docstring).
    """

    def __init__(
        self,
        units: Sequence[Unit],
        connections: Sequence[Connection],
        settings: MasterSettings | None = None,
        fixed_inputs: Mapping[str, Any] | None = None,
        record: Sequence[str] | None = None,
        input_tables: Mapping[str, TimedInputs] | None = None,
    ) -> None:
        self.units = list(units)
        self.settings = settings or MasterSettings()
        self.by_name = {u.name: u for u in self.units}
        self.leader = self.units[0]
        self.followers = self.units[1:]
        self.connections = list(connections)
        self.fixed_inputs = dict(fixed_inputs or {})
        self._check_connections()
        self._strings = StringTable()
        self._build_signals()
        # Recorded variables.
        if record is None:
            record = [f"{u.name}.{v}" for u in self.units for v in u.outputs]
        record = list(record)
        types = []
        for n in record:
            uname, var = n.split(".", 1)
            v = self.by_name[uname].variables.get(var) if uname in self.by_name else None
            if v is None:
                raise ValueError(f"record: unknown variable {n!r}")
            types.append(v.base_type)
        self.recording = Recording(names=record, types=types, strings=self._strings)
        self._rec_ch: list[tuple[Unit, Channel, np.ndarray]] = []
        self._rec_typed: list[tuple[Unit, Channel, np.ndarray]] = []
        for u in self.units:
            cols = [i for i, n in enumerate(record) if n.split(".", 1)[0] == u.name]
            names = {record[i].split(".", 1)[1]: i for i in cols}
            for vtype, group in by_type(u.variables, names).items():
                entry = (u, u.channel(group, vtype), np.array([names[g] for g in group], dtype=np.intp))
                (self._rec_ch if vtype == "Real" else self._rec_typed).append(entry)
        # Input tables: (unit, table, [(channel, positions in table.names)]).
        self._tables: list[tuple[Unit, TimedInputs, list[tuple[Channel, list[int]]]]] = []
        for uname, table in (input_tables or {}).items():
            u = self.by_name[uname]
            table_names = list(table.names)
            chans = [
                (u.channel(group, vtype), [table_names.index(g) for g in group])
                for vtype, group in by_type(u.variables, table_names).items()
            ]
            self._tables.append((u, table, chans))
        # How values move: Reals alone take the fast path; units with non-Real couplings or
        # recordings the typed one (gearcosim.cosim.exchange), chosen once here.
        real = RealExchange(
            self._signal,
            self._out_ch,
            self._out_slice,
            self._in_ch,
            self._in_idx,
            self._rec_ch,
            self.recording,
            self._in_lin,
        )
        self._io = make_exchange(real, self._out_typed, self._in_typed, self._rec_typed, self._strings)
        self._relax = _Relaxation(self.settings)
        self._u_prev: np.ndarray | None = None  # the tear values one and two steps back (predictor)
        self._u_prev2: np.ndarray | None = None
        self._warned = False
        self._segment: tuple[float, int] | None = None  # (t0, steps done) of the run() going on
        self._step_end: set[str] = set()  # units reading inputs at the step's end (initialize)
        self.time_in_units = dict.fromkeys(self.by_name, 0.0)
        self.t = 0.0

    def _check_connections(self) -> None:
        order = {u.name: i for i, u in enumerate(self.units)}
        for c in self.connections:
            for end in (c.source_unit, c.target_unit):
                if end not in order:
                    raise ValueError(f"connection {c.source} -> {c.target}: unknown unit {end!r}")
            if order[c.source_unit] >= order[c.target_unit] and c.target_unit != self.leader.name:
                raise ValueError(
                    f"connection {c.source} -> {c.target}: only the first unit in the order "
                    f"({self.leader.name!r}) may be fed by a later unit"
                )
        for c in self.connections:
            src, dst = self.by_name[c.source_unit], self.by_name[c.target_unit]
            if c.source_var not in src.outputs:
                raise ValueError(f"connection {c.source} -> {c.target}: {c.source} is not an output")
            if c.target_var not in dst.inputs:
                raise ValueError(f"connection {c.source} -> {c.target}: {c.target} is not an input")
            problem = connection_problem(src.variables[c.source_var], dst.variables[c.target_var])
            if problem:
                raise ValueError(f"connection {c.source} -> {c.target}: {problem}")
            if c.linear and dst.variables[c.target_var].type != "Real":
                raise ValueError(
                    f"connection {c.source} -> {c.target}: a linear transformation needs a Real input"
                )

    def _build_signals(self) -> None:
        """The signal vector: the coupled outputs of every unit, per unit its Reals (one ``get_real``,
        the fast path) then one block per other type; the inputs of every unit as indices into it."""
        self._out_ch: dict[str, Channel] = {}
        self._out_slice: dict[str, slice] = {}
        self._out_typed: dict[str, list[tuple[Channel, slice]]] = {}
        where: dict[str, int] = {}
        pos = 0
        for u in self.units:
            coupled = sorted(
                {c.source_var for c in self.connections if c.source_unit == u.name}, key=u.outputs.index
            )
            groups = by_type(u.variables, coupled)
            self._out_typed[u.name] = []
            self._out_ch[u.name] = u.channel(groups.pop("Real", []))
            self._out_slice[u.name] = slice(pos, pos + len(self._out_ch[u.name]))
            channels = [(self._out_ch[u.name], self._out_slice[u.name])]
            pos += len(self._out_ch[u.name])
            for vtype, names in groups.items():
                sl = slice(pos, pos + len(names))
                self._out_typed[u.name].append((u.channel(names, vtype), sl))
                channels.append(self._out_typed[u.name][-1])
                pos += len(names)
            for ch, sl in channels:
                where.update({f"{u.name}.{n}": sl.start + i for i, n in enumerate(ch.names)})
        self._signal = np.zeros(pos)
        # Inputs of each unit, from the signal vector.
        self._in_ch: dict[str, Channel] = {}
        self._in_idx: dict[str, np.ndarray] = {}
        self._in_lin: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # (factor, offset) of linear inputs
        self._in_typed: dict[str, list[tuple[Channel, np.ndarray]]] = {}
        for u in self.units:
            conns = {c.target_var: c.source for c in self.connections if c.target_unit == u.name}
            groups = by_type(u.variables, conns)
            real = groups.pop("Real", [])
            self._in_ch[u.name] = u.channel(real)
            self._in_idx[u.name] = np.array([where[conns[n]] for n in real], dtype=np.intp)
            lin = {c.target_var: (c.factor, c.offset) for c in self.connections if c.target_unit == u.name}
            if any(lin[n] != (1.0, 0.0) for n in real):  # else the plain gather (bit for bit as before)
                self._in_lin[u.name] = (
                    np.array([lin[n][0] for n in real]),
                    np.array([lin[n][1] for n in real]),
                )
            self._in_typed[u.name] = [
                (u.channel(names, vtype), np.array([where[conns[n]] for n in names], dtype=np.intp))
                for vtype, names in groups.items()
            ]
        leader = self.leader.name
        leader_out = self._out_slice[leader]
        self._y_idx = np.arange(leader_out.start, leader_out.stop)
        # Non-Real values around the leader (its inputs, all fed back by later units, and its coupled
        # outputs): not relaxed; a step has converged only when a pass leaves them unchanged.
        disc = list(self._in_typed[leader])
        disc += [(ch, np.arange(sl.start, sl.stop)) for ch, sl in self._out_typed[leader]]
        self._disc_idx = np.concatenate([idx for _, idx in disc]) if disc else np.zeros(0, dtype=np.intp)
        self._disc_names = [f"{leader}.{n}" for ch, _ in disc for n in ch.names]

    # -- set-up -----------------------------------------------------------------------------------
    def initialize(
        self, start_time: float, stop_time: float, parameters: Mapping[str, Mapping[str, Any]] | None = None
    ) -> None:
        """Initialise every unit with consistent initial couplings.

        The leader enters initialization mode, its initial outputs are read, each follower is
        initialised with them as inputs, and the followers' initial outputs are set into the leader as
        the tear values at ``start_time`` before the leader leaves initialization mode. Constant
        inputs and the input tables' values at ``start_time`` are set in initialization mode.
        """
        parameters = parameters or {}
        self._step_end = {
            u.name for u in self.units if reads_inputs_at_step_end(u, parameters.get(u.name, {}))
        }

        def set_fixed(unit: Unit) -> None:
            for key, value in self.fixed_inputs.items():
                uname, var = key.split(".", 1)
                if uname == unit.name:
                    unit.set_value(var, value)
            for entry in self._tables:
                if entry[0] is unit:
                    self._apply_table(entry, start_time, after_event=False)

        def leader_init(leader: Unit) -> None:
            set_fixed(leader)
            self._io.read_outputs(leader)
            for f in self.followers:
                f.initialize(
                    start_time,
                    stop_time,
                    unit_parameters(f, parameters.get(f.name, {})),
                    in_initialization=feed,
                )
                self._io.read_outputs(f)
            self._io.set_inputs(leader)

        def feed(unit: Unit) -> None:
            set_fixed(unit)
            self._io.set_inputs(unit)

        self.leader.initialize(
            start_time,
            stop_time,
            unit_parameters(self.leader, parameters.get(self.leader.name, {})),
            in_initialization=leader_init,
        )
        for u in self.units:  # outputs after initialization mode (FMUs may compute them on exit)
            self._io.read_outputs(u)
        self.t = start_time
        self._u = self._tear()
        self._u_prev = self._u_prev2 = None
        self._io.record(start_time)

    def _tear(self) -> np.ndarray:
        return self._io.inputs(self.leader.name).copy()

    def _apply_table(
        self, entry: tuple[Unit, TimedInputs, list[tuple[Channel, list[int]]]], t: float, after_event: bool
    ) -> None:
        unit, table, chans = entry
        values = table.values_at(t, after_event)
        for ch, cols in chans:
            unit.set_values(ch, [values[i] for i in cols])

    # -- stepping ---------------------------------------------------------------------------------
    def _gauss_seidel_pass(
        self, t: float, h: float, u: np.ndarray, rollback: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """One pass over the units in master order with the leader's inputs ``u``; returns the new
        tear values (the leader's inputs the followers produced) and the leader's coupled outputs."""
        tic = _time.perf_counter
        leader = self.leader
        self._io.set_inputs(leader, u)
        t0 = tic()
        leader.do_step(t, h, rollback_possible=rollback)
        self.time_in_units[leader.name] += tic() - t0
        self._io.read_outputs(leader)
        for f in self.followers:
            self._io.set_inputs(f)
            t0 = tic()
            f.do_step(t, h, rollback_possible=rollback)
            self.time_in_units[f.name] += tic() - t0
            self._io.read_outputs(f)
        return self._tear(), self._signal[self._y_idx].copy()

    def step(self, h: float) -> StepStats:
        """Advance every unit by one communication step of ``h`` seconds and record statistics."""
        s = self.settings
        t = self.t
        u = self._u.copy()
        if s.predictor != "constant" and self._u_prev is not None:
            if s.predictor == "quadratic" and self._u_prev2 is not None:
                u = 3.0 * (self._u - self._u_prev) + self._u_prev2
            else:  # linear (and quadratic's second step)
                u = 2.0 * self._u - self._u_prev
        for entry in self._tables:  # before the states are saved: a restore keeps these inputs
            if entry[0].name in self._step_end:  # the value the unit ramps to (module docstring)
                self._apply_table(entry, t + h, after_event=False)
            else:
                self._apply_table(entry, t, after_event=True)
        if s.mode == "explicit":
            ut, _ = self._gauss_seidel_pass(t, h, u, rollback=False)
            stats = StepStats(1, _amax(ut - u), 0.0, True)
        else:
            stats = self._iterate(t, h, u)
        self._u_prev2, self._u_prev, self._u = self._u_prev, self._u, self._tear()
        self.t = t + h
        rec = self.recording
        rec.step_t.append(self.t)
        rec.iterations.append(stats.iterations)
        rec.residual_force.append(stats.residual_force)
        rec.residual_displacement.append(stats.residual_displacement)
        rec.converged.append(stats.converged)
        return stats

    def _iterate(self, t: float, h: float, u: np.ndarray) -> StepStats:
        s = self.settings
        stateful = [x for x in self.units if not x.memoryless]
        saved = [x.get_state() for x in stateful]
        relax = self._relax
        relax.start()
        y_prev: np.ndarray | None = None
        res_f = res_y = np.inf
        tol_f = tol_y = 0.0
        disc = self._disc_idx if self._disc_idx.size else None
        changed: list[str] = []
        estimate = s.displacement_residual == "estimate"
        du = 0.0  # size of the last tear update
        try:
            for k in range(1, s.max_iterations + 1):
                if k > 1:
                    for x, st in zip(stateful, saved, strict=True):
                        x.set_state(st)
                if disc is not None:
                    before = self._signal[disc]
                ut, y = self._gauss_seidel_pass(t, h, u, rollback=True)
                if disc is not None:
                    moved = np.flatnonzero(self._signal[disc] != before)
                    changed = [self._disc_names[i] for i in moved]
                res_f = _amax(ut - u)
                tol_f = s.atol_force + s.rtol * _amax(ut)
                if y_prev is not None:
                    res_y = _amax(y - y_prev)
                    if estimate and res_f < du:  # contracting: the change times the contraction
                        res_y *= res_f / du
                    tol_y = s.atol_displacement + s.rtol * _amax(y)
                if res_f <= tol_f and y_prev is not None and res_y <= tol_y and not changed:
                    relax.accept()
                    return StepStats(k, res_f, res_y, True)
                if k == s.max_iterations:
                    break
                y_prev = y
                u_next = relax.update(u, ut)
                du = _amax(u_next - u)
                u = u_next
        finally:
            for x, st in zip(stateful, saved, strict=True):
                x.free_state(st)
        relax.accept()
        if s.on_nonconvergence == "error":
            raise NonConvergenceError(
                t,
                h,
                s.max_iterations,
                residual_force=res_f,
                tol_force=tol_f,
                residual_displacement=res_y,
                tol_displacement=tol_y,
                unsettled=changed,
            )
        if not self._warned:
            self._warned = True
            note = f", non-Real values still changing: {', '.join(changed)}" if changed else ""
            warnings.warn(
                f"step at t = {t:.9g} s did not converge ({s.max_iterations} iterations, force residual "
                f"{res_f:.3e} N, tolerance {tol_f:.3e} N{note}); accepting it (master.on_nonconvergence = "
                "'warn'); further non-converged steps are counted in the manifest",
                RuntimeWarning,
                stacklevel=3,
            )
        return StepStats(s.max_iterations, res_f, res_y, False)

    def run(
        self,
        stop_time: float,
        h: float,
        record_every: int = 1,
        callback: Callable[[float, StepStats], None] | None = None,
    ) -> Recording:
        """Step from the current time to ``stop_time`` with communication step ``h``.

        The number of steps is ``round((stop_time - t) / h)``; times are computed as
        ``t0 + n h`` (no accumulated round-off), and the last step ends exactly at ``stop_time``:
        ``t + h`` of a constant ``h`` can round past it, and a unit may refuse a step past the stop time
        it was given, so where it does the last step is :func:`step_to` its end (``h`` otherwise).
        Outputs are recorded every ``record_every`` steps.
        ``callback(t, stats)`` is called after every accepted step (progress bars).

        A master restored with :meth:`set_run_state` from a state saved during a run continues that
        run: the same ``t0``, ``n`` counting on from the steps it had done (the same times and
        recorded steps as the run that was not interrupted).
        """
        t0, done = self._segment if self._segment is not None else (self.t, 0)
        n_steps = round((stop_time - t0) / h)
        try:
            for n in range(done + 1, n_steps + 1):
                t_n = t0 + n * h
                if n == n_steps:  # the last step ends exactly at the stop time (gearcosim.cosim.step_size)
                    t_n = stop_time if abs(stop_time - t_n) <= 1e-9 * h else t_n
                last = n == n_steps and self.t + h != t_n  # h itself where it ends there (bit for bit)
                try:
                    stats = self.step(step_to(self.t, t_n) if last else h)
                except UnitTerminated as exc:
                    self._record_last(exc)
                    raise
                self.t = t_n
                self._segment = (t0, n)
                if n % record_every == 0 or n == n_steps:
                    self._io.record(self.t)
                if callback is not None:
                    callback(self.t, stats)
        finally:
            self._segment = None
        return self.recording

    def _record_last(self, exc: UnitTerminated) -> None:
        """A unit that ended the simulation inside a step it got into (``exc.last_time`` past the
        step's start): its outputs at that time are recorded as the last row (the other units' are
        those of the step's start), as fmusim and the Reference FMUs' results keep them."""
        if exc.last_time is None or not exc.last_time > self.t:
            return
        self._io.read_outputs(self.by_name[exc.unit])
        self._io.record(exc.last_time)

    # -- run state (a run's resume file, gearcosim.run.resume) ------------------------------------
    def get_run_state(self) -> dict[str, np.ndarray]:
        """Everything that decides the rest of a run, as named arrays (:mod:`gearcosim.cosim.run_state`).

        Raises
        ------
        UnitError
            A unit cannot serialize its state.
        """
        from gearcosim.cosim.run_state import master_run_state

        return master_run_state(self)

    def set_run_state(self, state: Mapping[str, np.ndarray]) -> None:
        """Restore :meth:`get_run_state`'s arrays into this master, built and initialised as the one
        that saved them; :meth:`run` then continues that run (:mod:`gearcosim.cosim.run_state`).

        Raises
        ------
        UnitError
            A unit refused its saved state.
        KeyError, ValueError
            The state is not a master's, or does not fit this one.
        """
        from gearcosim.cosim.run_state import restore_master_run_state

        restore_master_run_state(self, state)

    def terminate(self) -> None:
        """Terminate every unit."""
        for u in self.units:
            u.terminate()
