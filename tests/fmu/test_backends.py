"""Damper backends: the defaults (the elastic ring's exact model), and for the source's kinematic ring
(the tests' :func:`source_damper`) the shipped surrogate, its refusal for untrained settings, auto, full."""

from __future__ import annotations

import math

import ersfd
import pytest
from ersfd import surrogate
from ersfd_damper_slave import OUTPUTS, ErsfdDamper
from fmu_helpers import start
from source_damper import source_damper

STATES = [(3e-5, -2e-5, 0.02, 0.01), (-8e-5, 6e-5, -0.05, 0.03), (1.2e-4, 0.0, 0.0, 0.08)]
HAVE_SHIPPED = surrogate.shipped_path(0.20e-3, "pi").exists()


@pytest.fixture(autouse=True)
def empty_surrogate_cache(tmp_path, monkeypatch):
    """Only the shipped surrogates count (not whatever the user trained into ~/.cache)."""
    monkeypatch.setenv("GEARCOSIM_CACHE", str(tmp_path / "cache"))


def _slave(**params) -> ErsfdDamper:
    d = source_damper("d")
    for k, v in params.items():
        setattr(d, k, v)
    start(d)
    return d


def test_the_default_is_the_elastic_rings_exact_model_on_the_2pi_film():
    """No parameter given: the elastic ring (a unit with state) on the uncavitated film, ``backend =
    "auto"`` taking its exact model without a warning (the elastic ring has no surrogate by design)."""
    from ersfd.elastic_ring import ElasticERSFD

    d = ErsfdDamper(instance_name="default")
    assert (d.ring, d.film, d.backend) == ("elastic", "2pi", "auto")
    start(d)
    assert not [m.msg for m in d.log_queue if int(m.status) >= 1]
    assert isinstance(d.kernel(), ElasticERSFD) and d.kernel().has_state
    d.x, d.y, d.vx, d.vy = STATES[0]
    assert d.do_step(0.0, 1e-5) and math.isfinite(d.Fx) and d.Fx != 0.0


def test_untrained_settings_are_refused_by_the_surrogate_backend():
    d = _slave(L=0.031)  # no surrogate is trained for L = 31 mm
    errors = [m.msg for m in d.log_queue if int(m.status) >= 3]
    assert errors and "no trained surrogate" in errors[0]
    d.x, d.vx = 2e-5, 0.01
    assert d.do_step(0.0, 1e-4) is False
    assert all(math.isfinite(getattr(d, n)) for n in OUTPUTS)


def test_auto_backend_falls_back_to_the_full_model_with_a_warning():
    auto = _slave(L=0.031, backend="auto")
    warnings = [m.msg for m in auto.log_queue if int(m.status) == 1]
    assert warnings and "the full model is used" in warnings[0]
    full = ersfd.ERSFD(ersfd.ERSFDParams(L=0.031))
    for st in STATES:
        auto.x, auto.y, auto.vx, auto.vy = st
        assert auto.do_step(0.0, 1e-4)
        res = full.evaluate(*st)
        assert [getattr(auto, n) for n in OUTPUTS] == [float(getattr(res, n)) for n in OUTPUTS]
        # the native engine runs the same kernel (it used to get the stand-in, which has no forces())
        assert auto.kernel().forces(*st) == (res.Fx, res.Fy)


def test_flsfd_uses_its_full_model_and_says_so():
    d = _slave(model="flsfd")
    assert any("has no surrogate" in m.msg for m in d.log_queue)
    d.x, d.vy = 5e-5, 0.02
    assert d.do_step(0.0, 1e-4) and d.Fy != 0.0


TINY_GRID = (8, 4)  # a coarse grid so that training a surrogate here takes a fraction of a second
TINY_SPEC = dict(n_eps=6, n_b=4, n_phi=12, n_val_pos=4, n_val_dir=3, widths=(1.7,), taus=(1e-9,))


@pytest.fixture
def cached_surrogate(tmp_path):
    """A surrogate trained into the (test's) user cache, as ``gearcosim surrogate train`` would; returned
    as loaded back from that cache (what the slave gets)."""
    grid = ersfd.Grid(*TINY_GRID)
    surrogate.for_params(
        ersfd.ERSFDParams(), film="pi", grid=grid, retrain=True, spec=surrogate.TrainSpec(**TINY_SPEC)
    )
    return surrogate.for_params(ersfd.ERSFDParams(), film="pi", grid=grid)


@pytest.mark.slow
def test_surrogate_backend_uses_a_trained_surrogate_for_exactly_these_settings(cached_surrogate, make_fmu):
    n_theta, n_z = TINY_GRID
    d = _slave(n_theta=n_theta, n_z=n_z)
    assert not [m.msg for m in d.log_queue if int(m.status) >= 1]
    fmu = make_fmu("ErsfdDamper", "sur", n_theta=n_theta, n_z=n_z)
    assert not [m for s_, m in fmu.messages if s_ in ("warning", "error")]
    for st in STATES:
        d.x, d.y, d.vx, d.vy = st
        assert d.do_step(0.0, 1e-4)
        ref = cached_surrogate.evaluate(*st)
        assert [getattr(d, n) for n in OUTPUTS] == [float(getattr(ref, n)) for n in OUTPUTS]
        fmu.set(**dict(zip(("x", "y", "vx", "vy"), st, strict=True)))
        fmu.step(1e-4)
        assert fmu.get(*OUTPUTS) == [getattr(d, n) for n in OUTPUTS]
    # beyond the training range eps_max the step is refused like contact, never extrapolated
    d.x, d.y = 0.95 * 0.2e-3, 0.0
    assert d.do_step(0.0, 1e-4) is False
    assert "eps_max" in d.log_queue[-1].msg and int(d.log_queue[-1].status) == 2


@pytest.mark.skipif(not HAVE_SHIPPED, reason="no shipped surrogate in ersfd/data yet")
def test_the_kinematic_rings_surrogate_backend_is_the_shipped_surrogate(make_fmu):
    d = _slave()
    assert not [m for m in d.log_queue if int(m.status) >= 1]
    shipped = surrogate.shipped(0.20e-3, "pi")
    full = ersfd.ERSFD()
    fmu = make_fmu("ErsfdDamper", "sur")
    for st in STATES:
        d.x, d.y, d.vx, d.vy = st
        assert d.do_step(0.0, 1e-4)
        ref = shipped.evaluate(*st)
        assert [getattr(d, n) for n in OUTPUTS] == [float(getattr(ref, n)) for n in OUTPUTS]
        fmu.set(**dict(zip(("x", "y", "vx", "vy"), st, strict=True)))
        fmu.step(1e-4)
        assert fmu.get(*OUTPUTS) == [getattr(d, n) for n in OUTPUTS]
        exact = full.evaluate(*st)
        scale = max(abs(exact.Fx), abs(exact.Fy))
        assert abs(d.Fx - exact.Fx) < 0.02 * scale and abs(d.Fy - exact.Fy) < 0.02 * scale


def test_kernel_is_the_model_the_instance_evaluates_or_says_why_not():
    """``kernel()`` (what the native engine runs) is the object behind the outputs; rejected
    parameters raise with the slave's own reason instead of handing out nothing."""
    d = _slave(backend="full")
    d.x, d.y, d.vx, d.vy = STATES[0]
    assert d.do_step(0.0, 1e-4) is True
    assert d.kernel().forces(*STATES[0]) == pytest.approx((d.Fx, d.Fy), rel=1e-12)
    bad = _slave(L=0.031)  # no surrogate trained for it
    with pytest.raises(ValueError, match="no trained surrogate"):
        bad.kernel()
