"""The validator's dry initialisation: each unit initialised once, alone, with its parameters, to report
what it refuses (under the key of the parameter it names) and keep what it logs (``gearcosim
validate --log-level``)."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import cast

from gearcosim.builtin import is_fmu_only, load_slave_class
from gearcosim.cosim.fmu_unit import fmu_unit
from gearcosim.cosim.inprocess_unit import InProcessUnit
from gearcosim.cosim.tempdirs import FmuUnpackError, remove_stale
from gearcosim.cosim.unit_log import UnitLog
from gearcosim.cosim.units import Unit
from gearcosim.scenario.dependents import root_message
from gearcosim.scenario.model import UnitSpec
from gearcosim.scenario.values import input_setter
from gearcosim.status import step

__all__ = ["dry_initialize"]


def dry_initialize(units: dict[str, UnitSpec], fail: Callable[[str, str], None]) -> list[UnitLog]:
    """Initialise each unit alone with its parameters; report what it refuses.

    The FMUs unpacked here are removed when each unit terminates; those of a validation killed
    before (``gcs-fmu-<pid>-*`` of a process that is gone) are removed first. An FMU that cannot be
    unpacked (a full disk, too large) is reported under the unit's ``fmu`` key.

    Parameters
    ----------
    units : dict
        The unit specifications without problems of their own, by name.
    fail : callable
        ``fail(key, reason)``: records a problem under a scenario key.

    Returns
    -------
    list of UnitLog
        What each unit initialised logged (:mod:`gearcosim.cosim.unit_log`), in the order of ``units``.
    """
    remove_stale()
    logs: list[UnitLog] = []
    for uname, spec in units.items():
        try:
            unit: Unit = (
                InProcessUnit(uname, load_slave_class(spec.builtin))
                if spec.builtin and not is_fmu_only(spec.builtin)
                else fmu_unit(uname, cast(Path, spec.path), interface=spec.interface)  # None: in-process
            )
        except Exception as exc:
            fail(f"units.{uname}.fmu", f"cannot instantiate: {exc}")
            continue
        try:
            # a first initialisation compiles the unit's numba kernels (cached on disk after)
            with step(f"initialising unit {uname} (the first time: compiling its numba kernels, cached)"):
                unit.initialize(0.0, None, spec.fmi_parameters, in_initialization=input_setter(spec.inputs))
        except FmuUnpackError as exc:  # not the parameters: the FMU file or the disk
            fail(f"units.{uname}.fmu", str(exc))
        except Exception as exc:  # UnitError, or whatever else an FMU's library raises
            message = root_message(exc)
            # point at the parameter the unit names, when it names one of ours
            named = [
                key
                for target, key in spec.param_keys.items()
                if re.search(rf"(?<![A-Za-z0-9_]){re.escape(target)}(?![A-Za-z0-9_])", message)
            ]
            where = f"units.{uname}.parameters" + (f".{named[0]}" if len(named) == 1 else "")
            fail(where, f"refused by the unit: {message}")
        finally:
            unit.terminate()
            logs.append(unit.log)
    return logs
