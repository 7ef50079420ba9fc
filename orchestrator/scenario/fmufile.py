"""Checks of an FMU file that its model description cannot show: a binary for this platform.

An FMU is a zip archive; its co-simulation binary lives in ``binaries/<platform>/<modelIdentifier>``
with the platform's shared-library suffix (FMI 2.0 section 2.3: ``linux64``; FMI 3.0 section 2.5.1:
the platform tuple, ``x86_64-linux``). fmpy reads the model description
of any FMU, but instantiating one without the binary for this machine fails deep inside fmpy
("Cannot find shared library"); :func:`binary_problem` says so at validation, with what the FMU
does ship.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import fmpy
from fmpy import read_model_description

__all__ = ["binary_problem"]


def binary_problem(path: Path) -> str | None:
    """Why the FMU at ``path`` cannot run on this machine (no binary for this platform), or None."""
    try:
        md = read_model_description(str(path), validate=False)
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
    except Exception:  # unreadable FMUs are reported by describe_fmu
        return None
    if md.coSimulation is None:
        return None
    platform = fmpy.platform_tuple if str(md.fmiVersion).startswith("3.") else fmpy.platform
    want = f"binaries/{platform}/{md.coSimulation.modelIdentifier}{fmpy.sharedLibraryExtension}"
    if want in names:
        return None
    shipped = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2})
    has = (
        f"it has binaries for {', '.join(shipped)}" if shipped else "it has no binaries at all (source only?)"
    )
    return f"FMU {path.name} cannot run on this machine: no {want} ({has}); build or export it for {platform}"
