"""The backends behind one run: each advances a validated scenario and hands its data to the run folder.

A backend (``Backend``) is what :func:`gearcosim.run.runner.run_scenario` drives; it knows its
engine, not the run folder:

- :class:`CosimBackend` (``fmu``, ``inprocess``): the units (FMUs through fmpy, or the built-in slave
  classes in this process) and the block-iteration master;
- :class:`NativeBackend` (``native``): the monolithic compiled engine, advanced in chunks of steps
  so that progress, checkpoints and interruption work as for the master.

Both record the scenario's output variables at every ``record_every``-th step and the last one, and
watch the dampers' contact limit (:mod:`gearcosim.run.contact`): the native backend ends the run at
the first step beyond it under ``contact = "error"`` (the FMUs refuse such a step themselves), and
both count the steps beyond it under ``"saturate"``. Any exception a backend raises ends the run as
``failed`` with the data up to the last accepted step (:mod:`gearcosim.run.runner`).
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from gearcosim.builtin import builtin_fmu_path, is_fmu_only, load_slave_class
from gearcosim.cosim.fmu_unit import fmu_unit
from gearcosim.cosim.inprocess_unit import InProcessUnit
from gearcosim.cosim.interface import UnitError
from gearcosim.cosim.master import Master, NonConvergenceError, StepStats
from gearcosim.cosim.unit_log import UnitLog, UnitMessage, merge
from gearcosim.cosim.units import Unit
from gearcosim.native import CoupledSystem, integrate_system, recorded_values
from gearcosim.run.contact import ContactLimit, ContactWatch, damper_kernel
from gearcosim.run.data import RunData
from gearcosim.scenario import Scenario
from gearcosim.status import step

__all__ = ["Backend", "CosimBackend", "IntegrationFailure", "NativeBackend", "build_units", "make_backend"]

#: A native state with a displacement beyond this (m) has blown up (clearances are a fraction of a mm).
BLOWN_UP_DISPLACEMENT = 1.0


class IntegrationFailure(RuntimeError):
    """The native integration cannot go on: an RK4 step beyond the gear's stability limit, or a state
    that became non-finite or absurd; the message has the numbers."""


#: ``on_step(t, steps_done, note)``: called after each accepted step (or chunk of steps).
StepCallback = Callable[[float, int, str], None]


class Backend:
    """What a run needs from an engine (subclasses implement every method).

    Attributes
    ----------
    failures : tuple of exception types
        The engine's own failures, reported by their message alone (:meth:`failure_message`); any
        other exception also ends the run as ``failed``, with its type named.
    watch : ContactWatch or None
        The dampers whose contact limit the backend watches.
    t : float
        Time reached (s).
    steps_done : int
        Accepted communication steps.
    t_setup, t_sim : float
        Wall time of set-up and of the stepping (s).
    """

    failures: tuple[type[BaseException], ...] = ()

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.t = scenario.start
        self.steps_done = 0
        self.t_setup = 0.0
        self.t_sim = 0.0
        self.watch: ContactWatch | None = None

    def setup(self) -> None:
        """Instantiate and initialise (timed as ``t_setup``)."""
        raise NotImplementedError

    def run(self, on_step: StepCallback) -> None:
        """Advance to ``scenario.stop`` (timed as ``t_sim``)."""
        raise NotImplementedError

    def data(self) -> RunData:
        """What the run recorded so far."""
        raise NotImplementedError

    def attrs(self) -> dict[str, Any]:
        """Global attributes of ``timeseries.nc``."""
        raise NotImplementedError

    def manifest(self) -> dict[str, Any]:
        """Backend-specific manifest entries (``completed``, ``convergence``, ``timings``...)."""
        raise NotImplementedError

    def close(self) -> None:
        """Free what :meth:`setup` made (always called)."""

    def unit_logs(self) -> list[UnitLog]:
        """The log of each unit (the default: none)."""
        return []

    def unit_messages(self, level: str) -> tuple[list[UnitMessage], list[str]]:
        """The units' log messages shown at ``level`` and the notes of dropped ones
        (:func:`gearcosim.cosim.unit_log.merge`)."""
        return merge(self.unit_logs(), level)

    def get_run_state(self) -> dict[str, np.ndarray]:
        """The engine's state after the last accepted step, as named arrays: everything the rest of
        the run and the final manifest depend on (a checkpoint's resume file,
        :mod:`gearcosim.run.resume`)."""
        raise NotImplementedError

    def set_run_state(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`get_run_state`'s arrays after :meth:`setup`; :meth:`run` then continues the run."""
        raise NotImplementedError

    def _watch_state(self) -> dict[str, np.ndarray]:
        return {f"watch/{k}": v for k, v in self.watch.get_state().items()} if self.watch else {}

    def _set_watch_state(self, state: dict[str, np.ndarray]) -> None:
        if self.watch:
            self.watch.set_state({k[6:]: v for k, v in state.items() if k.startswith("watch/")})

    def failure_message(self, exc: BaseException) -> str:
        """The manifest's message for an exception that ended the run."""
        if isinstance(exc, self.failures):
            return f"t = {self.t:.9g} s: {exc}"
        return f"t = {self.t:.9g} s: {type(exc).__name__}: {exc}"


def build_units(scenario: Scenario, backend: str | None = None) -> list[Unit]:
    """Instantiate the units of a scenario in master order for the ``fmu`` or ``inprocess`` backend."""
    backend = backend or scenario.backend
    units: list[Unit] = []
    for name in scenario.order:
        spec = scenario.units[name]
        if spec.builtin is not None and backend == "inprocess" and not is_fmu_only(spec.builtin):
            units.append(InProcessUnit(name, load_slave_class(spec.builtin), memoryless=spec.memoryless))
        else:
            path = spec.path
            if path is None:  # validated for another backend: build the built-in FMU now
                path = builtin_fmu_path(spec.builtin)
            units.append(fmu_unit(name, path, memoryless=spec.memoryless))
    return units


class CosimBackend(Backend):
    """Units and the block-iteration master (backends ``fmu`` and ``inprocess``)."""

    failures = (NonConvergenceError, UnitError)

    def __init__(self, scenario: Scenario) -> None:
        super().__init__(scenario)
        tic = _time.perf_counter()
        how = (
            "each FMU unpacked and loaded"
            if scenario.backend == "fmu"
            else "the slave classes in this process"
        )
        with step(f"loading {len(scenario.order)} units ({how})"):
            units = build_units(scenario)
        self.master = Master(
            units,
            scenario.connections,
            scenario.master,
            scenario.fixed_inputs(),
            record=scenario.outputs,
            input_tables=scenario.input_tables(),
        )
        self._tic = tic

    def setup(self) -> None:
        s = self.scenario
        with step(f"initialising {len(s.order)} units for the run"):
            self.master.initialize(s.start, s.stop, {n: u.fmi_parameters for n, u in s.units.items()})
        self.watch, self._journals = _saturating_dampers(s, self.master)
        self.t_setup = _time.perf_counter() - self._tic

    def run(self, on_step: StepCallback) -> None:
        def callback(t: float, stats: StepStats) -> None:
            self.t = t
            self.steps_done += 1
            for unit, read in self._journals.items():  # contact = "saturate": count the clamped steps
                assert self.watch is not None  # journals come with their watch
                self.watch.count(unit, np.array([t]), read()[None, :])
            on_step(t, self.steps_done, f"{stats.iterations} it/step")

        t0 = _time.perf_counter()
        try:
            self.master.run(self.scenario.stop, self.scenario.step, self.scenario.record_every, callback)
        finally:
            self.t_sim = _time.perf_counter() - t0
            self.t = self.master.t

    def data(self) -> RunData:
        return RunData.from_recording(self.master.recording)

    def attrs(self) -> dict[str, Any]:
        s = self.scenario
        return {
            "scenario": s.name,
            "backend": s.backend,
            "mesh_period": s.mesh_period,
            "master_mode": s.master.mode,
            "step": s.step,
        }

    def manifest(self) -> dict[str, Any]:
        stats = self.master.recording.statistics()
        n = max(stats.get("steps", 0), 1)
        return {
            "contact": self.watch.manifest(self.steps_done) if self.watch else {},
            "completed": {"steps": stats.get("steps", 0), "t_reached": self.master.t},
            "convergence": stats,
            "timings": {
                "setup_s": self.t_setup,
                "simulate_s": self.t_sim,
                "per_step_ms": 1e3 * self.t_sim / n,
                "in_units_s": dict(self.master.time_in_units),
            },
        }

    def close(self) -> None:
        self.master.terminate()

    def unit_logs(self) -> list[UnitLog]:
        return [u.log for u in self.master.units]

    def get_run_state(self) -> dict[str, np.ndarray]:
        """The master's run state with every unit's serialized FMU state
        (:meth:`~gearcosim.cosim.Master.get_run_state`), the steps done and the contact counters."""
        state = {f"master/{k}": v for k, v in self.master.get_run_state().items()}
        # 0-d, as the resume file gives it back
        state["steps_done"] = np.array(self.steps_done, dtype=np.int64)
        return {**state, **self._watch_state()}

    def set_run_state(self, state: dict[str, np.ndarray]) -> None:
        self.master.set_run_state({k[7:]: v for k, v in state.items() if k.startswith("master/")})
        self.steps_done = int(state["steps_done"])
        self.t = self.master.t
        self._set_watch_state(state)

    def failure_message(self, exc: BaseException) -> str:
        if isinstance(exc, NonConvergenceError):
            return str(exc)  # it names the time and the residuals
        self.t = self.master.t
        return super().failure_message(exc)


class NativeBackend(Backend):
    """The monolithic compiled engine (backend ``native``): RK4 with the dampers at every stage.

    The engine is advanced in :attr:`CHUNKS` chunks of steps; between chunks the run folder's
    lifecycle checks signals and writes checkpoints. After each chunk the state at the end of every
    step is checked against both dampers' contact limits (:class:`~gearcosim.run.contact.ContactWatch`):
    the compiled loop clamps a surrogate beyond its range silently, so under ``contact = "error"``
    the run ends at the first such step (the data up to the step before is kept), as the damper FMU
    would refuse it. A damper that raises inside a chunk (the full models on the callback path) is
    found step by step, so the data again ends at the last accepted step.
    """

    #: Chunks per run (progress, checkpoints and interruption are checked between chunks).
    CHUNKS = 50
    failures = (ContactLimit, IntegrationFailure)
    #: Whether a communication step is ``gear.n_substeps`` RK4 steps, as the gear FMU takes it (on
    #: since the native quickstart was re-pinned with it, tests/pinned: 3.8e-4 of a column's largest
    #: value from the one-step-per-communication-step reference). False: one RK4 step per
    #: communication step, checked against the same stability limit.
    HONOURS_SUBSTEPS = True

    def __init__(self, scenario: Scenario) -> None:
        super().__init__(scenario)
        self.system: CoupledSystem | None = None
        self.wiring: dict[str, str] = {}
        self.path = "callback"
        self.n_substeps = 1
        self._ts: list[np.ndarray] = []
        self._ys: list[np.ndarray] = []
        self._values: list[np.ndarray] = []  # recorded variables of each chunk, computed once
        self._gear_log: UnitLog | None = None

    def setup(self) -> None:
        tic = _time.perf_counter()
        self.system, self.wiring = CoupledSystem.from_scenario(self.scenario)
        self.watch = ContactWatch(
            {self.wiring["p"]: self.system.damper_p, self.wiring["g"]: self.system.damper_g}
        )
        self.n_substeps = self._gear_substeps() if self.HONOURS_SUBSTEPS else 1
        self.t_setup = _time.perf_counter() - tic
        y = self.system.equilibrium()
        self._ts, self._ys = [np.array([self.scenario.start])], [y[None, :]]

    def _gear_substeps(self) -> int:
        """RK4 steps per communication step: the gear unit's ``n_substeps``, as its FMU takes them."""
        spec = self.scenario.units[self.wiring["gear"]]
        value = spec.fmi_parameters.get("n_substeps")
        if value is None and spec.interface is not None:
            value = spec.interface.variables["n_substeps"].start
        return int(value) if value is not None else 1

    def run(self, on_step: StepCallback) -> None:
        s = self.scenario
        n_total, every = s.n_steps, s.record_every
        chunk = max(every, (max(n_total // self.CHUNKS, 1) // every) * every)
        y = self._ys[-1][-1]
        assert self.system is not None  # set by setup()
        refusal = self.system.pair.substep_refusal(s.step, self.n_substeps)  # the gear FMU's own rule
        if refusal is not None:
            if not self.HONOURS_SUBSTEPS:
                refusal += f" ({self._shorter_step()})"
            raise IntegrationFailure(f"{self.wiring['gear']}: {refusal}")
        refusal = self.system.ring_step_refusal(s.step / self.n_substeps, self._ys[0][0])  # at the start
        if refusal is not None:
            raise IntegrationFailure(f"native backend: {refusal}")
        self._advise_substeps()
        t0 = _time.perf_counter()
        try:
            while self.steps_done < n_total:
                done = self.steps_done
                n = min(chunk, n_total - done)
                t_start = s.start + done * s.step
                try:
                    t_c, y_c, self.path = integrate_system(
                        self.system, t_start, y, s.step, n, 1, self.n_substeps
                    )
                    error = None
                except Exception as exc:  # a damper refused a state inside the chunk
                    t_c, y_c, error = self._until_failure(t_start, y, n, exc)
                t_c, y_c, blown = self._check_blow_up(t_c, y_c)
                t_c, y_c, refused = self._check_contact(t_c, y_c)
                if refused is not None:
                    blown = None  # the contact limit comes first
                m = len(t_c) - 1  # accepted steps of this chunk
                keep = [i for i in range(1, m + 1) if (done + i) % every == 0 or done + i == n_total]
                self._ts.append(t_c[keep])
                self._ys.append(y_c[keep])
                self.steps_done = done + m
                self.t = s.start + self.steps_done * s.step
                if refused is not None:
                    raise ContactLimit(refused)
                if blown is not None:
                    raise IntegrationFailure(blown)
                if error is not None:
                    raise error
                y = y_c[-1]
                on_step(self.t, self.steps_done, f"{n} steps/chunk")
        finally:
            self.t_sim = _time.perf_counter() - t0

    def _advise_substeps(self) -> None:
        """The gear kernel's warning of a sub-step beyond the recommended one, as the gear FMU logs it
        (once, at the start of the run: the step is fixed)."""
        assert self.system is not None  # set by setup()
        if not self.HONOURS_SUBSTEPS:
            return
        gear = self.wiring["gear"]
        self._gear_log = UnitLog(gear)
        advice = self.system.pair.substep_advice(self.scenario.step, self.n_substeps)
        if advice is not None:
            self._gear_log.add(self.t, "warning", "logStatusWarning", f"{gear}: {advice}")

    def unit_logs(self) -> list[UnitLog]:
        return [self._gear_log] if self._gear_log is not None else []

    def _shorter_step(self) -> str:
        """What makes the native RK4 step shorter."""
        if self.HONOURS_SUBSTEPS:
            return "raise gear.n_substeps or shorten the communication step"
        return (
            "the native engine takes one RK4 step per communication step: gear.n_substeps = "
            f"{self._gear_substeps()} is not used there; shorten the communication step"
        )

    def _check_blow_up(self, t_c: np.ndarray, y_c: np.ndarray) -> tuple[np.ndarray, np.ndarray, str | None]:
        """Truncate a chunk before its first state that is not finite or has a displacement beyond
        :data:`BLOWN_UP_DISPLACEMENT` (returns the message with the numbers)."""
        assert self.system is not None  # set by setup()
        names = self.system.pair.state_names  # the pair's: a damper's own state follows them
        disp = [i for i, n in enumerate(names) if not n.startswith(("v", "d", "theta"))]
        bad = ~np.isfinite(y_c[1:]).all(axis=1) | (np.abs(y_c[1:, disp]) > BLOWN_UP_DISPLACEMENT).any(axis=1)
        if not bad.any():
            return t_c, y_c, None
        k = int(np.argmax(bad)) + 1
        row = y_c[k]
        worst = max(disp, key=lambda i: abs(row[i]) if np.isfinite(row[i]) else np.inf)
        which = [n for n, v in zip(names, row[: len(names)], strict=True) if not np.isfinite(v)]
        if not which and not np.isfinite(row).all():
            which = ["a damper's ring state"]
        what = f"{', '.join(which[:4])} not finite" if which else f"{names[worst]} = {row[worst]:.3g} m"
        stable, _ = self.system.pair.rk4_step_limits()
        h_sub = self.scenario.step / self.n_substeps
        message = (
            f"t = {float(t_c[k]):.9g} s: the native integration blew up: {what} (a displacement beyond "
            f"{BLOWN_UP_DISPLACEMENT:g} m or a non-finite state); RK4 step h/n_substeps = {h_sub:.3g} s, "
            f"the gear's stability limit {stable:.3g} s (the dampers add stiffness and damping); "
            f"{self._shorter_step()}; the data up to the step before is kept"
        )
        if self.system.has_state:  # the elastic ring near contact: stiff where its films close
            try:
                ring = self.system.ring_step_refusal(h_sub, y_c[k - 1])
            except Exception:  # the state before may itself be beyond what the ring can be put at
                ring = None
            if ring is not None:
                message += f"; at the step before, {ring}"
        return t_c[:k], y_c[:k], message

    def _until_failure(
        self, t_start: float, y: np.ndarray, n: int, exc: Exception
    ) -> tuple[np.ndarray, np.ndarray, Exception]:
        """Redo a chunk that raised one step at a time: the steps before the failing one, and its error."""
        h = self.scenario.step
        ts, ys = [t_start], [y]
        for k in range(n):
            try:
                t1, y1, _ = integrate_system(self.system, t_start + k * h, ys[-1], h, 1, 1, self.n_substeps)
            except Exception as err:
                return np.asarray(ts), np.asarray(ys), err
            ts.append(float(t1[-1]))
            ys.append(y1[-1])
        return np.asarray(ts), np.asarray(ys), exc

    def _check_contact(self, t_c: np.ndarray, y_c: np.ndarray) -> tuple[np.ndarray, np.ndarray, str | None]:
        """Truncate a chunk before its first step beyond a contact limit under ``contact = "error"``
        (returns the refusal message), and count the steps beyond it under ``"saturate"``."""
        assert self.system is not None and self.watch is not None  # set by setup()
        journals = {
            self.wiring["p"]: list(self.system.journal_p[:2]),
            self.wiring["g"]: list(self.system.journal_g[:2]),
        }
        first, message = len(t_c), None
        for unit, idx in journals.items():
            i = self.watch.first_refused(unit, y_c[1:, idx])
            if i is not None and i + 1 < first:
                first = i + 1
                message = self.watch.refusal(unit, float(t_c[first]), *map(float, y_c[first, idx]))
        t_c, y_c = t_c[:first], y_c[:first]
        for unit, idx in journals.items():
            self.watch.count(unit, t_c[1:], y_c[1:, idx])
        return t_c, y_c, message

    def data(self) -> RunData:
        names = list(self.scenario.outputs)
        if self.system is None:
            return RunData(names, np.zeros(0), np.zeros((0, len(names))))
        for i in range(len(self._values), len(self._ys)):  # each chunk once (row by row: same numbers)
            self._values.append(recorded_values(self.system, self.wiring, names, self._ts[i], self._ys[i]))
        return RunData(names, np.concatenate(self._ts), np.concatenate(self._values))

    def attrs(self) -> dict[str, Any]:
        s = self.scenario
        return {"scenario": s.name, "backend": "native", "mesh_period": s.mesh_period, "step": s.step}

    def manifest(self) -> dict[str, Any]:
        done = self.steps_done
        return {
            "contact": self.watch.manifest(done) if self.watch else {},
            "completed": {"steps": done, "t_reached": self.scenario.start + done * self.scenario.step},
            "convergence": {"steps": done, "note": "monolithic: no coupling iterations"},
            "timings": {
                "setup_s": self.t_setup,
                "simulate_s": self.t_sim,
                "per_step_ms": 1e3 * self.t_sim / max(done, 1),
            },
            "native_path": self.path,
            "native_substeps": self.n_substeps,
        }

    def get_run_state(self) -> dict[str, np.ndarray]:
        """The recorded states so far (``ys``, the last one the state vector at ``steps_done``: chunks
        end on recorded steps), their times, the chunks' lengths, the steps done, the integration
        path and the contact counters."""
        return {
            "steps_done": np.array(self.steps_done, dtype=np.int64),
            "chunks": np.array([len(t) for t in self._ts], dtype=np.int64),
            "ts": np.concatenate(self._ts),
            "ys": np.concatenate(self._ys),
            "path": np.array(self.path),
            **self._watch_state(),
        }

    def set_run_state(self, state: dict[str, np.ndarray]) -> None:
        ends = np.cumsum(state["chunks"])[:-1]
        ts, ys = np.split(state["ts"], ends), np.split(state["ys"], ends, axis=0)
        if ys[0].shape[1:] != self._ys[0].shape[1:]:
            raise ValueError(
                f"the saved native state has {ys[0].shape[1]} components, this model {self._ys[0].shape[1]}"
            )
        self._ts, self._ys, self._values = list(ts), list(ys), []
        self.steps_done = int(state["steps_done"])
        self.t = self.scenario.start + self.steps_done * self.scenario.step
        self.path = str(state["path"])
        self._set_watch_state(state)

    def failure_message(self, exc: BaseException) -> str:
        if isinstance(exc, ContactLimit) or (
            isinstance(exc, IntegrationFailure) and str(exc).startswith("t = ")
        ):
            return str(exc)  # it names the time, the unit and the limit
        return super().failure_message(exc)


def _saturating_dampers(
    scenario: Scenario, master: Master
) -> tuple[ContactWatch | None, dict[str, Callable[[], np.ndarray]]]:
    """The built-in damper units with ``contact = "saturate"`` and, per unit, how to read the journal
    position it sees (the outputs connected to its ``x`` and ``y``, or their constant inputs)."""
    kernels: dict[str, Any] = {}
    journals: dict[str, Callable[[], np.ndarray]] = {}
    feeds = {c.target: c for c in scenario.connections}
    for name, spec in scenario.units.items():
        if spec.builtin != "ersfd_damper" or spec.interface is None:
            continue
        if spec.fmi_parameters.get("contact", spec.interface.variables["contact"].start) != "saturate":
            continue
        kernels[name] = damper_kernel(spec.fmi_parameters)
        readers: list[Callable[[], float]] = []
        for var in ("x", "y"):
            conn = feeds.get(f"{name}.{var}")
            if conn is None:
                value = float(spec.inputs.get(var, 0.0))
                readers.append(partial(float, value))
            else:
                u = master.by_name[conn.source_unit]
                ch = u.channel([conn.source_var])
                if conn.linear:  # the value the damper gets
                    readers.append(partial(_read_linear, u, ch, conn.factor, conn.offset))
                else:
                    readers.append(partial(_read, u, ch))
        journals[name] = partial(_read_all, tuple(readers))
    return (ContactWatch(kernels) if kernels else None), journals


def _read(u: Unit, ch: Any) -> float:
    return float(u.get_real(ch)[0])


def _read_linear(u: Unit, ch: Any, factor: float, offset: float) -> float:
    return factor * float(u.get_real(ch)[0]) + offset


def _read_all(readers: tuple[Callable[[], float], ...]) -> np.ndarray:
    return np.array([f() for f in readers])


def make_backend(scenario: Scenario) -> Backend:
    """The backend of a validated scenario (``scenario.backend``)."""
    return NativeBackend(scenario) if scenario.backend == "native" else CosimBackend(scenario)
