"""Measured: how many numbers describe a cavity's film thickness with the elastic ring.

Run: ``.venv/bin/python -m benchmarks.elastic_film_profiles``. A surrogate of the films tabulates
their forces over the film geometry; with the kinematic ring the geometry is fixed by the journal's
position (two numbers), with the elastic ring every cavity's thickness profile also carries the
ring's deflection. This drives the elastic ring (the default: with its mass, ``n_per = 4``) along
centred circular orbits at eps 0.3, 0.6 and 0.85, 5000 rpm, for one and a half turns, and collects
every cavity's normalised thickness ``h / c`` at its interior nodes over the last turn (inner and outer
films). Reported per film: the singular values of the profiles (mean removed) relative to the first,
and the largest residual of least-squares Legendre fits of degree 2-8 over the cavity: the inputs a
per-cavity table would need. Writes ``benchmarks/results/elastic_film_profiles.json``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from ersfd.elastic_ring import ElasticERSFD
from ersfd.ring_dynamics import drive

OUT = Path(__file__).parent / "results" / "elastic_film_profiles.json"


def profiles(model: ElasticERSFD, eps_list=(0.3, 0.6, 0.85), rpm: float = 5000.0, n: int = 600):
    """The inner and outer cavities' normalised thickness profiles ``(samples x cavities, nodes)``."""
    p = model.params
    w = rpm * 2 * math.pi / 60
    period = 2 * math.pi / w
    inner, outer = [], []
    for eps in eps_list:
        e = eps * p.c1

        def orbit(t, e=e):
            return (
                e * math.cos(w * t),
                e * math.sin(w * t),
                -e * w * math.sin(w * t),
                e * w * math.cos(w * t),
            )

        t = np.linspace(0.0, 1.5 * period, n)
        out = drive(model, orbit, t, substeps=2)
        for i in range(n // 3, n, 4):  # the last turn
            x, y, _, _ = orbit(t[i])
            (h1, _), (h2, _), _ = model._films_at(x, y, out["d"][i])
            inner.append(h1 / p.c1)
            outer.append(h2 / p.c2)
    return np.concatenate(inner), np.concatenate(outer)


def measures(H: np.ndarray) -> dict:
    """Relative singular values and the Legendre fits' largest residual (of ``h / c``)."""
    s = np.linalg.svd(H - H.mean(axis=0), compute_uv=False)
    xi = np.linspace(-1.0, 1.0, H.shape[1])
    fits = {}
    for deg in (2, 4, 6, 8):
        V = np.polynomial.legendre.legvander(xi, deg)
        c, *_ = np.linalg.lstsq(V, H.T, rcond=None)
        fits[str(deg)] = float(np.abs(H.T - V @ c).max())
    return {
        "profiles": int(H.shape[0]),
        "nodes": int(H.shape[1]),
        "h_over_c_range": [float(H.min()), float(H.max())],
        "singular_values_rel": [float(v) for v in (s / s[0])[:12]],
        "modes_to_1e-4": int(np.argmax(s / s[0] < 1e-4)),
        "legendre_max_residual": fits,
    }


def main() -> dict:
    model = ElasticERSFD(film="2pi")
    inner, outer = profiles(model)
    out = {"inner": measures(inner), "outer": measures(outer)}
    for film, m in out.items():
        print(
            f"{film}: {m['profiles']} profiles, h/c {m['h_over_c_range'][0]:.3f}-"
            f"{m['h_over_c_range'][1]:.3f}; "
            f"{m['modes_to_1e-4']} modes to 1e-4 of the first singular value; Legendre residual "
            + ", ".join(f"deg {k}: {v:.2e}" for k, v in m["legendre_max_residual"].items())
        )
    OUT.write_text(json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
