"""A third-party FMI 2.0 master, libcosim (libcosimpy), runs the standalone damper FMU: alone, two instances,
and coupled to the gear FMU in libcosim's own fixed-step master, where it gives what the Python damper
FMU gives."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from fmpy_driver import SOURCE_RING
from sa_helpers import INPUTS, OUTPUTS, close, reference

libcosimpy = pytest.importorskip("libcosimpy")

from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimManipulator import CosimManipulator  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402


class Cosim:
    """A libcosim execution with an override manipulator and a last-value observer."""

    def __init__(self, step_ns: int) -> None:
        log_output_level(CosimLogLevel.WARNING)
        self.ex = CosimExecution.from_step_size(step_size=step_ns)
        self.man, self.obs = CosimManipulator.create_override(), CosimObserver.create_last_value()
        assert self.ex.add_manipulator(self.man) and self.ex.add_observer(self.obs)
        self.vr: dict[int, dict[str, int]] = {}
        self._keep: list = []

    def add(self, fmu, name: str) -> int:
        slave = CosimLocalSlave(fmu_path=str(fmu), instance_name=name)
        self._keep.append(slave)
        idx = self.ex.add_local_slave(slave)
        assert idx >= 0, f"libcosim could not load {fmu}"
        self.vr[idx] = {v.name.decode(): v.reference for v in self.ex.slave_variables(idx)}
        for n, text in SOURCE_RING.items() if "ring" in self.vr[idx] else ():  # a damper: the source's
            assert self.ex.string_initial_value(
                idx, self.vr[idx][n], text
            )  # memoryless ring, as the reference
        return idx

    def get(self, idx: int, *names: str) -> list[float]:
        return self.obs.last_real_values(idx, [self.vr[idx][n] for n in names])


def test_libcosim_runs_two_standalone_dampers(sa_fmus):
    sim = Cosim(step_ns=100_000)
    p, g = sim.add(sa_fmus["ErsfdDamperStandalone"], "p"), sim.add(sa_fmus["ErsfdDamperStandalone"], "g")
    assert sim.ex.real_initial_value(g, sim.vr[g]["h_boss"], 0.15e-3)
    orbit = [
        (4e-5 * math.cos(0.7 * k), 3e-5 * math.sin(0.7 * k), -0.03, 0.02 * math.cos(k)) for k in range(6)
    ]
    for k, st in enumerate(orbit):
        other = orbit[(k + 3) % len(orbit)]
        for idx, s in ((p, st), (g, other)):
            assert sim.man.slave_real_values(idx, [sim.vr[idx][n] for n in INPUTS], list(s))
        assert sim.ex.step(), sim.ex.status()
        assert close(sim.get(p, *OUTPUTS), reference(st))
        assert close(sim.get(g, *OUTPUTS), reference(other, h_boss=0.15e-3))


def _coupled(gear_fmu, damper_fmu) -> list[float]:
    sim = Cosim(step_ns=10_000)  # 1e-5 s, libcosim's own fixed-step master
    gear = sim.add(gear_fmu, "gear")
    dampers = {"p": sim.add(damper_fmu, "damper_p"), "g": sim.add(damper_fmu, "damper_g")}
    for body, d in dampers.items():
        for v in INPUTS:
            sim.ex.connect_real_variables(gear, sim.vr[gear][f"{v}_{body}"], d, sim.vr[d][v])
        for comp in ("x", "y"):
            sim.ex.connect_real_variables(d, sim.vr[d][f"F{comp}"], gear, sim.vr[gear][f"F{body}{comp}"])
    assert sim.ex.simulate_until(target_time=2_000_000), sim.ex.status()  # 2 ms
    return sim.get(gear, "x_p", "y_p", "x_g", "y_g", "mesh_force", "Fpx", "Fpy", "Fgx", "Fgy")


def test_libcosim_couples_the_gear_to_standalone_dampers_as_to_the_python_ones(sa_fmus):
    from gearcosim.builtin import build_fmu

    gear = build_fmu("Gear8Dof", Path(sa_fmus["ErsfdDamper"]).parent)
    with_c = _coupled(gear, sa_fmus["ErsfdDamperStandalone"])
    with_py = _coupled(gear, sa_fmus["ErsfdDamper"])
    assert abs(with_c[5]) + abs(with_c[6]) > 0  # the damper force reached the gear
    for a, b, scale in zip(with_c, with_py, [1e-4] * 4 + [max(map(abs, with_py[4:]))] * 5, strict=True):
        assert abs(a - b) <= 1e-9 * max(abs(b), scale), (with_c, with_py)
