"""The damper slave in process with the source's settings (:data:`fmpy_driver.SOURCE_RING`): the kinematic
ring, the half-Sommerfeld film and its surrogate, as the suites' fmpy driver sets a damper FMU. The
slave's own default is the elastic ring; the tests of the elastic ring set it themselves."""

from __future__ import annotations

from typing import Any

from fmpy_driver import SOURCE_RING


def source_damper(instance_name: str, **kwargs: Any) -> Any:
    """``ErsfdDamper(instance_name=..., **kwargs)`` set to :data:`SOURCE_RING` (attributes written
    afterwards override it, as a host's start values would)."""
    from ersfd_damper_slave import ErsfdDamper

    d = ErsfdDamper(instance_name=instance_name, **kwargs)
    for name, value in SOURCE_RING.items():
        setattr(d, name, value)
    return d
