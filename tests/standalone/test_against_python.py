"""The standalone damper FMUs against the Python damper FMU (pythonfmu, backend surrogate), all through fmpy:
the same outputs (1e-9), FMI 3.0 = FMI 2.0 (1e-12), the same refusals with the same fields named, the same
handling of non-finite inputs and of states past the surrogate's training range."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from sa_helpers import INPUTS, Fmi2, driver

SA = ("ErsfdDamperStandalone", "ErsfdDamperStandalone3")
CASES = [{"h_boss": h, "film": film} for h in (0.15e-3, 0.20e-3, 0.25e-3) for film in ("pi", "2pi")] + [
    {"journal_force": "total"},
    {"contact": "saturate"},
    {"backend": "auto", "h_boss": 0.25e-3},
]


def random_states(n: int, c1: float, seed: int, eps_max: float = 0.88) -> np.ndarray:
    rng = np.random.default_rng(seed)
    r = c1 * eps_max * np.sqrt(rng.uniform(0, 1, n))
    th = rng.uniform(-math.pi, math.pi, n)
    v = rng.normal(0.0, 0.03, (n, 2))
    v[: n // 10] = 0.0
    return np.column_stack([r * np.cos(th), r * np.sin(th), v])


def scaled_error(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference of the outputs (n, 9), each group against its scale at that state (forces: |F|,
    outer forces: |F_outer|, pressures: the larger peak; eps, beta, h_min: their magnitude)."""
    a, b = np.asarray(a), np.asarray(b)
    err = np.abs(a - b)
    scale = np.empty_like(b)
    scale[:, 0:2] = np.hypot(b[:, 0], b[:, 1])[:, None]
    scale[:, 7:9] = np.hypot(b[:, 7], b[:, 8])[:, None]
    scale[:, 5:7] = b[:, 5:7].max(axis=1)[:, None]
    scale[:, 2:5] = np.abs(b[:, 2:5])
    return float(np.max(np.where(scale > 0, err / np.where(scale > 0, scale, 1), err)))


@pytest.mark.parametrize("params", CASES, ids=lambda p: "-".join(f"{k}={v}" for k, v in p.items()))
def test_outputs_equal_the_python_damper_fmu_and_fmi3_equals_fmi2(sa_unzipped, params):
    drivers = {name: driver(sa_unzipped[name], "d") for name in (*SA, "ErsfdDamper")}
    for d in drivers.values():
        d.initialize(**params)
    c1 = params.get("h_boss", 0.20e-3)
    X = random_states(150, c1, seed=len(str(params)), eps_max=1.05 if "contact" in params else 0.88)
    got = {name: [] for name in drivers}
    for state in X:
        for name, d in drivers.items():
            d.set_inputs(state)
            assert d.step() == 0, d.texts()
            got[name].append(d.outputs())
        if "contact" in params:
            beyond = math.hypot(state[0], state[1]) / c1 > 0.9
            assert drivers[SA[0]].saturated() == beyond == drivers[SA[1]].saturated()
    ref = np.array(got["ErsfdDamper"])
    assert np.abs(ref[:, :2]).max() > 1.0  # real film forces
    fmi2, fmi3 = np.array(got[SA[0]]), np.array(got[SA[1]])
    assert scaled_error(fmi2, ref) <= 1e-9
    assert scaled_error(fmi3, fmi2) <= 1e-12
    for d in drivers.values():
        assert not d.texts("error") and not d.texts("warning"), d.texts()
        d.free()


REFUSED = [
    ({"h_boss": 0.30e-3}, {"h_boss", "c1", "c2"}),
    ({"L": 0.031}, {"L"}),
    ({"mu": 0.02}, {"mu"}),
    ({"n_boss": 4}, {"n_boss"}),
    ({"feed_holes": "ambient"}, {"feed_holes"}),
    ({"film": "reynolds"}, {"film"}),
    ({"n_theta": 40}, {"grid"}),
    ({"c1": 0.25e-3}, {"c1"}),
]


@pytest.mark.parametrize("name", SA)
@pytest.mark.parametrize(("params", "fields"), REFUSED, ids=[str(p) for p, _ in REFUSED])
def test_parameters_without_a_surrogate_are_refused_naming_the_same_fields(sa_unzipped, name, params, fields):
    d = driver(sa_unzipped[name], "d")
    with pytest.raises(FMICallException) as exc:
        d.initialize(**params)
    assert exc.value.status == 3  # fmi2Error / fmi3Error at exitInitializationMode
    (message,) = d.texts("error")
    assert message.startswith("d initialisation: no trained surrogate for these damper settings")
    named = set(_named(message))
    assert named == fields, message
    # the Python damper refuses the same set, naming the same fields (it logs and refuses every step)
    py = Fmi2(sa_unzipped["ErsfdDamper"], "py")
    py.initialize(**params)
    (py_message,) = py.texts("error")
    assert "no trained surrogate" in py_message and set(_named(py_message)) == fields, py_message
    py.free()
    # an instance in the error state refuses to step, and a reset makes it usable again
    with pytest.raises(FMICallException):
        d.step()
    assert "not allowed in state error" in d.texts("error")[-1]
    d.fmu.reset()
    d.initialize()
    d.set_inputs((2e-5, 1e-5, 0.01, -0.02))
    assert d.step() == 0
    d.free()


def _named(message: str) -> list[str]:
    import re

    return re.findall(r"(\w+): file ", message.split("differs in:", 1)[1])


OPTIONS = [
    ({"model": "flsfd"}, "model 'flsfd' has no surrogate"),
    ({"backend": "full"}, "backend 'full' (the Reynolds solve at every call) is not in the standalone FMU"),
    ({"backend": "auto", "L": 0.031}, "backend 'auto' would fall back to the full model"),
    ({"contact": "clamp"}, "parameter contact = 'clamp' is not one of ('error', 'saturate')"),
    ({"film": "half"}, "parameter film = 'half' is not one of ('pi', '2pi', 'reynolds')"),
    ({"c2": -1e-4}, "parameter c2 = -0.0001 m must be >= 0 (0 = h_boss)"),
    ({"c1": math.nan}, "parameter c1 = nan m must be >= 0 (0 = h_boss)"),
]


@pytest.mark.parametrize("name", SA)
@pytest.mark.parametrize(("params", "text"), OPTIONS, ids=[str(p) for p, _ in OPTIONS])
def test_options_the_standalone_fmu_does_not_cover_are_refused_at_initialisation(
    sa_unzipped, name, params, text
):
    d = driver(sa_unzipped[name], "d")
    with pytest.raises(FMICallException):
        d.initialize(**params)
    assert text in d.texts("error")[0], d.texts()
    d.free()


@pytest.mark.parametrize("name", SA)
def test_a_string_longer_than_63_characters_is_refused_when_set(sa_unzipped, name):
    d = driver(sa_unzipped[name], "d")
    d.enter_init()
    with pytest.raises(FMICallException):
        d.set(film="p" * 64)
    assert "film: a value of 64 characters is too long (at most 63)" in d.texts("error")[0]
    d.set(film="p" * 63)  # stored; refused at initialisation like any unknown value
    with pytest.raises(FMICallException):
        d.fmu.exitInitializationMode()
    assert "is not one of" in d.texts("error")[-1]
    d.free()


@pytest.mark.parametrize("name", SA)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("which", INPUTS)
def test_non_finite_inputs_are_refused_naming_the_input(sa_unzipped, name, which, bad):
    d = driver(sa_unzipped[name], "d")
    d.initialize()
    good = (3e-5, -2e-5, 0.02, 0.01)
    d.set_inputs(good)
    assert d.step() == 0
    before = d.outputs()
    state = d.fmu.getFMUState() if name.endswith("3") else d.fmu.getFMUstate()
    d.set(**{which: bad})
    assert d.step() == 2  # discard: outputs unchanged, never NaN
    assert d.outputs() == before
    expected = f"input {which} = {'nan' if math.isnan(bad) else ('inf' if bad > 0 else '-inf')} is not finite"
    status, category, message = d.messages[-1]
    assert (status, category) == ("error", "logStatusError") and message.endswith(expected), d.messages[-1]
    # as the Python damper words it
    py = Fmi2(sa_unzipped["ErsfdDamper"], "py")
    py.initialize()
    py.set_inputs(good)
    py.set(**{which: bad})
    assert py.step() == 2 and py.texts("error")[-1].endswith(expected)
    py.free()
    # after a discarded step: no step until a state is restored (the standard's "redo the step")
    with pytest.raises(FMICallException):
        d.step()
    d.fmu.setFMUState(state) if name.endswith("3") else d.fmu.setFMUstate(state)
    assert d.get(*INPUTS) == list(good)
    assert d.step() == 0 and d.outputs() == before
    d.free()


@pytest.mark.parametrize("name", SA)
def test_past_the_training_range_a_step_is_refused_or_clamped(sa_unzipped, name):
    c1 = 0.20e-3
    d = driver(sa_unzipped[name], "d")
    d.initialize()
    d.set_inputs((0.91 * c1, 0.0, 0.0, 0.01))
    assert d.step() == 2
    status, category, message = d.messages[-1]
    assert (status, category) == ("discard", "logStatusDiscard")
    assert (
        "outside the surrogate's training range eps <= eps_max = 0.9" in message
        and "x = 0.000182 m" in message
    )
    d.free()
    s = driver(sa_unzipped[name], "s")
    s.initialize(contact="saturate")
    s.set_inputs((0.91 * c1, 0.0, 0.0, 0.01))
    assert s.step() == 0 and s.saturated()
    assert s.get("eps") == [0.9]
    s.set_inputs((0.5 * c1, 0.0, 0.0, 0.01))
    assert s.step() == 0 and not s.saturated()
    s.free()
