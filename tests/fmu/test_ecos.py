"""Ecos (PyPI ``ecospy``, a C++ FMI/SSP co-simulation engine) as a host of our FMUs, beside libcosim
and fmpy: the coupled quickstart exported to SSP runs in Ecos as in libcosim (both fixed-step Jacobi
masters: the same numbers), and the standalone damper gives in Ecos the forces it gives through fmpy.

ecospy's binaries need Intel TBB (``libtbb.so.12``; Debian/Ubuntu: ``apt install libtbb12``); without it
these tests are skipped with that reason."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from gearcosim.cli import main as cli_main

try:
    import ecospy
except OSError as exc:  # the package is there, a library its binaries need is not
    pytest.skip(f"ecospy cannot load its binaries ({exc}): apt install libtbb12", allow_module_level=True)
except ImportError:
    pytest.skip("ecospy is not installed (pip install -e '.[test]')", allow_module_level=True)
pytest.importorskip("libcosimpy")

HERE = Path(__file__).resolve().parent
QUICKSTART = HERE.parents[1] / "scenarios" / "quickstart.toml"
GEAR_SIGNALS = ["gear.x_p", "gear.y_p", "gear.x_g", "gear.y_g", "gear.mesh_force"]
DAMPER_SIGNALS = ["damper_p.Fx", "damper_p.Fy", "damper_g.Fx", "damper_g.Fy"]


def _host(script: str, ssp: Path, n: int, out: Path, variables: list[str], step: float) -> np.ndarray:
    proc = subprocess.run(
        [sys.executable, str(HERE / script), f"--step={step!r}", str(ssp), str(n), str(out), *variables],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return np.load(out)


@pytest.mark.fmu
@pytest.mark.slow
def test_the_exported_quickstart_runs_in_ecos_as_in_libcosim(tmp_path, capsys):
    """64 steps of 8 us. The gear signals agree to rounding (measured: 1.4e-15 of each signal's largest
    value at most). The damper forces are the same numbers one step apart (measured: 1.3e-14): Ecos
    reads a feedthrough output after it passed the step's new inputs on, libcosim's observer before
    (Fx in Ecos at step k is libcosim's at k + 1)."""
    ssp = tmp_path / "q8.ssp"
    args = ["export-ssp", str(QUICKSTART), "--step", "8e-6", "--set", "time.stop=5.12e-4", "--out", str(ssp)]
    assert cli_main(args) == 0
    capsys.readouterr()
    names = GEAR_SIGNALS + DAMPER_SIGNALS
    ecos = _host("ecos_ssp_run.py", ssp, 64, tmp_path / "ecos.npy", names, 8e-6)
    cosim = _host("libcosim_ssp_run.py", ssp, 64, tmp_path / "libcosim.npy", names, 8e-6)
    assert ecos.shape == cosim.shape == (64, len(names))
    gear = slice(0, len(GEAR_SIGNALS))
    scale = np.max(np.abs(cosim[:, gear]), axis=0)
    assert np.all(np.max(np.abs(ecos[:, gear] - cosim[:, gear]), axis=0) <= 1e-12 * scale)
    damper = slice(len(GEAR_SIGNALS), None)
    scale = np.max(np.abs(cosim[:, damper]), axis=0)
    assert np.all(np.max(np.abs(ecos[:-1, damper] - cosim[1:, damper]), axis=0) <= 1e-12 * scale)


@pytest.fixture(scope="module")
def standalone(tmp_path_factory) -> dict[str, Path]:
    from gearcosim.builtin import build_standalone

    return build_standalone(tmp_path_factory.mktemp("sa"))


@pytest.mark.fmu
@pytest.mark.slow
@pytest.mark.parametrize("name", ["ErsfdDamperStandalone", "ErsfdDamperStandalone3"])
def test_the_standalone_damper_gives_in_ecos_the_forces_it_gives_through_fmpy(standalone, name):
    """Both the FMI 2.0 and the FMI 3.0 build in Ecos, against the FMI 2.0 build through fmpy (our
    FmuUnit): the same C code at the same inputs, the same bits."""
    from gearcosim.cosim.fmu_unit import FmuUnit

    fmu = standalone[name]
    states = [(1e-4 * np.cos(0.7 * k), 8e-5 * np.sin(0.5 * k), 0.04 * np.sin(k), 0.02) for k in range(20)]
    outputs = ["Fx", "Fy", "eps"]
    unit = FmuUnit("d", standalone["ErsfdDamperStandalone"])
    unit.initialize(0.0, None, {})
    inputs, outs = unit.channel(["x", "y", "vx", "vy"]), unit.channel(outputs)
    want = []
    for k, state in enumerate(states):
        unit.set_real(inputs, np.array(state))
        unit.do_step(k * 1e-5, 1e-5)
        want.append(unit.get_real(outs))
    unit.terminate()
    got = []
    with ecospy.EcosSimulationStructure() as ss:
        ss.add_model("d", str(fmu))
        with ecospy.EcosSimulation(structure=ss, step_size=1e-5) as sim:
            sim.init()
            for state in states:
                for name, value in zip(["x", "y", "vx", "vy"], state, strict=True):
                    sim.set_real(f"d::{name}", float(value))
                sim.step()
                got.append([sim.get_real(f"d::{n}") for n in outputs])
            sim.terminate()
    assert np.array_equal(np.array(got), np.array(want))
