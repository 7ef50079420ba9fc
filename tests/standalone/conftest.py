"""Fixtures of the standalone damper FMU tests: both standalone FMUs and the Python damper FMU, built once
per session from the current sources and extracted once; the C kernel compiled with its test entry point."""

from __future__ import annotations

import ctypes
from pathlib import Path

import pytest
from gearcosim.builtin import build_fmu, build_standalone
from gearcosim.builtin.c_fmu import compile_shared_library
from gearcosim.builtin.standalone import C_SOURCE_DIR


@pytest.fixture(autouse=True)
def empty_surrogate_cache(tmp_path, monkeypatch):
    """Only the shipped surrogates count for the Python damper (not whatever is in ~/.cache)."""
    monkeypatch.setenv("GEARCOSIM_CACHE", str(tmp_path / "cache"))


@pytest.fixture(scope="session")
def sa_fmus(tmp_path_factory) -> dict[str, Path]:
    """ErsfdDamperStandalone.fmu (FMI 2.0), ErsfdDamperStandalone3.fmu (FMI 3.0) and ErsfdDamper.fmu."""
    out = tmp_path_factory.mktemp("sa_fmus")
    fmus = build_standalone(out)
    fmus["ErsfdDamper"] = build_fmu("ErsfdDamper", out)
    return fmus


@pytest.fixture(scope="session")
def sa_unzipped(sa_fmus, tmp_path_factory) -> dict[str, Path]:
    """Each FMU extracted once per session."""
    from fmpy import extract

    root = tmp_path_factory.mktemp("sa_unzipped")
    return {name: Path(extract(str(path), str(root / name))) for name, path in sa_fmus.items()}


@pytest.fixture(scope="session")
def kernel(tmp_path_factory) -> ctypes.CDLL:
    """The C evaluation (gcs_ersfd_surrogate.c, gcs_ersfd_hmin.c) compiled with its test entry point
    ``gcs_eval_many`` (not in the FMU)."""
    lib = tmp_path_factory.mktemp("kernel") / "gcs_kernel.so"
    sources = [C_SOURCE_DIR / "gcs_ersfd_surrogate.c", C_SOURCE_DIR / "gcs_ersfd_hmin.c"]
    compile_shared_library(sources, lib, defines={"GCS_KERNEL_TEST_API": "1"}, flags=("-O2",))
    k = ctypes.CDLL(str(lib))
    p = ctypes.POINTER(ctypes.c_double)
    k.gcs_eval_many.argtypes = [p, ctypes.c_size_t, p, p, p, p, p, p]
    k.gcs_eval_many.restype = None
    for name in ("gcs_h_min_table_size", "gcs_pairs_size"):
        getattr(k, name).argtypes = [p]
        getattr(k, name).restype = ctypes.c_size_t
    for name in ("gcs_h_min_prepare", "gcs_pairs_prepare"):
        getattr(k, name).argtypes = [p, p]
        getattr(k, name).restype = None
    k.gcs_packed_problem.argtypes = [p, ctypes.c_size_t]
    k.gcs_packed_problem.restype = ctypes.c_char_p
    k.gcs_geometry_problem.argtypes = [p, ctypes.c_size_t]
    k.gcs_geometry_problem.restype = ctypes.c_char_p
    return k
