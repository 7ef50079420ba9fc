"""How the master moves values between the units and its signal vector: one strategy object per
master, chosen once at its construction (:func:`make_exchange`).

:class:`RealExchange` is the fast path for systems whose couplings and recordings are all Real: one
``get_real`` / ``set_real`` per unit and call. :class:`TypedExchange` adds, per unit, one typed call per
other value type (Integer, Boolean, String; Strings travel as indices into the master's
:class:`gearcosim.cosim.signals.StringTable`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from gearcosim.cosim.recording import Recording
from gearcosim.cosim.signals import StringTable
from gearcosim.cosim.units import Channel, Unit

__all__ = ["RealExchange", "TypedExchange", "make_exchange"]


@dataclass
class RealExchange:
    """Reals only.

    Attributes
    ----------
    signal : ndarray
        The master's signal vector (shared, updated in place).
    out_ch, out_slice : dict
        Per unit: the channel of its coupled Real outputs and their place in ``signal``.
    in_ch, in_idx : dict
        Per unit: the channel of its connected Real inputs and the indices of their sources in ``signal``.
    rec_ch : list of (Unit, Channel, ndarray)
        The recorded Reals: unit, channel, columns of the recording.
    recording : Recording
    in_lin : dict
        Per unit with a linear transformation on a connected Real input: ``(factor, offset)`` arrays
        over its Real inputs (the input is ``factor * source + offset``); the others gather plainly.
    """

    signal: np.ndarray
    out_ch: dict[str, Channel]
    out_slice: dict[str, slice]
    in_ch: dict[str, Channel]
    in_idx: dict[str, np.ndarray]
    rec_ch: list[tuple[Unit, Channel, np.ndarray]]
    recording: Recording
    in_lin: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    def read_outputs(self, unit: Unit) -> None:
        """The unit's coupled outputs into the signal vector."""
        ch = self.out_ch[unit.name]
        if len(ch):
            self.signal[self.out_slice[unit.name]] = unit.get_real(ch)

    def inputs(self, name: str) -> np.ndarray:
        """The connected Real inputs of unit ``name`` from the signal vector (transformed)."""
        v = self.signal[self.in_idx[name]]
        lin = self.in_lin.get(name)
        return v if lin is None else lin[0] * v + lin[1]

    def set_inputs(self, unit: Unit, values: np.ndarray | None = None) -> None:
        """The unit's connected inputs from the signal vector (its Reals from ``values`` if given)."""
        ch = self.in_ch[unit.name]
        if len(ch):
            unit.set_real(ch, self.inputs(unit.name) if values is None else values)

    def record(self, t: float) -> None:
        """One row of the recorded variables at time ``t`` (s)."""
        row = np.empty(len(self.recording.names))
        for unit, ch, cols in self.rec_ch:
            row[cols] = unit.get_real(ch)
        self.recording.t.append(t)
        self.recording.values.append(row)


@dataclass
class TypedExchange(RealExchange):
    """Reals as :class:`RealExchange`, and the other value types.

    Attributes
    ----------
    out_typed : dict
        Per unit: ``(channel, slice of signal)`` of its coupled non-Real outputs, one per type.
    in_typed : dict
        Per unit: ``(channel, source indices)`` of its connected non-Real inputs, one per type.
    rec_typed : list of (Unit, Channel, ndarray)
        The recorded non-Real variables.
    strings : StringTable
    """

    out_typed: dict[str, list[tuple[Channel, slice]]] = field(default_factory=dict)
    in_typed: dict[str, list[tuple[Channel, np.ndarray]]] = field(default_factory=dict)
    rec_typed: list[tuple[Unit, Channel, np.ndarray]] = field(default_factory=list)
    strings: StringTable = field(default_factory=StringTable)

    def _encode(self, ch: Channel, values: Any) -> Any:
        return self.strings.encode(values) if ch.type == "String" else values

    def read_outputs(self, unit: Unit) -> None:
        super().read_outputs(unit)
        for ch, sl in self.out_typed[unit.name]:
            self.signal[sl] = self._encode(ch, unit.get_values(ch))

    def set_inputs(self, unit: Unit, values: np.ndarray | None = None) -> None:
        super().set_inputs(unit, values)
        for ch, idx in self.in_typed[unit.name]:
            v = self.signal[idx]
            unit.set_values(ch, self.strings.decode(v) if ch.type == "String" else v)

    def record(self, t: float) -> None:
        super().record(t)
        row = self.recording.values[-1]
        for unit, ch, cols in self.rec_typed:
            row[cols] = self._encode(ch, unit.get_values(ch))


def make_exchange(
    real: RealExchange,
    out_typed: dict[str, list[tuple[Channel, slice]]],
    in_typed: dict[str, list[tuple[Channel, np.ndarray]]],
    rec_typed: list[tuple[Unit, Channel, np.ndarray]],
    strings: StringTable,
) -> RealExchange:
    """``real`` where every coupling and recording is Real, else the :class:`TypedExchange` over the
    same Real tables and these typed ones."""
    if not (rec_typed or any(out_typed.values()) or any(in_typed.values())):
        return real
    shared = {f.name: getattr(real, f.name) for f in fields(RealExchange)}
    return TypedExchange(
        **shared, out_typed=out_typed, in_typed=in_typed, rec_typed=rec_typed, strings=strings
    )
