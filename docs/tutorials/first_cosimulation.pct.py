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
# # A first co-simulation from Python
#
# This tutorial runs the quickstart scenario (the spiral bevel gear pair at 5000 rpm and 500 N m on
# two elastic ring squeeze film dampers, h_boss = 0.20 mm) from Python, looks at the results and
# draws the pinion journal's orbit. It is a jupytext percent script: it runs as it is
# (`python first_cosimulation.pct.py`), opens as a notebook in Jupyter with jupytext, and is executed
# every time the documentation is built, so what you see below is what this version of gearcosim
# prints.
#
# Everything it writes goes into a temporary folder, removed at the end.

# %%
# %matplotlib inline
import shutil
import tempfile
from pathlib import Path

import gearcosim
import matplotlib.pyplot as plt
from gearcosim.builtin.examples import copy_examples
from IPython.display import display

work = Path(tempfile.mkdtemp(prefix="gearcosim-tutorial-"))

# %% [markdown]
# ## The scenario
#
# The example scenarios ship with the package; `gearcosim examples --out DIR` copies them into a
# folder of yours, as `copy_examples` does here. In a clone of the repository they are the files of
# `scenarios/`. `load_scenario` reads a file, applies overrides and runs every check of
# `gearcosim validate`; a refused scenario raises `gearcosim.scenario.ScenarioError` naming each key
# and what is wrong with it.

# %%
copy_examples(work / "examples")
quickstart = work / "examples" / "quickstart.toml"

scenario = gearcosim.load_scenario(quickstart, set={"time.n_mesh_periods": 10}, backend="native")
print(scenario.name, "-", scenario.description)
print("units:", ", ".join(scenario.units))

# %% [markdown]
# A unit's parameters, with their units, defaults and ranges, are listed by
# `gearcosim.parameters` (`gearcosim params UNIT` on the command line):

# %%
for p in gearcosim.parameters("ersfd_damper")[:6]:
    print(f"{p.name:12s} {p.unit:6s} default {p.default:<10.4g} {p.range:24s} {p.description}")

# %% [markdown]
# ## A short run
#
# Ten mesh periods (2.6 ms at 5000 rpm) on the `native` backend. The scenario's own backend is `fmu`:
# the two FMUs under the block-iteration master, which converges each communication step. `native`
# integrates the same gear pair and dampers, built from the same parameters through the FMUs' slave
# classes, as one compiled ODE, without coupling iterations and much faster (docs/orchestrator.md,
# "Native engine"). `run` writes a run folder (`manifest.json`, `timeseries.nc`, figures) and returns
# a `RunResult`.

# %%
r = gearcosim.run(
    quickstart,
    set={"time.n_mesh_periods": 10},
    backend="native",
    out=work / "quickstart",
    progress=False,
)
print(r)
timings = r.manifest["timings"]
print(f"{r.status}: simulated in {timings['simulate_s']:.2f} s, files written in {timings['write_s']:.2f} s")

# %% [markdown]
# A run that fails or is interrupted is a result with that status and its data up to that point,
# not an exception. The manifest records what was run: the scenario as run, the overrides, the
# versions and the timings.

# %%
print(r.manifest["scenario"]["overrides"], r.manifest["time"])
print(sorted(p.name for p in r.folder.iterdir()))

# %% [markdown]
# ## The dataset
#
# `r.dataset` is an `xarray.Dataset` over time (s): one variable per recorded output, named
# `unit.variable`, in SI units, each with its `units` and a `long_name`.

# %%
ds = r.dataset
ds

# %%
x = ds["gear.x_p"]
print(x.attrs["long_name"], "- units:", x.attrs["units"])
print(
    f"pinion x: {x.min().item() * 1e6:.2f} .. {x.max().item() * 1e6:.2f} um over {ds.sizes['time']} samples"
)

# %% [markdown]
# ## The orbit
#
# Ten mesh periods are a fragment of the motion, which starts from the static equilibrium. For an
# orbit, run longer: 400 mesh periods (about 8.5 pinion revolutions), keeping the last half.
#
# gearcosim draws its own figures as `matplotlib.figure.Figure` objects, outside pyplot, and never
# selects a backend: after a run (figures written or not) the notebook's backend is the one it had,
# so this figure of our own is drawn with pyplot and shown with `plt.show()` as usual.

# %%
r = gearcosim.run(
    quickstart,
    set={"time.n_mesh_periods": 400},
    backend="native",
    out=work / "quickstart_400",
    progress=False,
    figures=False,
)
ds = r.dataset
steady = ds.isel(time=slice(ds.sizes["time"] // 2, None))
last = ds.sel(time=slice(ds["time"].values[-1] - 5 * ds.attrs["mesh_period"], None))

fig, (ax_p, ax_e) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
ax_p.plot(steady["gear.x_p"] * 1e6, steady["gear.y_p"] * 1e6, lw=0.8)
ax_p.set(
    xlabel="x_p (um)", ylabel="y_p (um)", title="Pinion orbit, last 200 mesh periods (axes not to scale)"
)
ax_e.plot(last["time"] * 1e3, last["damper_p.eps"], label="pinion damper")
ax_e.plot(last["time"] * 1e3, last["damper_g.eps"], label="gear damper")
ax_e.set(
    xlabel="time (ms)", ylabel="eccentricity ratio (-)", title="Damper eccentricity, last 5 mesh periods"
)
ax_e.legend()
plt.show()

# %% [markdown]
# The run's standard figures (those `gearcosim plot` writes) are at hand as figures too:
# `r.figures()` returns them by name (`time_histories`, `orbits`, `spectrum`), each shown as a
# cell's value or with `display`, and saved with `fig.savefig(...)`.

# %%
display(r.figures()["time_histories"])

# %% [markdown]
# At this operating point (500 N m, period-1 motion) the orbit is all but a straight line: the pinion
# moves to and fro along one direction, once per mesh period, as the eccentricity of both dampers
# shows. The same run from the command line is
# `gearcosim run quickstart.toml --backend native --set time.n_mesh_periods=400 --out results/q`,
# and `gearcosim plot results/q` draws the run's standard figures (time histories, orbits,
# spectrum). Next: [a small boss-thickness study](boss_thickness_study.pct.py).

# %%
shutil.rmtree(work)
