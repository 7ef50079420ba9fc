# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # A small boss-thickness study
#
# The source study varies the boss thickness h_boss of both ERSFDs (0.15, 0.20 and 0.25 mm) and
# sweeps the pinion speed from 1000 to 10000 rpm, classifying the motion at every speed
# ([the study's report](../study/report.md)). The whole sweep takes about ten minutes on two cores
# (`scenarios/paper_boss_thickness.toml`). This tutorial runs the same scenario on a tiny grid,
# five speeds by three boss thicknesses on the `native` backend, in a few seconds, and draws its
# bifurcation diagrams and a peak-to-peak table.
#
# Like the [first tutorial](first_cosimulation.pct.py) it is a jupytext percent script executed at
# every documentation build, and it writes only into a temporary folder, removed at the end.

# %%
# %matplotlib inline
import shutil
import tempfile
from pathlib import Path

import gearcosim
import pandas as pd
from gearcosim.builtin.examples import copy_examples
from gearcosim.study import figures
from IPython.display import display

work = Path(tempfile.mkdtemp(prefix="gearcosim-tutorial-"))
copy_examples(work / "examples")  # as `gearcosim examples --out DIR`
study = work / "examples" / "paper_boss_thickness.toml"

# %% [markdown]
# ## The tiny grid
#
# The scenario's `[sweep]` table holds the swept parameter (`gear.speed_rpm`), the values, the
# directions, the three cases (one per boss thickness) and the analysis protocol of every point.
# Every key can be overridden as on the command line (`--set sweep.values.step=1500`), here with
# Python values:
#
# - five speeds, 2000 to 8000 rpm, swept up only (each speed starts from the state of the previous
#   one);
# - a shorter protocol per point: 100 transient mesh periods (extended up to 200 until the Poincaré
#   points settle), 128 recorded mesh periods, no Lyapunov run (so the class comes from the
#   period-k test and the 0-1 test alone);
# - no FMU cross-check and no report (the report sets a full sweep against the source's claims);
# - one worker: the points run in this process.

# %%
tiny = {
    "sweep.values": {"start": 2000.0, "stop": 8000.0, "step": 1500.0},
    "sweep.directions": ["up"],
    "sweep.workers": 1,
    "sweep.fmu_check_points": 0,
    "sweep.analysis.transient_periods": 100,
    "sweep.analysis.max_transient_periods": 200,
    "sweep.analysis.settle_block": 64,
    "sweep.analysis.record_periods": 128,
    "sweep.analysis.lyapunov_periods": 0,
    "sweep.report.figures": False,
    "sweep.report.sensitivity": False,
}
spec = gearcosim.load_scenario(study, set=tiny)
print(spec.name, "-", spec.description)

# %%
r = gearcosim.run(study, set=tiny, out=work / "study", progress=False)
print(r)
print(f"{r.summary['computed']} points in {r.summary['wall_seconds']:.1f} s")

# %% [markdown]
# ## The results
#
# `r.dataset` is the sweep's `sweep.nc`: one entry per (case, direction, speed), with the class
# label of the motion, the peak-to-peak amplitude of four stored coordinates (pinion x, y and their
# velocities) and the Poincaré points of the observable (pinion x, once per mesh period).

# %%
ds = r.dataset
ds

# %% [markdown]
# The peak-to-peak amplitude of the pinion's lateral displacement x_p, in micrometres, one column per
# boss thickness, and the class of each point:

# %%
ptp = ds["ptp"].sel(coord=0, direction="up") * 1e6
table = pd.DataFrame(ptp.values.T, index=ds["value"].values, columns=ds["case"].values)
table.index.name = "speed (rpm)"
table.round(3)

# %%
labels = pd.DataFrame(ds["label"].sel(direction="up").values.T, index=table.index, columns=table.columns)
labels

# %% [markdown]
# ## Bifurcation diagrams
#
# `gearcosim.study.figures` draws the study's figures from a sweep folder (`gearcosim plot FOLDER`
# writes them all). The bifurcation diagram plots the Poincaré values of pinion x against the speed,
# with the class of every point as a colour band underneath; on five speeds it is a coarse view of
# what the full study resolves at 50 rpm. The functions return matplotlib figures (made outside
# pyplot: the notebook's backend is left alone), shown here with `display` and saved with
# `fig.savefig(...)`; `r.figures()` returns the whole set by name.

# %%
display(figures.bifurcation_diagram(r.folder, case=1))

# %% [markdown]
# The amplitude against speed for the three boss thicknesses on one plot:

# %%
display(figures.amplitude_vs_parameter(r.folder))

# %% [markdown]
# To run the full study, drop the overrides:
# `gearcosim run paper_boss_thickness.toml --out results/paper_boss_thickness` (resumable with
# `--resume` after a stop; docs/analysis.md).

# %%
shutil.rmtree(work)
