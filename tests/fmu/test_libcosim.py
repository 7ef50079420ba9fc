"""A third-party FMI 2.0 master: libcosimpy (libcosim, from PyPI) loads and drives our FMUs.

libcosimpy runs in this Python process, so the FMUs reuse its interpreter (no libpython preload needed;
a C host needs it, see test_c_host.py and docs/fmus.md). Steps of 1e-4 s as integer nanoseconds.
"""

from __future__ import annotations

import math

import pytest

libcosimpy = pytest.importorskip("libcosimpy")

from ersfd_damper_slave import OUTPUTS  # noqa: E402
from fmu_helpers import start  # noqa: E402
from gear_8dof_slave import Gear8Dof  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimManipulator import CosimManipulator  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402
from source_damper import source_damper  # noqa: E402

STEP_NS = 100_000  # 1e-4 s
ORBIT = [
    (4e-5 * math.cos(0.7 * k), 3e-5 * math.sin(0.7 * k), -0.03 * math.sin(0.7 * k), 0.02 * math.cos(0.7 * k))
    for k in range(6)
]


class Cosim:
    """A libcosim execution with an override manipulator and a last-value observer."""

    def __init__(self, step_ns: int = STEP_NS) -> None:
        log_output_level(CosimLogLevel.WARNING)
        self.ex = CosimExecution.from_step_size(step_size=step_ns)
        self.man = CosimManipulator.create_override()
        self.obs = CosimObserver.create_last_value()
        assert self.ex.add_manipulator(self.man) and self.ex.add_observer(self.obs)
        self.vr: dict[int, dict[str, int]] = {}
        self._keep = []

    def add(self, fmu, name: str) -> int:
        slave = CosimLocalSlave(fmu_path=str(fmu), instance_name=name)
        self._keep.append(slave)
        idx = self.ex.add_local_slave(slave)
        assert idx >= 0, f"libcosim could not load {fmu}"
        self.vr[idx] = {v.name.decode(): v.reference for v in self.ex.slave_variables(idx)}
        return idx

    def set_inputs(self, idx: int, **values: float) -> None:
        names = list(values)
        assert self.man.slave_real_values(idx, [self.vr[idx][n] for n in names], [values[n] for n in names])

    def get(self, idx: int, *names: str) -> list[float]:
        return self.obs.last_real_values(idx, [self.vr[idx][n] for n in names])


def test_libcosim_damper_forces_equal_the_inprocess_slave(fmus):
    sim = Cosim()
    pinion = sim.add(fmus["ErsfdDamper"], "pinion_damper")
    gear_j = sim.add(fmus["ErsfdDamper"], "gear_damper")
    assert sim.ex.real_initial_value(gear_j, sim.vr[gear_j]["h_boss"], 0.25e-3)
    for idx in (pinion, gear_j):  # the shipped surrogate when there is one, else the full model
        for name, text in {"ring": "kinematic", "film": "pi", "backend": "auto"}.items():
            assert sim.ex.string_initial_value(idx, sim.vr[idx][name], text)
    refs = {}
    for idx, h_boss in ((pinion, 0.20e-3), (gear_j, 0.25e-3)):
        ref = source_damper(f"ref{idx}")
        ref.h_boss, ref.backend = h_boss, "auto"
        start(ref)
        refs[idx] = ref
    for k, state in enumerate(ORBIT):
        other = ORBIT[(k + 3) % len(ORBIT)]
        sim.set_inputs(pinion, **dict(zip(("x", "y", "vx", "vy"), state, strict=True)))
        sim.set_inputs(gear_j, **dict(zip(("x", "y", "vx", "vy"), other, strict=True)))
        assert sim.ex.step(), sim.ex.status()
        for idx, st in ((pinion, state), (gear_j, other)):
            ref = refs[idx]
            ref.x, ref.y, ref.vx, ref.vy = st
            assert ref.do_step(0.0, 1e-4)
            got = sim.get(idx, *OUTPUTS)
            assert got == [getattr(ref, n) for n in OUTPUTS]
            assert got[0] != 0.0 or got[1] != 0.0
    # the two instances are independent (different states and bosses, different forces)
    assert sim.get(pinion, "Fx") != sim.get(gear_j, "Fx")


def test_libcosim_gear_steps_and_matches_the_inprocess_slave(fmus):
    sim = Cosim(step_ns=20_000)  # 2e-5 s
    gear = sim.add(fmus["Gear8Dof"], "gear")
    ref = Gear8Dof(instance_name="ref")
    start(ref)
    names = ["x_p", "y_p", "theta_p", "dtheta_g", "dte", "mesh_force"]
    t = 0.0
    for k in range(10):
        forces = {"Fpx": 20.0 * k, "Fpy": -5.0, "Fgx": 0.0, "Fgy": 3.0 * k}
        sim.set_inputs(gear, **forces)
        assert sim.ex.step(), sim.ex.status()
        ref.Fpx, ref.Fpy, ref.Fgx, ref.Fgy = forces.values()
        assert ref.do_step(t, 2e-5)
        t += 2e-5
        assert sim.get(gear, *names) == pytest.approx([getattr(ref, n) for n in names], rel=1e-12, abs=0)


def test_libcosim_runs_the_coupled_gear_and_dampers(fmus):
    """Gear and two dampers wired in libcosim's own (fixed-step Jacobi) master: a third-party coupled run."""
    sim = Cosim(step_ns=10_000)  # 1e-5 s
    gear = sim.add(fmus["Gear8Dof"], "gear")
    dampers = {"p": sim.add(fmus["ErsfdDamper"], "damper_p"), "g": sim.add(fmus["ErsfdDamper"], "damper_g")}
    for d in dampers.values():
        assert sim.ex.string_initial_value(d, sim.vr[d]["backend"], "auto")
    for body, d in dampers.items():
        for src, dst in (("x", "x"), ("y", "y"), ("vx", "vx"), ("vy", "vy")):
            sim.ex.connect_real_variables(gear, sim.vr[gear][f"{src}_{body}"], d, sim.vr[d][dst])
        for comp in ("x", "y"):
            sim.ex.connect_real_variables(d, sim.vr[d][f"F{comp}"], gear, sim.vr[gear][f"F{body}{comp}"])
    assert sim.ex.simulate_until(target_time=2_000_000), sim.ex.status()  # 2 ms
    out = sim.get(gear, "x_p", "y_p", "x_g", "y_g", "mesh_force", "Fpx", "Fgy")
    assert all(math.isfinite(v) for v in out)
    assert max(abs(v) for v in out[:4]) < 0.2e-3  # journals stay inside the clearance
    # the damper force reached the gear's input (connections work) and is a real film force
    Fp = sim.get(gear, "Fpx", "Fpy")
    assert Fp != [0.0, 0.0] and all(math.isfinite(v) for v in Fp)
