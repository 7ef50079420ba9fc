"""The fast solver equals the assembled 5-point FD system (spsolve reference); default grid accuracy."""

import math

import numpy as np
import pytest
from ersfd import ERSFD, FLSFD, ERSFDParams, Grid
from ersfd.reynolds import solve_modes
from ersfd_testkit import orbit_state

STATES = [(1.2e-4, 5e-5, 0.01, -0.03), (-1.7e-4, 0.4e-4, -0.2, 0.05), (0.0, 0.0, 0.0, 0.01)]


@pytest.mark.parametrize("film", ["pi", "2pi"])
@pytest.mark.parametrize("n_boss", [8, 4])
def test_ersfd_equals_assembled_reference(reference, film, n_boss):
    m = ERSFD(ERSFDParams(n_boss=n_boss), grid=Grid(16, 10), film=film)
    for st in STATES:
        ref = reference.ersfd_reference(m, *st)
        r = m.evaluate(*st)
        scale = max(abs(ref["Fx"]), abs(ref["Fy"]), abs(ref["Fx_outer"]), abs(ref["Fy_outer"]))
        for k, v in ref.items():
            assert abs(getattr(r, k) - v) <= 1e-9 * scale * (1 if k[0] == "F" else 1e4), k


@pytest.mark.parametrize("film", ["pi", "2pi"])
def test_flsfd_equals_assembled_reference(reference, film):
    m = FLSFD(grid=Grid(48, 10), film=film)
    for st in STATES:
        ref = reference.flsfd_reference(m, *st)
        r = m.evaluate(*st)
        assert r.Fx == pytest.approx(ref["Fx"], rel=1e-9, abs=1e-12)
        assert r.Fy == pytest.approx(ref["Fy"], rel=1e-9, abs=1e-12)
        assert r.p_max_inner == pytest.approx(ref["p_max_inner"], rel=1e-9)


@pytest.mark.parametrize("periodic", [False, True])
def test_batched_thomas_against_dense(periodic):
    rng = np.random.default_rng(3)
    n, m = 23, 4
    lo, up = rng.uniform(0.5, 1.5, n), rng.uniform(0.5, 1.5, n)
    if not periodic:
        lo[[0, 11]] = 0.0  # two blocks: no coupling across index 10/11
        up[[10, n - 1]] = 0.0
    dg0 = -(lo + up) - 0.1
    h3 = rng.uniform(0.2, 2.0, n)
    lam = np.array([0.0, 1.0, 10.0, 300.0])
    rhs = rng.normal(size=(m, n))
    x = solve_modes(lo, up, dg0, h3, lam, rhs, periodic)
    for k in range(m):
        A = np.diag(dg0 - lam[k] * h3)
        for i in range(n):
            if i > 0:
                A[i, i - 1] = lo[i]
            if i < n - 1:
                A[i, i + 1] = up[i]
        if periodic:
            A[0, n - 1], A[n - 1, 0] = lo[0], up[n - 1]
        np.testing.assert_allclose(x[k], np.linalg.solve(A, rhs[k]), rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("kind", ["ersfd", "flsfd"])
@pytest.mark.parametrize("film", ["pi", "2pi"])
def test_default_grid_meets_one_percent(kind, film):
    """Default grid within 1 % of the Richardson extrapolation of two fine grids (eps to 0.95)."""
    cls = ERSFD if kind == "ersfd" else FLSFD
    fine = [Grid(96, 48), Grid(192, 96)] if kind == "ersfd" else [Grid(384, 48), Grid(768, 96)]
    models = [cls(film=film)] + [cls(grid=g, film=film) for g in fine]
    assert models[0].grid == cls.default_grid
    worst = 0.0
    for eps in (0.1, 0.5, 0.8, 0.95):
        for beta in (0.0, 0.2):
            st = orbit_state(eps, beta, 2e-4)
            f = [np.array(mm.forces(*st)) for mm in models]
            ref = f[2] + (f[2] - f[1]) / 3
            worst = max(worst, np.linalg.norm(f[0] - ref) / np.linalg.norm(ref))
    assert worst < 0.01, worst
    assert math.isfinite(worst)
