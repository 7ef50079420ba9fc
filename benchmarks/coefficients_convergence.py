"""Measured accuracy of the linearised damper coefficients (``ersfd.coefficients``) and the design
tables of docs/damper_coefficients.md.

Run: ``.venv/bin/python -m benchmarks.coefficients_convergence`` (prints every table quoted there; ~10 s).
The pass/fail checks of the same quantities are in tests/ersfd/test_coefficients.py.
"""

from __future__ import annotations

import math

import numpy as np
from ersfd import ERSFD, FLSFD, ERSFDParams, FLSFDParams, Grid, linearise, orbit_coefficients

P = FLSFDParams()


def _a(p: FLSFDParams) -> float:
    return p.mu * p.Rj * p.L**3 / p.c**3


def short_static(eps: float, p: FLSFDParams = P) -> np.ndarray:
    """2pi short-bearing C at rest at ``e = eps c`` along x (N s/m)."""
    return _a(p) * np.diag([math.pi * (1 + 2 * eps**2) / (1 - eps**2) ** 2.5, math.pi / (1 - eps**2) ** 1.5])


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def table_short_static() -> None:
    print("FLSFD short bearing at rest, e = eps c along x: max|C - C_exact| / max|C_exact|")
    print("film  eps   (64,8)     (128,16)   (256,32)   (512,64)   order")
    for film, half in (("2pi", 1.0), ("pi", 0.5)):
        for eps in (0.0, 0.3, 0.6, 0.9):
            errs = []
            for n in (8, 16, 32, 64):
                m = FLSFD(P, Grid(8 * n, n), film=film, approximation="short")
                errs.append(rel(linearise(m, eps * P.c, 0.0).damping, half * short_static(eps)))
            order = math.log2(errs[-2] / errs[-1])
            print(f"{film:4}  {eps:.1f}  " + "  ".join(f"{e:.3e}" for e in errs) + f"  {order:.2f}")


def table_cco() -> None:
    print(
        "\nFLSFD short bearing, centred circular orbits (forward + backward), radius eps c, 50 Hz, (256,32):"
    )
    print("film  eps   K          K_exact    C          C_exact    rel err K  rel err C")
    w = 2 * math.pi * 50.0
    z = 1 - 1 / 32**2  # the z trapezoid of the parabola, exactly
    for film in ("2pi", "pi"):
        for eps in (0.2, 0.5, 0.8):
            m = FLSFD(P, Grid(256, 32), film=film, approximation="short")
            co = orbit_coefficients(m, 0.0, 0.0, 50.0, eps * P.c, orbit="circular", n_samples=64)
            if film == "2pi":
                K, C = 0.0, _a(P) * math.pi / (1 - eps**2) ** 1.5
            else:
                K, C = 2 * _a(P) * w * eps / (1 - eps**2) ** 2, _a(P) * math.pi / (2 * (1 - eps**2) ** 1.5)
            ek = abs(co.stiffness[0, 0] - z * K) / (K if K else C * w)
            ec = abs(co.damping[0, 0] - z * C) / C
            print(
                f"{film:4}  {eps:.1f}  {co.stiffness[0, 0]:.4e} {K:.4e} {co.damping[0, 0]:.4e} {C:.4e} "
                f" {ek:.2e}   {ec:.2e}"
            )


def table_finite_length() -> None:
    print(
        "\nfull 2-D FLSFD (256,32), 2pi, eps 0.5, against the short-bearing C (z trapezoid factor included):"
    )
    print("L/D    gap")
    for L in (0.02, 0.01, 0.005):
        p = P.replace(L=L)
        co = linearise(FLSFD(p, Grid(256, 32), film="2pi"), 0.5 * p.c, 0.0)
        print(f"{L / (2 * p.Rj):.3f}  {rel(co.damping, short_static(0.5, p) * (1 - 1 / 32**2)):.3e}")


def table_steps() -> None:
    print("\nstep halving (convergence field) and a 100x smaller step, ERSFD default grid:")
    print("film  eps  beta  convergence  max rel diff to step/100")
    for film in ("pi", "2pi"):
        for eps, beta in ((0.0, 0.0), (0.5, 0.0), (0.5, 0.2), (0.9, 0.3)):
            m = ERSFD(film=film)
            c = m.params.c1
            q = (eps * c * math.cos(beta), eps * c * math.sin(beta))
            co = linearise(m, *q)
            fine = linearise(m, *q, step=co.step / 100)
            d = max(rel(fine.damping, co.damping), rel(fine.stiffness, co.stiffness))
            print(f"{film:4}  {eps:.1f}  {beta:.1f}   {co.convergence:.2e}     {d:.2e}")


def table_orbits() -> None:
    print("\nERSFD: linearised vs equivalent coefficients of line orbits (50 Hz), amplitude a:")
    print("film  eps  beta   a/c1    rel|K_eq - K|  rel|C_eq - C|")
    for film in ("2pi", "pi"):
        for eps, beta in ((0.5, 0.2), (0.0, 0.0)):
            m = ERSFD(film=film)
            c = m.params.c1
            q = (eps * c * math.cos(beta), eps * c * math.sin(beta))
            co = linearise(m, *q)
            for a in (0.05, 0.01, 0.001):
                oc = orbit_coefficients(m, *q, 50.0, a * c)
                print(
                    f"{film:4}  {eps:.1f}  {beta:.1f}  {a:6.3f}   {rel(oc.stiffness, co.stiffness):.2e}"
                    f"       {rel(oc.damping, co.damping):.2e}"
                )


def table_frequency() -> None:
    print("\nERSFD pi film about the centre: K_eq = K_ring + omega kappa; kappa (N s/m) and C_eq (N s/m):")
    print("orbit     a/c1   kappa@10Hz kappa@1kHz C_eq@10Hz  C_eq@1kHz")
    m = ERSFD()
    c = m.params.c1
    kr = linearise(m).stiffness[0, 0]
    for orbit in ("line", "circular"):
        for a in (0.1, 0.05, 0.01, 0.001):
            row = []
            for f in (10.0, 1000.0):
                oc = orbit_coefficients(m, 0.0, 0.0, f, a * c, orbit=orbit)
                row.append(((oc.stiffness[0, 0] - kr) / (2 * math.pi * f), oc.damping[0, 0]))
            print(
                f"{orbit:8}  {a:5.3f}  {row[0][0]:9.2f}  {row[1][0]:9.2f}  {row[0][1]:9.2f}  {row[1][1]:9.2f}"
            )


def table_design() -> None:
    print("\nboss height (defaults otherwise, centred, small-perturbation limit):")
    print("h_boss mm  K_ring N/m  C_pi total  inner   outer   C_2pi total  FLSFD C_pi  FLSFD C_2pi")
    ref = None
    for hb in (0.15, 0.20, 0.25, 0.30):
        p = ERSFDParams(h_boss=hb * 1e-3)
        pi = linearise(ERSFD(p))
        full = linearise(ERSFD(p, film="2pi"))
        fp = linearise(FLSFD(FLSFDParams.from_ersfd(p)))
        f2 = linearise(FLSFD(FLSFDParams.from_ersfd(p), film="2pi"))
        ref = ref or pi.damping[0, 0]
        print(
            f"{hb:.2f}       {pi.stiffness[0, 0]:.4e}  {pi.damping[0, 0]:8.1f}  "
            f"{pi.parts['inner_film'][1][0, 0]:6.1f}  {pi.parts['outer_film'][1][0, 0]:6.1f}  "
            f"{full.damping[0, 0]:8.1f}     {fp.damping[0, 0]:8.1f}    {f2.damping[0, 0]:8.1f}"
        )
    lo = linearise(ERSFD(ERSFDParams(h_boss=0.15e-3))).damping[0, 0]
    hi = linearise(ERSFD(ERSFDParams(h_boss=0.30e-3))).damping[0, 0]
    print(f"ratio C(0.15) / C(0.30) = {lo / hi:.3f} (published 5790 / 718 = {5790 / 718:.3f})")
    print("\nring thickness t (h_boss 0.20 mm): K_ring N/m")
    for t in (0.8, 0.9, 1.0):
        print(f"t = {t:.1f} mm  {linearise(ERSFD(ERSFDParams(t=t * 1e-3))).stiffness[0, 0]:.4e}")


def main() -> None:
    table_short_static()
    table_cco()
    table_finite_length()
    table_steps()
    table_orbits()
    table_frequency()
    table_design()


if __name__ == "__main__":
    main()
