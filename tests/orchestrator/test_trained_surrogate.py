"""A trained surrogate reaches a run: ``gearcosim surrogate train --out s.npz`` -> a scenario's damper units
name it (``surrogate = "s.npz"``) -> runs on the fmu, inprocess and native backends with that surrogate's
forces; the refusals (missing, corrupt, wrong parameters, a unit or settings that use no surrogate); the
FMU build caches keyed by the file's digest (the standalone C FMU: ``build-fmus --surrogate`` fills the
folder the scenario uses, never rebuilt without it); the manifest, the resume fingerprint, the SSP export.

The surrogate is trained by the command line for a boss thickness that is not shipped (0.18 mm) on a
coarse full-model grid (8 x 4) and training grid: about a second, once per module.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from ersfd import ERSFD, ERSFDParams, Grid, surrogate
from gearcosim.builtin.build import build_fmu, fmu_cache_dir, standalone_cache_dir, surrogate_key
from gearcosim.cli import main as cli_main
from gearcosim.run import run_scenario
from gearcosim.run.resume import fingerprint
from gearcosim.scenario import load_scenario
from gearcosim.scenario.model import ScenarioError

#: The ring and film the file was trained for (the kinematic ring; the units' default is the elastic one).
KINEMATIC = {"ring": "kinematic", "film": "pi"}

REPO = Path(__file__).resolve().parents[2]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"
GRID = Grid(8, 4)
#: `surrogate train` settings: h_boss 0.18 mm (not shipped), the coarse grid, a small training grid.
TRAIN = ["--set", "h_boss_mm=0.18", "--set", "n_theta=8", "--set", "n_z=4"]
TRAIN += ["--n-eps", "6", "--n-b", "4", "--n-phi", "12"]
SHORT = ["time.n_mesh_periods=10", "outputs.figures=false"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """The trained file, as `gearcosim surrogate train ... --out` writes it."""
    out = tmp_path_factory.mktemp("trained") / "s018.npz"
    assert cli_main(["surrogate", "train", *TRAIN, "--out", str(out)]) == 0
    return out


def _scenario(folder: Path, trained: Path, fmu: str = "ersfd_damper", h_boss_mm: float = 0.18) -> Path:
    """The quickstart with both dampers at ``h_boss_mm`` on the coarse grid, naming ``s.npz`` (a copy
    of ``trained`` beside the scenario, so the path is relative to the scenario file)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "s.npz").write_bytes(trained.read_bytes())
    text = QUICKSTART.read_text()
    for unit in ("damper_p", "damper_g"):
        head = f'[units.{unit}]\nfmu = "ersfd_damper"\n'
        assert head in text
        text = text.replace(head, f'[units.{unit}]\nfmu = "{fmu}"\nsurrogate = "s.npz"\n')
        params = f"[units.{unit}.parameters]\n"
        text = text.replace(params, f"{params}n_theta = 8\nn_z = 4\n")
    text = text.replace("h_boss_mm = 0.20", f"h_boss_mm = {h_boss_mm}")
    path = folder / "s.toml"
    path.write_text(text)
    return path


def _run(path: Path, out: Path, backend: str, overrides=SHORT) -> xr.Dataset:
    result = run_scenario(load_scenario(path, overrides, backend=backend), out, progress=False)
    assert result.status == "complete", result
    with xr.open_dataset(out / "timeseries.nc", engine="h5netcdf") as ds:
        return ds.load()


def _states(ds: xr.Dataset, body: str = "p") -> np.ndarray:
    return np.column_stack([ds[f"gear.{n}_{body}"].values for n in ("x", "y", "vx", "vy")])


def _rewrite(source: Path, target: Path, change) -> None:
    """``source`` saved to ``target`` with its JSON meta changed by ``change(meta)`` (the weights kept)."""
    with np.load(source) as z:
        arrays = dict(z)
    meta = json.loads(str(arrays["meta"]))
    change(meta)
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez_compressed(target, **arrays)


def _issues(path: Path, overrides=(), backend: str = "inprocess") -> dict[str, str]:
    with pytest.raises(ScenarioError) as err:
        load_scenario(path, list(overrides), backend=backend, check_units=False)
    return dict(err.value.issues)


# ------------------------------------------------------------------------------------------------
# train -> scenario -> run on every backend
# ------------------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.fmu
def test_the_trained_surrogate_runs_on_every_backend(trained, tmp_path):
    path = _scenario(tmp_path / "case", trained)
    runs = {b: _run(path, tmp_path / b, b) for b in ("fmu", "inprocess", "native")}
    sur = surrogate.load(trained)
    assert sur.params.h_boss == pytest.approx(0.18e-3) and sur.grid == GRID
    ref = runs["fmu"]
    for name in ("damper_p.Fx", "damper_p.Fy", "damper_g.Fx", "damper_g.Fy", "gear.x_p", "gear.dte"):
        scale = np.abs(ref[name].values).max()
        assert scale > 0
        np.testing.assert_array_equal(runs["inprocess"][name].values, ref[name].values)  # one slave
        assert np.abs(runs["native"][name].values - ref[name].values).max() <= 2e-3 * scale, name
    for backend, ds in runs.items():  # the recorded forces are the trained surrogate's at the states
        for body, unit in (("p", "damper_p"), ("g", "damper_g")):
            F = sur.forces_many(_states(ds, body))
            got = np.column_stack([ds[f"{unit}.Fx"].values, ds[f"{unit}.Fy"].values])
            scale = np.abs(F).max()
            assert np.abs(got - F).max() <= 1e-12 * scale, (backend, unit)
    # ... the forces of h_boss = 0.18 mm: the full model at that thickness, not the shipped 0.20 mm file
    X = _states(ref)[-40:]
    got = ref["damper_p.Fy"].values[-40:]
    full = ERSFD(ERSFDParams(h_boss=0.18e-3), grid=GRID).evaluate_many(X).Fy
    shipped = surrogate.shipped(0.20e-3).forces_many(X)[:, 1]
    scale = np.abs(full).max()
    assert np.abs(got - full).max() <= 2e-2 * scale  # the coarse training grid's accuracy
    assert np.abs(shipped - full).max() >= 0.1 * scale  # another thickness is far off
    # the manifest's provenance: the file, its digest, what it was trained for
    digest = hashlib.sha256(trained.read_bytes()).hexdigest()
    for backend in runs:
        manifest = json.loads((tmp_path / backend / "manifest.json").read_text())
        entry = manifest["surrogates"]["damper_p"]
        assert entry["sha256"] == digest and entry["file"] == str(tmp_path / "case" / "s.npz")
        assert entry["identity_hash"] == sur.hash and entry["grid"] == [8, 4] and entry["film"] == "pi"


def test_the_unit_gets_the_file_and_the_fingerprint_its_digest(trained, tmp_path):
    path = _scenario(tmp_path, trained)
    sc = load_scenario(path, backend="inprocess", check_units=False)
    for unit in ("damper_p", "damper_g"):
        spec = sc.units[unit]
        assert spec.surrogate.path == tmp_path / "s.npz"
        assert spec.fmi_parameters["surrogate_file"] == str(tmp_path / "s.npz")  # every backend: one value
    digest = hashlib.sha256(trained.read_bytes()).hexdigest()
    fp = fingerprint(sc)
    assert fp["surrogates"] == {"damper_p": digest, "damper_g": digest}
    # another file of the same name (retrained: the same identity, other bytes) gives another fingerprint,
    # so a resume with it is refused
    _rewrite(trained, tmp_path / "s.npz", lambda meta: meta["stats"].update(train_seconds=-1.0))
    again = load_scenario(path, backend="inprocess", check_units=False)
    assert again.units["damper_p"].surrogate.identity == sc.units["damper_p"].surrogate.identity
    assert fingerprint(again)["surrogates"]["damper_p"] != digest
    plain = load_scenario(QUICKSTART, backend="inprocess", check_units=False)
    assert "surrogates" not in fingerprint(plain)  # unchanged for the scenarios without one


# ------------------------------------------------------------------------------------------------
# refusals
# ------------------------------------------------------------------------------------------------
def test_a_missing_file_is_refused_with_the_key_and_the_path(trained, tmp_path):
    path = _scenario(tmp_path, trained)
    issues = _issues(path, ["units.damper_p.surrogate=nope.npz"])
    reason = issues["units.damper_p.surrogate"]
    assert "'nope.npz'" in reason and f"file not found: {tmp_path / 'nope.npz'}" in reason
    assert "relative to the scenario file" in reason and "units.damper_g.surrogate" not in issues


def test_a_surrogate_for_other_parameters_is_refused_naming_them(trained, tmp_path):
    path = _scenario(tmp_path, trained, h_boss_mm=0.20)
    issues = _issues(path)
    reason = issues["units.damper_p.surrogate"]
    assert str(tmp_path / "s.npz") in reason and "trained for other damper settings" in reason
    assert "h_boss: file 0.00018, unit 'damper_p' 0.0002" in reason
    assert "gearcosim surrogate train" in reason
    issues = _issues(_scenario(tmp_path, trained), ["ersfd_damper.n_z=6", "ersfd_damper.film=2pi"])
    reason = issues["units.damper_g.surrogate"]
    assert "grid: file Grid(n_theta=8, n_z=4), unit 'damper_g' Grid(n_theta=8, n_z=6)" in reason
    assert "film: file 'pi', unit 'damper_g' '2pi'" in reason


@pytest.mark.parametrize(
    "content, what",
    [
        (b"not a zip at all", "is not a readable surrogate file of gearcosim (BadZipFile"),
        (None, "is not a readable surrogate file of gearcosim (KeyError"),  # an .npz without its meta
        ("cut", "is not a readable surrogate file of gearcosim"),  # a file cut short
        ("tampered", "stored hash does not match its parameters (corrupt file)"),
    ],
)
def test_a_corrupt_file_is_refused(trained, tmp_path, content, what):
    path = _scenario(tmp_path, trained)
    target = tmp_path / "s.npz"
    if content is None:
        np.savez(target, weights=np.zeros(3))
    elif content == "cut":
        target.write_bytes(trained.read_bytes()[:5000])
    elif content == "tampered":  # the stored parameters changed, the stored hash not
        _rewrite(trained, target, lambda meta: meta["params"].update(h_boss=0.19e-3))
    else:
        target.write_bytes(content)
    reason = _issues(path)["units.damper_p.surrogate"]
    assert reason.startswith("'s.npz': ") and str(target) in reason and what in reason


def test_units_and_settings_that_use_no_surrogate_refuse_the_key(trained, tmp_path):
    path = _scenario(tmp_path, trained)
    issues = _issues(path, ["units.gear.surrogate=s.npz"])
    assert (
        "a trained surrogate is for the built-in dampers (ersfd_damper, ersfd_damper_standalone)"
        in (issues["units.gear.surrogate"])
    )
    for override, text in (
        ("ersfd_damper.backend=full", "parameter backend = 'full' uses no surrogate"),
        ("ersfd_damper.model=flsfd", "parameter model = 'flsfd' uses no surrogate"),
    ):
        reason = _issues(path, [override])["units.damper_p.surrogate"]
        assert text in reason and "remove the key" in reason
    issues = _issues(path, ["units.damper_p.parameters.surrogate_file=s.npz"])
    assert (
        "set by the unit's key 'units.damper_p.surrogate'"
        in issues["units.damper_p.parameters.surrogate_file"]
    )
    issues = _issues(path, ["units.damper_p.surrogate=3"])
    assert "units.damper_p.surrogate" in issues  # the schema's type check: a string


def test_the_slave_refuses_a_file_for_other_parameters_itself(trained):
    """Another host (or a sweep point changing h_boss) sets surrogate_file itself: the unit refuses."""
    from gearcosim.builtin import load_slave_class
    from gearcosim.cosim.inprocess_unit import InProcessUnit

    unit = InProcessUnit("d", load_slave_class("ersfd_damper"))
    with pytest.raises(Exception, match=r"surrogate_file: .*s018.npz was trained for other damper settings"):
        unit.initialize(
            0.0, None, {**KINEMATIC, "h_boss": 0.2e-3, "n_theta": 8, "n_z": 4, "surrogate_file": str(trained)}
        )
    unit.terminate()


# ------------------------------------------------------------------------------------------------
# builds keyed by the file's digest
# ------------------------------------------------------------------------------------------------
def test_the_cache_key_is_the_content_digest(trained, tmp_path):
    copy = tmp_path / "other_name.npz"
    copy.write_bytes(trained.read_bytes())
    changed = tmp_path / "changed.npz"
    changed.write_bytes(trained.read_bytes() + b"\0")
    assert surrogate_key() == "" and surrogate_key([trained]) == surrogate_key([copy])
    assert surrogate_key([trained]) != surrogate_key([changed]) and len(surrogate_key([trained])) == 18
    assert standalone_cache_dir() != standalone_cache_dir([trained])
    assert fmu_cache_dir("ErsfdDamper") != fmu_cache_dir("ErsfdDamper", trained)
    assert fmu_cache_dir("ErsfdDamper", trained) == fmu_cache_dir("ErsfdDamper", copy)


@pytest.mark.slow
@pytest.mark.fmu
def test_the_standalone_fmu_built_with_the_surrogate_is_the_one_the_scenario_uses(trained, tmp_path):
    path = _scenario(tmp_path / "case", trained, fmu="ersfd_damper_standalone")
    assert cli_main(["build-fmus", "--surrogate", str(trained)]) == 0  # into the cache
    keyed = standalone_cache_dir([trained]) / "ErsfdDamperStandalone.fmu"
    built = keyed.stat().st_mtime_ns
    with zipfile.ZipFile(keyed) as z:
        index = z.read("resources/surrogates.txt").decode().split()
    assert index[0] == "s018.gcsur" and len(index) == 7  # the given file first, then the shipped six
    sc = load_scenario(path, SHORT, backend="fmu")
    assert sc.units["damper_p"].path == keyed and keyed.stat().st_mtime_ns == built  # reused, not rebuilt
    assert "surrogate_file" not in sc.units["damper_p"].fmi_parameters  # the C FMU has it packed
    plain = load_scenario(REPO / "scenarios" / "standalone_damper.toml", backend="fmu", check_units=False)
    assert plain.units["damper_p"].path.parent == standalone_cache_dir()  # the plain build elsewhere
    assert keyed.stat().st_mtime_ns == built  # ... which leaves the keyed one alone
    with zipfile.ZipFile(plain.units["damper_p"].path) as z:
        assert "resources/s018.gcsur" not in z.namelist()
    # the run: the C FMU evaluates the packed copy of the same surrogate
    ds = _run(path, tmp_path / "run", "fmu")
    F = surrogate.load(trained).forces_many(_states(ds))
    got = np.column_stack([ds["damper_p.Fx"].values, ds["damper_p.Fy"].values])
    assert np.abs(got - F).max() <= 1e-9 * np.abs(F).max()


@pytest.mark.slow
@pytest.mark.fmu
def test_the_ssp_export_carries_the_file_in_the_damper_fmu(trained, tmp_path):
    from gearcosim.cosim.fmu_unit import FmuUnit

    path = _scenario(tmp_path / "case", trained)
    out = tmp_path / "s.ssp"
    assert cli_main(["export-ssp", str(path), "--out", str(out)]) == 0
    with zipfile.ZipFile(out) as z:
        ssd = z.read("SystemStructure.ssd").decode()
        fmus = [n for n in z.namelist() if n.endswith(".fmu")]
        z.extractall(tmp_path / "ssp")
    assert '<ssv:String value="surrogates/s.npz"' in ssd and str(tmp_path) not in ssd
    damper = next(n for n in fmus if "ErsfdDamper" in n)
    fmu = tmp_path / "ssp" / damper
    with zipfile.ZipFile(fmu) as z:
        assert "resources/surrogates/s.npz" in z.namelist()
    assert build_fmu("ErsfdDamper", surrogate=trained).parent == fmu_cache_dir("ErsfdDamper", trained)
    # the exported FMU finds its bundled copy through the resources-relative value
    unit = FmuUnit("d", fmu)
    try:
        params = {
            **KINEMATIC,
            "h_boss": 0.18e-3,
            "n_theta": 8,
            "n_z": 4,
            "surrogate_file": "surrogates/s.npz",
        }
        unit.initialize(0.0, None, params)
        state = (0.4 * 0.18e-3, -0.2 * 0.18e-3, 0.01, -0.02)
        for name, value in zip(("x", "y", "vx", "vy"), state, strict=True):
            unit.set_value(name, value)
        unit.do_step(0.0, 1e-6)
        want = surrogate.load(trained).forces(*state)
        assert unit.get_value("Fx") == pytest.approx(want[0], rel=1e-12)
        assert unit.get_value("Fy") == pytest.approx(want[1], rel=1e-12)
    finally:
        unit.terminate()


def test_a_sweep_over_a_trained_for_parameter_is_refused(trained, tmp_path):
    from gearcosim.study import sweep_problems

    path = _scenario(tmp_path, trained)
    base = path.read_text() + '\n[sweep]\nparameter = "gear.speed_rpm"\nvalues = [3000.0, 5000.0]\n'
    path.write_text(base + '[[sweep.cases]]\nlabel = "thin"\n"damper_p.h_boss_mm" = 0.15\n')
    with pytest.raises(ScenarioError) as err:
        load_scenario(path, backend="inprocess", check_units=False, table_checks={"sweep": sweep_problems})
    reason = dict(err.value.issues)["sweep.cases.damper_p.h_boss_mm"]
    assert "units.damper_p.surrogate = 's.npz' is trained for one value of 'h_boss'" in reason
    # over the speed alone it is fine
    path.write_text(
        path.read_text().replace('[[sweep.cases]]\nlabel = "thin"\n"damper_p.h_boss_mm" = 0.15\n', "")
    )
    sc = load_scenario(path, backend="inprocess", check_units=False, table_checks={"sweep": sweep_problems})
    assert sc.units["damper_p"].surrogate is not None


def test_a_sweep_summary_records_the_surrogate_files(trained, tmp_path):
    from gearcosim.study.sweep import _add_provenance

    sc = load_scenario(_scenario(tmp_path, trained), backend="native", check_units=False)
    summary = {"computed": 0, "skipped": 0, "wall_seconds": 0.0}
    _add_provenance(summary, sc, tmp_path, {"git": None}, "now")
    digest = hashlib.sha256(trained.read_bytes()).hexdigest()
    recorded = {u: e["sha256"] for u, e in summary["surrogates"].items()}
    assert recorded == {"damper_p": digest, "damper_g": digest}
