"""The damper FMU with ring = "elastic": a unit with state (the ring's coordinates), in-process and in
fmpy's simulate_fmu; refusals, rollback through FMU states, agreement with the kernel."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ersfd.elastic_ring import ElasticERSFD, ElasticRingParams
from ersfd.ring_dynamics import advance, drive
from ersfd.ring_unit import hermite_journal
from fmpy import simulate_fmu
from source_damper import source_damper

C1 = 2e-4
OMEGA = 5000 * 2 * math.pi / 60
ELASTIC = {"ring": "elastic", "backend": "full", "film": "2pi", "n_per": 1}


def circle(t, eps=0.5):
    a = eps * C1
    c, s = math.cos(OMEGA * t), math.sin(OMEGA * t)
    return a * c, a * s, -a * OMEGA * s, a * OMEGA * c


class Slave:
    """An in-process instance with a log."""

    def __init__(self, **params):
        self.s = source_damper("damper")
        self.logs: list[str] = []
        self.s.log = lambda msg, status=None, *a, **k: self.logs.append(str(msg))
        self.vr = {v.name: v.value_reference for v in self.s.vars.values()}
        for name, value in params.items():
            kind = self.s._kind_of[name]
            setter = {"String": self.s.set_string, "Integer": self.s.set_integer, "Real": self.s.set_real}
            setter.get(kind, self.s.set_boolean)([self.vr[name]], [value])

    def inputs(self, u):
        self.s.set_real([self.vr[n] for n in ("x", "y", "vx", "vy")], list(u))

    def get(self, *names):
        return self.s.get_real([self.vr[n] for n in names])

    def start(self, u):
        self.inputs(u)
        self.s.enter_initialization_mode()
        self.s.exit_initialization_mode()


@pytest.mark.parametrize(
    ("params", "words"),
    [
        ({"ring": "elastic", "film": "2pi"}, "has no surrogate (it runs its exact compiled model"),
        ({"ring": "elastic", "backend": "full"}, "'2pi' only"),
        ({"ring": "elastic", "backend": "full", "film": "2pi", "n_per": 0}, "n_per"),
        ({"ring": "elastic", "backend": "full", "film": "2pi", "ring_max_step": -1e-6}, "ring_max_step"),
    ],
)
def test_refused_settings_are_named_and_every_step_refused(params, words):
    sl = Slave(**params)
    sl.start((0.0, 0.0, 0.0, 0.0))
    assert any(words in m for m in sl.logs), sl.logs
    assert sl.s.do_step(0.0, 1e-5) is False


def test_the_plain_sfd_has_no_ring_and_ignores_the_ring_default():
    """``ring`` (default "elastic") applies to the ERSFD: ``model = "flsfd"`` runs the plain SFD,
    memoryless."""
    from ersfd_damper_slave import ErsfdDamper

    d = ErsfdDamper(instance_name="plain")
    assert d.ring == "elastic"  # the FMU's default
    sl = Slave(model="flsfd", ring="elastic", backend="full")
    sl.start((0.3 * C1, 0.0, 0.0, 0.01))
    assert not any("refused" in m or "ring" in m for m in sl.logs), sl.logs
    assert sl.s.do_step(0.0, 1e-5) and sl.get("Fy")[0] != 0.0
    assert not getattr(sl.s.kernel(), "has_state", False)


def test_follows_the_kernel_on_a_driven_orbit_inputs_at_step_end():
    """With inputs at the step's end the slave's journal follows the Hermite curve through the samples;
    the kernel driven along the exact orbit agrees to the interpolation's O(h^4)."""
    n, turns = 100, 0.25
    period = 2 * math.pi / OMEGA
    t = np.linspace(0.0, turns * period, int(n * turns) + 1)
    sl = Slave(**ELASTIC, ring_inputs_at_step_end=True, ring_max_step=0.0)  # drive's stepping
    sl.start(circle(0.0))
    F = [sl.get("Fx", "Fy")]
    for k in range(1, t.size):
        sl.inputs(circle(t[k]))
        assert sl.s.do_step(t[k - 1], t[k] - t[k - 1]), sl.logs
        F.append(sl.get("Fx", "Fy"))
    F = np.array(F)
    model = ElasticERSFD(ring=ElasticRingParams(n_per=1))
    ref = drive(model, circle, t)
    want = np.c_[ref["Fx"], ref["Fy"]]
    assert np.max(np.abs(F - want)) < 2e-3 * np.max(np.abs(want))
    # the boss outputs are the ring's state
    d_in = sl.get(*(f"ring_in_{k}" for k in range(8)))
    np.testing.assert_allclose(d_in, ref["d"][-1][model.ring.inner_nodes], rtol=0, atol=1e-3 * C1)


def test_the_ring_takes_sub_steps_of_ring_max_step():
    """At the defaults a communication step is taken in ring steps of at most ``ring_max_step``
    (2 us): the slave follows the kernel advanced with that ``max_step`` along the same Hermite
    journal, and differs from one implicit step per communication step."""
    h, n = 8e-6, 6
    t = h * np.arange(n + 1)
    got = {}
    for max_step in (2e-6, 0.0):
        sl = Slave(**ELASTIC, ring_inputs_at_step_end=True, ring_max_step=max_step)
        sl.start(circle(0.0))
        F = [sl.get("Fx", "Fy")]
        for k in range(1, n + 1):
            sl.inputs(circle(t[k]))
            assert sl.s.do_step(t[k - 1], h), sl.logs
            F.append(sl.get("Fx", "Fy"))
        got[max_step] = np.array(F)
    model = ElasticERSFD(ring=ElasticRingParams(n_per=1))
    d = model.static_ring(*circle(0.0)[:2])
    want = [[(r := model.rate(*circle(0.0), d).result).Fx, r.Fy]]
    for k in range(1, n + 1):
        d = advance(model, d, h, hermite_journal(circle(t[k - 1]), circle(t[k]), h), 2e-6).state
        want.append([(r := model.rate(*circle(t[k]), d).result).Fx, r.Fy])
    want = np.array(want)
    np.testing.assert_allclose(got[2e-6], want, rtol=0, atol=1e-9 * np.abs(want).max())
    assert np.abs(got[0.0] - want).max() > 1e-4 * np.abs(want).max()


def test_rollback_through_fmu_states_repeats_a_step_exactly():
    sl = Slave(**ELASTIC)
    sl.start(circle(0.0))
    h = 2 * math.pi / OMEGA / 200
    for k in range(5):
        sl.inputs(circle(k * h))
        assert sl.s.do_step(k * h, h)
    saved = sl.s._get_fmu_state()
    blob = sl.s._fmu_state_to_bytes(saved)
    sl.inputs(circle(5 * h))
    assert sl.s.do_step(5 * h, h)
    first = sl.get("Fx", "Fy", "ring_in_0", "ring_out_3")
    for state in (saved, sl.s._fmu_state_from_bytes(blob)):
        sl.s._set_fmu_state(state)
        sl.inputs(circle(5 * h))
        assert sl.s.do_step(5 * h, h)
        assert sl.get("Fx", "Fy", "ring_in_0", "ring_out_3") == first
    assert not any("refused" in m for m in sl.logs)


def test_a_jump_of_the_journal_is_taken_not_refused():
    """Initialised at the centre, then the journal set at eps 0.5: the ring is pushed hard at once
    (contact forces of ~1e4 N); the implicit step takes it (its predictor falls back to the base point)."""
    sl = Slave(**ELASTIC)
    sl.start((0.0, 0.0, 0.0, 0.0))
    sl.inputs(circle(0.0))
    assert sl.s.do_step(0.0, 3e-5), sl.logs
    assert all(math.isfinite(v) for v in sl.get("Fx", "Fy", "ring_in_0"))


def test_the_kinematic_ring_reports_its_boss_push():
    sl = Slave(backend="full")
    x, y = 0.3 * C1, 0.1 * C1
    sl.start((x, y, 0.0, 0.0))
    th = 2 * math.pi * np.arange(8) / 8
    np.testing.assert_allclose(
        sl.get(*(f"ring_in_{k}" for k in range(8))), np.maximum(x * np.cos(th) + y * np.sin(th), 0)
    )
    assert sl.get(*(f"ring_out_{k}" for k in range(8))) == [0.0] * 8


@pytest.mark.fmu
def test_simulate_fmu_runs_the_elastic_ring_as_the_slave_does(fmus):
    """fmpy's simulate_fmu (inputs at the step's start, FMI 2.0): the built FMU gives the in-process
    slave's numbers."""
    h, n = 2 * math.pi / OMEGA / 400, 40
    t = np.arange(n + 1) * h
    sig = np.array(
        [(tk, *circle(tk)) for tk in t],
        dtype=[("time", float), ("x", float), ("y", float), ("vx", float), ("vy", float)],
    )
    res = simulate_fmu(
        str(fmus["ErsfdDamper"]),
        stop_time=t[-1],
        step_size=h,
        output_interval=h,
        input=sig,
        output=["Fx", "Fy", "ring_in_0"],
        start_values=ELASTIC,
    )
    sl = Slave(**ELASTIC)
    sl.start(circle(0.0))
    want = [sl.get("Fx", "Fy", "ring_in_0")]
    for k in range(n):
        sl.inputs(circle(t[k]))
        assert sl.s.do_step(t[k], h)
        want.append(sl.get("Fx", "Fy", "ring_in_0"))
    got = np.c_[res["Fx"], res["Fy"], res["ring_in_0"]]
    np.testing.assert_allclose(got, np.array(want)[: len(got)], rtol=1e-9, atol=1e-12)
