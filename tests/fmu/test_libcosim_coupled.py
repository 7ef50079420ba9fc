"""The gear and two dampers coupled by standard FMI 2.0 hosts agree with our iterated master.

Both hosts run the FMUs with their FMI 2.0 input semantics (an input set before ``doStep(t, h)`` is
the value at ``t``; the gear holds it over the step, the damper's outputs follow its inputs) and one
pass per step, no iteration: first-order coupling. Our master iterates each step to convergence with
end-of-step inputs (``inputs_at_step_end``, second order). So the difference of the runs is first
order in the step, measured at 16, 8 and 4 us on the quickstart's operating point (5000 rpm, 500 N m,
h_boss = 0.20 mm; 5.12 ms, about 20 mesh periods), relative to each gear signal's largest magnitude:

- **libcosim** (Open Simulation Platform, via libcosimpy), its fixed-step algorithm: before each step
  every input gets the value its source output had after the previous step, then all units step
  (Jacobi). The damper's output after a step is the force of the journal state at the *start* of that
  step, so the gear holds a force one step older than the communication point: an effective lag of
  1.5 steps. At 8 us the displacements, rotations, dte, lambda_n and the mesh force agree within
  0.22 %, the velocities within 1.44 % (0.36 % at 2 us); order 1.00.
- **a Gauss-Seidel host on fmpy** (below, a standard fixed-step master that uses the declared direct
  feedthrough): step the gear, set its new journal states into the dampers, read their forces without
  a step (feedthrough), set them into the gear at the communication point. Lag 0.5 step: every gear
  signal agrees within 0.5 % at 8 us; order 1.00.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy_driver import FmuDriver

libcosimpy = pytest.importorskip("libcosimpy")

from gear_8dof_slave import OUTPUTS as GEAR_OUTPUTS  # noqa: E402
from gearcosim.builtin.catalog import REPO_ROOT  # noqa: E402
from gearcosim.cosim import FmuUnit, Master  # noqa: E402
from gearcosim.scenario import load_scenario  # noqa: E402
from libcosimpy.CosimEnums import CosimVariableType  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

T_END = 5.12e-3  # s: 640 steps of 8 us
STEPS_US = (16, 8, 4)
SIGNALS = list(GEAR_OUTPUTS)
VELOCITIES = [s for s in SIGNALS if s.startswith(("v", "dtheta"))]


@pytest.fixture(scope="module")
def quickstart():
    """The quickstart scenario's units, parameters (FMI names, SI) and wiring."""
    return load_scenario(REPO_ROOT / "scenarios" / "quickstart.toml", check_units=False)


def _typed_setter(ex: CosimExecution, idx: int, var, value) -> None:
    kind = CosimVariableType(int(var.type))
    if kind == CosimVariableType.REAL:
        assert ex.real_initial_value(idx, var.reference, float(value))
    elif kind == CosimVariableType.INTEGER:
        assert ex.integer_initial_value(idx, var.reference, int(value))
    elif kind == CosimVariableType.BOOLEAN:
        assert ex.boolean_initial_value(idx, var.reference, bool(value))
    else:
        assert ex.string_initial_value(idx, var.reference, str(value))


def _fmu_of(fmus, spec) -> str:
    return str(fmus["Gear8Dof" if spec.builtin == "gear_8dof" else "ErsfdDamper"])


def run_libcosim(fmus, scenario, h_us: int) -> np.ndarray:
    """Gear outputs (n_steps + 1, len(SIGNALS)) of the scenario's system in libcosim, every step."""
    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(step_size=h_us * 1000)
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(obs)
    idx, variables, keep = {}, {}, []
    for name in scenario.order:
        spec = scenario.units[name]
        slave = CosimLocalSlave(fmu_path=_fmu_of(fmus, spec), instance_name=name)
        keep.append(slave)
        idx[name] = ex.add_local_slave(slave)
        assert idx[name] >= 0
        variables[name] = {v.name.decode(): v for v in ex.slave_variables(idx[name])}
        for pname, value in spec.fmi_parameters.items():
            _typed_setter(ex, idx[name], variables[name][pname], value)
    for c in scenario.connections:
        src = variables[c.source_unit][c.source_var]
        dst = variables[c.target_unit][c.target_var]
        assert (
            ex.connect_real_variables(idx[c.source_unit], src.reference, idx[c.target_unit], dst.reference)
            == 0
        )
    gear = next(n for n, s in scenario.units.items() if s.builtin == "gear_8dof")
    refs = [variables[gear][s].reference for s in SIGNALS]
    n = round(T_END / (h_us * 1e-6))
    rows = [[np.nan] * len(SIGNALS)]  # the last-value observer has nothing before the first step
    for _ in range(n):
        assert ex.step(), ex.status()
        rows.append(obs.last_real_values(idx[gear], refs))
    return np.array(rows)


def run_gauss_seidel(unzipped, scenario, h_us: int) -> np.ndarray:
    """A standard fixed-step FMI 2.0 host on fmpy: Gauss-Seidel, one pass per step, no rollback.

    Per step from ``t``: the gear steps with the forces set at ``t``; its outputs at ``t + h`` go into
    the dampers, whose outputs follow at once (declared feedthrough, no step needed to read them); the
    dampers step (nothing to integrate); their forces go into the gear as the values at ``t + h``.
    """
    h = h_us * 1e-6
    units: dict[str, FmuDriver] = {}
    for name in scenario.order:
        spec = scenario.units[name]
        key = "Gear8Dof" if spec.builtin == "gear_8dof" else "ErsfdDamper"
        unit = FmuDriver(unzipped[key], name, logging=False, raise_from=2)  # the tests' one fmpy driver
        unit.enter_init(0.0)
        unit.set(**spec.fmi_parameters)
        unit.fmu.exitInitializationMode()
        units[name] = unit

    def transfer(targets: set[str]) -> None:
        for c in scenario.connections:
            if c.target_unit in targets:
                src, dst = units[c.source_unit], units[c.target_unit]
                dst.fmu.setReal(dst.vr(c.target_var), src.get(c.source_var))

    gear = next(n for n, s in scenario.units.items() if s.builtin == "gear_8dof")
    dampers = set(scenario.order) - {gear}
    g = units[gear]
    try:
        transfer(dampers)
        transfer({gear})
        rows = [g.get(*SIGNALS)]
        for k in range(round(T_END / h)):
            g.fmu.doStep(k * h, h)
            transfer(dampers)
            for d in dampers:
                units[d].fmu.doStep(k * h, h)
            transfer({gear})
            rows.append(g.get(*SIGNALS))
    finally:
        for unit in units.values():
            unit.free(terminate=True)  # library kept loaded (docs/fmus.md)
    return np.array(rows)


def run_master(fmus, scenario, h_us: int) -> np.ndarray:
    """The same system through our master (FMUs via fmpy, block iteration), every step."""
    units = [
        FmuUnit(
            name,
            fmus["Gear8Dof" if scenario.units[name].builtin == "gear_8dof" else "ErsfdDamper"],
            memoryless=scenario.units[name].memoryless,
        )
        for name in scenario.order
    ]
    gear = next(n for n, s in scenario.units.items() if s.builtin == "gear_8dof")
    master = Master(units, scenario.connections, scenario.master, record=[f"{gear}.{s}" for s in SIGNALS])
    try:
        master.initialize(0.0, T_END, {n: s.fmi_parameters for n, s in scenario.units.items()})
        rec = master.run(T_END, h_us * 1e-6)
    finally:
        master.terminate()
    return rec.as_arrays()["values"]


def relative_differences(a: np.ndarray, b: np.ndarray, every: int) -> np.ndarray:
    """Largest |a - b| per signal over the common times after t = 0 (multiples of ``every`` steps),
    relative to the signal's largest |b|."""
    a, b = a[every::every], b[every::every]
    return np.max(np.abs(a - b), axis=0) / np.max(np.abs(b), axis=0)


@pytest.fixture(scope="module")
def master_runs(fmus, quickstart) -> dict[int, np.ndarray]:
    return {h: run_master(fmus, quickstart, h) for h in STEPS_US}


def _orders(diffs: dict[int, np.ndarray]) -> np.ndarray:
    logs = np.log([diffs[h] for h in STEPS_US])
    return np.polyfit(np.log(STEPS_US), logs, 1)[0]


def _table(diffs: dict[int, np.ndarray], names: list[str]) -> str:
    cols = [SIGNALS.index(n) for n in names]
    return ", ".join(
        f"{h} us: {diffs[h][cols].max():.3%} ({names[int(np.argmax(diffs[h][cols]))]})" for h in STEPS_US
    )


@pytest.mark.slow
def test_libcosim_coupled_run_differs_from_our_master_at_first_order(fmus, quickstart, master_runs):
    diffs = {
        h: relative_differences(run_libcosim(fmus, quickstart, h), master_runs[h], 16 // h) for h in STEPS_US
    }
    others = [s for s in SIGNALS if s not in VELOCITIES]
    print(
        f"\nlibcosim vs our master: displacements, rotations, mesh {_table(diffs, others)}; "
        f"velocities {_table(diffs, VELOCITIES)}; orders {np.round(_orders(diffs), 2)}"
    )
    assert max(diffs[8][SIGNALS.index(s)] for s in others) < 5e-3, _table(diffs, others)
    assert max(diffs[8][SIGNALS.index(s)] for s in VELOCITIES) < 1.6e-2, _table(diffs, VELOCITIES)
    assert np.all((_orders(diffs) > 0.9) & (_orders(diffs) < 1.1)), _orders(diffs)


@pytest.mark.slow
def test_gauss_seidel_host_agrees_with_our_master_within_half_a_percent(unzipped, quickstart, master_runs):
    diffs = {
        h: relative_differences(run_gauss_seidel(unzipped, quickstart, h), master_runs[h], 16 // h)
        for h in STEPS_US
    }
    orders = np.round(_orders(diffs), 2)
    print(f"\nfmpy Gauss-Seidel host vs our master: {_table(diffs, SIGNALS)}; orders {orders}")
    assert diffs[8].max() < 5e-3, _table(diffs, SIGNALS)
    assert np.all((_orders(diffs) > 0.9) & (_orders(diffs) < 1.1)), _orders(diffs)
