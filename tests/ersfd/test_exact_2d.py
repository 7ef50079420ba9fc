"""2-D FD solution of one cavity against the exact (double sine series) solution of the Poisson problem.

Uniform film ``H = 1`` and uniform squeeze velocity ``g`` in one cavity of the ERSFD inner film
(others unloaded): ``P_tt + Lam P_zz = g`` on ``[0, a] x [-1/2, 1/2]`` with ``P = 0`` on the edges,
whose solution is ``P = sum_{m,n odd} -g_mn / (pi^2 ((m/a)^2 + (n/b)^2)) sin(m pi t/a) sin(n pi y/b)``
with ``y = (zeta + 1/2) / sqrt(Lam)``, ``b = 1 / sqrt(Lam)``, ``g_mn = 16 g / (pi^2 m n)``. This checks
the layout, the axial scaling Lam = (R/L)^2, the pressure scale 12 mu R^2 / c^3 and the force integral
``-int int p cos(theta) R dtheta dz`` independently of the closed forms, at second order.
"""

import math

import numpy as np
import pytest
from ersfd import ERSFD, ERSFDParams, Grid
from ersfd_testkit import observed_orders


def exact_force(p: ERSFDParams, g: float, phi: float, a: float, n_terms: int = 2001):
    """Force (N) of the series solution on the cavity ``theta in [phi, phi + a]`` (analytic integrals)."""
    lam = (p.Rj / p.L) ** 2
    b = 1.0 / math.sqrt(lam)
    m = np.arange(1, n_terms, 2, dtype=float)[:, None]
    n = np.arange(1, n_terms, 2, dtype=float)[None, :]
    pmn = -(16 * g / (math.pi**2 * m * n)) / (math.pi**2 * ((m / a) ** 2 + (n / b) ** 2))
    iz = 2 * b / (n * math.pi) * math.sqrt(lam)  # int sin(n pi y / b) dzeta, dzeta = sqrt(Lam) dy
    k = m[:, 0] * math.pi / a  # > 1: the cavity is shorter than pi
    kp, km = k + 1.0, k - 1.0
    # int_0^a sin(k t) cos(t + phi) dt and int_0^a sin(k t) sin(t + phi) dt
    ic = 0.5 * ((math.cos(phi) - np.cos(kp * a + phi)) / kp + (math.cos(phi) - np.cos(km * a - phi)) / km)
    is_ = 0.5 * ((np.sin(km * a - phi) + math.sin(phi)) / km - (np.sin(kp * a + phi) - math.sin(phi)) / kp)
    load = np.sum(pmn * iz, axis=1)
    scale = -12 * p.mu * p.Rj**2 / p.c1**3 * p.Rj * p.L
    return scale * float(np.sum(load * ic)), scale * float(np.sum(load * is_))


@pytest.mark.parametrize("n_boss", [8, 4])
def test_single_cavity_against_series(n_boss):
    p = ERSFDParams(n_boss=n_boss)
    g = 1e-3  # m/s
    errs = []
    for k in (1, 2, 4, 8):
        m = ERSFD(p, grid=Grid(8 * k, 4 * k), film="2pi")
        lay = m.inner_layout
        n_cav, n_i = lay.interior.shape
        gg = np.zeros((n_cav, n_i))
        gg[0] = g
        out = m.inner.solve(np.full((n_cav, n_i), p.c1), np.full(lay.theta_mid.shape, p.c1), gg)
        ex = exact_force(p, g, lay.theta_node[0, 0], lay.theta_node[0, -1] - lay.theta_node[0, 0])
        errs.append(math.hypot(out.Fx - ex[0], out.Fy - ex[1]) / math.hypot(*ex))
    orders = observed_orders(errs)
    assert all(1.9 < o < 2.1 for o in orders), (errs, orders)
    assert errs[-1] < 2e-3
