"""The tensor-product Gaussian RBF core: exactness, convergence, conditioning, window truncation."""

import numpy as np
import pytest
from ersfd.surrogate_rbf import angle_axis, choose_window, even_axis, fit_tensor_rbf, kernel_matrix, to_even


def _f(x, phi):
    """Smooth test function of a bounded coordinate x in [0, 1] and an angle."""
    return np.stack([np.sin(3 * x) * np.cos(phi) + x**2, np.exp(x) * np.sin(2 * phi)], axis=-1)


def _fit(n, width=1.3, tau=1e-13):
    axes = (even_axis(n, width), angle_axis(2 * n, width))
    x = 0.5 * (1 - np.cos(np.pi * axes[0].nodes))
    X, P = np.meshgrid(x, axes[1].nodes, indexing="ij")
    return fit_tensor_rbf(axes, _f(X, P), tau=tau)


def _max_err(rbf, n=3000, seed=0):
    rng = np.random.default_rng(seed)
    x, phi = rng.random(n), rng.uniform(-np.pi, np.pi, n)
    return np.abs(rbf.evaluate(to_even(x), phi, full=True) - _f(x, phi)).max()


def test_interpolates_the_training_nodes():
    rbf = _fit(9)
    a0, a1 = rbf.axes
    S, P = np.meshgrid(a0.nodes, a1.nodes, indexing="ij")
    X = 0.5 * (1 - np.cos(np.pi * S))
    pred = rbf.evaluate(S.ravel(), P.ravel(), full=True)
    assert np.abs(pred - _f(X, P).reshape(-1, 2)).max() < 1e-9


def test_converges_fast_without_boundary_error():
    """The cosine map makes the bounded axis periodic: errors fall by orders of magnitude per doubling,
    uniformly up to the ends of the interval (a plain Gaussian interpolant stalls at the ends)."""
    e = [_max_err(_fit(n, width=1.7)) for n in (6, 11, 21)]
    assert e[1] < e[0] / 30 and e[2] < e[1] / 30, e
    assert e[2] < 1e-7


def test_condition_number_is_that_of_the_kronecker_matrix():
    rbf = _fit(6, width=1.3)
    a0, a1 = rbf.axes
    A = np.kron(kernel_matrix(a0, a0.centres), kernel_matrix(a1, a1.centres))
    assert rbf.cond == pytest.approx(np.linalg.cond(A), rel=1e-6)


def test_regularisation_bounds_the_effective_condition_number():
    tau = 1e-4
    rbf = _fit(11, width=2.2, tau=tau)
    assert rbf.cond > 1e9  # ill-conditioned design ...
    assert rbf.cond_eff <= 1.0001 / tau**2 < rbf.cond  # ... solved with a bounded effective condition


def test_window_truncation_stays_within_tolerance():
    rbf = _fit(11, width=1.3)
    rng = np.random.default_rng(1)
    s, phi = to_even(rng.random(500)), rng.uniform(-np.pi, np.pi, 500)
    narrow = choose_window(rbf, (s, phi), 1e-6)
    assert narrow.window[0] < rbf.window[0]
    assert np.abs(narrow.evaluate(s, phi) - rbf.evaluate(s, phi, full=True)).max() <= 1e-6
