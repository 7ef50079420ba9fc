"""FMI 2.0 plumbing shared by the gearcosim pythonfmu slaves (``ErsfdDamper``, ``Gear8Dof``).

:class:`SlavePlumbing` is a mixin placed before ``pythonfmu.Fmi2Slave`` in a slave's bases
(``class ErsfdDamper(SlavePlumbing, Fmi2Slave)``). It holds what both slaves need and do not differ in:

- variable registration in one style (:meth:`~SlavePlumbing._register_input`,
  :meth:`~SlavePlumbing._register_parameter`, :meth:`~SlavePlumbing._register_output`); the order of
  the calls sets the value references, so each slave keeps its own order;
- the FMI 2.0 co-simulation state machine (instantiated -> initialisation mode -> stepping ->
  terminated): the FMI entry points ``setup_experiment``, ``enter_initialization_mode``,
  ``exit_initialization_mode``, ``do_step`` and ``terminate`` are defined here, check the state and
  the arguments, and call the slave's hooks ``_on_setup_experiment``, ``_on_exit_initialization``,
  ``_step``, ``_on_terminate``;
- checked ``get_*`` / ``set_*`` for every type by value reference: one dict lookup per variable on the
  per-step path; a call in the wrong state, on the wrong type or on a variable that cannot be set there
  (an output; a fixed parameter after initialisation) is refused (:class:`FmiRefusal`, nothing set)
  with a message naming the variable;
- the FMU state (``canGetAndSetFMUstate``, ``canSerializeFMUstate``): a copy of every registered
  variable, of the internal attributes in ``_STATE_ATTRS`` and of the state-machine state, in a byte
  format that cannot run code (``gcs_fmu_state``), accepted only by the FMU and version that wrote it;
- the refusals (:class:`FmiRefusal`) and the messages of a refused step or initialisation
  (:meth:`~SlavePlumbing._log_problem`, :meth:`~SlavePlumbing._rejected`).

Statuses. This file was first written for pythonfmu 0.7's own binary, which turned a Python exception
into ``fmi2Fatal`` and freed the Python instance, so no call raised and a refused call returned
``fmi2OK`` with a logged error. Our FMUs carry the wrapper built from PythonFMU's sources
(``fmus/pythonfmu_export``), which returns ``fmi2Error`` for an exception, logs it and keeps the
instance. So now:

- ``do_step`` in the wrong state, with a bad step size, or a step the slave refuses, returns False:
  ``fmi2Discard``, with a logged message (category ``logStatusError`` / ``logStatusDiscard``);
- any other refused call raises :class:`FmiRefusal` *before* it changes anything: a life-cycle call in
  the wrong state, a non-finite start time, a set of an output, of a fixed parameter after
  initialisation, of anything after ``terminate``, a wrong type or unknown value reference (set or
  get), a crafted, malformed or foreign FMU state (``_fmu_state_from_bytes``, ``_set_fmu_state``). The
  binary returns ``fmi2Error`` and logs ``FmiRefusal: <message>`` (category ``logStatusError``,
  whether or not the host turned logging on); the message names the instance, the call, the
  variable and value or the state, and what is allowed. The slave logs nothing itself (a message it
  queued would reach the host only with the next successful call).
- After such an ``fmi2Error`` FMI 2.0 (section 2.1.3) lets a host only restore a state, reset or free
  the instance. Ours allow more: nothing changed, so the instance stays in the state it was in and
  every call allowed there still works (tested).
- Rejected parameters at ``exitInitializationMode`` are not a refused call: the instance enters step
  mode, logs the error, and every ``do_step`` is refused with the same message (``fmi2Discard``).

Where pythonfmu's own binary is still used (the ``binaries/win64`` DLL, and Linux with
``GEARCOSIM_PYTHONFMU_WRAPPER=pythonfmu``) a refusal is ``fmi2Fatal`` and frees the instance's Python
objects: docs/fmus.md, "Known limits of the statuses". In-process (the class constructed directly) the
same checks raise the same :class:`FmiRefusal`, which ``InProcessUnit`` reports as a ``UnitError``
naming the unit and the call; attribute writes in-process (``slave.x = ...``) are the Python API and
are not checked.

Where it lives and how a slave finds it. The source is ``fmus/common/gcs_fmi_slave.py``; each slave
module imports it (after ``gcs_fmu_env``, which checks the host's Python first):

- inside an FMU, ``gearcosim.builtin`` bundles this file (and ``gcs_fmu_env.py``, ``gcs_fmu_state.py``)
  into ``resources/`` next to the slave module, and pythonfmu puts ``resources/`` at the front of
  ``sys.path`` before it imports the slave, so the import succeeds as is;
- from the source tree, the import fails, and only then the slave appends its sibling folder
  ``../common`` (this folder) to ``sys.path`` and imports again.

Why the unique names. Every Python FMU loaded into one process shares ``sys.modules``, so the first
``gcs_fmi_slave`` imported serves every gearcosim slave of the process. A generic name could collide
with another vendor's FMU or with the host.
"""

from __future__ import annotations

import copy
import hashlib
import math
import operator
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import gcs_fmu_env
import gcs_fmu_state
import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

__all__ = [
    "INITIALIZATION",
    "INSTANTIATED",
    "STEP",
    "TERMINATED",
    "FmiRefusal",
    "Problem",
    "SlavePlumbing",
]

#: Why a step or the initialisation is refused: the FMI status to log and the message.
Problem = tuple[Fmi2Status, str]

#: States of the FMI 2.0 co-simulation state machine (``_fmi_mode``).
INSTANTIATED, INITIALIZATION, STEP, TERMINATED = (
    "instantiated",
    "initialization mode",
    "step mode",
    "terminated",
)


class FmiRefusal(RuntimeError):
    """A refused FMI call: it had no effect, and the FMU's binary returns ``fmi2Error`` with the message.

    The message names the instance, the FMI function, the variable or state and what is allowed. The
    binary logs ``repr`` of the exception (``FmiRefusal: <message>``) after the name of the failed
    Python call; in-process, :class:`gearcosim.cosim.inprocess_unit.InProcessUnit` turns it into a
    ``UnitError`` naming the unit and the call.
    """

    def __repr__(self) -> str:
        return f"{type(self).__name__}: {self}"


_TYPES = ((Real, "Real"), (Integer, "Integer"), (Boolean, "Boolean"), (String, "String"))
_PYTHON_TYPE = {"Real": float, "Integer": int, "Boolean": bool, "String": str}

#: Values a state shares with the instance (immutable): no copy needed.
_IMMUTABLE = frozenset((float, int, bool, str, bytes, type(None), np.float64, np.int64, np.bool_))


def _copy_one(v: Any) -> Any:
    """``copy.deepcopy(v)``, cheaper for immutable scalars (shared) and arrays of numbers."""
    cls = type(v)
    if cls in _IMMUTABLE:
        return v
    return v.copy() if cls is np.ndarray and v.dtype.kind in "biuf" else copy.deepcopy(v)


class StateCopier:
    """Copies of a slave's state values that share nothing mutable with them: ``copy.deepcopy``'s
    result, ~20x cheaper (a master saves the gear's state every step and restores it every iteration).

    Parameters
    ----------
    names : sequence of str
        Every name of the values.
    internal : sequence of str
        The names that may hold mutable values (arrays, ...); the others are the FMI variables, whose
        values are immutable scalars: checked in one pass in C, and shared (anything else there, a
        slave's bug, is deep-copied too).
    """

    def __init__(self, names: Sequence[str], internal: Sequence[str]) -> None:
        scalars = [n for n in names if n not in set(internal)]
        self._scalars = operator.itemgetter(*scalars, *scalars[:1])  # a tuple for one name too
        self._internal = tuple(internal)

    def __call__(self, values: dict[str, Any]) -> dict[str, Any]:
        out = dict(values)
        if _IMMUTABLE.issuperset(map(type, self._scalars(out))):
            for name in self._internal:
                out[name] = _copy_one(out[name])
        else:
            for name, v in out.items():
                out[name] = _copy_one(v)
        return out


class SlavePlumbing:
    """FMI plumbing mixin of the gearcosim slaves; see the module docstring.

    Use it before ``pythonfmu.Fmi2Slave`` in the bases; the methods use the ``Fmi2Slave`` attributes
    (``vars``, ``register_variable``, ``log``, ``instance_name``). Call :meth:`_index_reals` once at
    the end of ``__init__``, after every variable is registered. A slave implements ``_step(t, h)``
    (returns None or a :data:`Problem`) and may implement ``_on_setup_experiment``,
    ``_on_exit_initialization`` and ``_on_terminate``.
    """

    #: Internal (unregistered) attributes saved in the FMU state besides the variables.
    _STATE_ATTRS: ClassVar[tuple[str, ...]] = ()
    #: FMU version (modelDescription ``version``), part of the identity of a saved state.
    version: ClassVar[str] = "0"

    def __init__(self, **kwargs: Any) -> None:
        if "logger" in kwargs:  # constructed by pythonfmu's C wrapper (fmi2Instantiate), not in-process
            gcs_fmu_env.guard_pythonfmu_teardown(kwargs.get("resources"), type(self).__name__)
        super().__init__(**kwargs)
        self._fmi_mode = INSTANTIATED

    # ------------------------------------------------------------------ variable registration
    def _register_input(self, name: str, description: str) -> None:
        """Register a continuous Real input, start value 0.0.

        Parameters
        ----------
        name : str
            FMI variable name (also the attribute name).
        description : str
            Description with the unit in brackets, e.g. ``"journal centre x [m]"``.
        """
        setattr(self, name, 0.0)
        self.register_variable(
            Real(
                name,
                causality=Fmi2Causality.input,
                variability=Fmi2Variability.continuous,
                description=description,
            )
        )

    def _register_parameter(
        self, name: str, value: float | int | str | bool, variability: Fmi2Variability, description: str
    ) -> None:
        """Register a parameter and set its start value; the FMI type follows the value's type.

        Parameters
        ----------
        name : str
            FMI variable name (also the attribute name).
        value : float, int, str or bool
            Start value: a ``str`` gives a String, a ``bool`` a Boolean, an ``int`` an Integer, anything
            else a Real (stored as ``float``; SI unit as in ``description``).
        variability : Fmi2Variability
            ``fixed`` (set before ``exitInitializationMode``) or ``tunable`` (may change between steps).
        description : str
            Description with the unit (or the allowed values) in brackets.
        """
        kind: Any
        if isinstance(value, str):
            kind = String
        elif isinstance(value, bool):
            kind = Boolean
        elif isinstance(value, int):
            kind = Integer
        else:
            kind, value = Real, float(value)
        setattr(self, name, value)
        self.register_variable(
            kind(name, causality=Fmi2Causality.parameter, variability=variability, description=description)
        )

    def _register_output(self, name: str, description: str) -> None:
        """Register a continuous Real output with ``initial="exact"``.

        The attribute must hold its start value already: pythonfmu gives a variable a setter only if
        the attribute exists when it is registered, and writes the start value into the model
        description.

        Parameters
        ----------
        name : str
            FMI variable name (also the attribute name).
        description : str
            Description with the unit in brackets.
        """
        self.register_variable(
            Real(
                name,
                causality=Fmi2Causality.output,
                variability=Fmi2Variability.continuous,
                initial=Fmi2Initial.exact,
                description=description,
            )
        )

    def _index_reals(self) -> None:
        """Index every variable by value reference (type, causality, variability): the tables of the
        checked ``get_*`` / ``set_*``. Call once, after every variable is registered."""
        self._var_info: dict[int, tuple[str, str, str, str]] = {}
        for vr, v in self.vars.items():
            kind = next(k for cls, k in _TYPES if isinstance(v, cls))
            causality = v.causality.name if v.causality is not None else "local"
            variability = v.variability.name if v.variability is not None else "continuous"
            self._var_info[vr] = (v.name, kind, causality, variability)
        self._real_names = {vr: i[0] for vr, i in self._var_info.items() if i[1] == "Real"}
        self._kind_of = {i[0]: i[1] for i in self._var_info.values()}
        self._schema = self._state_schema()
        self._saved_names = frozenset(self._state_names())
        self._settable: dict[str, dict[str, dict[int, str]]] = {}
        for mode in (INSTANTIATED, INITIALIZATION, STEP, TERMINATED):
            self._settable[mode] = {
                kind: {
                    vr: i[0] for vr, i in self._var_info.items() if i[1] == kind and self._can_set(i, mode)
                }
                for kind in _PYTHON_TYPE
            }
        self._set_mode(self._fmi_mode)

    @staticmethod
    def _can_set(info: tuple[str, str, str, str], mode: str) -> bool:
        """FMI 2.0 co-simulation: which variables ``fmi2Set*`` may change in a state."""
        _, _, causality, variability = info
        if mode == TERMINATED or causality not in ("input", "parameter") or variability == "constant":
            return False
        return not (mode == STEP and causality == "parameter" and variability == "fixed")

    def _set_mode(self, mode: str) -> None:
        self._fmi_mode = mode
        tables = self._settable[mode]
        self._real_settable = tables["Real"]
        self._mode_tables = tables

    # ------------------------------------------------------------------ FMI life cycle (checked)
    def _refuse_call(self, call: str, allowed: str) -> FmiRefusal:
        """The refusal of a life-cycle call in the wrong state (to raise)."""
        return FmiRefusal(
            f"{self.instance_name} {call} is not allowed in state '{self._fmi_mode}' (allowed in: "
            f"{allowed}); the call has no effect"
        )

    def setup_experiment(
        self, start_time: float, stop_time: float | None = None, tolerance: float | None = None
    ) -> None:
        """fmi2SetupExperiment: only right after instantiation, with a finite start time (else
        :class:`FmiRefusal`); the slave's hook gets the values."""
        if self._fmi_mode != INSTANTIATED:
            raise self._refuse_call("fmi2SetupExperiment", INSTANTIATED)
        if not math.isfinite(start_time):
            raise FmiRefusal(
                f"{self.instance_name} fmi2SetupExperiment: startTime = {start_time!r} refused: it must be "
                "finite; the call has no effect"
            )
        self._on_setup_experiment(float(start_time), stop_time, tolerance)

    def enter_initialization_mode(self) -> None:
        """fmi2EnterInitializationMode: only from the instantiated state (else :class:`FmiRefusal`)."""
        if self._fmi_mode != INSTANTIATED:
            raise self._refuse_call("fmi2EnterInitializationMode", INSTANTIATED)
        self._set_mode(INITIALIZATION)
        self._on_enter_initialization()

    def exit_initialization_mode(self) -> None:
        """fmi2ExitInitializationMode: only from initialisation mode (else :class:`FmiRefusal`); runs the
        slave's initialisation."""
        if self._fmi_mode != INITIALIZATION:
            raise self._refuse_call("fmi2ExitInitializationMode", INITIALIZATION)
        self._set_mode(STEP)
        self._on_exit_initialization()

    def do_step(self, current_time: float, step_size: float) -> bool:
        """fmi2DoStep: checks the state and the step, then the slave's ``_step``; False = fmi2Discard."""
        where = f"t={current_time:.9g} s, h={step_size:.6g} s"
        if self._fmi_mode != STEP:
            hint = {
                INSTANTIATED: "call fmi2EnterInitializationMode and fmi2ExitInitializationMode first",
                INITIALIZATION: "call fmi2ExitInitializationMode first",
                TERMINATED: "the instance is terminated (fmi2Reset or a new instance)",
            }[self._fmi_mode]
            self._log_problem(
                where,
                f"fmi2DoStep is not allowed in state '{self._fmi_mode}': {hint}; step refused",
                Fmi2Status.error,
            )
            return False
        if not (math.isfinite(current_time) and math.isfinite(step_size) and step_size > 0.0):
            self._log_problem(
                where,
                f"communication step size {step_size!r} s at t = {current_time!r} s: both must be finite "
                "and the step > 0; step refused",
                Fmi2Status.error,
            )
            return False
        try:
            problem = self._step(float(current_time), float(step_size))
        except Exception as exc:  # a failed step is a refused one (fmi2Discard), not fmi2Error
            problem = Fmi2Status.error, f"step failed: {type(exc).__name__}: {exc}"
        if problem is None:
            return True
        self._log_problem(where, problem[1], problem[0])
        return False

    def terminate(self) -> None:
        """fmi2Terminate: only after initialisation (else :class:`FmiRefusal`); afterwards only reads
        are allowed."""
        if self._fmi_mode != STEP:
            raise self._refuse_call("fmi2Terminate", STEP)
        self._set_mode(TERMINATED)
        self._on_terminate()

    # hooks of the slave
    def _on_setup_experiment(
        self, start_time: float, stop_time: float | None, tolerance: float | None
    ) -> None:
        """Hook: the experiment's start and stop time (s) and tolerance (default: ignored)."""

    def _on_enter_initialization(self) -> None:
        """Hook: outputs for the parameters set so far, for a host that reads them in initialisation
        mode (default: nothing; never raise)."""

    def _on_exit_initialization(self) -> None:
        """Hook: compute the initial state and outputs (never raise: log rejected parameters, and let
        every later ``_step`` refuse, see the module docstring)."""

    def _step(self, t: float, h: float) -> Problem | None:
        """Hook: advance from ``t`` by ``h`` (both checked finite, ``h > 0``); a Problem refuses."""
        raise NotImplementedError

    def _on_terminate(self) -> None:
        """Hook: end of the simulation (default: nothing)."""

    # ------------------------------------------------------------------ checked variable access
    def _describe_vr(self, vr: int) -> str:
        info = self._var_info.get(vr)
        if info is None:
            return f"value reference {vr} (no such variable)"
        name, kind, causality, variability = info
        return f"{name} ({variability} {kind} {causality})"

    def _refuse_set(self, call: str, kind: str, vr: int, value: Any) -> FmiRefusal:
        """The refusal of setting ``vr`` to ``value`` (to raise): why, and what is allowed."""
        info = self._var_info.get(vr)
        if info is None:
            why = "no variable has this value reference"
        elif info[1] != kind:
            why = f"it is a {info[1]} variable, not {kind}"
        elif self._fmi_mode == TERMINATED:
            why = "the instance is terminated"
        elif info[2] not in ("input", "parameter"):
            why = f"it is an {info[2]} (computed by the FMU); only inputs and parameters can be set"
        else:
            why = (
                f"it is a fixed parameter: it can be set only before fmi2ExitInitializationMode; the "
                f"FMU keeps {getattr(self, info[0])!r}"
            )
        return FmiRefusal(
            f"{self.instance_name} {call}: {self._describe_vr(vr)} = {value!r} refused in state "
            f"'{self._fmi_mode}': {why}; nothing was set"
        )

    def _refuse_get(self, call: str, kind: str, vr: int) -> FmiRefusal:
        """The refusal of reading ``vr`` as ``kind`` (to raise)."""
        info = self._var_info.get(vr)
        why = "no variable has this value reference" if info is None else f"it is a {info[1]} variable"
        return FmiRefusal(
            f"{self.instance_name} {call}: {self._describe_vr(vr)} cannot be read as {kind}: {why}"
        )

    @staticmethod
    def _check_lengths(call: str, vrs: Sequence[int], values: Sequence[Any]) -> None:
        if len(vrs) != len(values):
            raise FmiRefusal(f"{call}: {len(vrs)} value references and {len(values)} values; nothing was set")

    def get_real(self, vrs: list[int]) -> list[float]:
        """Real values by value reference (one dict lookup per variable; all stored as float).

        Parameters
        ----------
        vrs : list of int
            Value references of Real variables.

        Returns
        -------
        list of float
            The values, in the variables' SI units.

        Raises
        ------
        FmiRefusal
            A value reference that is no Real variable (``fmi2Error``; nothing is returned).
        """
        d, names = self.__dict__, self._real_names
        try:
            return [d[names[vr]] for vr in vrs]
        except KeyError:
            bad = next((vr for vr in vrs if vr not in names), None)
            if bad is None:  # a registered variable without its attribute: a slave's bug
                raise
            raise self._refuse_get("fmi2GetReal", "Real", bad) from None

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        """Set Real variables by value reference (values are checked later, in do_step / initialisation).

        Parameters
        ----------
        vrs : list of int
            Value references of Real inputs and parameters that may be set in the current state.
        values : list of float
            New values, in the variables' SI units (stored as ``float``).

        Raises
        ------
        FmiRefusal
            One of the variables cannot be set in this state (see the module docstring): none is set.
        """
        self._check_lengths("fmi2SetReal", vrs, values)
        names = self._real_settable
        try:
            keys = [names[vr] for vr in vrs]
        except KeyError:
            bad = next(i for i, vr in enumerate(vrs) if vr not in names)
            raise self._refuse_set("fmi2SetReal", "Real", vrs[bad], values[bad]) from None
        self.__dict__.update(zip(keys, [float(v) for v in values], strict=True))

    def _get_typed(self, call: str, kind: str, vrs: list[int]) -> list[Any]:
        out = []
        for vr in vrs:
            info = self._var_info.get(vr)
            if info is None or info[1] != kind:
                raise self._refuse_get(call, kind, vr)
            out.append(_PYTHON_TYPE[kind](getattr(self, info[0])))
        return out

    def _set_typed(self, call: str, kind: str, vrs: list[int], values: list[Any]) -> None:
        self._check_lengths(call, vrs, values)
        names = self._mode_tables[kind]
        for vr, value in zip(vrs, values, strict=True):
            if vr not in names:
                raise self._refuse_set(call, kind, vr, value)
        converted = [_PYTHON_TYPE[kind](v) for v in values]
        for vr, value in zip(vrs, converted, strict=True):
            setattr(self, names[vr], value)

    def get_integer(self, vrs: list[int]) -> list[int]:
        """Integer values by value reference (another variable: :class:`FmiRefusal`)."""
        return self._get_typed("fmi2GetInteger", "Integer", vrs)

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        """Boolean values by value reference (another variable: :class:`FmiRefusal`)."""
        return self._get_typed("fmi2GetBoolean", "Boolean", vrs)

    def get_string(self, vrs: list[int]) -> list[str]:
        """String values by value reference (another variable: :class:`FmiRefusal`)."""
        return self._get_typed("fmi2GetString", "String", vrs)

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        """Set Integer inputs/parameters allowed in the current state (else :class:`FmiRefusal`, none
        set)."""
        self._set_typed("fmi2SetInteger", "Integer", vrs, values)

    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        """Set Boolean inputs/parameters allowed in the current state (else :class:`FmiRefusal`, none
        set)."""
        self._set_typed("fmi2SetBoolean", "Boolean", vrs, values)

    def set_string(self, vrs: list[int], values: list[str]) -> None:
        """Set String inputs/parameters allowed in the current state (else :class:`FmiRefusal`, none
        set)."""
        self._set_typed("fmi2SetString", "String", vrs, values)

    # ------------------------------------------------------------------ messages
    def _log_problem(self, where: str, message: str, status: Fmi2Status) -> None:
        """Log ``"<instance> <where>: <message>"`` with ``status`` (a refused step or initialisation)."""
        self.log(f"{self.instance_name} {where}: {message}", status)

    @staticmethod
    def _rejected(exc: Exception) -> Problem:
        """The problem of parameters the kernel refuses: an error that every later step repeats."""
        return Fmi2Status.error, f"{exc} (the instance cannot step with these parameters)"

    # ------------------------------------------------------------------ FMU state
    def _state_names(self) -> list[str]:
        return [v.name for v in self.vars.values()] + list(self._STATE_ATTRS) + ["_fmi_mode"]

    def _state_access(self) -> tuple[list[str], Callable[[Any], tuple], StateCopier]:
        """The names of :meth:`_state_names`, their getter (one C call) and the copier of their
        values, made at the first use (after the constructor registered every variable)."""
        access = self.__dict__.get("_state_access_")
        if access is None:
            names = self._state_names()
            copier = StateCopier(names, self._STATE_ATTRS)
            access = self._state_access_ = (names, operator.attrgetter(*names, names[0]), copier)
        return access

    def _copied_state_values(self) -> dict[str, Any]:
        """A copy of the current values of :meth:`_state_names` (sharing nothing mutable)."""
        names, get, copier = self._state_access()
        return copier(dict(zip(names, get(self)[:-1], strict=True)))

    def _state_schema(self) -> str:
        """Hash of the saved names with their FMI (or internal) types: a state's shape."""
        parts = [f"{i[0]}:{i[1]}" for i in self._var_info.values()] + [
            f"{a}:internal" for a in self._STATE_ATTRS
        ]
        return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]

    def _get_fmu_state(self) -> gcs_fmu_state.FmuState:
        """Copy of every variable, internal value and the state-machine state (owns no live array).

        Returns
        -------
        gcs_fmu_state.FmuState
            Tagged with this FMU's model identifier, version and state schema.
        """
        values = self._copied_state_values()
        return gcs_fmu_state.FmuState(
            type(self).__name__, type(self).version, self._schema, values, checked=True
        )

    def _state_problem(self, state: Any) -> str | None:
        """Why ``state`` cannot be restored into this instance (None: it can). One pass over the
        values (a master restores the gear's state at every iteration)."""
        if isinstance(state, gcs_fmu_state.RefusedState):
            return state.reason
        if not isinstance(state, gcs_fmu_state.FmuState):
            return f"{type(state).__name__} is not an FMU state of a gearcosim FMU"
        model, version = type(self).__name__, type(self).version
        if (state.model, state.version) != (model, version):
            return f"a state of {state.model} version {state.version}; this is {model} version {version}"
        if state.schema != self._schema or state.values.keys() != self._saved_names:
            return f"the state's variables (schema {state.schema}) are not this FMU's ({self._schema})"
        if state.checked:  # saved by a slave of this FMU and version: its values fit
            return None
        kinds, d = self._kind_of, self.__dict__
        for name, value in state.values.items():
            kind = kinds.get(name)
            if kind is not None:  # a variable: exactly its FMI type (a bool is not an Integer or Real)
                cls = type(value)
                ok = cls is _PYTHON_TYPE[kind] or (kind == "Real" and cls is int)
                if ok and cls is int and kind == "Real":
                    state.values[name] = float(value)  # an integer in the JSON of a Real
            elif name == "_fmi_mode":
                ok = value in self._settable
            else:
                current = d.get(name)
                if isinstance(current, np.ndarray):
                    ok = isinstance(value, np.ndarray) and value.shape == current.shape
                else:
                    ok = value is None or current is None or isinstance(value, type(current))
            if not ok:
                return (
                    f"state value {name} = {value!r} does not fit this FMU's {name} = {getattr(self, name)!r}"
                )
        state.checked = True  # restored again (a master's rollback): no second check
        return None

    def _set_fmu_state(self, state: Any) -> None:
        """Restore a state from :meth:`_get_fmu_state` (or decoded bytes); the saved object stays
        untouched.

        Parameters
        ----------
        state : gcs_fmu_state.FmuState
            A state from :meth:`_get_fmu_state` or :meth:`_fmu_state_from_bytes`.

        Raises
        ------
        FmiRefusal
            A state of another FMU or version, with other variables or values that do not fit (a
            crafted state): nothing changed.
        """
        problem = self._state_problem(state)
        if problem is not None:
            raise FmiRefusal(
                f"{self.instance_name} fmi2SetFMUstate: state refused, nothing changed: {problem}"
            )
        values = self._state_access()[2](state.values)
        mode = values.pop("_fmi_mode")
        self.__dict__.update(values)
        self._set_mode(mode)
        self._state_restored()

    def _state_restored(self) -> None:
        """Hook run after :meth:`_set_fmu_state`: drop a kernel built for other parameters."""

    @staticmethod
    def _fmu_state_to_bytes(state: Any) -> bytes:
        """Serialise a state from :meth:`_get_fmu_state` (``gcs_fmu_state`` format, no pickle).

        Raises
        ------
        FmiRefusal
            ``state`` is not a gearcosim FMU state.
        """
        if isinstance(state, gcs_fmu_state.FmuState):
            return gcs_fmu_state.encode(state)
        raise FmiRefusal(
            f"fmi2SerializeFMUstate: {type(state).__name__} is not an FMU state of a gearcosim FMU; "
            "nothing serialised"
        )

    @classmethod
    def _fmu_state_from_bytes(cls, state: bytes) -> gcs_fmu_state.FmuState:
        """A state from serialised bytes, never by running code (``gcs_fmu_state``). The bytes must be
        a state of this FMU (model identifier and version); its variables and values are checked when
        it is set (:meth:`_set_fmu_state`, which knows the instance).

        Raises
        ------
        FmiRefusal
            Malformed bytes, or a state of another FMU or version: no state is created.
        """
        decoded = gcs_fmu_state.decode(state)
        model, version = cls.__name__, cls.version
        if isinstance(decoded, gcs_fmu_state.RefusedState):
            problem = decoded.reason
        elif (decoded.model, decoded.version) != (model, version):
            problem = (
                f"a state of {decoded.model} version {decoded.version}; this is {model} version {version}"
            )
        else:
            return decoded
        raise FmiRefusal(f"{model} fmi2DeSerializeFMUstate: state refused, no state created: {problem}")
