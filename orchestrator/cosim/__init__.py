"""Co-simulation: the unit interface, FMU and in-process units, typed signals, and the block-iteration
master."""

from gearcosim.cosim.fmu_unit import FmuUnit
from gearcosim.cosim.inprocess_unit import InProcessUnit
from gearcosim.cosim.interface import (
    FMI_TYPES,
    Interface,
    UnitError,
    UnitTerminated,
    Variable,
    describe_fmu,
    describe_slave,
    physical_unit,
)
from gearcosim.cosim.master import (
    Connection,
    Master,
    MasterSettings,
    NonConvergenceError,
)
from gearcosim.cosim.recording import Recording, StepStats
from gearcosim.cosim.signals import WIDENINGS, StringTable, TimedInputs, by_type, connection_problem
from gearcosim.cosim.units import Channel, Unit

__all__ = [
    "FMI_TYPES",
    "WIDENINGS",
    "Channel",
    "Connection",
    "FmuUnit",
    "InProcessUnit",
    "Interface",
    "Master",
    "MasterSettings",
    "NonConvergenceError",
    "Recording",
    "StepStats",
    "StringTable",
    "TimedInputs",
    "Unit",
    "UnitError",
    "UnitTerminated",
    "Variable",
    "by_type",
    "connection_problem",
    "describe_fmu",
    "describe_slave",
    "physical_unit",
]
