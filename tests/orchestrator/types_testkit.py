"""The GcsTypes test FMU (a variable of every FMI 2.0 type), built from C source against the FMI 2.0
headers that fmpy ships, and readers for the typed CSV files of the FMI reference results.

``fmu_sources/gcs_types/gcs_types.c`` says what the FMU computes; the closed forms below give the
same numbers independently of any master (they made the committed ``GcsTypes*_ref.csv`` files).
"""

from __future__ import annotations

import csv
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np

HERE = Path(__file__).parent
SOURCE = HERE / "fmu_sources" / "gcs_types"
DATA = HERE / "types_data"


def build_types_fmu(out_dir: Path) -> Path:
    """Compile ``gcs_types.c`` with gcc into ``out_dir/GcsTypes.fmu`` (skip the test without a compiler)."""
    import pytest

    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None or fmpy.platform != "linux64":
        pytest.skip("needs gcc on linux64 to build the GcsTypes test FMU")
    build = out_dir / "GcsTypes_build"
    binaries = build / "binaries" / fmpy.platform
    binaries.mkdir(parents=True, exist_ok=True)
    include = Path(fmpy.__file__).parent / "c-code"
    lib = binaries / "GcsTypes.so"
    # -ffp-contract=off: no fused multiply-add, so x += h * u rounds as in the closed forms
    cmd = [cc, "-shared", "-fPIC", "-O1", "-ffp-contract=off", "-Wall", f"-I{include}"]
    subprocess.run([*cmd, "-o", str(lib), str(SOURCE / "gcs_types.c")], check=True)
    fmu = out_dir / "GcsTypes.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(SOURCE / "modelDescription.xml", "modelDescription.xml")
        z.write(lib, f"binaries/{fmpy.platform}/GcsTypes.so")
    return fmu


def read_typed_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    """Header names (quotes removed) and the rows as text, of a CSV file like the FMI reference results."""
    with path.open(newline="", encoding="utf-8") as f:
        rows = [r for r in csv.reader(f) if r]
    return [h.strip('"') for h in rows[0]], rows[1:]


def columns(path: Path, prefix: str = "") -> dict[str, list[str]]:
    """Columns of a typed CSV by name, as text; ``prefix`` (``"unit."``) is removed from the names."""
    names, rows = read_typed_csv(path)
    out = {}
    for j, n in enumerate(names):
        out[n[len(prefix) :] if prefix and n.startswith(prefix) else n] = [r[j] for r in rows]
    return out


def numeric(text: list[str]) -> np.ndarray:
    """A column as numbers for fmpy's cross-check comparison: Reals as float64, Integers as int32,
    Booleans ``true``/``false`` as int32 1/0 (fmpy compares non-float64 signals as steps)."""
    if all(t in ("true", "false") for t in text):
        return np.array([t == "true" for t in text], dtype=np.int32)
    try:
        return np.array([int(t) for t in text], dtype=np.int32)
    except ValueError:
        return np.array([float(t) for t in text], dtype=np.float64)


def structured(cols: dict[str, list[str]], names: list[str]) -> np.ndarray:
    """``time`` and ``names`` as the structured array fmpy's ``validate_result`` takes."""
    arrays = [np.array([float(t) for t in cols["time"]])] + [numeric(cols[n]) for n in names]
    dtype = [("time", np.float64)] + [(n, a.dtype) for n, a in zip(names, arrays[1:], strict=True)]
    out = np.empty(len(arrays[0]), dtype=dtype)
    for (n, _), a in zip(dtype, arrays, strict=True):
        out[n] = a
    return out


# -- closed forms (the reference files) ------------------------------------------------------------
H = 0.25
N_STEPS = 8


def fmt(v: object) -> str:
    """A value as the reference files write it (the run folder's CSV text)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return f"{v:.17g}"
    return str(v)


def single_reference(inputs_at) -> list[dict[str, object]]:
    """One GcsTypes (gain 0.5, n0 10, direction down, enabled, label "run") fed by ``inputs_at(t,
    after_event) -> (u, k, b, s)``: before doStep(t, h) the inputs take their values at t."""
    gain, n0, d, label = 0.5, 10, -1, "run"
    rows, x = [], 0.0
    u, k, b, s = inputs_at(0.0, False)
    for n in range(N_STEPS + 1):
        t = n * H
        if n > 0:
            x += H * u  # the step from t - h used the inputs set at t - h
        counter = n0 + d * n
        rows.append(
            {
                "time": t,
                "y": gain * x,
                "counter": counter,
                "ksum": counter + k,
                "direction_out": 2,
                "even": counter % 2 == 0,
                "both": bool(b),
                "text": f"{label}/{s}",
            }
        )
        u, k, b, s = inputs_at(t, True)  # set before doStep(t, h)
    return rows


def pair_reference() -> list[dict[str, object]]:
    """Two GcsTypes coupled (docs in test_types.py): a (n0 1, up, label "A", gain 1) leads, b (n0 100,
    up, label "B", gain 0.25) follows; a.counter -> b.k, a.even -> b.b, a.text -> b.s, a.ksum -> b.u
    (Integer -> Real), b.ksum -> a.k and b.y -> a.u fed back; a.b = true, a.s = "x" constant."""
    rows, xa, xb = [], 0.0, 0.0
    for n in range(N_STEPS + 1):
        ca, cb = 1 + n, 100 + n
        ksum_b = cb + ca
        ksum_a = ca + ksum_b
        if n > 0:
            xb += H * float(ksum_a)  # b's input at the end of the step (the master's convention)
            xa += H * (0.25 * xb)  # a's input: b.y at the end of the step, converged
        rows.append(
            {
                "time": n * H,
                "a.y": xa,
                "a.counter": ca,
                "a.ksum": ksum_a,
                "a.even": ca % 2 == 0,
                "a.text": "A/x",
                "b.y": 0.25 * xb,
                "b.counter": cb,
                "b.ksum": ksum_b,
                "b.both": ca % 2 == 0,
                "b.text": "B/A/x",
                "b.direction_out": 1,
            }
        )
    return rows


def write_reference(rows: list[dict[str, object]], path: Path) -> None:
    names = list(rows[0])
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(names)
        for r in rows:
            w.writerow([fmt(r[n]) for n in names])


def fmpy_inputs_at(path: Path):
    """``inputs_at(t, after_event) -> (u, k, b, s)`` of an ``_in.csv`` by fmpy's own interpolation
    (``fmpy.simulation.Input.interpolate``: linear for the continuous Real ``u``, steps for the rest)."""
    from fmpy.simulation import Input

    cols = columns(path)
    t = np.array([float(v) for v in cols["time"]])
    u = np.array([[float(v) for v in cols["u"]]])
    k = np.array([[int(float(v)) for v in cols["k"]]])
    b = np.array([[v.strip().lower() in ("true", "1") for v in cols["b"]]])
    rows = np.arange(len(t))[None, :]

    def inputs_at(time: float, after_event: bool):
        def at(table, discrete):
            return Input.interpolate(time, t.copy(), table, discrete=discrete, after_event=after_event)[0][0]

        return (
            float(at(u, False)),
            int(at(k, True)),
            bool(at(b, True)),
            cols["s"][int(at(rows, True))],
        )

    return inputs_at
