"""Measured: how continuous the elastic ring's force is along driven orbits, and its convergence.

Run: ``.venv/bin/python -m benchmarks.elastic_ring_continuity [--k-contact K] [--n-per N]
[--interference I] [--inertia yes|no] [--orbit circle|line|both]`` (prints the figures quoted in
docs/ersfd.md "Elastic ring"). Two orbits at
5000 rpm, eps 0.5: a centred circle and a line through the centre (along x). Each is driven from a
state without start-up transient (the circle: half a turn at 400 samples a turn first; the line: from
its turning point, where the journal is at rest and the static ring is the ring's state), then sampled
at 20 000 samples a turn over the span where every boss switches once (the circle: an eighth of a
turn, its symmetry period; the line: +-1/80 turn about the centre). Reported: the largest change of
the force between two samples over the largest force (the issue's criterion, for the inner film force
and for the total force on the journal), and the median change. The pass/fail checks of the same
properties are in tests/ersfd/test_elastic_ring.py.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from ersfd.elastic_ring import ElasticERSFD, ElasticRingParams
from ersfd.ring_dynamics import drive

RPM = 5000.0
EPS = 0.5
PER_TURN = 20000


def _measure(model, orbit, t, k0):
    out = drive(model, orbit, t)
    inner = np.c_[out["Fx"] - out["Fx_ring"], out["Fy"] - out["Fy_ring"]]
    total = np.c_[out["Fx"], out["Fy"]]
    res = {}
    for name, F in (("inner", inner), ("total", total)):
        fmax = float(np.max(np.hypot(F[:, 0], F[:, 1])))
        dF = np.hypot(*np.diff(F[k0:], axis=0).T)
        res[name] = (float(dF.max()) / fmax, float(np.median(dF)) / fmax, fmax)
    return res


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k-contact", type=float, default=ElasticRingParams.k_contact)
    ap.add_argument("--interference", type=float, default=ElasticRingParams.interference)
    ap.add_argument("--n-per", type=int, default=ElasticRingParams.n_per)
    ap.add_argument("--orbit", choices=("circle", "line", "both"), default="both")
    ap.add_argument("--inertia", choices=("yes", "no"), default="yes" if ElasticRingParams.inertia else "no")
    a = ap.parse_args(argv)
    ring = ElasticRingParams(
        k_contact=a.k_contact, interference=a.interference, n_per=a.n_per, inertia=a.inertia == "yes"
    )
    model = ElasticERSFD(ring=ring, journal_force="total")
    omega = RPM * 2 * math.pi / 60
    period = 2 * math.pi / omega
    amp = EPS * model.params.c1
    print(
        f"k_contact = {ring.k_contact:.3g} N/m, interference = {ring.interference:.3g} m, "
        f"n_per = {ring.n_per}, inertia = {ring.inertia}"
    )
    if a.orbit in ("circle", "both"):

        def circle(t):
            c, s = math.cos(omega * t), math.sin(omega * t)
            return amp * c, amp * s, -amp * omega * s, amp * omega * c

        lead = np.linspace(0.0, period / 2, 201)[:-1]
        fine = np.linspace(period / 2, period / 2 + period / 8, PER_TURN // 8 + 1)
        t0 = time.perf_counter()
        r = _measure(model, circle, np.r_[lead, fine], lead.size)
        _print("circle", r, time.perf_counter() - t0)
    if a.orbit in ("line", "both"):

        def line(t):
            return amp * math.sin(omega * t), 0.0, amp * omega * math.cos(omega * t), 0.0

        w = period / 80
        lead = np.linspace(-period / 4, -w, 101)[:-1]
        fine = np.linspace(-w, w, PER_TURN // 40 + 1)
        t0 = time.perf_counter()
        r = _measure(model, line, np.r_[lead, fine], lead.size)
        _print("line", r, time.perf_counter() - t0)


def _print(name, r, wall):
    for part, (mx, med, fmax) in r.items():
        print(
            f"{name:6} {part:5}: largest change {100 * mx:.3f} % of the largest force ({fmax:.2f} N), "
            f"median {100 * med:.4f} %  [{wall:.0f} s]"
        )


if __name__ == "__main__":
    main()
