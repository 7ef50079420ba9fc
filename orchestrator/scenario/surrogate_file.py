"""A damper unit's trained surrogate file (``[units.NAME] surrogate = "s.npz"``): read, checked, passed on.

A built-in damper unit (``ersfd_damper``, ``ersfd_damper_standalone``) may name a surrogate file
trained with ``gearcosim surrogate train --out FILE`` (docs/surrogate.md). The validator

1. reads it (:func:`read_surrogate`): the path relative to the scenario file (as input tables and
   FMU files), a regular readable file, an ``ersfd`` surrogate of this code's file format whose stored
   identity hash matches its stored parameters; its content digest (SHA-256) keys the FMU builds that
   carry it and is recorded in the run manifest (:meth:`SurrogateFile.manifest`) and the resume
   fingerprint;
2. checks it against the unit's parameters (:func:`surrogate_problems`): trained for exactly the unit's
   damper geometry, film and grid (floats within the rounding ``ersfd.surrogate.PARAM_RTOL``), with
   ``model = "ersfd"``, the kinematic ring and a backend that uses a surrogate (``surrogate`` or
   ``auto``);
3. passes it to the unit (:func:`surrogate_parameter`): ``ErsfdDamper`` takes its absolute path
   through its parameter ``surrogate_file`` on every backend (the FMU through fmpy, the slave class in
   process, the native engine and the contact watch through that class: one value, whoever builds
   the damper from the unit's parameters); the standalone C FMU has the file packed into its own
   build, keyed by the file's digest (first in its index, so it is the one used for the unit's
   parameters). An SSP export bundles the file in the exported ``ErsfdDamper.fmu`` and sets
   ``surrogate_file`` to the copy (:func:`bundled_value`).

Every refusal names the key (``units.NAME.surrogate``), the value as written, the file and what is
allowed.
"""

from __future__ import annotations

import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gearcosim.files import file_problem

__all__ = [
    "DAMPERS",
    "PARAMETER",
    "SurrogateFile",
    "bundled_value",
    "read_surrogate",
    "surrogate_parameter",
    "surrogate_problems",
    "sweep_problem",
]

#: The built-in units that take a ``surrogate`` key.
DAMPERS = ("ersfd_damper", "ersfd_damper_standalone")
#: The damper slave's parameter the file reaches ``ErsfdDamper`` through.
PARAMETER = "surrogate_file"

#: The settings under which a damper unit uses a surrogate: parameter -> allowed values.
_USES_A_SURROGATE = (("model", ("ersfd",)), ("backend", ("surrogate", "auto")), ("ring", ("kinematic",)))
_TRAIN_HINT = "train one with `gearcosim surrogate train --set KEY=VALUE ... --out FILE`"


@dataclass(frozen=True)
class SurrogateFile:
    """A damper unit's surrogate file, read and checked as a surrogate.

    Attributes
    ----------
    written : str
        The value as written in the scenario.
    path : Path
        The file (absolute).
    sha256 : str
        SHA-256 of the file's bytes (hex): the FMU builds carrying it are keyed by it.
    identity : str
        The surrogate's identity hash (``ersfd.surrogate.identity_hash``: parameters, film, grid, format).
    film : str
        The film it was trained for.
    params : Any
        The ``ersfd.ERSFDParams`` it was trained for (SI).
    grid : Any
        The ``ersfd.Grid`` of the full model it was trained on.
    eps_max : float
        Its training range of the eccentricity ratio.
    """

    written: str
    path: Path
    sha256: str
    identity: str
    film: str
    params: Any
    grid: Any
    eps_max: float

    def manifest(self) -> dict[str, Any]:
        """JSON-able provenance: file, digests, what it was trained for."""
        return {
            "file": str(self.path),
            "written": self.written,
            "sha256": self.sha256,
            "identity_hash": self.identity,
            "film": self.film,
            "grid": [self.grid.n_theta, self.grid.n_z],
            "eps_max": self.eps_max,
            "h_boss": self.params.h_boss,
        }


def read_surrogate(
    raw: Any, key: str, folder: Path, builtin: str | None
) -> tuple[SurrogateFile | None, list[tuple[str, str]]]:
    """Read the surrogate file a unit names (``raw``: the TOML value of ``key``, None when absent).

    Parameters
    ----------
    raw : Any
        The value as written (a string; other types are refused by the schema's type check).
    key : str
        ``units.NAME.surrogate``.
    folder : Path
        The scenario file's folder (relative paths start there).
    builtin : str or None
        The unit's built-in name (None: an FMU file, which takes no ``surrogate``).

    Returns
    -------
    (SurrogateFile or None, list of (key, reason))
        The file, or None with the problems.
    """
    if raw is None or not isinstance(raw, str):
        return None, []
    if builtin not in DAMPERS:
        what = f"the built-in {builtin!r}" if builtin else "an FMU file"
        return None, [
            (
                key,
                f"{raw!r}: a trained surrogate is for the built-in dampers ({', '.join(DAMPERS)}), and "
                f"this unit is {what}; remove the key",
            )
        ]
    path = Path(raw).expanduser()
    if not path.is_absolute():
        path = (folder / path).resolve()
    problem = file_problem(path, "a surrogate file (.npz, gearcosim surrogate train --out FILE)")
    if problem is not None:
        return None, [(key, f"{raw!r}: {problem} (paths are relative to the scenario file)")]
    from ersfd import surrogate  # numba inside: imported where a unit names a surrogate
    from gearcosim.builtin.build import file_digest

    try:
        if not zipfile.is_zipfile(path):  # np.load would try it as a pickle and say so
            raise zipfile.BadZipFile("not an .npz archive (not a zip file)")
        sur = surrogate.load(path)
        digest = file_digest(path)
    except surrogate.SurrogateMismatch as exc:  # another file format, or a stored hash that does not fit
        return None, [(key, f"{raw!r}: {exc}")]
    except (OSError, EOFError, KeyError, TypeError, ValueError, zipfile.BadZipFile) as exc:
        return None, [
            (
                key,
                f"{raw!r}: {path} is not a readable surrogate file of gearcosim "
                f"({type(exc).__name__}: {exc}); {_TRAIN_HINT}",
            )
        ]
    return (
        SurrogateFile(raw, path, digest, sur.hash, sur.film, sur.params, sur.grid, float(sur.eps_max)),
        [],
    )


def _value(spec: Any, name: str) -> Any:
    """A unit's parameter value: the scenario's, else the unit's start value (``UnitSpec.value``)."""
    return spec.value(name)


def surrogate_problems(spec: Any) -> list[tuple[str, str]]:
    """Whether a unit's surrogate file fits the unit, and if so pass it on (:func:`surrogate_parameter`).

    Parameters
    ----------
    spec : UnitSpec
        The unit, its parameters read: the file must be trained for exactly its damper parameters,
        film and grid, and its settings must use a surrogate.

    Returns
    -------
    list of (key, reason)
        Empty when it fits (or the unit names none).
    """
    sur = spec.surrogate
    key = f"units.{spec.name}.surrogate"
    if spec.builtin == "ersfd_damper" and spec.fmi_parameters.get(PARAMETER):  # "" (the default) is no file
        where = f"units.{spec.name}.parameters.{PARAMETER}"
        return [
            (
                where,
                f"{spec.fmi_parameters[PARAMETER]!r}: a surrogate file is set by the unit's key {key!r} "
                "(a path relative to the scenario file, checked), not as a parameter",
            )
        ]
    if sur is None or spec.interface is None:
        return []
    for name, allowed in _USES_A_SURROGATE:
        value = _value(spec, name)
        if value is not None and value not in allowed:
            return [
                (
                    key,
                    f"{sur.written!r}: parameter {name} = {value!r} uses no surrogate; a surrogate file "
                    f"needs {name} = {' | '.join(repr(a) for a in allowed)} (or remove the key)",
                )
            ]
    from ersfd import surrogate

    slave = sys.modules[_slave_class().__module__]
    values = {n: v for n in slave.SETTINGS if (v := _value(spec, n)) is not None}
    try:
        params, grid = slave.damper_settings(values)
    except (TypeError, ValueError):
        return []  # the parameters themselves are refused (the dry initialisation says why)
    film = _value(spec, "film") or "pi"
    diffs = surrogate.differences(sur.params, sur.film, sur.grid, params, film, grid)
    if diffs:
        text = "; ".join(d.replace(", requested ", f", unit {spec.name!r} ") for d in diffs)
        return [
            (
                key,
                f"{sur.written!r}: {sur.path} was trained for other damper settings than the unit's; "
                f"differing: {text}. A surrogate file must be trained for exactly the unit's parameters: "
                f"{_TRAIN_HINT}, or set the unit's parameters to the file's",
            )
        ]
    surrogate_parameter(spec)
    return []


def surrogate_parameter(spec: Any) -> None:
    """Pass a checked surrogate file to an ``ersfd_damper`` unit: its parameter ``surrogate_file``, the
    file's absolute path."""
    if spec.surrogate is not None and spec.builtin == "ersfd_damper":
        spec.fmi_parameters[PARAMETER] = str(spec.surrogate.path)


def bundled_value(spec: Any) -> str | None:
    """``surrogate_file`` of a unit's self-contained FMU build (the bundled copy, relative to its
    resources folder: ``build_fmu("ErsfdDamper", surrogate=...)``), or None without a surrogate."""
    if spec.surrogate is None or spec.builtin != "ersfd_damper":
        return None
    from gearcosim.builtin.build import SURROGATE_FOLDER

    return f"{SURROGATE_FOLDER}/{spec.surrogate.path.name}"


def sweep_problem(spec: Any, target: str) -> str | None:
    """Why a sweep over the FMU parameter ``target`` of a unit cannot keep the unit's surrogate file
    (one file is trained for one value of each of the damper's geometry, film and grid parameters,
    and of the settings that use it), or None."""
    if spec.surrogate is None:
        return None
    slave = sys.modules[_slave_class().__module__]
    if target not in {*slave.SETTINGS, "film", *(n for n, _ in _USES_A_SURROGATE)}:
        return None
    return (
        f"units.{spec.name}.surrogate = {spec.surrogate.written!r} is trained for one value of "
        f"{target!r} (the file's settings: every point would be refused); sweep without the key (each "
        "point then looks up the surrogate for its parameters) or over another parameter"
    )


def _slave_class() -> type:
    from gearcosim.builtin import load_slave_class

    return load_slave_class("ersfd_damper")
