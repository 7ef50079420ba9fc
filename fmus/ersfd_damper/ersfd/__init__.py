"""ersfd: elastic ring squeeze film damper (ERSFD) and plain finite-length SFD film models (SI).

Public API (docs/contracts.md): :class:`ERSFDParams`, :class:`FLSFDParams`, :class:`Grid`,
:class:`ERSFD`, :class:`FLSFD`, :class:`DamperResult`, :class:`ContactError`; pressure fields through
``ERSFD.pressure_field`` / ``FLSFD.pressure_field`` (:class:`FilmField`, :class:`ERSFDField`); the
protocol all damper models implement (the surrogate too), :class:`DamperModel`; linearised stiffness and
damping matrices, :func:`linearise` -> :class:`DamperCoefficients` (``ersfd.coefficients``).
"""

from .coefficients import DamperCoefficients, linearise, orbit_coefficients
from .damper_protocol import DamperModel
from .ersfd_model import ERSFD, FILMS, ERSFDField
from .flsfd_model import FLSFD
from .forces import FilmField
from .params import ERSFDParams, FLSFDParams, Grid
from .result import ContactError, DamperResult

__all__ = [
    "ERSFD",
    "FILMS",
    "FLSFD",
    "ContactError",
    "DamperCoefficients",
    "DamperModel",
    "DamperResult",
    "ERSFDField",
    "ERSFDParams",
    "FLSFDParams",
    "FilmField",
    "Grid",
    "linearise",
    "orbit_coefficients",
]
