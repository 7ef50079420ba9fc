"""The shipped surrogates: they load for their parameters and meet the accuracy figure on held-out states.

Reduced held-out set for CI (60 states x 12 velocity directions for the local scale); the full check is
``gearcosim surrogate check --set h_boss_mm=H`` (numbers in docs/surrogate.md).
"""

import numpy as np
import pytest
from ersfd import ERSFD, ERSFDParams
from ersfd.surrogate import DATA_DIR, SurrogateMismatch, for_params, shipped, shipped_path
from ersfd.surrogate_check import accuracy, random_states

H_BOSS = (0.15e-3, 0.20e-3, 0.25e-3)


@pytest.mark.parametrize("h", H_BOSS)
def test_shipped_file_exists_is_small_and_matches_its_parameters(h):
    path = shipped_path(h)
    assert path.exists() and path.stat().st_size < 1_000_000
    sur = shipped(h)
    assert sur.params == ERSFDParams(h_boss=h) and sur.film == "pi" and sur.grid == ERSFD.default_grid
    assert for_params(ERSFDParams(h_boss=h)).hash == sur.hash  # the lookup finds it without training


@pytest.mark.parametrize("h", H_BOSS)
def test_shipped_accuracy_against_the_full_model(h):
    sur = shipped(h)
    full = ERSFD(sur.params, grid=sur.grid, film="pi")
    acc = accuracy(sur, full, n_states=60, n_dirs=12, seed=101)
    assert acc["inner"]["max"] <= 5e-3, acc
    assert acc["h_min_max_abs_diff"] == 0.0  # computed exactly, not learnt


def test_exact_parts_equal_the_full_model():
    sur = shipped(0.20e-3).configured(journal_force="total")
    full = ERSFD(sur.params, grid=sur.grid, film="pi", journal_force="total")
    X = random_states(20, sur.params.c1, sur.eps_max, seed=5)
    rs, rf = sur.evaluate_many(X), full.evaluate_many(X)
    assert np.allclose(rs.Fx_ring, rf.Fx_ring, rtol=1e-12, atol=1e-9)
    assert np.allclose(rs.Fy_ring, rf.Fy_ring, rtol=1e-12, atol=1e-9)
    assert np.array_equal(rs.h_min, rf.h_min)
    assert np.allclose(rs.eps, rf.eps, rtol=1e-14) and np.allclose(rs.beta, rf.beta, rtol=1e-14)
    # total = inner + outer + ring: the scale of the total force is the ring's
    scale = np.abs(rf.Fx_ring).max()
    assert np.abs(rs.Fx - rf.Fx).max() <= 5e-3 * scale


def test_shipped_2pi_if_present():
    path = shipped_path(0.20e-3, "2pi")
    if not path.exists():
        pytest.skip("2pi surrogate not shipped")
    sur = shipped(0.20e-3, "2pi")
    acc = accuracy(sur, ERSFD(sur.params, film="2pi"), n_states=40, n_dirs=8, seed=7)
    assert acc["inner"]["max"] <= 5e-3


def test_other_parameters_are_refused_with_the_difference():
    with pytest.raises(SurrogateMismatch, match=r"L: file 0\.02, requested 0\.03"):
        for_params(ERSFDParams(L=0.03), cache_dir=DATA_DIR / "no-such-cache")
