"""The FMI 3.0 value types in the master's vocabulary (what :func:`gearcosim.cosim.interface.describe_fmu`
makes of an FMI 3.0 co-simulation FMU, :func:`~gearcosim.cosim.interface.describe_fmu3`).

FMI 3.0 has more value types than FMI 2.0; the master exchanges four
(:data:`~gearcosim.cosim.interface.FMI_TYPES`), and each FMI 3.0 type maps onto one of them
(:data:`FMI3_TYPES`): the floats are ``Real``, the integers (``Int8`` ... ``UInt64``) ``Integer``,
Enumerations ``Enumeration`` (an ``Int64`` in FMI 3.0), and ``Boolean`` and ``String`` are themselves.
:attr:`~gearcosim.cosim.interface.Variable.fmi_type` keeps the FMI 3.0 type, from which
:class:`~gearcosim.cosim.fmu3_unit.FmuUnit3` picks the C function (``fmi3SetFloat32``,
``fmi3GetUInt16`` ...).

Refused by name when an FMU is described (the FMU's file, the variable and why; locals of these
kinds are left out of the variable table, nothing ever reads them):

- ``Binary`` and ``Clock`` variables, and array variables (``<Dimension>``), that are parameters,
  inputs or outputs: the master's signals are scalars of the four types;
- an FMU without ``<CoSimulation>`` (model exchange or scheduled execution only): the master steps
  co-simulation units, fixed step, without event mode.
"""

from __future__ import annotations

import ctypes
from typing import Any

__all__ = ["FMI3_CTYPES", "FMI3_RANGES", "FMI3_TYPES"]

#: FMI 3.0 value type -> the master's value type.
FMI3_TYPES: dict[str, str] = {
    "Float64": "Real",
    "Float32": "Real",
    "Int8": "Integer",
    "UInt8": "Integer",
    "Int16": "Integer",
    "UInt16": "Integer",
    "Int32": "Integer",
    "UInt32": "Integer",
    "Int64": "Integer",
    "UInt64": "Integer",
    "Enumeration": "Enumeration",
    "Boolean": "Boolean",
    "String": "String",
}

#: C type of one value of each FMI 3.0 type (``fmi3PlatformTypes.h``; an Enumeration is an Int64).
FMI3_CTYPES: dict[str, Any] = {
    "Float64": ctypes.c_double,
    "Float32": ctypes.c_float,
    "Int8": ctypes.c_int8,
    "UInt8": ctypes.c_uint8,
    "Int16": ctypes.c_int16,
    "UInt16": ctypes.c_uint16,
    "Int32": ctypes.c_int32,
    "UInt32": ctypes.c_uint32,
    "Int64": ctypes.c_int64,
    "UInt64": ctypes.c_uint64,
    "Enumeration": ctypes.c_int64,
    "Boolean": ctypes.c_bool,
    "String": ctypes.c_char_p,
}

#: The value range of each FMI 3.0 integer type (Enumerations are Int64).
FMI3_RANGES: dict[str, tuple[int, int]] = {
    name: (-(2 ** (bits - 1)), 2 ** (bits - 1) - 1) if name.startswith("Int") else (0, 2**bits - 1)
    for name, bits in (
        ("Int8", 8),
        ("UInt8", 8),
        ("Int16", 16),
        ("UInt16", 16),
        ("Int32", 32),
        ("UInt32", 32),
        ("Int64", 64),
        ("UInt64", 64),
    )
}
FMI3_RANGES["Enumeration"] = FMI3_RANGES["Int64"]
