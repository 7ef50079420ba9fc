"""A refused call is the same error on gearcosim's two paths to a Python FMU (issue 26).

Through the FMU (:class:`FmuUnit`) the slave's ``FmiRefusal`` is ``fmi2Error`` with the message logged;
in-process (:class:`InProcessUnit`) the slave's method raises it directly. Both give a ``UnitError``
that names the unit, the call and the slave's message, and the refused call changes nothing.
"""

from __future__ import annotations

import numpy as np
import pytest
from ersfd_damper_slave import ErsfdDamper
from gearcosim.cosim.fmu_unit import FmuUnit
from gearcosim.cosim.inprocess_unit import InProcessUnit
from gearcosim.cosim.interface import UnitError

pytestmark = pytest.mark.fmu


@pytest.mark.parametrize("path", ["fmu", "inprocess"])
def test_a_refused_call_is_a_unit_error_naming_unit_and_call_and_changes_nothing(fmus, path):
    unit = (
        FmuUnit("d", fmus["ErsfdDamper"], memoryless=True)
        if path == "fmu"
        else InProcessUnit("d", ErsfdDamper, memoryless=True)
    )
    ch_in, ch_out = unit.channel(["x", "y", "vx", "vy"]), unit.channel(["Fx", "Fy"])
    try:
        unit.initialize(0.0, 1e-3, {"backend": "full"})
        unit.set_real(ch_in, np.array([3e-5, -1e-5, 0.0, 0.02]))
        unit.do_step(0.0, 1e-5)
        before = unit.get_real(ch_out)
        with pytest.raises(UnitError) as err:
            unit.set_real(ch_out, np.array([123.0, 0.0]))
        text = str(err.value)
        assert text.startswith("unit 'd': setReal ") and "failed: " in text
        assert "d fmi2SetReal: Fx (continuous Real output) = 123.0 refused in state 'step mode'" in text
        np.testing.assert_array_equal(unit.get_real(ch_out), before)

        blob = unit.serialize_state()
        with pytest.raises(UnitError) as err:
            unit.restore_serialized_state(b"not a state of the damper")
        text = str(err.value)
        assert text.startswith("unit 'd' (ErsfdDamper") and "state refused: " in text
        assert "fmi2DeSerializeFMUstate: state refused, no state created: not a gearcosim FMU state" in text
        assert "\n" not in text
        unit.set_real(ch_in, np.array([-2e-5, 1e-5, 0.01, 0.0]))
        unit.do_step(1e-5, 1e-5)
        unit.restore_serialized_state(blob)  # a genuine state still restores
        np.testing.assert_array_equal(unit.get_real(ch_out), before)
        unit.do_step(1e-5, 1e-5)
    finally:
        unit.terminate()
