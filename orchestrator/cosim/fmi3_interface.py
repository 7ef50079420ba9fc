"""The interface of an FMI 3.0 co-simulation FMU, in the master's vocabulary.

FMI 3.0 has more value types than FMI 2.0; the master exchanges four (:data:`~gearcosim.cosim.
interface.FMI_TYPES`), and each FMI 3.0 type maps onto one of them (:data:`FMI3_TYPES`): the floats
are ``Real``, the integers (``Int8`` ... ``UInt64``) ``Integer``, Enumerations ``Enumeration`` (an
``Int64`` in FMI 3.0), and ``Boolean`` and ``String`` are themselves. :attr:`Variable.fmi_type` keeps
the FMI 3.0 type, from which :class:`~gearcosim.cosim.fmu3_unit.FmuUnit3` picks the C function
(``fmi3SetFloat32``, ``fmi3GetUInt16`` ...).

Refused by name (the FMU's file, the variable and why; locals of these kinds are left out of the
variable table, nothing ever reads them):

- ``Binary`` and ``Clock`` variables, and array variables (``<Dimension>``), that are parameters,
  inputs or outputs: the master's signals are scalars of the four types;
- an FMU without ``<CoSimulation>`` (model exchange or scheduled execution only): the master steps
  co-simulation units, fixed step, without event mode.
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any

from gearcosim.cosim.interface import (
    Interface,
    UnitError,
    Variable,
    _declared,
    _items,
    _to_float,
    description_problems,
)

__all__ = ["FMI3_CTYPES", "FMI3_RANGES", "FMI3_TYPES", "describe_fmu3"]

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

#: Causalities whose variables the master sets or reads.
_EXCHANGED = ("parameter", "structuralParameter", "calculatedParameter", "input", "output")


def describe_fmu3(path: Path, md: Any) -> Interface:
    """The :class:`Interface` of an FMI 3.0 FMU from fmpy's model description ``md``.

    Parameters
    ----------
    path : Path
        The ``.fmu`` file (for messages).
    md : fmpy.model_description.ModelDescription
        Its model description, read with ``validate=False``.

    Raises
    ------
    UnitError
        No ``<CoSimulation>`` (the message says what the FMU offers), a Binary, Clock or array
        variable that is a parameter, input or output, or a model description that contradicts itself.
    """
    cs = md.coSimulation
    if cs is None:
        offers = [
            kind
            for kind, element in (
                ("model exchange", md.modelExchange),
                ("scheduled execution", md.scheduledExecution),
            )
            if element is not None
        ]
        raise UnitError(
            f"{path}: FMI 3.0 FMU without <CoSimulation> (it offers "
            f"{' and '.join(offers) or 'no interface'}): only co-simulation FMUs run here (fixed step, "
            "without event mode)"
        )
    refused = []
    kept = []
    for v in md.modelVariables:
        exchanged = (v.causality or "local") in _EXCHANGED
        why = None
        if v.type not in FMI3_TYPES:
            why = f"a {v.type} variable"
        elif getattr(v, "dimensions", None) or getattr(v, "dimensionValueReferences", None):
            why = f"an array ({v.type} with <Dimension>)"
        if why is None:
            kept.append(v)
        elif exchanged:
            refused.append(
                f"{v.causality} {v.name!r} (line {v.sourceline}) is {why}: the master exchanges scalar "
                "Float64/Float32, Int8..UInt64, Enumeration, Boolean and String variables only"
            )
    if refused:
        raise UnitError(f"{path}: {'; '.join(refused)}")
    lies = description_problems(kept)
    if lies:
        raise UnitError(f"{path}: its modelDescription.xml contradicts itself: {'; '.join(lies)}")
    variables = {}
    for v in kept:
        declared = getattr(v, "declaredType", None)
        vtype = FMI3_TYPES[v.type]
        variables[v.name] = Variable(
            name=v.name,
            value_reference=int(v.valueReference),
            causality=_causality(v.causality),
            variability=v.variability or ("continuous" if vtype == "Real" else "discrete"),
            type=vtype,
            start=_start(v.type, v.start),
            description=v.description or "",
            min=_to_float(_declared(v, declared, "min")),
            max=_to_float(_declared(v, declared, "max")),
            items=_items(declared) if v.type == "Enumeration" else (),
            unit=str(_declared(v, declared, "unit") or ""),
            fmi_type=v.type,
        )
    return Interface(
        model_name=md.modelName,
        variables=variables,
        can_get_and_set_state=bool(cs.canGetAndSetFMUstate),
        can_serialize_state=bool(cs.canSerializeFMUstate),
        fmi_version=str(md.fmiVersion),
        generation_tool=str(getattr(md, "generationTool", None) or ""),
    )


def _causality(causality: str | None) -> str:
    """FMI 3.0's ``structuralParameter`` is set as a parameter is (before initialization)."""
    return "parameter" if causality == "structuralParameter" else causality or "local"


def _start(fmi_type: str, start: Any) -> Any:
    """A start value as the master's type (``None`` if absent or not one value)."""
    if start is None:
        return None
    text = str(start).strip()
    try:
        if fmi_type.startswith("Float"):
            return float(text)
        if fmi_type in FMI3_RANGES:
            return int(text)
        if fmi_type == "Boolean":
            return text.lower() in ("true", "1")
    except (TypeError, ValueError):
        return start
    return str(start)
