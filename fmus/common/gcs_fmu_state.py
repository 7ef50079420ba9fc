"""FMU state of the gearcosim slaves: the in-memory object and a byte format that cannot run code.

``fmi2SerializeFMUstate`` used to pickle the state, so ``fmi2DeSerializeFMUstate`` unpickled whatever
bytes a host handed it, and crafted bytes ran arbitrary code in the host (tested). The format here
holds only numbers, strings and flat float64 arrays, and is read with ``json`` and ``numpy.frombuffer``
(neither can execute anything):

``b"GCSFMUSTATE\\0"`` (12 bytes) | ``u32`` format version | ``u32`` header length ``n`` | ``n`` bytes of
UTF-8 JSON | the arrays' raw little-endian float64 bytes, in the header's order.

The JSON header is ``{"model", "version", "schema", "values": {name: scalar | {"array": i}},
"arrays": [[shape...], ...]}``. ``model`` and ``version`` are the FMU's model identifier and version,
``schema`` a hash of the saved names and their FMI types: a state is accepted only by the FMU and
version that wrote it, with exactly the saved names (checked by the slave, which knows itself; see
``gcs_fmi_slave.SlavePlumbing._set_fmu_state``). Anything malformed decodes to a
:class:`RefusedState` carrying the reason, never to an exception (whatever the bytes, the decoder's
own failures are reasons too); the slave raises ``gcs_fmi_slave.FmiRefusal`` with that reason
(``fmi2DeSerializeFMUstate`` returns ``fmi2Error``, no state created).
"""

from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["FORMAT_VERSION", "MAGIC", "FmuState", "RefusedState", "decode", "encode"]

MAGIC = b"GCSFMUSTATE\0"
FORMAT_VERSION = 1
_HEAD = struct.Struct("<II")
#: Largest header and array payload accepted (bytes): far above any real state, far below harm.
MAX_HEADER = 1 << 20
MAX_ARRAYS = 1 << 26


@dataclass
class FmuState:
    """One saved FMU state: which FMU wrote it and its values (copies, owned by the state).

    Attributes
    ----------
    model : str
        Model identifier of the FMU (``ErsfdDamper``, ``Gear8Dof``).
    version : str
        FMU version (the modelDescription's ``version``).
    schema : str
        Hash of the saved names and their types (``gcs_fmi_slave.SlavePlumbing._state_schema``).
    values : dict
        Name -> value: ``float``, ``int``, ``bool``, ``str``, ``None`` or a float64 ``ndarray``.
    checked : bool
        The values are known to fit the FMU: true for a state a slave saved itself, false for one
        decoded from bytes until a slave has checked every value (then it is set true).
    """

    model: str
    version: str
    schema: str
    values: dict[str, Any] = field(default_factory=dict)
    checked: bool = False


@dataclass(frozen=True)
class RefusedState:
    """What bytes that are not a state of a gearcosim FMU decode to: the reason, for the log."""

    reason: str


def encode(state: FmuState) -> bytes:
    """The bytes of a state (see the module docstring).

    Raises
    ------
    TypeError
        A value of a type the format does not hold (a slave bug, not a host's mistake).
    """
    values: dict[str, Any] = {}
    arrays: list[np.ndarray] = []
    for name, value in state.values.items():
        if isinstance(value, np.ndarray):
            if value.dtype != np.float64:
                raise TypeError(f"state value {name}: array of {value.dtype}, the format holds float64")
            values[name] = {"array": len(arrays)}
            arrays.append(np.ascontiguousarray(value, dtype="<f8"))
        elif value is None or isinstance(value, bool | int | float | str):
            values[name] = value
        else:
            raise TypeError(f"state value {name}: {type(value).__name__} is not a number, string or array")
    header = {
        "model": state.model,
        "version": state.version,
        "schema": state.schema,
        "values": values,
        "arrays": [list(a.shape) for a in arrays],
    }
    text = json.dumps(header, allow_nan=True, separators=(",", ":")).encode("utf-8")
    return b"".join([MAGIC, _HEAD.pack(FORMAT_VERSION, len(text)), text, *(a.tobytes() for a in arrays)])


def _scalar_ok(value: Any) -> bool:
    return value is None or isinstance(value, bool | int | float | str)


def decode(data: bytes) -> FmuState | RefusedState:
    """A state from :func:`encode`'s bytes, or a :class:`RefusedState` saying what is wrong."""
    try:
        return _decode(bytes(data))
    except Exception as exc:  # never raise: see the module docstring
        return RefusedState(f"unreadable state bytes ({type(exc).__name__}: {exc})")


def _decode(data: bytes) -> FmuState | RefusedState:
    start = len(MAGIC) + _HEAD.size
    if len(data) < start or not data.startswith(MAGIC):
        return RefusedState(
            f"not a gearcosim FMU state ({len(data)} bytes without the header {MAGIC[:-1].decode()!r}; "
            "pickled states of earlier versions are not read)"
        )
    version, n = _HEAD.unpack_from(data, len(MAGIC))
    if version != FORMAT_VERSION:
        return RefusedState(f"state format {version}, this FMU reads format {FORMAT_VERSION}")
    if n > MAX_HEADER or start + n > len(data):
        return RefusedState(f"state header of {n} bytes does not fit the {len(data)} bytes given")
    header = json.loads(data[start : start + n].decode("utf-8"))
    if not isinstance(header, dict) or set(header) != {"model", "version", "schema", "values", "arrays"}:
        return RefusedState("state header lacks model, version, schema, values or arrays")
    model, fmu_version, schema = header["model"], header["version"], header["schema"]
    values, shapes = header["values"], header["arrays"]
    if not all(isinstance(x, str) for x in (model, fmu_version, schema)):
        return RefusedState("state header: model, version and schema must be strings")
    if not isinstance(values, dict) or not isinstance(shapes, list):
        return RefusedState("state header: values must be an object and arrays a list")
    sizes = []
    for shape in shapes:
        if not (isinstance(shape, list) and all(isinstance(d, int) and 0 <= d < MAX_ARRAYS for d in shape)):
            return RefusedState(f"state header: array shape {shape!r} is not a list of sizes")
        sizes.append(math.prod(shape))
    payload = data[start + n :]
    if 8 * sum(sizes) != len(payload) or len(payload) > MAX_ARRAYS:
        return RefusedState(f"state arrays need {8 * sum(sizes)} bytes, {len(payload)} given")
    arrays, offset = [], 0
    for shape, size in zip(shapes, sizes, strict=True):
        arrays.append(np.frombuffer(payload, dtype="<f8", count=size, offset=offset).reshape(shape).copy())
        offset += 8 * size
    out: dict[str, Any] = {}
    used = set()
    for name, value in values.items():
        if isinstance(value, dict):
            index = value.get("array")
            if set(value) != {"array"} or not isinstance(index, int) or not 0 <= index < len(arrays):
                return RefusedState(f"state value {name}: {value!r} is not an array reference")
            if index in used:
                return RefusedState(f"state value {name}: array {index} used twice")
            used.add(index)
            out[name] = arrays[index].astype(np.float64)
        elif _scalar_ok(value):
            out[name] = value
        else:
            return RefusedState(f"state value {name}: {type(value).__name__} is not a number or string")
    if len(used) != len(arrays):
        return RefusedState("state carries arrays that no value refers to")
    return FmuState(model=model, version=fmu_version, schema=schema, values=out)
