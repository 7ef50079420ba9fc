"""The standalone damper FMUs in the tests: the tests' one fmpy driver (:mod:`fmpy_driver`) with the log
messages captured and (FMI 2.0) the host's memory callbacks counted; the Python damper as reference."""

from __future__ import annotations

from pathlib import Path

from fmpy import read_model_description
from fmpy_driver import SOURCE_RING, STATUS, FmuDriver, call_status

INPUTS = ("x", "y", "vx", "vy")
OUTPUTS = ("Fx", "Fy", "eps", "beta", "h_min", "p_max_inner", "p_max_outer", "Fx_outer", "Fy_outer")


class Driver(FmuDriver):
    """A standalone damper FMU through the tests' one fmpy driver (:mod:`fmpy_driver`): a status of
    error or worse raises ``FMICallException``, the memory callbacks of FMI 2.0 counted in ``n_alloc``,
    ``n_free``."""

    NO_SET_PRIOR = False

    def __init__(self, unzipdir: Path, instance_name: str = "inst", logging: bool = True) -> None:
        super().__init__(unzipdir, instance_name, logging=logging, count_memory=True)

    def set_inputs(self, state) -> None:
        self.set(**dict(zip(INPUTS, state, strict=True)))

    def outputs(self) -> list[float]:
        return self.get(*OUTPUTS)

    def saturated(self) -> bool:
        return bool(self.fmu.getBoolean(self.vr("saturated"))[0])

    def step(self, h: float = 1e-4) -> int:
        """doStep; returns the status (0 ok, 2 discard), raises FMICallException on error."""
        return super().step(h)

    def free(self) -> None:
        super().free()


class Fmi2(Driver):
    """An FMI 2.0 FMU (through fmpy's ``FMU2Slave``)."""


class Fmi3(Driver):
    """An FMI 3.0 FMU (through fmpy's ``FMU3Slave``)."""


def reference(state, **params) -> list[float]:
    """The Python damper slave's outputs at one state (in this process, the same surrogate; the source's
    kinematic ring, :data:`fmpy_driver.SOURCE_RING`, unless ``params`` say otherwise)."""
    from ersfd_damper_slave import ErsfdDamper

    ref = ErsfdDamper(instance_name="ref")
    for k, v in {**SOURCE_RING, **params}.items():
        setattr(ref, k, v)
    ref.setup_experiment(0.0, None, None)
    ref.enter_initialization_mode()
    ref.exit_initialization_mode()
    ref.x, ref.y, ref.vx, ref.vy = state
    assert ref.do_step(0.0, 1e-4)
    return [getattr(ref, n) for n in OUTPUTS]


def close(a, b, rtol=1e-9) -> bool:
    scale = max(abs(v) for v in b)
    return all(abs(x - y) <= rtol * scale for x, y in zip(a, b, strict=True))


def driver(unzipdir: Path, instance_name: str = "inst", logging: bool = True) -> Fmi2 | Fmi3:
    """The driver of the FMU's FMI version."""
    version = read_model_description(str(unzipdir)).fmiVersion
    cls = Fmi3 if version.startswith("3") else Fmi2
    return cls(unzipdir, instance_name, logging)


__all__ = ["INPUTS", "OUTPUTS", "STATUS", "Fmi2", "Fmi3", "call_status", "close", "driver", "reference"]
