"""FMI 2.0 co-simulation slave of the 8-DOF spiral bevel gear pair, over ``gearpair``.

The same class runs inside ``Gear8Dof.fmu`` (pythonfmu) and in-process (``Gear8Dof(instance_name="g")``,
then ``enter_initialization_mode()``, ``exit_initialization_mode()``, ``do_step(t, h)``) with identical
results.

Variables (SI; names are the contract of docs/contracts.md):

- inputs ``Fpx, Fpy, Fgx, Fgy`` (N): damper forces on the pinion and gear journals, body frames;
- outputs: the 16 state entries ``x_p ... dtheta_g`` (m, rad, m/s, rad/s) of the bodies (their
  centres), ``dte`` (m), ``mesh_force`` (N), ``lambda_n`` (m), and the motion of the journals the
  dampers sit on, ``xj_p, yj_p, vxj_p, vyj_p, xj_g, yj_g, vxj_g, vyj_g`` (m, m/s): with
  ``support = "series"`` the journal DOFs (the bearings' outer races), with ``"parallel"`` the body
  centres (equal to ``x_p`` ...); they depend on the state only (no direct feedthrough);
- parameters: every field of :class:`gearpair.GearParams` (the Fourier tuples ``kh_cos`` ... as one
  Real per harmonic, ``kh_cos_1`` ... ``kh_cos_8``), ``n_substeps`` (RK4 sub-steps per communication
  step), ``inputs_at_step_end`` (Boolean, input timing, below). ``speed_rpm``, ``T_p`` and
  ``n_substeps`` are ``tunable`` (a speed sweep may continue from the current state), the others
  ``fixed``.

Input timing (docs/fmus.md, "Semantics"):

- ``inputs_at_step_end = false`` (default; FMI 2.0): the inputs set before ``doStep(t, h)`` are the
  values at the communication point ``t`` and hold over ``[t, t + h]``. A host that gives a force ``F``
  before one short step of ``h`` sees the pinion gain ``F h / m_p`` of velocity.
- ``inputs_at_step_end = true`` (a parameter the gearcosim master sets, for its second-order block
  iteration, docs/design.md section 6): the inputs are the values at ``t + h``; the force is linear
  over the step between the previous step's inputs (internal state ``F_prev``, part of the FMU state)
  and the new ones, and every RK4 stage sees the force at its own time. After an accepted step
  ``F_prev`` is the new input.

At ``exitInitializationMode`` the state is the static equilibrium of ``gearpair`` under the start
inputs and ``F_prev`` is the start input.

Decisions where the design is silent (also in docs/fmus.md):

- Statuses and the FMI state machine: :mod:`gcs_fmi_slave` (a refused ``doStep`` is ``fmi2Discard``;
  any other refused call, a crafted FMU state too, raises ``FmiRefusal``: ``fmi2Error``, no effect).
  A non-finite input, or a step that would leave the state non-finite, logs a message naming the
  variable and value and returns ``fmi2Discard`` with the state unchanged (the master may retry with a
  smaller step); out-of-range parameters are logged (``logStatusError``) at ``exitInitializationMode``
  with the parameter, value and allowed range, and every later step is refused with the same message
  (tunable ones: from the step that sees them).
- A sub-step ``h / n_substeps`` longer than ``GearPair.recommended_step()`` (1/128 of the mesh period,
  1/20 of the fastest mode's period) logs one warning per model (the step still runs). A sub-step
  beyond the RK4 stability limit of the fastest linearised mode (``2.5 / omega_max``; RK4's limit on
  the imaginary axis is 2.83) would diverge: that step is refused (``fmi2Discard``) with the
  ``n_substeps`` needed.
- The excitations use the absolute time, ``cos(w_m t)``: changing ``speed_rpm`` between steps keeps the
  state and changes the phase rate from then on.
- FMU state: a copy of every variable and internal array (``y``, ``F_prev``) (:mod:`gcs_fmu_state`: no
  pickle); pythonfmu's default would save registered variables only, by reference.
"""

from __future__ import annotations

import math
import operator
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any, ClassVar

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

try:  # bundled next to this module in the FMU's resources/
    import gcs_fmu_env
except ModuleNotFoundError as exc:  # the source tree: fmus/common (see gcs_fmi_slave's docstring)
    if exc.name != "gcs_fmu_env":
        raise
    sys.path.append(str(Path(__file__).resolve().parents[1] / "common"))
    import gcs_fmu_env

# Before numpy and the physics package: a host Python without them is told what to install
# (ImportError -> fmi2Instantiate fails with that message), and the kernels compile into the per-user
# cache.
gcs_fmu_env.prepare_host(__file__, "Gear8Dof", ("gearpair",))

import gcs_fmi_slave  # noqa: E402
import gearpair.modal  # noqa: E402, F401  (eager: a later lazy import would look in a deleted extraction)
import numpy as np  # noqa: E402
from gearpair.layout import JOURNAL_NAMES, STATE_NAMES  # noqa: E402
from gearpair.mesh import mesh_state  # noqa: E402
from gearpair.pair import GearPair  # noqa: E402
from gearpair.params import MAX_HARMONICS, GearParams  # noqa: E402

#: Inputs: name -> description (SI).
INPUTS: dict[str, str] = {
    "Fpx": "damper force on the pinion journal, x_p [N]",
    "Fpy": "damper force on the pinion journal, y_p [N]",
    "Fgx": "damper force on the gear journal, x_g [N]",
    "Fgy": "damper force on the gear journal, y_g [N]",
}

_STATE_DESC = {
    "x": "displacement along x_{b} [m]",
    "y": "displacement along y_{b} [m]",
    "z": "displacement along z_{b} (axial) [m]",
    "theta": "vibratory rotation about z_{b} [rad]",
    "vx": "velocity along x_{b} [m/s]",
    "vy": "velocity along y_{b} [m/s]",
    "vz": "velocity along z_{b} [m/s]",
    "dtheta": "vibratory angular velocity about z_{b} [rad/s]",
}
#: Outputs: name -> description (SI).
OUTPUTS: dict[str, str] = {
    **{
        n: ("pinion " if n.endswith("_p") else "gear ") + _STATE_DESC[n[:-2]].format(b=n[-1])
        for n in STATE_NAMES
    },
    "dte": "dynamic transmission error along the line of action [m]",
    "mesh_force": "normal mesh force F_n [N]",
    "lambda_n": "relative mesh displacement DTE - e_n(t) [m]",
    **{
        name: f"{'pinion' if body == 'p' else 'gear'} damper journal (series: bearing outer race; parallel: "
        f"body centre) {what} {axis}_{body}, the damper's input {inp} [{unit}]"
        for body, names in JOURNAL_NAMES.items()
        for name, what, axis, inp, unit in zip(
            names,
            ("displacement along", "displacement along", "velocity along", "velocity along"),
            ("x", "y", "x", "y"),
            ("x", "y", "vx", "vy"),
            ("m", "m", "m/s", "m/s"),
            strict=True,
        )
    },
}

#: ModelStructure ``dependencies``: every output is a function of the state, none of the inputs
#: directly (the force acts through the integration over the step).
OUTPUT_DEPENDENCIES: dict[str, tuple[str, ...]] = {name: () for name in OUTPUTS}

#: Units of the GearParams fields (descriptions are "<field> [<unit>]").
_UNITS = {
    "z_p": "1",
    "z_g": "1",
    "m_p": "kg",
    "m_g": "kg",
    "I_p": "kg m^2",
    "I_g": "kg m^2",
    "e_p": "m",
    "e_g": "m",
    "k_m": "N/m",
    "kh_cos": "1",
    "kh_sin": "1",
    "xi_h": "N s/m",
    "k_px": "N/m",
    "k_py": "N/m",
    "k_pz": "N/m",
    "k_gx": "N/m",
    "k_gy": "N/m",
    "k_gz": "N/m",
    "zeta_support": "1",
    "ste_cos": "m",
    "ste_sin": "m",
    "b_c": "m",
    "alpha_n_deg": "deg",
    "beta_m_deg": "deg",
    "shaft_angle_deg": "deg",
    "module": "m",
    "face_width": "m",
    "side": "drive | coast",
    "T_p": "N m",
    "speed_rpm": "rpm",
    "gravity": "m/s^2",
    "support": "parallel | series",
    "m_jp": "kg",
    "m_jg": "kg",
    "k_cp": "N/m",
    "k_cg": "N/m",
    "static_offset": "true | false",
}
_WHAT = {
    "z_p": "pinion teeth",
    "z_g": "gear teeth",
    "m_p": "pinion mass",
    "m_g": "gear mass",
    "I_p": "pinion polar inertia",
    "I_g": "gear polar inertia",
    "e_p": "pinion mass eccentricity",
    "e_g": "gear mass eccentricity",
    "k_m": "mean mesh stiffness",
    "kh_cos": "relative mesh stiffness Fourier cos coefficient, harmonic",
    "kh_sin": "relative mesh stiffness Fourier sin coefficient, harmonic",
    "xi_h": "mesh damping",
    "k_px": "pinion support stiffness x",
    "k_py": "pinion support stiffness y",
    "k_pz": "pinion support stiffness z",
    "k_gx": "gear support stiffness x",
    "k_gy": "gear support stiffness y",
    "k_gz": "gear support stiffness z",
    "zeta_support": "support damping ratio per direction",
    "ste_cos": "static transmission error cos coefficient, harmonic",
    "ste_sin": "static transmission error sin coefficient, harmonic",
    "b_c": "half backlash",
    "alpha_n_deg": "normal pressure angle",
    "beta_m_deg": "mean spiral angle",
    "shaft_angle_deg": "shaft angle",
    "module": "outer transverse module",
    "face_width": "face width",
    "side": "flank in contact",
    "T_p": "input torque on the pinion about +z_p",
    "speed_rpm": "pinion speed",
    "gravity": "gravitational acceleration",
    "support": "support topology: the damper on the body centre (parallel) or on the bearing's outer race",
    "m_jp": "pinion journal (bearing outer race) mass, series support",
    "m_jg": "gear journal (bearing outer race) mass, series support",
    "k_cp": "pinion centring spring stiffness, series support",
    "k_cg": "gear centring spring stiffness, series support",
    "static_offset": "series support: centring springs offset against the static journal load",
}
#: FMI names of GearParams fields whose own name is taken by an output (``z_p``, ``z_g`` are the axial
#: displacements of the contract; the teeth numbers become ``n_teeth_p``, ``n_teeth_g``).
FMI_NAMES = {"z_p": "n_teeth_p", "z_g": "n_teeth_g"}
#: Parameters a master may change between communication steps.
TUNABLE = ("speed_rpm", "T_p", "n_substeps")
STEP_END_DESCRIPTION = (
    "input timing: false (FMI 2.0) = the inputs set before doStep(t, h) are the values at t, held over "
    "the step; true = they are the values at t + h and the force is linear over the step from the "
    "previous step's inputs (set by the gearcosim master for its second-order block iteration) "
    "[true | false]"
)
_DEFAULTS = GearParams()
_TUPLE_FIELDS = tuple(f.name for f in fields(GearParams) if isinstance(getattr(_DEFAULTS, f.name), tuple))


def harmonic_names(field: str) -> list[str]:
    """FMI names of the per-harmonic Reals of a Fourier tuple field: ``kh_cos_1`` ... ``kh_cos_8``."""
    return [f"{field}_{j + 1}" for j in range(MAX_HARMONICS)]


class Gear8Dof(gcs_fmi_slave.SlavePlumbing, Fmi2Slave):
    """Spiral bevel gear pair slave (FMI 2.0 co-simulation, pythonfmu); see the module docstring."""

    author = "gearcosim"
    description = (
        "8-DOF spiral bevel gear pair (RK4 sub-steps), SI units; inputs at the communication point "
        "(FMI 2.0) unless inputs_at_step_end; a Python FMU (pythonfmu 0.7): needs Python >= 3.11 with "
        "the packages of resources/requirements.txt"
    )
    #: FMU version (modelDescription ``version``; part of a saved state's identity).
    version = "2.0"
    #: A run that works on its own (``fmpy simulate``): 2e-5 s steps of 8 RK4 sub-steps (2.5 us, under
    #: the recommended 3.3 us at the default 3000 rpm), 1000 steps.
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.02, step_size=2e-5)

    #: Internal (unregistered) attributes saved in the FMU state besides the variables.
    _STATE_ATTRS: ClassVar[tuple[str, ...]] = ("_y", "_F_prev", "_init_error")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._pair: GearPair | None = None
        self._pair_key: tuple | None = None
        self._pair_tunable: tuple | None = None
        self._h_recommended: float | None = None
        self._substep_warned = False
        self._init_error: str | None = None
        self._start_time = 0.0
        for name, desc in INPUTS.items():
            self._register_input(name, desc)
        for f in fields(GearParams):
            self._register_param(f.name, getattr(_DEFAULTS, f.name))
        self._model_param_names = tuple(
            v.name for v in self.vars.values() if v.causality == Fmi2Causality.parameter
        )
        # one C call for the key (a master restores the state, and so checks the key, every iteration)
        self._param_getter = operator.attrgetter(*self._model_param_names, "_model_param_names")
        self._register_parameter(
            "n_substeps", 8, Fmi2Variability.tunable, "RK4 sub-steps per communication step, >= 1 [1]"
        )
        self._register_parameter("inputs_at_step_end", False, Fmi2Variability.fixed, STEP_END_DESCRIPTION)
        self._F_prev = np.zeros(4)
        self._y = self._equilibrium(self._make_pair(), self._F_prev)
        self._set_outputs(0.0)
        for name, desc in OUTPUTS.items():
            self._register_output(name, desc)
        self._index_reals()

    def _register_param(self, field: str, default: Any) -> None:
        variability = Fmi2Variability.tunable if field in TUNABLE else Fmi2Variability.fixed
        what, unit = _WHAT.get(field, field), _UNITS.get(field, "see gearpair.GearParams")
        desc = f"{what} [{unit}]"
        name = FMI_NAMES.get(field, field)
        if isinstance(default, tuple):
            values = list(default) + [0.0] * (MAX_HARMONICS - len(default))
            for j, (hname, value) in enumerate(zip(harmonic_names(field), values, strict=True)):
                self._register_parameter(hname, float(value), variability, f"{what} {j + 1} [{unit}]")
        else:  # a String, Integer or Real after the value's type
            self._register_parameter(name, default, variability, desc)

    # ------------------------------------------------------------------ parameters and model
    def _gear_params(self) -> GearParams:
        """Validated GearParams from the parameter variables (ValueError names the bad one)."""
        values: dict[str, Any] = {}
        for f in fields(GearParams):
            if f.name in _TUPLE_FIELDS:
                coeffs = [float(getattr(self, h)) for h in harmonic_names(f.name)]
                while coeffs and coeffs[-1] == 0.0:
                    coeffs.pop()
                values[f.name] = tuple(coeffs)
            else:
                values[f.name] = getattr(self, FMI_NAMES.get(f.name, f.name))
        try:
            return GearParams(**values)
        except (TypeError, ValueError) as exc:
            message = str(exc)
            for field, fmi_name in FMI_NAMES.items():  # name the FMI variable the user set
                message = message.replace(f"GearParams.{field} ", f"{fmi_name} (GearParams.{field}) ")
            raise ValueError(f"{self.instance_name}: parameter rejected: {message}") from exc

    def _param_key(self) -> tuple:
        """The values of every model parameter (n_substeps excluded: it is not part of the model)."""
        return self._param_getter(self)[:-1]

    def _make_pair(self) -> GearPair:
        pair = GearPair(self._gear_params())
        self._pair, self._pair_key = pair, self._param_key()
        self._pair_tunable = (self.speed_rpm, self.T_p)
        self._h_recommended = None  # computed at the first step (modal analysis)
        return pair

    def _check_substep_size(self, h: float, pair: GearPair) -> gcs_fmi_slave.Problem | None:
        """Refuse a sub-step beyond RK4's stability limit (``GearPair.substep_refusal``, shared with the
        native engine); warn once per model when it exceeds ``GearPair.recommended_step``."""
        if self._h_recommended is None:
            self._h_recommended = pair.rk4_step_limits()[1]
            self._substep_warned = False
        refusal = pair.substep_refusal(h, self.n_substeps)
        if refusal is not None:
            return Fmi2Status.discard, refusal
        advice = None if self._substep_warned else pair.substep_advice(h, self.n_substeps)
        if advice is not None:
            self._substep_warned = True
            self.log(f"{self.instance_name}: {advice}", Fmi2Status.warning)
        return None

    def kernel(self) -> GearPair:
        """The physics kernel (``gearpair.GearPair``) for the current parameters, for hosts that run
        the same model outside FMI (the native engine)."""
        return self._current_pair()

    def _current_pair(self) -> GearPair:
        """The model for the current parameters. Per step only the tunable ones are compared (fixed
        parameters cannot change after initialisation, FMI 2.0); a restored state is checked fully."""
        if self._pair is None or self._pair_tunable != (self.speed_rpm, self.T_p):
            return self._make_pair()
        return self._pair

    @staticmethod
    def _equilibrium(pair: GearPair, F: np.ndarray) -> np.ndarray:
        return np.array(pair.static_equilibrium(F), dtype=float)

    def _inputs(self) -> np.ndarray:
        return np.array([self.Fpx, self.Fpy, self.Fgx, self.Fgy], dtype=float)

    def _set_outputs(self, t: float, values: list[float] | None = None) -> None:
        """State and mesh outputs at time t (``values``: ``self._y.tolist()`` if already made)."""
        d = self.__dict__
        values = self._y.tolist() if values is None else values
        d.update(zip(STATE_NAMES, values[:16], strict=True))
        for body, names in JOURNAL_NAMES.items():
            d.update(zip(names, [values[i] for i in self._pair.journal_index[body]], strict=True))
        dte, lam, _, _, fn = mesh_state(float(t), self._y, self._pair.packed)
        d["dte"], d["lambda_n"], d["mesh_force"] = float(dte), float(lam), float(fn)

    # ------------------------------------------------------------------ FMI life cycle
    def _on_setup_experiment(
        self, start_time: float, stop_time: float | None, tolerance: float | None
    ) -> None:
        self._start_time = start_time

    def _on_enter_initialization(self) -> None:
        """Outputs in initialisation mode from the parameters set before it: the static equilibrium
        under the current inputs, so a host that reads the outputs there (the gearcosim master feeds them
        to the dampers) sees this model's start (with ``support = "series"`` a damper's ring force
        depends on where its journal starts). Bad parameters leave the build-time outputs; they are
        reported at ``exitInitializationMode``."""
        F = self._inputs()
        try:
            if not all(math.isfinite(v) for v in F):
                return
            pair = self._make_pair()
        except ValueError:
            return
        self._y = self._equilibrium(pair, F)
        self._set_outputs(self._start_time)

    def _on_exit_initialization(self) -> None:
        """Static equilibrium of the pair under the start inputs; F_prev = start inputs.

        Never raises (see the module docstring): a rejected parameter or input is logged as an error,
        the state stays at the build-time equilibrium and every later ``do_step`` refuses.
        """
        problem = self._initial_state()
        self._init_error = None if problem is None else f"initialisation failed: {problem[1]}"
        if problem is not None:
            self._pair = None
            self._log_problem("initialisation", problem[1], Fmi2Status.error)

    def _initial_state(self) -> gcs_fmi_slave.Problem | None:
        F = self._inputs()
        bad = [f"{n} = {float(v)!r}" for n, v in zip(INPUTS, F, strict=True) if not math.isfinite(v)]
        if bad:
            return Fmi2Status.error, f"start inputs not finite: {', '.join(bad)}"
        try:
            self._check_substeps()
            pair = self._make_pair()
        except ValueError as exc:
            self._pair = None
            return self._rejected(exc)
        self._y = self._equilibrium(pair, F)
        self._F_prev = F
        self._set_outputs(self._start_time)
        return None

    def _check_substeps(self) -> None:
        n = self.n_substeps
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"{self.instance_name}: parameter n_substeps = {n!r} must be an integer >= 1")

    def _step(self, t: float, h: float) -> gcs_fmi_slave.Problem | None:
        """n_substeps RK4 sub-steps over the step (``t``, ``h`` checked by the plumbing); the force is
        the inputs held over the step, or linear from F_prev to the inputs (``inputs_at_step_end``)."""
        if self._init_error is not None:  # no valid initial state: the instance cannot step
            return Fmi2Status.error, self._init_error
        if not math.isfinite(self.Fpx + self.Fpy + self.Fgx + self.Fgy):  # finite sum: all finite
            bad = [
                f"input {n} = {float(getattr(self, n))!r}"
                for n in INPUTS
                if not math.isfinite(getattr(self, n))
            ]
            if bad:  # (a sum of finite values can overflow: then the state check below decides)
                return Fmi2Status.error, f"{', '.join(bad)} is not finite"
        F1 = self._inputs()
        try:
            self._check_substeps()
            pair = self._current_pair()
        except ValueError as exc:
            self._pair = None
            return self._rejected(exc)
        problem = self._check_substep_size(h, pair)
        if problem is not None:
            return problem
        F0 = self._F_prev if self.inputs_at_step_end else F1
        y1 = pair.step_interpolated(t, self._y, h, int(self.n_substeps), F0, F1)
        values = y1.tolist()
        if not math.isfinite(sum(values)):
            return Fmi2Status.discard, "the state became non-finite; a smaller step may help"
        self._y = y1
        self._F_prev = F1
        self._set_outputs(t + h, values)
        return None

    # ------------------------------------------------------------------ FMU state
    def _state_restored(self) -> None:
        """After a restored FMU state: drop a model built for other parameters (rebuilt at the next step)."""
        if self._pair is not None and self._pair_key != self._param_key():
            self._pair = None
