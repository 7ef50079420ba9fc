"""The elastic ring in the standalone C FMUs (ring = "elastic"): the C kernel against the Python ring
(``ElasticERSFD``, ``ring_dynamics.advance``), both C FMUs against the Python damper FMU through fmpy on a
circular and a line orbit with both input timings, the issue's continuity criterion, rollback and
serialised FMU states, the refusals (unmatched parameters named, contact as fmi2Discard with the state
unchanged), no allocation in doStep."""

from __future__ import annotations

import ctypes
import math
import struct
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from gearcosim.builtin.c_fmu import compile_shared_library
from gearcosim.builtin.standalone import C_SOURCE_DIR, RingSet, pack_ring
from sa_helpers import INPUTS, OUTPUTS, close, driver

SA = ("ErsfdDamperStandalone", "ErsfdDamperStandalone3")
C1 = 2e-4
OMEGA = 5000 * 2 * math.pi / 60
ELASTIC = {"ring": "elastic", "backend": "full", "film": "2pi"}
RING = tuple(f"ring_{side}_{k}" for side in ("in", "out") for k in range(8))


def circle(t: float, eps: float = 0.5) -> tuple[float, float, float, float]:
    """The journal on a circle of radius eps c1 at 5000 rpm (m, m/s)."""
    a = eps * C1
    c, s = math.cos(OMEGA * t), math.sin(OMEGA * t)
    return a * c, a * s, -a * OMEGA * s, a * OMEGA * c


def line(t: float, eps: float = 0.5, phi: float = 0.3) -> tuple[float, float, float, float]:
    """The journal on a line through the centre at angle phi (off the boss axes), 5000 rpm."""
    a = eps * C1 * math.sin(OMEGA * t)
    v = eps * C1 * OMEGA * math.cos(OMEGA * t)
    return a * math.cos(phi), a * math.sin(phi), v * math.cos(phi), v * math.sin(phi)


def run(d, orbit, h: float, n: int, step_end: bool) -> np.ndarray:
    """Initialise ``d`` on the orbit at 0, take n steps of h with the inputs at the step's start (FMI 2.0
    reading) or end; the outputs and ring deflections after each step, (n, 25)."""
    d.initialize(**ELASTIC, ring_inputs_at_step_end=step_end, **dict(zip(INPUTS, orbit(0.0), strict=True)))
    out = []
    for k in range(1, n + 1):
        d.set_inputs(orbit((k if step_end else k - 1) * h))
        assert d.step(h) == 0, d.texts()
        out.append(d.get(*OUTPUTS, *RING))
    return np.array(out)


# ------------------------------------------------------------------------------------------------ kernel
@pytest.fixture(scope="module")
def ring_kernel(tmp_path_factory):
    """The elastic ring's C files (gcs_ersfd_ring.c with its test entry points, gcs_ersfd_ring_dynamics.c,
    gcs_ersfd_ring_rate.c), and the packed ring of the default damper."""
    import ersfd

    lib = tmp_path_factory.mktemp("ring") / "gcs_ring.so"
    sources = [C_SOURCE_DIR / f"gcs_ersfd_ring{part}.c" for part in ("", "_dynamics", "_rate")]
    compile_shared_library(sources, lib, defines={"GCS_RING_TEST_API": "1"}, flags=("-O2",))
    k = ctypes.CDLL(str(lib))
    p = ctypes.POINTER(ctypes.c_double)
    k.gcs_ring_test_size.argtypes = [p, p]
    k.gcs_ring_test_size.restype = ctypes.c_size_t
    k.gcs_ring_test_init.argtypes = [p, p, p, ctypes.c_double, ctypes.c_double, ctypes.c_int, ctypes.c_int]
    k.gcs_ring_test_init.restype = ctypes.c_double
    k.gcs_ring_test_rate.argtypes = [p, p, p, p, p, p]
    k.gcs_ring_test_lin.argtypes = [p, p, p, p, p, p, p]
    k.gcs_ring_test_static.argtypes = [p, ctypes.c_double, ctypes.c_double, p]
    k.gcs_ring_test_advance.argtypes = [p, p, ctypes.c_double, ctypes.c_int, p, p, ctypes.c_double]
    k.gcs_ring_test_reason.argtypes = [p]
    k.gcs_ring_test_reason.restype = ctypes.c_char_p
    raw = pack_ring(RingSet(ersfd.ERSFDParams(), ersfd.ERSFD.default_grid, 4)).data
    _, _, n_meta, n_packed, n_extra = struct.unpack("<8sIIQQ", raw[:32])
    at = 64 + 8 * n_meta
    data = np.frombuffer(raw, "<f8", n_packed, at).copy()
    extra = np.frombuffer(raw, "<f8", n_extra, at + 8 * n_packed).copy()
    return k, data, extra


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def test_the_c_ring_is_the_python_ring(ring_kernel):
    """The C rate, linearised rate, bounds, static ring and advance against ElasticERSFD and
    ring_dynamics.advance: to ~1e-13 (the dot products are summed in another order)."""
    from ersfd.elastic_ring import ElasticERSFD
    from ersfd.ring_unit import RingUnit

    k, data, extra = ring_kernel
    mem = np.zeros(k.gcs_ring_test_size(_ptr(data), _ptr(extra)))
    model = ElasticERSFD(film="2pi")
    omega2 = k.gcs_ring_test_init(_ptr(mem), _ptr(data), _ptr(extra), 1e8, 0.0, 0, 0)
    assert omega2 == pytest.approx(model._omega2_closed, rel=1e-13)
    n = model.n_nodes
    rng = np.random.default_rng(3)
    for trial in range(4):
        x, y = 0.6 * C1 * math.cos(trial + 0.2), 0.6 * C1 * math.sin(trial + 0.2)
        vx, vy = rng.normal(0.0, 0.05, 2)
        z = model.static_ring(x, y)
        z[:n] += rng.normal(0.0, 1e-6, n)
        z[n:] = rng.normal(0.0, 0.01, n)
        u = np.array([x, y, vx, vy])
        zd, hmin, out = np.zeros(2 * n), np.zeros(16), np.zeros(10)
        assert k.gcs_ring_test_rate(_ptr(mem), _ptr(u), _ptr(z), _ptr(zd), _ptr(hmin), _ptr(out)) == 0
        want, want_h = model.state_rate_hmin(x, y, vx, vy, z)
        assert np.abs(zd - want).max() <= 1e-13 * np.abs(want).max()
        np.testing.assert_allclose(hmin, want_h, rtol=1e-14)
        r = model.rate(x, y, vx, vy, z, linearise=False).result
        ref = [r.Fx, r.Fy, r.eps, r.beta, r.h_min, r.p_max_inner, r.p_max_outer, r.Fx_outer, r.Fy_outer]
        np.testing.assert_allclose(out[:9], ref, rtol=1e-12)
        jac, D, bounds = np.zeros((2 * n, 2 * n)), np.zeros((n, n)), np.zeros(2)
        args = (_ptr(mem), _ptr(u), _ptr(z), _ptr(zd), _ptr(jac), _ptr(D), _ptr(bounds))
        assert k.gcs_ring_test_lin(*args) == 0
        rl = model.rate(x, y, vx, vy, z)
        assert np.abs(zd - rl.state_rate).max() <= 1e-13 * np.abs(rl.state_rate).max()
        assert np.abs(D - rl.D).max() <= 1e-13 * np.abs(rl.D).max()
        assert np.abs(jac - rl.jacobian).max() <= 1e-13 * np.abs(rl.jacobian).max()
        assert bounds[0] == pytest.approx(model.rate_bound(rl), rel=1e-13)
        assert bounds[1] == pytest.approx(model.cheap_rate_bound(want_h), rel=1e-13)
    zs = np.zeros(2 * n)
    assert k.gcs_ring_test_static(_ptr(mem), 0.3 * C1, -0.2 * C1, _ptr(zs)) == 0
    np.testing.assert_allclose(zs, model.static_ring(0.3 * C1, -0.2 * C1), rtol=0, atol=1e-12 * C1)
    h = 1e-5
    for ends in (0, 1):
        for max_step in (2e-6, 0.0):  # explicit RK4 sub-steps, one implicit step
            u0, u1 = np.array(circle(0.0)), np.array(circle(h))
            z0 = model.static_ring(*u0[:2])
            zc = z0.copy()
            st = k.gcs_ring_test_advance(_ptr(mem), _ptr(zc), h, ends, _ptr(u0), _ptr(u1), max_step)
            assert st == 0, k.gcs_ring_test_reason(_ptr(mem))
            unit = RingUnit(model)
            unit.d = z0.copy()
            unit.step(u0, u1, h, "ends" if ends else "hold", max_step if max_step > 0 else None)
            assert np.abs(zc[:n] - unit.d[:n]).max() <= 1e-12 * np.abs(unit.d[:n]).max()
            assert np.abs(zc[n:] - unit.d[n:]).max() <= 1e-11 * np.abs(unit.d[n:]).max()


# ------------------------------------------------------------------------------------------------ FMUs
@pytest.mark.slow
@pytest.mark.parametrize("orbit", [circle, line], ids=["circle", "line"])
@pytest.mark.parametrize("step_end", [False, True], ids=["inputs-at-start", "inputs-at-end"])
def test_the_c_fmus_are_the_python_damper_fmu(sa_unzipped, orbit, step_end):
    """40 communication steps of 0.1 ms (a third of a turn, 50 ring sub-steps each at ring_max_step
    2 us): forces and ring deflections within 1e-9 of the largest force / deflection (measured
    ~1e-12: the same algorithm, the dot products summed in another order); FMI 3.0 = FMI 2.0 bit for bit."""
    h, n = 1e-4, 40
    got = {}
    for name in (*SA, "ErsfdDamper"):
        d = driver(sa_unzipped[name], "d")
        got[name] = run(d, orbit, h, n, step_end)
        assert not d.texts("error") and not d.texts("warning"), d.texts()
        d.free()
    ref = got["ErsfdDamper"]
    F = np.abs(ref[:, :2]).max()
    D = np.abs(ref[:, 9:]).max()
    assert F > 10.0 and D > 1e-6  # real film forces, a deflected ring
    c = got[SA[0]]
    assert np.abs(c[:, :2] - ref[:, :2]).max() <= 1e-9 * F
    assert np.abs(c[:, 7:9] - ref[:, 7:9]).max() <= 1e-9 * np.abs(ref[:, 7:9]).max()
    assert np.abs(c[:, 9:] - ref[:, 9:]).max() <= 1e-9 * D
    np.testing.assert_allclose(c[:, 2:5], ref[:, 2:5], rtol=1e-9)  # eps, beta, h_min
    assert np.array_equal(got[SA[1]], c)


@pytest.mark.slow
@pytest.mark.parametrize("name", SA)
@pytest.mark.parametrize("orbit", ["circle", "line"])
def test_the_force_is_continuous_through_fmpy(sa_fmus, name, orbit):
    """The issue's criterion with the C FMU, as benchmarks/elastic_ring_fmu_continuity.py measures the
    Python FMU: fmpy's simulate_fmu at 20 000 steps a turn (5000 rpm, eps 0.5, inputs at each step's
    start); the circle from the ring at rest through half a turn, then an eighth measured; the line
    through the centre from its turning point to 1/80 turn past the centre, the last 1/40 turn
    measured. The largest change of the force between two steps <= 1 % of the largest force (the Python
    FMU: 0.303 % circle, 0.967 % line)."""
    from fmpy import simulate_fmu

    period = 2 * math.pi / OMEGA
    h = period / 20_000
    if orbit == "circle":
        fn, t0, t1, t_from = circle, 0.0, period / 2 + period / 8, period / 2
    else:
        fn, t0, t1, t_from = lambda t: line(t, phi=0.0), -period / 4, period / 80, -period / 80
    t = t0 + h * np.arange(round((t1 - t0) / h) + 1)
    signal = np.array(
        [(tk, *fn(tk)) for tk in t],
        dtype=[("time", float), ("x", float), ("y", float), ("vx", float), ("vy", float)],
    )
    res = simulate_fmu(
        str(sa_fmus[name]),
        start_time=t0,
        stop_time=t[-1],
        step_size=h,
        output_interval=h,
        input=signal,
        output=["Fx", "Fy"],
        start_values=ELASTIC,
    )
    F = np.c_[res["Fx"], res["Fy"]]
    k = res["time"] >= t_from - 0.5 * h
    jump = float(np.hypot(*np.diff(F[k], axis=0).T).max() / np.hypot(F[:, 0], F[:, 1]).max())
    assert jump <= 0.01, jump
    assert jump == pytest.approx(0.00303 if orbit == "circle" else 0.00967, abs=5e-5)  # the Python FMU's


@pytest.mark.parametrize("name", SA)
def test_rollback_and_serialised_states_repeat_a_step_bit_for_bit(sa_unzipped, name):
    d = driver(sa_unzipped[name], "d")
    h = 1e-5
    d.initialize(**ELASTIC, **dict(zip(INPUTS, circle(0.0), strict=True)))
    for k in range(3):
        d.set_inputs(circle(k * h))
        assert d.step(h) == 0
    f = d.fmu
    state = f.getFMUState() if d.fmi3 else f.getFMUstate()
    blob = f.serializeFMUState(state) if d.fmi3 else f.serializeFMUstate(state)
    t0 = d.time
    d.set_inputs(circle(3 * h))
    assert d.step(h) == 0
    first = d.get(*OUTPUTS, *RING)
    for restore in ("state", "serialised"):
        if restore == "state":
            f.setFMUState(state) if d.fmi3 else f.setFMUstate(state)
        else:
            again = f.deserializeFMUState(bytes(blob))  # fmpy's name for both versions
            f.setFMUState(again) if d.fmi3 else f.setFMUstate(again)
            f.freeFMUState(again) if d.fmi3 else f.freeFMUstate(again)
        d.time = t0
        d.set_inputs(circle(3 * h))
        assert d.step(h) == 0
        assert d.get(*OUTPUTS, *RING) == first, restore
    f.freeFMUState(state) if d.fmi3 else f.freeFMUstate(state)
    d.free()


@pytest.mark.parametrize("name", SA)
def test_contact_is_a_discard_with_the_state_unchanged(sa_unzipped, name):
    d = driver(sa_unzipped[name], "d")
    h = 1e-5
    d.initialize(**ELASTIC, **dict(zip(INPUTS, circle(0.0), strict=True)))
    d.set_inputs(circle(0.0))
    assert d.step(h) == 0
    before = d.get(*OUTPUTS, *RING)
    f = d.fmu
    state = f.getFMUState() if d.fmi3 else f.getFMUstate()
    d.set_inputs((0.995 * C1, 0.0, 0.0, 0.0))  # past eps_limit 0.99
    assert d.step(h) == 2  # fmi2Discard / fmi3Discard
    assert any("contact" in m for m in d.texts("discard")), d.texts()
    f.setFMUState(state) if d.fmi3 else f.setFMUstate(state)  # stepFailed -> stepComplete
    assert d.get(*OUTPUTS, *RING) == before
    d.set_inputs(circle(h))
    assert d.step(h) == 0
    f.freeFMUState(state) if d.fmi3 else f.freeFMUstate(state)
    d.free()


def test_after_a_refused_step_the_outputs_are_those_of_the_current_inputs(sa_unzipped):
    """A step refused by contact during the ring's step (the film at the inputs themselves is admissible):
    the outputs read afterwards are the feedthrough of the current inputs at the unchanged ring state,
    whether or not the host read them between the set and the step (fmusim does not; the C FMUs then
    returned the outputs of the previous inputs), and the Python damper FMU's."""
    h = 1e-5
    got = {}
    for name in (*SA, "ErsfdDamper"):
        for read_before in (True, False):
            d = driver(sa_unzipped[name], "d")
            d.initialize(**ELASTIC)
            d.set_inputs((0.75 * C1, 0.0, 3.0, 0.0))
            assert d.step(h) == 0
            previous = d.outputs()
            d.set_inputs((0.9 * C1, 0.0, 3.0, 0.0))  # 3 m/s: the ring reaches contact within the step
            at_set = d.outputs() if read_before else None
            assert d.step(h) == 2, d.texts()
            assert any("contact during the ring's step" in m for m in d.texts("discard")), d.texts()
            got[name, read_before] = d.outputs()
            if read_before:
                assert got[name, True] == at_set
            d.free()
        assert got[name, False] == got[name, True]
        assert abs(got[name, False][0] - previous[0]) > 100.0  # not the outputs of the previous inputs
    assert got[SA[0], False] == got[SA[1], False]
    assert close(got[SA[0], False], got["ErsfdDamper", False])


REFUSED = [
    (
        {"h_boss": 0.3e-3},
        (
            "no packed elastic ring",
            "h_boss: file 0.00015, requested 0.0003",
            "c1:",
            "build-fmus --ring h_boss=0.0003,",
        ),
    ),
    ({"n_per": 6}, ("n_per: file 4, requested 6", "--ring n_per=6")),
    ({"n_theta": 40}, ("grid: file Grid(n_theta=32, n_z=16), requested Grid(n_theta=40, n_z=16)",)),
    ({"backend": "surrogate"}, ("ring = 'elastic' has no surrogate (it runs its exact compiled model",)),
    ({"film": "pi"}, ("the elastic ring takes film '2pi' only; got 'pi'",)),
    ({"ring_inertia": False}, ("ring_inertia = false (the massless ring) is not in the standalone FMU",)),
    ({"k_contact": -1.0}, ("parameter k_contact = -1.0 N/m must be a finite number > 0",)),
    ({"ring_max_step": -1e-6}, ("parameter ring_max_step = -1e-06 s must be >= 0",)),
]


@pytest.mark.parametrize(("params", "words"), REFUSED, ids=[next(iter(p)) for p, _ in REFUSED])
def test_unmatched_parameters_are_refused_and_named(sa_unzipped, params, words):
    d = driver(sa_unzipped[SA[0]], "d")
    with pytest.raises(FMICallException):
        d.initialize(**{**ELASTIC, **params})
    text = " ".join(d.texts("error"))
    for w in words:
        assert w in text, text
    d.free()


def test_settable_ring_scalars_change_the_numbers(sa_unzipped):
    """k_contact, interference, contact, journal_force apply at load (no other ring file): the force
    changes with them."""
    got = []
    for extra in ({}, {"k_contact": 3e8}, {"interference": 2e-6}, {"journal_force": "total"}):
        d = driver(sa_unzipped[SA[0]], "d")
        d.initialize(**ELASTIC, **extra, **dict(zip(INPUTS, circle(0.0), strict=True)))
        for k in range(3):
            d.set_inputs(circle(k * 1e-5))
            assert d.step(1e-5) == 0, d.texts()
        got.append(d.get("Fx", "Fy", "ring_in_0"))
        d.free()
    assert len({tuple(g) for g in got}) == len(got)


def test_no_allocation_in_do_step(sa_unzipped):
    d = driver(sa_unzipped[SA[0]], "d")
    d.initialize(**ELASTIC, **dict(zip(INPUTS, circle(0.0), strict=True)))
    n_alloc = d.n_alloc
    for k in range(30):
        d.set_inputs(circle(k * 1e-6))
        assert d.step(1e-6) == 0
        d.get(*OUTPUTS, *RING)
    assert d.n_alloc == n_alloc
    d.free()


def test_the_kinematic_ring_outputs_are_the_python_fmus(sa_unzipped):
    """ring_in_k, ring_out_k of the kinematic ring (the default): max(0, x cos theta_k + y sin theta_k) and
    0, as ErsfdDamper.fmu gives them."""
    drivers = {name: driver(sa_unzipped[name], "k") for name in (SA[0], "ErsfdDamper")}
    for d in drivers.values():
        d.initialize()
    got = {name: [] for name in drivers}
    for state in [(3e-5, -2e-5, 0.02, 0.01), (-6e-5, 4e-5, -0.03, 0.05), (1e-4, 0.0, 0.0, 0.0)]:
        for name, d in drivers.items():
            d.set_inputs(state)
            assert d.step(1e-4) == 0
            got[name].append(d.get(*RING))
    c, p = np.array(got[SA[0]]), np.array(got["ErsfdDamper"])
    assert np.abs(c - p).max() <= 1e-15 * C1 and np.abs(p[:, :8]).max() > 1e-5 and not p[:, 8:].any()
    for d in drivers.values():
        d.free()


@pytest.mark.slow
def test_a_ring_packed_on_request_is_shipped_and_used(sa_unzipped, tmp_path):
    """``build_standalone(rings=[...])`` (what ``gearcosim build-fmus --ring n_per=2`` does) adds a packed
    ring for other parameters: the FMU lists it and then accepts them, with the Python FMU's numbers."""
    from fmpy import extract
    from gearcosim.builtin.standalone import build_standalone, parse_ring_set

    fmu = build_standalone(tmp_path, names=[SA[0]], rings=[parse_ring_set("n_per=2")])[SA[0]]
    unzipped = extract(str(fmu), str(tmp_path / "x"))
    assert "ersfd_ring_hboss0.20mm_nper2.gcsring" in (tmp_path / "x" / "resources" / "rings.txt").read_text()
    got = {}
    for name, where in ((SA[0], unzipped), ("ErsfdDamper", sa_unzipped["ErsfdDamper"])):
        d = driver(where, "d")
        d.initialize(**ELASTIC, n_per=2, **dict(zip(INPUTS, circle(0.0), strict=True)))
        out = []
        for k in range(10):
            d.set_inputs(circle(k * 1e-5))
            assert d.step(1e-5) == 0, d.texts()
            out.append(d.get(*OUTPUTS, *RING))
        got[name] = np.array(out)
        d.free()
    ref = got["ErsfdDamper"]
    assert np.abs(got[SA[0]][:, :2] - ref[:, :2]).max() <= 1e-9 * np.abs(ref[:, :2]).max()


def test_build_fmus_refuses_a_bad_ring_before_building(tmp_path, capsys):
    from gearcosim.cli import main as cli_main

    assert cli_main(["build-fmus", "--out", str(tmp_path), "--ring", "h_boss=0.2e-3,n_per=9"]) == 2
    err = capsys.readouterr().err
    assert (
        "gearcosim build-fmus: --ring 'h_boss=0.2e-3,n_per=9': n_per = 9 must be an integer in [1, 8]" in err
    )
    assert "Traceback" not in err and not any(tmp_path.iterdir())


def test_a_c_host_without_python_runs_the_elastic_ring(sa_unzipped, tmp_path):
    """tests/standalone/hosts/ring_host.c: the FMI 2.0 FMU's elastic ring in a process with no Python (the
    dynamic loader's log shows none loaded), the same bits as through fmpy."""
    import os
    import shutil
    import subprocess

    import fmpy
    from gearcosim.builtin.catalog import REPO_ROOT

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    exe = tmp_path / "ring_host"
    src = REPO_ROOT / "tests" / "standalone" / "hosts" / "ring_host.c"
    include = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([cc, "-O1", "-o", str(exe), str(src), f"-I{include}", "-ldl", "-lm"], check=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "LD_PRELOAD", "VIRTUAL_ENV"))}
    h, n = 1e-5, 20
    r = subprocess.run(
        [str(exe), str(sa_unzipped[SA[0]]), str(n), repr(h)],
        capture_output=True,
        text=True,
        env=env | {"LD_DEBUG": "libs"},
        timeout=120,
    )
    assert r.returncode == 0, (r.returncode, r.stdout[-2000:], r.stderr[-2000:])
    assert "freed" in r.stdout.splitlines()
    loaded = [ln for ln in r.stderr.splitlines() if "calling init:" in ln]
    assert any("ErsfdDamperStandalone.so" in ln for ln in loaded)
    assert not any("python" in ln.lower() for ln in loaded), loaded
    host = np.array(
        [[float(v) for v in ln.split()[2:]] for ln in r.stdout.splitlines() if ln.startswith("out ")]
    )
    d = driver(sa_unzipped[SA[0]], "d")
    fm = run(d, circle, h, n, False)
    d.free()
    assert host.shape == (n, 4) and np.abs(host).max() > 0
    assert np.array_equal(host, fm[:, [0, 1, 9, 17]])  # Fx, Fy, ring_in_0, ring_out_0


def test_one_implicit_step_per_communication_step_is_the_python_fmus(sa_unzipped):
    """ring_max_step = 0: the L-stable SDIRK step with Newton and line search (and its halving) per
    communication step, through both FMUs: the same forces to 1e-9 of the largest."""
    got = {}
    for name in (SA[0], "ErsfdDamper"):
        d = driver(sa_unzipped[name], "d")
        d.initialize(**ELASTIC, ring_max_step=0.0, **dict(zip(INPUTS, circle(0.0), strict=True)))
        out = []
        for k in range(4):
            d.set_inputs(circle(k * 2e-5))
            assert d.step(2e-5) == 0, d.texts()
            out.append(d.get(*OUTPUTS, *RING))
        got[name] = np.array(out)
        d.free()
    ref = got["ErsfdDamper"]
    assert np.abs(got[SA[0]][:, :2] - ref[:, :2]).max() <= 1e-9 * np.abs(ref[:, :2]).max()
    assert np.abs(got[SA[0]][:, 9:] - ref[:, 9:]).max() <= 1e-9 * np.abs(ref[:, 9:]).max()
