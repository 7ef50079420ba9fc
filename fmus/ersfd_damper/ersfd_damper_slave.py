"""FMI 2.0 co-simulation slave of the squeeze film damper (ERSFD or plain FLSFD), over ``ersfd``.

The same class runs inside ``ErsfdDamper.fmu`` (pythonfmu) and in-process
(``ErsfdDamper(instance_name="p")``, then ``enter_initialization_mode()``,
``exit_initialization_mode()``, ``do_step(t, h)``) with identical results. Inputs ``x, y, vx, vy``
(journal centre position m and velocity m/s in the damper frame); outputs (SI): ``Fx, Fy`` (N, force
on the journal), ``eps`` (-), ``beta`` (rad), ``h_min`` (m), ``p_max_inner, p_max_outer`` (Pa),
``Fx_outer, Fy_outer`` (N, outer film force on the ring), ``ring_in_k, ring_out_k`` (m, the ring's
deflection at the bosses).

Two ring models (parameter ``ring``, docs/ersfd.md):

- ``"elastic"`` (the default): the ring a thin elastic structure between compliant boss contacts,
  loaded by both films; its deflection (and velocity) are the damper's state, advanced by ``doStep``
  (``ring_max_step``, ``ring_inputs_at_step_end``) and part of the FMU state. Its force is continuous
  in the journal's motion. It runs the exact (compiled) model on the uncavitated film: ``film = "2pi"``,
  ``backend`` ``"auto"`` (the default) or ``"full"``.
- ``"kinematic"``: the source's memoryless ring (every boss deflection prescribed by the journal
  position, its rate by the chain rule); the outputs are the film at the current inputs, a direct
  feedthrough. It takes any film and the RBF surrogate (``backend = "surrogate"``).

Parameters are ``fixed`` (set before ``exitInitializationMode``, refused afterwards; the kernel is
built there): the geometry of :class:`ersfd.ERSFDParams` (``c1 = c2 = 0`` means "derive from
``h_boss``"), ``model`` (``ersfd``/``flsfd``), ``backend`` (``auto``/``surrogate``/``full``), ``film``
(``2pi``/``pi``/``reynolds``), ``journal_force`` (``inner``/``total``), ``contact``
(``error``/``saturate``), grid ``n_theta, n_z`` (0 = the model's default grid), ``surrogate_file``
(a trained surrogate to use instead of the lookup by parameters; empty = the lookup), the ring's.

Decisions where the design is silent (also in docs/fmus.md):

- Backend ``auto`` (default): the kinematic ring's RBF surrogate where one is trained for exactly the
  damper parameters, film and grid (``ersfd.surrogate.for_params``: a file shipped in ``ersfd/data``,
  bundled in the FMU's resources and looked up in *this instance's* resources folder, or the user's
  surrogate cache), else its full model with a warning saying why; the elastic ring's exact model.
  ``backend="surrogate"`` refuses parameters without a surrogate, naming the differences (train one
  with ``gearcosim surrogate train``). The surrogate covers ``eps <= eps_max`` (0.9); beyond it a
  step is refused like contact (``contact="error"``) or clamped (``"saturate"``). The FLSFD has no
  surrogate: ``model="flsfd"`` always uses its full model (with a warning unless ``backend="full"``).
- ``surrogate_file`` names one trained surrogate (``.npz``: an absolute path, or relative to this
  instance's resources folder, where gearcosim bundles a scenario's ``surrogate`` file; in process
  without resources, relative to the working folder). It is used instead of the lookup, with
  ``backend`` ``surrogate`` or ``auto``, and must have been trained for exactly the damper parameters,
  film and grid: otherwise the parameters are rejected naming the file and every differing parameter
  (no fallback to the full model; ``backend="full"``, ``model="flsfd"`` and ``ring="elastic"`` refuse
  it, they use no surrogate).
- Statuses and the FMI state machine: :mod:`gcs_fmi_slave` (a refused ``doStep`` is ``fmi2Discard``;
  any other refused call, a crafted FMU state too, raises ``FmiRefusal``: ``fmi2Error``, no effect).
  A bad input (NaN/inf) or a state at/past contact makes ``do_step`` log a ``logStatusError`` (bad
  value) or ``logStatusDiscard`` (contact: a smaller step may help) message naming the variable and
  value; the outputs keep their last valid values (never NaN). Out-of-range parameters are logged at
  ``exitInitializationMode`` (``logStatusError``) with the parameter, value and allowed range, and
  every later step is refused with the same message.
- Start values of the outputs are those of the centred journal at rest (zero squeeze velocity gives
  zero pressure, exactly), so ``initial="exact"`` is honest; ``exitInitializationMode`` evaluates the
  kernel at the actual start inputs (and puts the elastic ring in static equilibrium there).
- FMU state (``canGetAndSetFMUstate``, ``canSerializeFMUstate``): a copy of every variable and the
  ring's state (:mod:`gcs_fmu_state`: no pickle); the kernel object is rebuilt from the saved
  parameters when they differ.
"""

from __future__ import annotations

import math
import struct
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pythonfmu import Fmi2Slave, Fmi2Variability
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

try:  # bundled next to this module in the FMU's resources/
    import gcs_fmu_env
except ModuleNotFoundError as exc:  # the source tree: fmus/common (see gcs_fmi_slave's docstring)
    if exc.name != "gcs_fmu_env":
        raise
    sys.path.append(str(Path(__file__).resolve().parents[1] / "common"))
    import gcs_fmu_env

# Before the physics package: a host Python without numba is told what to install (ImportError ->
# fmi2Instantiate fails with that message), and the kernels compile into the per-user cache.
gcs_fmu_env.prepare_host(__file__, "ErsfdDamper", ("ersfd",))

import ersfd  # noqa: E402
import ersfd.elastic_ring  # noqa: E402
import ersfd.ring_dynamics  # noqa: E402
import ersfd.ring_unit  # noqa: E402
import ersfd.surrogate  # noqa: E402  (eager: a later lazy import would look in a deleted extraction)
import gcs_fmi_slave  # noqa: E402

#: Inputs: name -> description (SI).
INPUTS: dict[str, str] = {
    "x": "journal centre x in the damper frame [m]",
    "y": "journal centre y in the damper frame [m]",
    "vx": "journal centre velocity dx/dt [m/s]",
    "vy": "journal centre velocity dy/dt [m/s]",
}

#: Outputs: name -> description (SI); the names are the contract of docs/contracts.md.
OUTPUTS: dict[str, str] = {
    "Fx": "film force on the journal, x component [N]",
    "Fy": "film force on the journal, y component [N]",
    "eps": "eccentricity ratio e/c1 [1]",
    "beta": "attitude angle atan2(y, x) [rad]",
    "h_min": "minimum film thickness (inner and outer films) [m]",
    "p_max_inner": "maximum inner film gauge pressure [Pa]",
    "p_max_outer": "maximum outer film gauge pressure [Pa]",
    "Fx_outer": "outer film force on the ring, x component [N]",
    "Fy_outer": "outer film force on the ring, y component [N]",
}
#: Bosses whose ring deflection is an output (``ring_in_k``, ``ring_out_k``; 0 for k >= n_boss).
N_BOSS_OUTPUTS = 8
#: The ring's outputs: name -> description (SI); registered after the film's so that those keep their
#: value references (the standalone C FMU has the same ones, docs/standalone_fmu.md "Value references").
RING_OUTPUTS: dict[str, str] = {
    **{
        f"ring_in_{k}": f"ring radial deflection at inner boss {k}, outward (kinematic ring: max(0, x cos + "
        "y sin)) [m]"
        for k in range(N_BOSS_OUTPUTS)
    },
    **{
        f"ring_out_{k}": f"ring radial deflection at outer boss {k}, outward (kinematic ring: 0) [m]"
        for k in range(N_BOSS_OUTPUTS)
    },
}

#: Direct feedthrough (ModelStructure ``dependencies``): output -> the inputs it depends on; the outputs
#: not listed (forces, pressures) depend on all four. The geometry follows the position alone.
OUTPUT_DEPENDENCIES: dict[str, tuple[str, ...]] = {"eps": ("x", "y"), "beta": ("x", "y"), "h_min": ("x", "y")}

#: Real geometry parameters: name -> (default, description); defaults of ERSFDParams
#: (docs/design.md section 3).
REAL_PARAMS: dict[str, tuple[float, str]] = {
    "L": (0.020, "ring (film) axial length [m]"),
    "mu": (0.01844, "oil dynamic viscosity [Pa s]"),
    "h_boss": (0.20e-3, "boss thickness; sets c1 = c2 = h_boss when they are 0 [m]"),
    "c1": (0.0, "inner (journal-ring) radial clearance, 0 = h_boss [m]"),
    "c2": (0.0, "outer (ring-housing) radial clearance, 0 = h_boss [m]"),
    "boss_width": (math.radians(4.0), "angular width of one boss, excluded from the films [rad]"),
    "Rj": (0.050, "journal (bearing outer race) radius [m]"),
    "t": (1.0e-3, "ring radial thickness; ring outer radius R = Rj + c1 + t [m]"),
    "E": (2.1e11, "ring Young's modulus [Pa]"),
    "theta0": (0.0, "angle of inner boss 0 in the damper frame [rad]"),
    "eps_limit": (0.99, "contact limit on eps (and on each film thickness ratio) [1]"),
}

#: Integer parameters: name -> (default, description).
INT_PARAMS: dict[str, tuple[int, str]] = {
    "n_boss": (8, "number of inner bosses (= outer bosses); half pitch gamma = pi/n_boss [1]"),
    "n_theta": (
        0,
        "FD intervals in theta per cavity (ERSFD) or per 360 deg (FLSFD), even >= 4; "
        "0 = the model's default grid [1]",
    ),
    "n_z": (0, "FD intervals over the length L, even >= 2; 0 = the model's default grid [1]"),
}

#: String parameters: name -> (default, allowed values, description).
STRING_PARAMS: dict[str, tuple[str, tuple[str, ...], str]] = {
    "model": ("ersfd", ("ersfd", "flsfd"), "damper model: elastic ring SFD or plain finite-length SFD"),
    "backend": (
        "auto",
        ("surrogate", "auto", "full"),
        "auto = the kinematic ring's RBF surrogate trained for these settings if there is one, else its "
        "full model with a warning; the elastic ring's exact model; surrogate = that surrogate (refused "
        "if none); full = the full Reynolds model",
    ),
    "film": (
        "2pi",
        tuple(ersfd.FILMS),
        "cavitation: pi = half-Sommerfeld, 2pi = uncavitated, reynolds = p >= 0 complementarity",
    ),
    "journal_force": ("inner", ("inner", "total"), "force on the journal: inner film, or + outer + ring"),
    "contact": ("error", ("error", "saturate"), "at eps >= eps_limit: refuse the step, or clamp"),
    "feed_holes": ("ignore", ("ignore", "ambient"), "oil feed holes: ignored, or ambient-pressure points"),
}


#: The elastic ring's parameters: name -> (default, allowed values or None, description); registered
#: after the film's outputs (see RING_OUTPUTS).
RING_PARAMS: dict[str, tuple[Any, tuple[str, ...] | None, str]] = {
    "ring": (
        "elastic",
        ("kinematic", "elastic"),
        "ERSFD ring: elastic (a structure with state; 2pi film, backend auto or full) or kinematic "
        "(the source's, memoryless)",
    ),
    "k_contact": (1.0e8, None, "elastic ring: stiffness of one boss contact [N/m]"),
    "interference": (0.0, None, "elastic ring: radial interference of every boss contact at assembly [m]"),
    "n_per": (4, None, "elastic ring: ring nodes per gap between an inner and an outer boss, 1-8 [1]"),
    "ring_inertia": (
        True,
        None,
        "elastic ring: keep the ring's mass (its velocity a state) or not (massless, a low-frequency "
        "model) [true | false]",
    ),
}

#: Description of the elastic ring's input-timing parameter (not the gear's ``inputs_at_step_end``: the
#: gearcosim master sets that on every unit declaring it and then feeds input tables at the step's end).
STEP_END_DESCRIPTION = (
    "input timing of the elastic ring: false (FMI 2.0) = the inputs set before doStep(t, h) are the "
    "journal's state at t, moving on with its velocity over the step; true = they are the state at t + h "
    "and the journal follows the cubic through both ends; the kinematic "
    "ring is memoryless and ignores it [true | false]"
)


#: Default longest ring step within a communication step (s): the series quickstart's RK4 step, where
#: the ring's explicit steps resolve its boss-contact modes (docs/ersfd.md "Elastic ring", "In runs").
RING_MAX_STEP = 2.0e-6
SURROGATE_FILE_DESCRIPTION = (
    "a trained surrogate (.npz, gearcosim surrogate train) used instead of the one looked up for the "
    "parameters: an absolute path or one relative to the FMU's resources folder; it must be trained "
    "for exactly these damper parameters, film and grid; empty = the lookup (shipped files, then the "
    "user's surrogate cache) [file]"
)
MAX_STEP_DESCRIPTION = (
    "elastic ring: the longest ring step within a communication step (the ring with its mass takes "
    "explicit RK4 steps within its stability bound there, the implicit step near contact; 0 = one "
    "implicit step per communication step) [s]"
)


class ErsfdDamper(gcs_fmi_slave.SlavePlumbing, Fmi2Slave):
    """Squeeze film damper slave (FMI 2.0 co-simulation, pythonfmu); see the module docstring."""

    #: The elastic ring's state (None for the memoryless kinematic ring and before initialisation).
    _STATE_ATTRS: ClassVar[tuple[str, ...]] = ("_ring_d", "_u_prev")

    author = "gearcosim"
    description = (
        "Elastic ring squeeze film damper (ERSFD) / plain finite-length SFD, SI units; a Python FMU "
        "(pythonfmu 0.7): needs Python >= 3.11 with the packages of resources/requirements.txt"
    )
    #: FMU version (modelDescription ``version``; part of a saved state's identity).
    version = "2.0"
    #: A run that works on its own (``fmpy simulate``): the memoryless damper takes any step.
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.01, step_size=1e-5)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._model: Any = None
        self._model_key: tuple | None = None
        self._evaluated: bytes | None = None  # the inputs the outputs belong to (packed), or None
        for name, desc in INPUTS.items():
            self._register_input(name, desc)
        for name, (default, desc) in REAL_PARAMS.items():
            self._register_parameter(name, float(default), Fmi2Variability.fixed, desc)
        for name, (default, desc) in INT_PARAMS.items():
            self._register_parameter(name, int(default), Fmi2Variability.fixed, desc)
        for name, (default, allowed, desc) in STRING_PARAMS.items():
            self._register_parameter(name, default, Fmi2Variability.fixed, f"{desc} [{' | '.join(allowed)}]")
        self._ring_d: Any = None
        self._u_prev: Any = None
        self._set_rest_outputs()
        for name, desc in OUTPUTS.items():
            self._register_output(name, desc)
        for name, (default, allowed, desc) in RING_PARAMS.items():
            text = f"{desc} [{' | '.join(allowed)}]" if allowed else desc
            self._register_parameter(name, default, Fmi2Variability.fixed, text)
        self._register_parameter(
            "ring_inputs_at_step_end", False, Fmi2Variability.fixed, STEP_END_DESCRIPTION
        )
        for name, desc in RING_OUTPUTS.items():
            self._register_output(name, desc)
        self._register_parameter("ring_max_step", RING_MAX_STEP, Fmi2Variability.fixed, MAX_STEP_DESCRIPTION)
        # last: every earlier variable keeps its value reference (the standalone C FMU shares them)
        self._register_parameter("surrogate_file", "", Fmi2Variability.fixed, SURROGATE_FILE_DESCRIPTION)
        self._index_reals()

    # ------------------------------------------------------------------ parameters and kernel
    def _set_rest_outputs(self) -> None:
        """Outputs of the centred journal at rest: zero velocity gives zero pressure exactly."""
        c1 = self.c1 if self.c1 > 0 else self.h_boss
        c2 = self.c2 if self.c2 > 0 else self.h_boss
        self.Fx = self.Fy = self.Fx_outer = self.Fy_outer = 0.0
        self.p_max_inner = self.p_max_outer = 0.0
        self.eps = self.beta = 0.0
        self.h_min = float(min(c1, c2)) if self.model == "ersfd" else float(c1)
        for k in range(N_BOSS_OUTPUTS):
            setattr(self, f"ring_in_{k}", 0.0)
            setattr(self, f"ring_out_{k}", 0.0)

    def _param_key(self) -> tuple:
        names = (
            *REAL_PARAMS,
            *INT_PARAMS,
            *STRING_PARAMS,
            *RING_PARAMS,
            "ring_inputs_at_step_end",
            "ring_max_step",
            "surrogate_file",
        )
        return tuple(getattr(self, n) for n in names)

    def _data_dirs(self) -> list[Path]:
        """Where the shipped surrogates are: this instance's resources (the FMU it was loaded from)
        first, then the built-in's source folder where gearcosim runs it in-process
        (``builtin_source_dir``), then the imported package's own folder (which, in a host that
        loaded the FMU before, may be an extraction folder that is gone)."""
        dirs = []
        if self.resources:
            dirs.append(Path(self.resources) / "ersfd" / "data")
        source = getattr(type(self), "builtin_source_dir", None)  # set by gearcosim for its built-ins
        if source:
            dirs.append(Path(source) / "ersfd" / "data")
        dirs.append(ersfd.surrogate.DATA_DIR)
        return dirs

    def _build_model(self) -> None:
        """Validate the parameters and build the damper kernel; ValueError names the bad one."""
        for name, (_, allowed, _) in (*STRING_PARAMS.items(), ("ring", RING_PARAMS["ring"])):
            value = getattr(self, name)
            if value not in allowed:
                raise ValueError(f"parameter {name} = {value!r} is not one of {allowed}")
        for name in ("c1", "c2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"parameter {name} = {value!r} m must be >= 0 (0 = h_boss)")
        if not (math.isfinite(self.ring_max_step) and self.ring_max_step >= 0):
            raise ValueError(
                f"parameter ring_max_step = {self.ring_max_step!r} s must be >= 0 (0 = one implicit ring "
                "step per communication step)"
            )
        try:
            params, grid = damper_settings({n: getattr(self, n) for n in SETTINGS})
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{self.instance_name}: parameter rejected: {exc}") from exc
        self._model = make_damper(
            params,
            grid,
            surrogate_file=self._surrogate_path(),
            model=self.model,
            backend=self.backend,
            film=self.film,
            journal_force=self.journal_force,
            contact=self.contact,
            data_dirs=self._data_dirs(),
            ring=self.ring,
            ring_params=(self.k_contact, self.interference, int(self.n_per), bool(self.ring_inertia)),
        )
        if self.model == "flsfd" and self.backend != "full":
            self.log(
                f"{self.instance_name}: model 'flsfd' has no surrogate; the full FLSFD model is used",
                Fmi2Status.warning,
            )
        if isinstance(self._model, _Fallback):
            self.log(f"{self.instance_name}: {self._model.reason}", Fmi2Status.warning)
        self._model_key = self._param_key()

    def _surrogate_path(self) -> Path | None:
        """The file ``surrogate_file`` names (relative: to this instance's resources folder, else the
        working folder), or None when it is empty."""
        value = str(self.surrogate_file)
        if not value:
            return None
        path = Path(value).expanduser()
        if not path.is_absolute() and self.resources:
            path = Path(self.resources) / path
        return path

    # ------------------------------------------------------------------ FMI life cycle
    def _on_exit_initialization(self) -> None:
        """Build the kernel from the parameters and evaluate it at the start inputs.

        Never raises (rejected parameters are not a refused call, :mod:`gcs_fmi_slave`): a rejected
        parameter is logged as an error and every later ``do_step`` refuses with the same message
        (``fmi2Discard``).
        """
        problem = self._ensure_model()
        if problem is None and isinstance(self._model, ersfd.ring_unit.RingUnit):
            problem = self._start_ring()
        if problem is None:
            problem = self._evaluate()
        if problem is not None:
            self._log_problem("initialisation", problem[1], Fmi2Status.error)

    def _start_ring(self) -> gcs_fmi_slave.Problem | None:
        """The elastic ring at rest in static equilibrium with the journal at the start inputs."""
        u = (self.x, self.y, self.vx, self.vy)
        if not math.isfinite(sum(u)):
            return None  # _evaluate names the bad input
        try:
            self._model.reset(self.x, self.y)
        except Exception as exc:
            return Fmi2Status.error, f"the ring's static equilibrium at x = {self.x!r}, y = {self.y!r}: {exc}"
        self._ring_d = self._model.d.copy()
        self._u_prev = np.array(u, dtype=float)
        return None

    def _step(self, t: float, h: float) -> gcs_fmi_slave.Problem | None:
        """Advance the elastic ring's state over the step (the kinematic ring has none), then evaluate
        the force at the current inputs."""
        problem = self._ensure_model()
        if problem is None and isinstance(self._model, ersfd.ring_unit.RingUnit):
            problem = self._step_ring(h)
        if problem is None:
            problem = self._evaluate()
        return problem

    def _step_ring(self, h: float) -> gcs_fmi_slave.Problem | None:
        u = np.array([self.x, self.y, self.vx, self.vy], dtype=float)
        if not np.all(np.isfinite(u)):
            return None  # _evaluate names the bad input
        if self._ring_d is None:
            return Fmi2Status.error, "the elastic ring has no state (restored from before initialisation)"
        unit = self._model
        unit.d = self._ring_d.copy()
        motion = "ends" if self.ring_inputs_at_step_end else "hold"
        try:
            unit.step(self._u_prev, u, h, motion, self.ring_max_step if self.ring_max_step > 0 else None)
        except ersfd.ContactError as exc:
            return (
                Fmi2Status.discard,
                f"contact during the ring's step of {h!r} s ({exc}); a smaller step may help",
            )
        except ersfd.ring_dynamics.RingStepError as exc:
            return Fmi2Status.discard, f"{exc}"
        except Exception as exc:
            return Fmi2Status.error, f"the ring's step failed: {type(exc).__name__}: {exc}"
        self._ring_d = unit.d.copy()
        self._u_prev = u
        return None

    def get_real(self, vrs: list[int]) -> list[float]:
        """Real values by value reference; outputs follow the current inputs (direct feedthrough).

        When inputs were set since the last evaluation (after initialisation), the film is evaluated
        at them first. If it refuses them (non-finite, contact) the outputs keep their last valid
        values, the reason is logged once, and the next ``doStep`` is refused with it.
        """
        if self._fmi_mode == gcs_fmi_slave.STEP and self._model is not None:
            key = struct.pack("4d", self.x, self.y, self.vx, self.vy)
            if key != self._evaluated:
                problem = self._evaluate()
                if problem is not None:
                    self._evaluated = key
                    self._log_problem(
                        "fmi2GetReal", f"{problem[1]}; the outputs keep their last values", problem[0]
                    )
        return super().get_real(vrs)

    def kernel(self) -> Any:
        """The physics kernel this instance evaluates (``ersfd.ERSFD``, ``FLSFD`` or a surrogate), for
        hosts that run the same model outside FMI (the native engine). With ``ring = "elastic"`` it is
        the :class:`ersfd.elastic_ring.ElasticERSFD`, whose ring state the host carries (``has_state``).
        Raises ``ValueError`` with the reason if the parameters are rejected."""
        problem = self._ensure_model()
        if problem is not None:
            raise ValueError(f"{self.instance_name}: {problem[1]}")
        model = self._model.model if isinstance(self._model, _Fallback) else self._model
        return model.model if isinstance(model, ersfd.ring_unit.RingUnit) else model

    def _ensure_model(self) -> gcs_fmi_slave.Problem | None:
        """Build the kernel if there is none; (status, message) if the parameters are rejected.

        All parameters are ``fixed``: they cannot change after initialisation (refused by the
        plumbing), so they are not compared per step; a restored FMU state with other parameters
        drops the kernel.
        """
        if self._model is None:
            try:
                self._build_model()
            except Exception as exc:
                return self._rejected(exc)
        return None

    def _evaluate(self) -> gcs_fmi_slave.Problem | None:
        """Evaluate the kernel at the inputs; set the outputs, or return (status, message) and keep them."""
        if not math.isfinite(self.x + self.y + self.vx + self.vy):  # a finite sum: all finite
            bad = [f"input {n} = {getattr(self, n)!r}" for n in INPUTS if not math.isfinite(getattr(self, n))]
            if bad:
                return Fmi2Status.error, f"{', '.join(bad)} is not finite"
        ring = isinstance(self._model, ersfd.ring_unit.RingUnit)
        try:
            if ring:
                self._model.d = self._ring_d.copy()
            res = self._model.evaluate(self.x, self.y, self.vx, self.vy)
        except ersfd.ContactError as exc:
            return Fmi2Status.discard, (
                f"contact or outside the model's domain: inputs x = {self.x!r} m, y = {self.y!r} m "
                f"({exc}); a smaller step may help"
            )
        except Exception as exc:  # a kernel failure refuses the step (fmi2Discard), named
            return Fmi2Status.error, (
                f"damper evaluation failed at x = {self.x!r}, y = {self.y!r}, vx = {self.vx!r}, "
                f"vy = {self.vy!r}: {type(exc).__name__}: {exc}"
            )
        values = {name: float(getattr(res, name)) for name in OUTPUTS}
        if not math.isfinite(sum(values.values())):
            bad = [f"{n} = {v!r}" for n, v in values.items() if not math.isfinite(v)]
            return Fmi2Status.error, (
                f"non-finite outputs {', '.join(bad)} at x = {self.x!r}, y = {self.y!r}, "
                f"vx = {self.vx!r}, vy = {self.vy!r}"
            )
        self.__dict__.update(values)
        self.__dict__.update(self._boss_outputs(ring))
        self._evaluated = struct.pack("4d", self.x, self.y, self.vx, self.vy)
        return None

    def _boss_outputs(self, ring: bool) -> dict[str, float]:
        """``ring_in_k``, ``ring_out_k``: the elastic ring's state, the kinematic ring's push."""
        n = int(self.n_boss) if self.model == "ersfd" else 0
        out = {f"ring_{side}_{k}": 0.0 for side in ("in", "out") for k in range(N_BOSS_OUTPUTS)}
        if ring:
            inner, outer = self._model.boss_deflections()
        elif n:
            th = self.theta0 + 2 * math.pi * np.arange(n) / n
            inner, outer = np.maximum(self.x * np.cos(th) + self.y * np.sin(th), 0.0), np.zeros(n)
        else:
            return out
        for k in range(min(n, N_BOSS_OUTPUTS)):
            out[f"ring_in_{k}"], out[f"ring_out_{k}"] = float(inner[k]), float(outer[k])
        return out

    # ------------------------------------------------------------------ FMU state
    def _state_restored(self) -> None:
        """After a restored FMU state: drop a kernel built for other parameters (rebuilt at the next
        step); the restored outputs belong to the restored inputs."""
        self._evaluated = struct.pack("4d", self.x, self.y, self.vx, self.vy)
        if self._model is not None and self._model_key != self._param_key():
            self._model = None


#: The parameters :func:`damper_settings` reads.
SETTINGS = (*REAL_PARAMS, *INT_PARAMS, "feed_holes", "model")


def damper_settings(values: Mapping[str, Any]) -> tuple[Any, Any]:
    """The damper geometry and FD grid of parameter values: ``(ersfd.ERSFDParams, ersfd.Grid)``.

    The one conversion of the slave's parameters (``c1 = c2 = 0``: derived from ``h_boss``; grid
    ``n_theta, n_z`` of 0: the model's default grid), also for hosts that check a surrogate file
    against a unit's parameters before running it.

    Parameters
    ----------
    values : mapping
        Parameter name -> value (SI) for the names of :data:`SETTINGS`; missing ones take the
        slave's defaults.

    Raises
    ------
    TypeError, ValueError
        A value :class:`ersfd.ERSFDParams` or :class:`ersfd.Grid` refuses.
    """
    defaults = {n: d for n, (d, *_) in (*REAL_PARAMS.items(), *INT_PARAMS.items(), *STRING_PARAMS.items())}
    v = {**defaults, **{k: values[k] for k in SETTINGS if k in values}}
    params = ersfd.ERSFDParams(
        L=v["L"],
        mu=v["mu"],
        h_boss=v["h_boss"],
        c1=v["c1"] if v["c1"] > 0 else None,
        c2=v["c2"] if v["c2"] > 0 else None,
        n_boss=int(v["n_boss"]),
        boss_width=v["boss_width"],
        Rj=v["Rj"],
        t=v["t"],
        E=v["E"],
        theta0=v["theta0"],
        feed_holes=v["feed_holes"],
        eps_limit=v["eps_limit"],
    )
    default = (ersfd.FLSFD if v["model"] == "flsfd" else ersfd.ERSFD).default_grid
    n_theta = int(v["n_theta"]) if v["n_theta"] != 0 else default.n_theta
    n_z = int(v["n_z"]) if v["n_z"] != 0 else default.n_z
    return params, ersfd.Grid(n_theta, n_z)


def make_damper(
    params: Any,
    grid: Any,
    *,
    model: str,
    backend: str,
    film: str,
    journal_force: str,
    contact: str,
    data_dirs: list[Path] | None = None,
    ring: str = "elastic",
    ring_params: tuple[float, float, int, bool] | None = None,
    surrogate_file: Path | None = None,
) -> Any:
    """The damper kernel for the slave's parameters (implements ``evaluate(x, y, vx, vy)``).

    Parameters
    ----------
    params : ersfd.ERSFDParams
        Geometry (SI); for ``model="flsfd"`` the reference plain SFD ``FLSFDParams.from_ersfd``.
    grid : ersfd.Grid
        FD grid of the full model (and of the model a surrogate was trained on).
    model, backend, film, journal_force, contact : str
        See the module docstring. ``backend="surrogate"`` (ERSFD only) takes the surrogate trained for
        exactly these parameters, film and grid: a file shipped in ``ersfd/data`` (bundled in the FMU)
        or one in the user's surrogate cache (``gearcosim surrogate train``); none is trained here.
    data_dirs : list of Path, optional
        Folders of shipped surrogates to search (default: the package's ``ersfd/data``).
    ring : {"kinematic", "elastic"}
        ``"elastic"``: an :class:`ersfd.ring_unit.RingUnit` over the exact model (the elastic ring
        has no surrogate, docs/ersfd.md: ``backend="surrogate"`` is refused, ``"auto"`` is the exact
        model); ``"kinematic"``: the source's memoryless ring.
    ring_params : (k_contact, interference, n_per, inertia), optional
        The elastic ring's :class:`ersfd.elastic_ring.ElasticRingParams`.
    surrogate_file : Path, optional
        A trained surrogate file to use instead of the lookup (``backend`` ``surrogate`` or ``auto``):
        it must be trained for exactly ``params``, ``film`` and ``grid``.

    Raises
    ------
    ValueError
        No surrogate for these settings (``ersfd.surrogate.SurrogateMismatch``, naming the differences
        from the closest shipped file), a ``surrogate_file`` that is missing, unreadable, not a
        surrogate or trained for other settings (naming the file and the differences), or a rejected
        option.
    """
    _check_surrogate_options(surrogate_file, model=model, backend=backend, ring=ring)
    if model == "flsfd":  # the plain SFD has no ring: ``ring`` (default "elastic") applies to the ERSFD
        return ersfd.FLSFD(ersfd.FLSFDParams.from_ersfd(params), grid=grid, film=film, contact=contact)
    if ring == "elastic":
        rp = ersfd.elastic_ring.ElasticRingParams(*ring_params) if ring_params else None
        return ersfd.ring_unit.RingUnit(
            ersfd.elastic_ring.ElasticERSFD(
                params, rp, grid=grid, film=film, journal_force=journal_force, contact=contact
            )
        )

    def full() -> Any:
        return ersfd.ERSFD(params, grid=grid, film=film, journal_force=journal_force, contact=contact)

    if backend == "full":
        return full()
    surrogate = ersfd.surrogate
    if surrogate_file is not None:
        return load_surrogate_file(surrogate_file, params, film, grid).configured(
            journal_force=journal_force, contact=contact
        )
    try:
        trained = surrogate.for_params(params, film=film, grid=grid, retrain=False, shipped_dirs=data_dirs)
    except surrogate.SurrogateMismatch as exc:
        if backend == "auto":
            return _Fallback(full(), f"no surrogate for these settings, the full model is used: {exc}")
        raise
    return trained.configured(journal_force=journal_force, contact=contact)


def _check_surrogate_options(surrogate_file: Path | None, *, model: str, backend: str, ring: str) -> None:
    """Refuse a ``surrogate_file`` or ``backend = "surrogate"`` the settings use no surrogate with
    (:func:`make_damper`; ValueError naming the setting)."""
    if surrogate_file is not None and (model == "flsfd" or ring == "elastic" or backend == "full"):
        what = f"ring = {ring!r}" if ring == "elastic" else f"backend = {backend!r}"
        what = f"model = {model!r}" if model == "flsfd" else what
        raise ValueError(
            f"parameter surrogate_file = {str(surrogate_file)!r}: {what} uses no surrogate; give it with "
            "model = 'ersfd', ring = 'kinematic' and backend 'surrogate' or 'auto', or leave it empty"
        )
    if model != "flsfd" and ring == "elastic" and backend == "surrogate":  # the plain SFD has no ring
        raise ValueError(
            "ring = 'elastic' has no surrogate (it runs its exact compiled model, docs/ersfd.md): set "
            "backend = 'auto' or 'full', or ring = 'kinematic' for the source's ring and its surrogate"
        )


def load_surrogate_file(path: Path, params: Any, film: str, grid: Any) -> Any:
    """The surrogate in ``path``, refused unless trained for exactly ``params``, ``film`` and ``grid``.

    Raises
    ------
    ValueError
        The file is missing or unreadable, is not a surrogate file of ``ersfd`` (a damaged or other
        ``.npz``, another file format), or was trained for other settings (``SurrogateMismatch``,
        naming every differing parameter with both values); the message names the file.
    """
    import zipfile

    if not path.is_file():
        raise ValueError(f"parameter surrogate_file: file not found: {path}")
    try:
        if not zipfile.is_zipfile(path):  # np.load would try it as a pickle and say so
            raise zipfile.BadZipFile("not an .npz archive (not a zip file)")
        return ersfd.surrogate.load(path, params=params, film=film, grid=grid)
    except ersfd.surrogate.SurrogateMismatch as exc:
        raise ValueError(f"parameter surrogate_file: {exc}") from exc
    except (OSError, EOFError, KeyError, TypeError, ValueError, zipfile.BadZipFile) as exc:
        raise ValueError(
            f"parameter surrogate_file: {path} is not a readable surrogate file "
            f"({type(exc).__name__}: {exc}); train one with `gearcosim surrogate train --out FILE`"
        ) from exc


class _Fallback:
    """The full model standing in for a missing surrogate (``backend="auto"``), with the reason."""

    def __init__(self, model: Any, reason: str) -> None:
        self.model, self.reason = model, reason
        self.evaluate = model.evaluate
