"""Run an SSP file in Ecos and store a few variables after every step (a test helper script).

``python ecos_ssp_run.py --step=S FILE.ssp N_STEPS OUT.npy UNIT.VAR [UNIT.VAR ...]``: loads the file
with ``ecospy.EcosSimulation(step_size=S, ssp_path=FILE)`` (Ecos takes the step as an argument, not
from the file), applies the parameter set ``initialValues`` (gearcosim export-ssp names every
component's set so), takes N_STEPS steps and saves the values (N_STEPS x n) to OUT.npy. Run in its own
process: the host loads the FMUs as a user's simulator would, with nothing of ours imported.
"""

from __future__ import annotations

import sys

import numpy as np
from ecospy import EcosSimulation


def main(argv: list[str]) -> int:
    step = float(argv.pop(0).split("=", 1)[1])
    ssp, n_steps, out, *variables = argv
    ids = ["::".join(v.split(".", 1)) for v in variables]
    with EcosSimulation(step_size=step, ssp_path=ssp) as sim:
        if sim.init(parameter_set="initialValues") is False:
            print("Ecos: init failed", file=sys.stderr)
            return 1
        rows = []
        for _ in range(int(n_steps)):
            sim.step()
            rows.append([sim.get_real(i) for i in ids])
        sim.terminate()
    np.save(out, np.array(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
