"""The C surrogate evaluation (fmus/ersfd_standalone/src/gcs_ersfd_surrogate.c) against the compiled Python
one, ``ersfd.surrogate_nb.eval_all_nb`` and ``h_min_nb``, on the same packed arrays.

Every shipped surrogate (pi and 2pi films, h_boss = 0.15 / 0.20 / 0.25 mm), both ``journal_force``
settings, 4000 random states each: positions up to 1.3 eps_max (beyond the training range the position is
clamped onto eps_max), zero velocity, the centred journal, attitudes exactly on the boss axes and midway
(the fold's edges), tiny and large speeds.

Tolerance 1e-12 relative, each output group against its own scale at that state: the journal force against
``|(Fx, Fy)|``, the outer film force against ``|(Fx_outer, Fy_outer)|``, the two peak pressures against the
larger of them. The Python side sums the RBF windows with fastmath (reassociation, fused multiply-add),
the C side in plain order, so the learnt outputs agree to rounding, not bit for bit; a relative error
against a component that cancels to nearly zero would measure that cancellation, not the port. What is
computed, not learnt, agrees exactly (eps, the clamped position, h_min) or to one rounding of a libm
function (beta, the ring force).
"""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from ersfd import surrogate
from ersfd.surrogate_nb import eval_many_nb, h_min_many_nb

SHIPPED = sorted(surrogate.DATA_DIR.glob("*.npz"))
RTOL = 1e-12
P = ctypes.POINTER(ctypes.c_double)


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(P)


def c_eval(kernel, X: np.ndarray, packed: np.ndarray, geo: np.ndarray, pairs: bool = True) -> np.ndarray:
    """The 13 outputs of eval_all_nb and h_min (column 13) from the C kernel, shape (n, 14); ``pairs``: with
    the rearranged weights (what the FMU uses) or without."""
    X = np.ascontiguousarray(X, dtype=np.float64)
    out = np.zeros((X.shape[0], 14))
    work = np.zeros(6 * int(geo[4]))
    table = np.zeros(kernel.gcs_h_min_table_size(_ptr(geo)))
    kernel.gcs_h_min_prepare(_ptr(geo), _ptr(table))
    paired = np.zeros(max(1, kernel.gcs_pairs_size(_ptr(packed))))
    kernel.gcs_pairs_prepare(_ptr(packed), _ptr(paired))
    pp = _ptr(paired) if pairs else None
    kernel.gcs_eval_many(_ptr(X), X.shape[0], _ptr(packed), _ptr(geo), _ptr(table), pp, _ptr(work), _ptr(out))
    return out


def states(sur, n: int, seed: int) -> np.ndarray:
    """Random journal states [x, y, vx, vy] with the special cases of the module docstring."""
    rng = np.random.default_rng(seed)
    p = sur.params
    r = rng.uniform(0.0, 1.3 * sur.eps_max, n) * p.c1
    th = rng.uniform(-math.pi, math.pi, n)
    speed = 10.0 ** rng.uniform(-12, 1, n)  # m/s
    phi = rng.uniform(-math.pi, math.pi, n)
    X = np.column_stack([r * np.cos(th), r * np.sin(th), speed * np.cos(phi), speed * np.sin(phi)])
    k = n // 10
    X[:k, 2:] = 0.0  # zero velocity
    X[k : 2 * k, :2] = 0.0  # centred journal, moving
    edges = p.theta0 + p.gamma * rng.integers(-2 * p.n_boss, 2 * p.n_boss, k)  # boss axes and midway
    X[2 * k : 3 * k, 0] = r[:k] * np.cos(edges)
    X[2 * k : 3 * k, 1] = r[:k] * np.sin(edges)
    X[3 * k, :2] = (sur.eps_max * p.c1, 0.0)  # exactly on eps_max
    return X


@pytest.mark.parametrize("journal_force", ["inner", "total"])
@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_c_evaluation_equals_eval_all_nb(kernel, path, journal_force):
    sur = surrogate.load(path).configured(journal_force=journal_force)
    packed, geo = np.ascontiguousarray(sur.packed()), np.ascontiguousarray(sur._geometry())
    X = states(sur, 4000, seed=len(path.stem) + (journal_force == "total"))
    ref = eval_many_nb(X, packed)
    ref_h = h_min_many_nb(np.ascontiguousarray(ref[:, 11]), np.ascontiguousarray(ref[:, 12]), geo)
    got = c_eval(kernel, X, packed, geo)
    assert ref[:, 10].any() and not ref[:, 10].all()  # some states were clamped onto eps_max
    plain = c_eval(kernel, X, packed, geo, pairs=False)  # the weights as packed, not rearranged

    for c in (got, plain):

        def rel(cols, scale, c=c):
            err = np.abs(c[:, cols] - ref[:, cols]).max(axis=1)
            return np.where(scale > 0, err / np.where(scale > 0, scale, 1.0), err)

        force = rel([0, 1], np.hypot(ref[:, 0], ref[:, 1]))
        outer = rel([6, 7], np.hypot(ref[:, 6], ref[:, 7]))
        pmax = rel([4, 5], ref[:, 4:6].max(axis=1))
        assert max(force.max(), outer.max(), pmax.max()) <= RTOL, (force.max(), outer.max(), pmax.max())
    # zero velocity: zero film force exactly (homogeneity), in both
    still = (X[:, 2] == 0) & (X[:, 3] == 0)
    assert still.sum() >= 400
    film = [4, 5, 6, 7] + ([] if journal_force == "total" else [0, 1])
    assert (got[still][:, film] == 0).all() and (ref[still][:, film] == 0).all()
    # computed, not learnt
    for col in (2, 10, 11, 12):  # eps, saturated, x_used, y_used
        assert np.array_equal(got[:, col], ref[:, col]), col
    assert np.array_equal(got[:, 13], ref_h)  # h_min
    assert np.allclose(got[:, 3], ref[:, 3], rtol=1e-15, atol=1e-15)  # beta
    ring = np.hypot(ref[:, 8], ref[:, 9])
    assert (np.abs(got[:, 8:10] - ref[:, 8:10]).max(axis=1) <= 1e-15 * ring + 1e-300).all()


def test_packed_array_checks_refuse_broken_arrays(kernel):
    sur = surrogate.shipped(0.20e-3, "pi")
    packed, geo = np.ascontiguousarray(sur.packed()), np.ascontiguousarray(sur._geometry())
    assert kernel.gcs_packed_problem(_ptr(packed), packed.size) is None
    assert kernel.gcs_geometry_problem(_ptr(geo), geo.size) is None
    assert b"past the end" in kernel.gcs_packed_problem(_ptr(packed), packed.size // 2)
    assert b"header" in kernel.gcs_packed_problem(_ptr(packed), 10)
    bad = packed.copy()
    bad[0] = 2.0  # another packed format
    assert b"format" in kernel.gcs_packed_problem(_ptr(bad), bad.size)
    bad = packed.copy()
    bad[16 + 4] = -1.0  # a negative window
    assert b"axis descriptor" in kernel.gcs_packed_problem(_ptr(bad), bad.size)
    assert b"length" in kernel.gcs_geometry_problem(_ptr(geo), geo.size - 1)
    bad = geo.copy()
    bad[7 + 2 * 8 + 2 * int(geo[5])] = 99.0  # an inner node pointing at boss 99 of 8
    assert b"boss index" in kernel.gcs_geometry_problem(_ptr(bad), bad.size)


@pytest.mark.parametrize("h_boss", [0.15e-3, 0.20e-3, 0.25e-3])
def test_h_min_visits_fewer_nodes_and_finds_the_same_minimum(kernel, h_boss):
    """gcs_h_min skips grid nodes that cannot hold the minimum (docstring there); the minimum must still be
    h_min_nb's bit for bit, also for journals exactly on a node's angle, on a boss axis and at the centre."""
    sur = surrogate.shipped(h_boss, "pi")
    packed, geo = np.ascontiguousarray(sur.packed()), np.ascontiguousarray(sur._geometry())
    rng = np.random.default_rng(11)
    n_b, n_in = int(geo[4]), int(geo[5])
    node_angles = np.arctan2(
        geo[7 + 2 * n_b + n_in : 7 + 2 * n_b + 2 * n_in], geo[7 + 2 * n_b : 7 + 2 * n_b + n_in]
    )
    th = np.concatenate(
        [rng.uniform(-np.pi, np.pi, 12000), rng.choice(node_angles, 4000), np.arange(16) * np.pi / 8]
    )
    r = sur.params.c1 * 0.9 * np.sqrt(rng.uniform(0, 1, th.size))
    r[:10] = 0.0
    X = np.column_stack([r * np.cos(th), r * np.sin(th), np.zeros((th.size, 2))])
    got = c_eval(kernel, X, packed, geo)[:, 13]
    ref = h_min_many_nb(np.ascontiguousarray(X[:, 0]), np.ascontiguousarray(X[:, 1]), geo)
    assert np.array_equal(got, ref)
