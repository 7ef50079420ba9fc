"""FMU state: deep copies (several restores from one saved state agree), serialisation round trips.

Platform fact (docs/design.md section 2): pythonfmu's default ``_get_fmu_state`` saves the registered
variables
only, by reference; the gear's internal state (``_y``, ``F_prev``) would not be rolled back.
"""

from __future__ import annotations

import numpy as np
from fmu_helpers import start
from gear_8dof_slave import Gear8Dof
from pythonfmu import Fmi2Slave
from source_damper import source_damper

H = 2e-5  # s, communication step (a fraction of the 3000 rpm mesh period, 0.43 ms)
GEAR_OUT = ["x_p", "y_p", "theta_p", "x_g", "dtheta_g", "dte", "mesh_force", "lambda_n"]


def _run_gear(g, k0: int, n: int, forces) -> list[list[float]]:
    """Steps k0 .. k0 + n - 1 in-process (step k starts at t = k H, force forces(k)); outputs after each."""
    out = []
    t = k0 * H
    for k in range(k0, k0 + n):
        g.Fpx, g.Fpy, g.Fgx, g.Fgy = forces(k)
        assert g.do_step(t, H)
        t += H
        out.append([getattr(g, n_) for n_ in GEAR_OUT])
    return out


def _forces(k):
    return (50.0 * np.sin(0.3 * k), -20.0 * k, 10.0, 5.0 * np.cos(0.2 * k))


def test_fact_default_pythonfmu_state_misses_internal_arrays():
    g = Gear8Dof(instance_name="g")
    start(g)
    default = Fmi2Slave._get_fmu_state(g)  # registered variables only
    assert "_y" not in default and "_F_prev" not in default
    y_saved = g._y.copy()
    _run_gear(g, 0, 5, _forces)
    Fmi2Slave._set_fmu_state(g, default)
    assert not np.array_equal(g._y, y_saved)  # the internal state was not rolled back


def test_inprocess_gear_restores_identically_several_times():
    g = Gear8Dof(instance_name="g")
    start(g)
    _run_gear(g, 0, 3, _forces)
    saved = g._get_fmu_state()
    runs = []
    for _ in range(3):
        g._set_fmu_state(saved)
        runs.append(_run_gear(g, 3, 6, _forces))
    assert runs[0] == runs[1] == runs[2]
    # a restored state also restores F_prev (the interpolation start): a fresh instance driven the same
    # way from the start agrees bit for bit
    fresh = Gear8Dof(instance_name="h")
    start(fresh)
    _run_gear(fresh, 0, 3, _forces)
    assert _run_gear(fresh, 3, 6, _forces) == runs[0]


def test_inprocess_gear_serialisation_round_trip():
    g = Gear8Dof(instance_name="g")
    start(g)
    _run_gear(g, 0, 4, _forces)
    blob = Gear8Dof._fmu_state_to_bytes(g._get_fmu_state())
    expected = _run_gear(g, 4, 5, _forces)
    other = Gear8Dof(instance_name="other")
    other._set_fmu_state(Gear8Dof._fmu_state_from_bytes(blob))
    assert _run_gear(other, 4, 5, _forces) == expected


def test_inprocess_damper_state_restores_parameters_and_outputs():
    d = source_damper("p")
    d.backend = "full"
    start(d)
    d.x, d.y, d.vx, d.vy = 4e-5, -1e-5, 0.02, 0.01
    assert d.do_step(0.0, H)
    saved = d._get_fmu_state()
    F = (d.Fx, d.Fy)
    d.x = 9e-5
    assert d.do_step(H, H) and d.Fx != F[0]
    for _ in range(2):
        d._set_fmu_state(saved)
        assert (d.Fx, d.Fy, d.x) == (*F, 4e-5)


def _fmpy_gear_run(s, n: int, k0: int) -> list[list[float]]:
    out = []
    for k in range(k0, k0 + n):
        Fpx, Fpy, Fgx, Fgy = _forces(k)
        s.set(Fpx=Fpx, Fpy=Fpy, Fgx=Fgx, Fgy=Fgy)
        s.step(H)
        out.append(s.get(*GEAR_OUT))
    return out


def test_fmpy_gear_state_restored_several_times(make_fmu):
    s = make_fmu("Gear8Dof", "g")
    _fmpy_gear_run(s, 3, 0)
    state = s.fmu.getFMUstate()
    t_saved = s.time
    runs = []
    for _ in range(3):
        s.fmu.setFMUstate(state)
        s.time = t_saved
        runs.append(_fmpy_gear_run(s, 5, 3))
    s.fmu.freeFMUstate(state)
    assert runs[0] == runs[1] == runs[2]
    # the FMU and the in-process slave give the same numbers
    g = Gear8Dof(instance_name="g")
    start(g)
    _run_gear(g, 0, 3, _forces)
    assert runs[0] == _run_gear(g, 3, 5, _forces)


def test_fmpy_gear_serialise_deserialise_into_another_instance(make_fmu):
    a = make_fmu("Gear8Dof", "a")
    _fmpy_gear_run(a, 4, 0)
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    a.fmu.freeFMUstate(state)
    assert isinstance(blob, bytes | bytearray) and len(blob) > 0
    t = a.time
    expected = _fmpy_gear_run(a, 5, 4)
    b = make_fmu("Gear8Dof", "b")
    restored = b.fmu.deSerializeFMUstate(blob)
    b.fmu.setFMUstate(restored)
    b.fmu.freeFMUstate(restored)
    b.time = t
    assert _fmpy_gear_run(b, 5, 4) == expected


def test_fmpy_damper_state_round_trip(make_fmu):
    d = make_fmu("ErsfdDamper", "p", backend="full")
    d.set(x=3e-5, y=2e-5, vx=-0.01, vy=0.03)
    d.step(H)
    saved_out = d.get("Fx", "Fy", "eps")
    state = d.fmu.getFMUstate()
    blob = d.fmu.serializeFMUstate(state)
    d.set(x=-6e-5, y=0.0, vx=0.05, vy=0.0)
    d.step(H)
    assert d.get("Fx", "Fy", "eps") != saved_out
    for _ in range(2):
        d.fmu.setFMUstate(state)
        assert d.get("Fx", "Fy", "eps") == saved_out
    d.fmu.freeFMUstate(state)
    restored = d.fmu.deSerializeFMUstate(blob)
    d.fmu.setFMUstate(restored)
    d.fmu.freeFMUstate(restored)
    assert d.get("Fx", "Fy", "eps", "x") == [*saved_out, 3e-5]


def test_restoring_a_state_saved_with_other_parameters_uses_them():
    """The state carries the parameters; the model is rebuilt when they differ from the instance's."""
    a = Gear8Dof(instance_name="a")
    start(a)
    _run_gear(a, 0, 2, _forces)
    blob = Gear8Dof._fmu_state_to_bytes(a._get_fmu_state())
    expected = _run_gear(a, 2, 4, _forces)
    b = Gear8Dof(instance_name="b")
    b.m_p, b.k_px = 1.0, 2.5e8  # fixed parameters different from a's
    start(b)
    _run_gear(b, 0, 1, _forces)
    b._set_fmu_state(Gear8Dof._fmu_state_from_bytes(blob))
    assert _run_gear(b, 2, 4, _forces) == expected
    d = source_damper("d")
    d.backend = "full"
    start(d)
    saved = d._get_fmu_state()
    e = source_damper("e")
    e.backend, e.h_boss = "full", 0.15e-3
    start(e)
    e._set_fmu_state(saved)
    for s in (d, e):
        s.x, s.y, s.vx, s.vy = 5e-5, 0.0, 0.0, 0.04
        assert s.do_step(0.0, 1e-4)
    assert (e.Fx, e.Fy) == (d.Fx, d.Fy)
