"""The elastic ring in the standalone C damper FMU against the pythonfmu damper FMU: one communication step.

Run: ``.venv/bin/python -m benchmarks standalone_ring``. Builds the FMUs (if stale) into ``build/fmus``,
extracts them into ``build/bench_standalone_ring`` and drives both with ``ring = "elastic"``,
``backend = "full"``, ``film = "2pi"``, the other parameters at their defaults (h_boss = 0.20 mm,
``ring_max_step`` 2 us), on the circle eps 0.5 at 5000 rpm, through fmpy's ``FMU2Slave`` methods (what
``gearcosim.cosim.FmuUnit`` calls): per step ``setReal`` (4 inputs), ``doStep``, ``getReal`` (the 9 film
outputs). Two communication steps: 8 us (the series quickstart's: 4 explicit ring sub-steps of 2 us) and
0.6 us (20 000 steps a turn: one sub-step). Blocks of the two FMUs interleave within each repeat (load
from other processes affects both alike); reported: the medians per step and the ratio python / C, in one
run. Writes ``benchmarks/results/standalone_ring.json``.
"""

from __future__ import annotations

import json
import math
import platform
import statistics
import time
from pathlib import Path

REPEATS = 7
STEPS = {8e-6: 100, 6e-7: 200}  # communication step (s) -> steps per block
PARAMS = {"ring": "elastic", "backend": "full", "film": "2pi"}
INPUTS = ("x", "y", "vx", "vy")
OUTPUTS = ("Fx", "Fy", "eps", "beta", "h_min", "p_max_inner", "p_max_outer", "Fx_outer", "Fy_outer")
PAIR = ("ErsfdDamperStandalone", "ErsfdDamper")
C1, OMEGA, EPS = 2e-4, 5000 * 2 * math.pi / 60, 0.5


def _circle(t: float) -> list[float]:
    a = EPS * C1
    c, s = math.cos(OMEGA * t), math.sin(OMEGA * t)
    return [a * c, a * s, -a * OMEGA * s, a * OMEGA * c]


class _Runner:
    """One FMU through fmpy's FMU2Slave, initialised on the circle; ``block(n, h)`` takes n steps."""

    def __init__(self, unzipdir: Path) -> None:
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave

        md = read_model_description(str(unzipdir))
        self.vr = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=str(unzipdir),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="bench",
        )
        f = self.fmu
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        for name, value in PARAMS.items():
            f.setString([self.vr[name].valueReference], [value])
        self.ins = [self.vr[n].valueReference for n in INPUTS]
        self.outs = [self.vr[n].valueReference for n in OUTPUTS]
        f.setReal(self.ins, _circle(0.0))
        f.exitInitializationMode()
        self.t = 0.0

    def block(self, n: int, h: float) -> None:
        f, t = self.fmu, self.t
        for _ in range(n):
            f.setReal(self.ins, _circle(t))
            f.doStep(t, h)
            f.getReal(self.outs)
            t += h
        self.t = t

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def main() -> dict:
    from fmpy import extract
    from gearcosim.builtin import build_fmu, build_standalone
    from gearcosim.builtin.catalog import REPO_ROOT

    out = REPO_ROOT / "build" / "fmus"
    fmus = build_standalone(out, names=[PAIR[0]])
    fmus[PAIR[1]] = build_fmu(PAIR[1], out)
    work = REPO_ROOT / "build" / "bench_standalone_ring"
    unzipped = {n: Path(extract(str(fmus[n]), str(work / n))) for n in PAIR}
    results: dict = {"platform": platform.platform(), "repeats": REPEATS, "steps": {}}
    for h, n in STEPS.items():
        runners = {name: _Runner(unzipped[name]) for name in PAIR}
        for r in runners.values():  # warm-up (the numba cache of the Python FMU, first allocations)
            r.block(5, h)
        times: dict[str, list[float]] = {name: [] for name in PAIR}
        for _ in range(REPEATS):
            for name, r in runners.items():
                t0 = time.perf_counter()
                r.block(n, h)
                times[name].append((time.perf_counter() - t0) / n)
        for r in runners.values():
            r.close()
        med = {name: statistics.median(v) for name, v in times.items()}
        ratio = med[PAIR[1]] / med[PAIR[0]]
        results["steps"][f"{h:g}"] = {
            "standalone_us": 1e6 * med[PAIR[0]],
            "pythonfmu_us": 1e6 * med[PAIR[1]],
            "ratio": ratio,
            "samples_us": {k: [1e6 * x for x in v] for k, v in times.items()},
        }
        print(
            f"h = {h:g} s: standalone {1e6 * med[PAIR[0]]:.0f} us, pythonfmu {1e6 * med[PAIR[1]]:.0f} us "
            f"per step (set + doStep + get), ratio {ratio:.2f}"
        )
    dest = Path(__file__).parent / "results" / "standalone_ring.json"
    dest.write_text(json.dumps(results, indent=2) + "\n")
    return results


if __name__ == "__main__":
    main()
