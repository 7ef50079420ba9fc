"""Run an SSP file in libcosim and store a few variables after every step (a test helper script).

``python libcosim_ssp_run.py [--step=S] FILE.ssp N_STEPS OUT.npy UNIT.VAR [UNIT.VAR ...]``: loads the
file with ``CosimExecution.from_ssp_file`` (its DefaultExperiment gives the fixed step, or ``--step``
in seconds, whole nanoseconds), takes N_STEPS steps and saves the values (N_STEPS x n) to OUT.npy.
Run in its own process: a host loads the FMUs as a user's
simulator would, with nothing of ours imported.
"""

from __future__ import annotations

import sys

import numpy as np
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver


def main(argv: list[str]) -> int:
    step = float(argv.pop(0).split("=", 1)[1]) if argv[0].startswith("--step=") else None
    ssp, n_steps, out, *variables = argv
    log_output_level(CosimLogLevel.ERROR)
    ex = (
        CosimExecution.from_ssp_file(ssp, step_size=round(step * 1e9))
        if step
        else CosimExecution.from_ssp_file(ssp)
    )
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(obs)
    slaves = {s.name.decode(): s.index for s in ex.slave_infos()}
    refs = {n: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for n, i in slaves.items()}
    wanted = [(slaves[u], refs[u][v]) for u, v in (x.split(".", 1) for x in variables)]
    rows = []
    for _ in range(int(n_steps)):
        if not ex.step():
            print(f"libcosim step failed: {ex.status()}", file=sys.stderr)
            return 1
        rows.append([obs.last_real_values(i, [r])[0] for i, r in wanted])
    np.save(out, np.array(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
