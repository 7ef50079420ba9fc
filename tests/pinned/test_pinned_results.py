"""Results pinned across refactors: the quickstart time series and two stored study points.

The reference files in ``data/`` were written by ``python tests/pinned/test_pinned_results.py`` on the
code before the orchestrator was restructured into layers; a change that is meant to keep behaviour
(a refactor, a move, a rename) must leave these numbers bit for bit as they are. The runs go through
the public command line (``gearcosim run``), so the test does not depend on module names.

Compiled kernels (numba, LLVM) may round differently on another CPU model (fused multiply-adds,
vector widths): where the CPU or the numba version differs from the one recorded with the references,
the comparison is to 1e-12 relative of each column's largest magnitude instead of bit for bit, and the
test says so. The stored study points are compared on every CPU: their classes, periods and other
labels exactly, their numbers (Lyapunov exponents, residuals, amplitudes) to :data:`SCALAR_RTOL`
relative: a tolerance that rounding differences between CPUs stay far inside (on an AMD znver4 the
references, recorded on an Intel rocketlake, are reproduced bit for bit) and that a changed model, step
or analysis cannot meet.

One deliberate change since: ``quickstart_native.csv`` was re-pinned when the native backend began to
integrate a communication step with the gear's ``n_substeps`` RK4 sub-steps, as the gear FMU does
(``NativeBackend.HONOURS_SUBSTEPS``; the quickstart has ``n_substeps = 4``): 3.78e-4 of a column's
largest value from the one-step reference, nothing else changed (docs/orchestrator.md, "Native
engine"). It was written on a znver4 CPU, where the other references reproduce byte for byte.
"""

from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
DATA = Path(__file__).parent / "data"
QUICKSTART = REPO / "scenarios" / "quickstart.toml"
STUDY = REPO / "scenarios" / "study_h020.toml"
QUICK_SET = ["time.n_mesh_periods=10", "time.steps_per_mesh_period=32"]
STUDY_SET = [
    "sweep.values=[5000.0, 7600.0]",
    'sweep.directions=["up"]',
    "sweep.workers=1",
    "sweep.analysis.transient_periods=60",
    "sweep.analysis.max_transient_periods=60",
    "sweep.analysis.record_periods=128",
    "sweep.analysis.settle_block=32",
    "sweep.analysis.lyapunov_periods=16",
    "sweep.analysis.steps_per_period=64",
    "sweep.analysis.record_every=2",
    "sweep.analysis.orbit_periods=4",
]
#: Scalars of a stored point that are wall times or process ids, not results.
VOLATILE = {"seconds_simulation", "seconds_total", "seconds_point", "pid"}
#: Relative tolerance of a stored point's numbers on another CPU or numba (exact on the recording one).
SCALAR_RTOL = 1e-9


def _platform() -> dict[str, str]:
    import llvmlite.binding as llvm
    import numba

    return {"cpu": llvm.get_host_cpu_name(), "numba": numba.__version__, "numpy": np.__version__}


def _exact() -> bool:
    meta = json.loads((DATA / "platform.json").read_text())
    return meta == _platform()


def _run(args: list[str]) -> None:
    from gearcosim.cli import main

    assert main(args) == 0


def _quickstart_csv(tmp: Path, backend: str) -> str:
    out = tmp / f"quick_{backend}"
    sets = [x for s in QUICK_SET for x in ("--set", s)]
    _run(
        [
            "run",
            str(QUICKSTART),
            "--backend",
            backend,
            *sets,
            "--out",
            str(out),
            "--no-progress",
            "--no-figures",
        ]
    )
    return (out / "timeseries.csv").read_text()


def _study_points(tmp: Path) -> dict[str, dict]:
    out = tmp / "study"
    sets = [x for s in STUDY_SET for x in ("--set", s)]
    _run(["run", str(STUDY), *sets, "--out", str(out), "--no-progress"])
    points = {}
    for p in sorted((out / "points").glob("*/*.npz")):
        with np.load(p) as z:
            arrays = {k: z[k].copy() for k in z.files if k != "scalars"}
            scalars = {k: v for k, v in json.loads(str(z["scalars"])).items() if k not in VOLATILE}
        points[f"{p.parent.name}/{p.stem}"] = {"arrays": arrays, "scalars": scalars}
    return points


def _table(text: str) -> tuple[list[str], np.ndarray]:
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array(rows[1:], dtype=float)


def _scalar_mismatches(got: dict, want: dict, exact: bool) -> list[str]:
    """The pinned scalars of one point that differ: every key of ``want``; strings, booleans and
    integers (labels, classes, periods, indices) exactly, floats (alone or in lists) bit for bit when
    ``exact``, else to :data:`SCALAR_RTOL` relative."""
    bad = []
    for key, w in want.items():
        g = got.get(key)
        if exact or not _is_float(w):
            if g != w or type(g) is not type(w):
                bad.append(f"{key} = {g!r}, pinned {w!r}")
            continue
        if not _is_float(g) or np.shape(g) != np.shape(w):
            bad.append(f"{key} = {g!r}, pinned {w!r}")
        elif not np.allclose(g, w, rtol=SCALAR_RTOL, atol=0.0):
            bad.append(f"{key} = {g!r}, pinned {w!r} (rtol {SCALAR_RTOL:g})")
    return bad


def _is_float(value) -> bool:
    """A float or a non-empty list of numbers with a float in it (JSON's numbers)."""
    if isinstance(value, list):
        numbers = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        return bool(value) and numbers and any(isinstance(v, float) for v in value)
    return isinstance(value, float)


def _compare_csv(got: str, want: str, what: str) -> None:
    if _exact():
        assert got == want, f"{what}: the time series changed (bit-for-bit comparison, same CPU and numba)"
        return
    gh, g = _table(got)
    wh, w = _table(want)
    assert gh == wh and g.shape == w.shape, what
    scale = np.maximum(np.max(np.abs(w), axis=0), 1e-300)
    assert np.max(np.abs(g - w) / scale) < 1e-12, f"{what} (another CPU/numba: compared to 1e-12)"


@pytest.mark.parametrize("backend", ["native", "inprocess"])
def test_quickstart_time_series_unchanged(tmp_path, backend):
    got = _quickstart_csv(tmp_path, backend)
    _compare_csv(got, (DATA / f"quickstart_{backend}.csv").read_text(), f"quickstart ({backend})")


@pytest.mark.fmu
def test_study_points_unchanged(tmp_path):
    got = _study_points(tmp_path)
    with np.load(DATA / "study_points.npz") as z:
        want_arrays = {k: z[k] for k in z.files}
    want_scalars = json.loads((DATA / "study_points.json").read_text())
    assert sorted(got) == sorted(want_scalars)
    exact = _exact()
    for name, point in got.items():
        # every pinned scalar unchanged; scalars added since (e.g. the contact check) are not pinned
        bad = _scalar_mismatches(point["scalars"], want_scalars[name], exact)
        assert not bad, f"{name}: pinned scalars changed ({'exact' if exact else 'another CPU'}): {bad}"
        assert {"eps_max_p", "eps_max_g", "contact_samples"} <= set(point["scalars"]), name
        for k, v in point["arrays"].items():
            w = want_arrays[f"{name}/{k}"]
            if exact:
                np.testing.assert_array_equal(v, w, err_msg=f"{name}: {k}")
            else:
                np.testing.assert_allclose(v, w, rtol=1e-9, atol=1e-12 * np.max(np.abs(w), initial=0))


def test_the_scalar_comparison_catches_a_wrong_class_period_or_value():
    """The comparison of stored points, checked on the stored references themselves: a changed class,
    period or flag fails on any CPU, and so does a Lyapunov value or amplitude off by 1e-6 relative;
    a rounding difference (1e-13) passes on another CPU only."""
    want = json.loads((DATA / "study_points.json").read_text())
    point = want["000_up/00000"]
    assert not _scalar_mismatches(dict(point), point, exact=True)
    assert not _scalar_mismatches(dict(point), point, exact=False)
    for key, wrong in [("label", "period-4"), ("period", 1), ("family", "chaos"), ("settled", False)]:
        for exact in (True, False):
            assert _scalar_mismatches({**point, key: wrong}, point, exact) == [
                f"{key} = {wrong!r}, pinned {point[key]!r}"
            ], (key, exact)
    for key in ("lam_T", "K", "period_residual_min", "drift_mean"):
        for rel, fails_elsewhere in [(1e-6, True), (1e-13, False)]:
            got = {**point, key: point[key] * (1 + rel)}
            assert _scalar_mismatches(got, point, exact=True), (key, rel)
            assert bool(_scalar_mismatches(got, point, exact=False)) == fails_elsewhere, (key, rel)
    ptp = list(point["ptp"])
    ptp[2] *= 1 + 1e-6
    assert _scalar_mismatches({**point, "ptp": ptp}, point, exact=False)
    assert _scalar_mismatches({**point, "ptp": ptp[:3]}, point, exact=False)
    missing = {k: v for k, v in point.items() if k != "lam_T"}
    assert _scalar_mismatches(missing, point, exact=False)


def _write_references(tmp: Path) -> None:  # pragma: no cover - run by hand on the reference code
    DATA.mkdir(exist_ok=True)
    for backend in ("native", "inprocess"):
        (DATA / f"quickstart_{backend}.csv").write_text(_quickstart_csv(tmp, backend))
    points = _study_points(tmp)
    np.savez_compressed(
        DATA / "study_points.npz",
        **{f"{n}/{k}": v for n, p in points.items() for k, v in p["arrays"].items()},
    )
    (DATA / "study_points.json").write_text(
        json.dumps({n: p["scalars"] for n, p in points.items()}, indent=1)
    )
    (DATA / "platform.json").write_text(json.dumps(_platform(), indent=1))


if __name__ == "__main__":  # pragma: no cover
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        _write_references(Path(d))
    print("references written to", DATA, file=sys.stderr)
