"""The master's last step ends exactly at the stop time: a unit that refuses ``t + h > stopTime``
(tests/support/c_fmus/gcs_strict_stop.c, as libcosim's crane demo units) completes its run."""

from __future__ import annotations

import math
import random
from pathlib import Path

import pytest
from gearcosim.cosim.fmu_unit import FmuUnit
from gearcosim.cosim.master import Master, MasterSettings
from gearcosim.cosim.step_size import step_to
from strict_stop_fmu import build_strict_stop_fmu


@pytest.fixture(scope="module")
def strict_fmu(tmp_path_factory) -> Path:
    return build_strict_stop_fmu(tmp_path_factory.mktemp("cfmu"))


@pytest.mark.fmu
def test_the_last_step_ends_exactly_at_the_stop_time(strict_fmu):
    """10 steps of 1 ms to 0.01 s: 0.009 + 0.001 rounds to 0.010000000000000002 > 0.01, which the unit
    refuses; the master's last step is h = stop - t_last, and the last recorded time is the stop."""
    assert 9 * 0.001 + 0.001 > 10 * 0.001  # the rounding the test is about
    unit = FmuUnit("u", strict_fmu)
    master = Master([unit], [], MasterSettings(mode="explicit"), record=["u.y"])
    try:
        master.initialize(0.0, 0.01, {"u": {}})
        rec = master.run(0.01, 0.001)
    finally:
        master.terminate()
    assert master.t == 0.01 and rec.t[-1] == 0.01 and rec.values[-1][0] == 0.01


@pytest.mark.parametrize(
    ("h", "n"), [(0.001, 10), (0.1, 13), (0.3, 6), (0.2, 13), (7.978723404255319e-06, 64)]
)
def test_the_last_step_of_a_run_ends_at_its_stop(h, n):
    """The cases where ``(n - 1) h + h`` rounds past ``n h`` and those where it does not: the last step
    of :func:`step_to` ends at ``n h`` exactly."""
    t_last, stop = (n - 1) * h, n * h
    assert t_last + step_to(t_last, stop) == stop


def test_step_to_never_passes_the_end():
    rng = random.Random(26)
    for _ in range(20000):
        t = rng.random() * rng.choice([1e-6, 1.0, 1e3])
        end = t + t * rng.random() * rng.choice([1e-9, 1e-3, 1.0, 3.0])
        if end > t:
            h = step_to(t, end)
            assert h > 0 and t + h <= end


@pytest.mark.parametrize(("t", "end"), [(1.0, 1.0), (1.0, 0.5), (0.0, math.inf), (math.nan, 1.0)])
def test_step_to_refuses_a_step_that_does_not_end_after_its_start(t, end):
    with pytest.raises(ValueError, match="must end after it, at a finite time"):
        step_to(t, end)
