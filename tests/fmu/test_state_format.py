"""Serialised FMU states: a format that cannot run code, accepted only by the FMU and version that wrote it.

The previous format was pickle: ``fmi2DeSerializeFMUstate`` unpickled any bytes, and crafted bytes ran
code in the host (the fact is shown below with ``pickle`` itself). Now crafted, truncated or foreign
bytes are refused (``gcs_fmi_slave.FmiRefusal``: fmi2Error through the FMU) with the reason, and
nothing changes; a genuine state still round-trips (issue 26).
"""

from __future__ import annotations

import json
import pickle
import struct

import gcs_fmu_state
import numpy as np
import pytest
from ersfd_damper_slave import ErsfdDamper
from fmpy.fmi1 import FMICallException
from fmpy_driver import FmuDriver
from fmu_helpers import start
from gcs_fmi_slave import FmiRefusal
from gear_8dof_slave import Gear8Dof
from source_damper import source_damper


class _Payload:
    """Unpickling this creates a file: arbitrary code in whoever calls ``pickle.loads``."""

    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _crafted(tmp_path) -> tuple[bytes, object]:
    marker = tmp_path / "code_ran"
    return pickle.dumps({"x": _Payload(str(marker))}), marker


def test_fact_pickled_state_bytes_run_code(tmp_path):
    blob, marker = _crafted(tmp_path)
    pickle.loads(blob).get("x").close()
    assert marker.exists()  # what the old fmi2DeSerializeFMUstate did with these bytes


def _error(d: FmuDriver, call, *args) -> str:
    """``call``: fmi2Error, one message logged (``logStatusError``, by the binary); its text."""
    before = len(d.messages)
    with pytest.raises(FMICallException) as err:
        call(*args)
    assert err.value.status == 3  # fmi2Error
    ((status, category, text),) = d.messages[before:]
    assert (status, category) == ("error", "logStatusError") and "FmiRefusal: " in text
    return text


@pytest.mark.fmu
def test_crafted_states_through_the_fmu_are_errors_run_nothing_and_a_genuine_one_round_trips(
    unzipped, tmp_path
):
    blob, marker = _crafted(tmp_path)
    d = FmuDriver(unzipped["ErsfdDamper"], "d")  # logging on: FMI's default of a host, not required
    try:
        d.enter_init()
        d.set(backend="full")
        d.fmu.exitInitializationMode()
        d.set(x=3e-5, vy=0.02)
        d.step(1e-5)
        names = ("Fx", "Fy", "p_max_inner", "x", "vy")
        before = d.get(*names)
        saved = d.fmu.getFMUstate()
        genuine = d.fmu.serializeFMUstate(saved)
        d.fmu.freeFMUstate(saved)

        text = _error(d, d.fmu.deSerializeFMUstate, blob)  # pickled bytes: no state created
        assert not marker.exists()
        assert "fmi2DeSerializeFMUstate: state refused, no state created: not a gearcosim FMU state" in text
        edited = _rewrite_header(genuine, lambda h: h["values"].update(h_boss="thick"))
        state = d.fmu.deSerializeFMUstate(edited)  # well-formed bytes of this FMU: decoded ...
        text = _error(d, d.fmu.setFMUstate, state)  # ... refused when set, values checked
        d.fmu.freeFMUstate(state)
        assert "fmi2SetFMUstate: state refused, nothing changed: state value h_boss = 'thick'" in text
        assert d.get(*names) == before  # nothing changed

        d.set(x=-2e-5, vy=-0.01)
        d.step(1e-5)
        assert d.get(*names) != before
        state = d.fmu.deSerializeFMUstate(genuine)  # the genuine state still round-trips
        d.fmu.setFMUstate(state)
        d.fmu.freeFMUstate(state)
        assert d.get(*names) == before
        d.time = 1e-5
        d.step(1e-5)
        assert not d.errors()[2:]  # only the two refusals
    finally:
        d.free(terminate=True)


def test_a_genuine_state_round_trips_bit_for_bit():
    g = start(Gear8Dof(instance_name="g"))
    g.Fpx, g.Fgy = 40.0, -3.0
    assert g.do_step(0.0, 2e-5)
    saved = g._get_fmu_state()
    blob = Gear8Dof._fmu_state_to_bytes(saved)
    assert blob.startswith(gcs_fmu_state.MAGIC)
    back = Gear8Dof._fmu_state_from_bytes(blob)
    assert isinstance(back, gcs_fmu_state.FmuState) and back.model == "Gear8Dof" and back.version == "2.0"
    assert back.values.keys() == saved.values.keys()
    for name, value in saved.values.items():
        if isinstance(value, np.ndarray):
            assert back.values[name].tobytes() == value.tobytes()
        else:
            assert back.values[name] == value or (value != value and back.values[name] != back.values[name])
    other = start(Gear8Dof(instance_name="other"))
    other._set_fmu_state(back)  # raises if refused
    for s in (g, other):
        s.Fpx = 10.0
        assert s.do_step(2e-5, 2e-5)
    assert other._y.tolist() == g._y.tolist()


def _genuine() -> tuple[ErsfdDamper, bytes]:
    d = source_damper("d")
    d.backend = "full"
    start(d)
    return d, ErsfdDamper._fmu_state_to_bytes(d._get_fmu_state())


def _rewrite_header(blob: bytes, change) -> bytes:
    n = struct.unpack_from("<II", blob, len(gcs_fmu_state.MAGIC))[1]
    start_ = len(gcs_fmu_state.MAGIC) + 8
    header = json.loads(blob[start_ : start_ + n])
    change(header)
    text = json.dumps(header).encode()
    return gcs_fmu_state.MAGIC + struct.pack("<II", 1, len(text)) + text + blob[start_ + n :]


@pytest.mark.parametrize(
    ("case", "text"),
    [
        ("empty", "not a gearcosim FMU state"),
        ("truncated", "does not fit"),
        ("format", "state format 99"),
        ("version", "version 1.0; this is ErsfdDamper version 2.0"),
        ("model", "a state of Gear8Dof"),
        ("renamed", "are not this FMU's"),
        ("type", "state value h_boss = 'thick' does not fit"),
        ("mode", "state value _fmi_mode = 'flying' does not fit"),
        ("array", "is not an array reference"),
        ("json", "unreadable state bytes"),
    ],
)
def test_malformed_or_foreign_state_bytes_are_refused(case, text):
    d, blob = _genuine()
    bad = {
        "empty": lambda: b"",
        "truncated": lambda: blob[:40],
        "format": lambda: gcs_fmu_state.MAGIC + struct.pack("<II", 99, 2) + b"{}",
        "version": lambda: _rewrite_header(blob, lambda h: h.update(version="1.0")),
        "model": lambda: _rewrite_header(blob, lambda h: h.update(model="Gear8Dof")),
        "renamed": lambda: _rewrite_header(blob, lambda h: h["values"].update(L2=h["values"].pop("L"))),
        "type": lambda: _rewrite_header(blob, lambda h: h["values"].update(h_boss="thick")),
        "mode": lambda: _rewrite_header(blob, lambda h: h["values"].update(_fmi_mode="flying")),
        "array": lambda: _rewrite_header(blob, lambda h: h["values"].update(x={"array": 7})),
        "json": lambda: gcs_fmu_state.MAGIC + struct.pack("<II", 1, 3) + b"{x:",
    }[case]()
    before = {n: getattr(d, n) for n in ("x", "h_boss", "Fx", "_fmi_mode")}
    with pytest.raises(FmiRefusal) as err:  # deserialising (bytes, model, version) or setting (values)
        d._set_fmu_state(ErsfdDamper._fmu_state_from_bytes(bad))
    assert text in str(err.value) and (
        "nothing changed" in str(err.value) or "no state created" in str(err.value)
    )
    assert {n: getattr(d, n) for n in ("x", "h_boss", "Fx", "_fmi_mode")} == before
    assert not d.log_queue


def test_serialising_something_else_is_refused():
    with pytest.raises(FmiRefusal, match="dict is not an FMU state of a gearcosim FMU"):
        ErsfdDamper._fmu_state_to_bytes({"not": "a state"})
    assert isinstance(gcs_fmu_state.decode(b"not a state"), gcs_fmu_state.RefusedState)
