"""Parameters of the 8-DOF spiral bevel gear pair (SI units), validated on construction.

Defaults are docs/design.md section 5 (source values where the source gives them, our assumptions
otherwise). Every field is SI except the angles (``*_deg``, degrees) and the speed (``speed_rpm``,
pinion revolutions per minute), whose units are in their names.

Model decisions where the design is silent (also in ``docs/gearpair.md``):

- The mesh stiffness and the static transmission error are Fourier series in the mesh phase
  ``phi = omega_m t``: ``k_h = k_m (1 + sum_j kh_cos[j] cos((j+1) phi) + kh_sin[j] sin((j+1) phi))`` and
  ``e_n = sum_j ste_cos[j] cos((j+1) phi) + ste_sin[j] sin((j+1) phi)``, at most ``MAX_HARMONICS``
  harmonics each; the series must keep ``k_h > 0`` (sum of absolute coefficients < 1).
- Support damping is given as a damping ratio of each support direction alone,
  ``c = 2 zeta_support sqrt(k m)`` (docs/design.md section 5: 2 % of critical per direction).
- ``gravity`` (m/s^2) acts along +y_p and -y_g (the source's signs); in our frames both are the same
  global direction (normal to the plane of the two axes), see :mod:`gearpair.geometry`.
- ``support`` (docs/gearpair.md, "Support topology"): ``"parallel"`` (the source) puts the damper force
  on the body centre, in parallel with the support stiffness ``k_px ...``; ``"series"`` gives each
  journal (the bearing's outer race) its own lateral DOF pair of mass ``m_jp`` / ``m_jg``, joined to the
  body centre by the bearing (``k_px, k_py`` / ``k_gx, k_gy`` and their damping, ``zeta_support``) and
  to the housing by the centring spring ``k_cp`` / ``k_cg`` in parallel with the damper; with
  ``static_offset`` the centring spring is offset against the static load (mean mesh force and
  gravity at ``T_p``), so the journal sits centred under the operating load.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

#: Maximum number of harmonics of the mesh stiffness and STE Fourier series (packed array size).
MAX_HARMONICS = 8
#: Support topologies (docs/gearpair.md, "Support topology").
SUPPORTS = ("parallel", "series")


def _fail(name: str, value: Any, allowed: str) -> None:
    raise ValueError(f"GearParams.{name} = {value!r} is out of range: allowed {allowed}")


@dataclass(frozen=True)
class GearParams:
    """Validated parameters of the gear pair (SI; angles in degrees; speed in rpm).

    Parameters
    ----------
    z_p, z_g : int
        Teeth numbers of pinion and gear (positive integers, >= 5).
    m_p, m_g : float
        Masses (kg), > 0.
    I_p, I_g : float
        Polar moments of inertia about the own axis (kg m^2), > 0.
    e_p, e_g : float
        Mass eccentricities (m), >= 0.
    k_m : float
        Mean mesh stiffness along the line of action (N/m), > 0.
    kh_cos, kh_sin : tuple of float
        Relative Fourier coefficients of the mesh stiffness, harmonics 1, 2, ... of the mesh frequency.
    xi_h : float
        Mesh damping (N s/m), >= 0.
    k_px, k_py, k_pz, k_gx, k_gy, k_gz : float
        Support stiffness per body direction (N/m), > 0.
    zeta_support : float
        Support damping ratio per direction (-), in [0, 1).
    ste_cos, ste_sin : tuple of float
        Fourier coefficients of the static transmission error (m).
    b_c : float
        Half backlash (m), >= 0 (the normalised form needs > 0).
    alpha_n_deg, beta_m_deg, shaft_angle_deg : float
        Normal pressure angle in (0, 45), mean spiral angle in [0, 60), shaft angle in (0, 180) (deg).
    module : float
        Outer transverse module (m), > 0.
    face_width : float
        Face width (m), > 0 and below the outer cone distance.
    side : str
        ``"drive"`` (s = +1) or ``"coast"`` (s = -1): flank whose line of action is used.
    T_p : float
        Input torque on the pinion about +z_p (N m); the gear torque balances it in the mean.
    speed_rpm : float
        Pinion speed (rpm), >= 0.
    gravity : float
        Gravitational acceleration (m/s^2), >= 0.
    support : str
        ``"parallel"`` (damper on the body centre, the source) or ``"series"`` (damper on a journal
        that the bearing joins to the body centre).
    m_jp, m_jg : float
        Journal (bearing outer race) masses (kg), > 0; used with ``support="series"``.
    k_cp, k_cg : float
        Centring spring (squirrel cage) stiffness between each journal and the housing (N/m), >= 0;
        used with ``support="series"``.
    static_offset : bool
        With ``support="series"``: offset the centring springs against the static journal load
        (mean mesh force at ``T_p`` and gravity), so the static journal position is the damper centre.
    """

    z_p: int = 47
    z_g: int = 53
    m_p: float = 0.8
    m_g: float = 1.5
    I_p: float = 1040e-6
    I_g: float = 3120e-6
    e_p: float = 0.5e-6
    e_g: float = 0.5e-6
    k_m: float = 3.0e8
    kh_cos: tuple[float, ...] = field(default=(0.1,))
    kh_sin: tuple[float, ...] = field(default=())
    xi_h: float = 1000.0
    k_px: float = 3.0e8
    k_py: float = 3.0e8
    k_pz: float = 3.0e8
    k_gx: float = 3.0e8
    k_gy: float = 3.0e8
    k_gz: float = 3.0e8
    zeta_support: float = 0.02
    ste_cos: tuple[float, ...] = field(default=())
    ste_sin: tuple[float, ...] = field(default=(5.0e-6,))
    b_c: float = 50.0e-6
    alpha_n_deg: float = 20.0
    beta_m_deg: float = 35.0
    shaft_angle_deg: float = 90.0
    module: float = 2.5e-3
    face_width: float = 20.0e-3
    side: str = "drive"
    T_p: float = 500.0
    speed_rpm: float = 3000.0
    gravity: float = 9.81
    support: str = "parallel"
    m_jp: float = 0.25
    m_jg: float = 0.25
    k_cp: float = 3.5e6
    k_cg: float = 3.5e6
    static_offset: bool = True

    def __post_init__(self) -> None:
        for name in ("z_p", "z_g"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 5:
                _fail(name, v, "an integer >= 5")
        positive = (
            "m_p",
            "m_g",
            "I_p",
            "I_g",
            "k_m",
            "k_px",
            "k_py",
            "k_pz",
            "k_gx",
            "k_gy",
            "k_gz",
            "module",
            "face_width",
            "m_jp",
            "m_jg",
        )
        nonneg = ("e_p", "e_g", "xi_h", "b_c", "speed_rpm", "gravity", "k_cp", "k_cg")
        for name in positive:
            v = getattr(self, name)
            if not _is_real(v) or not v > 0 or not math.isfinite(v):
                _fail(name, v, "a finite number > 0")
        for name in nonneg:
            v = getattr(self, name)
            if not _is_real(v) or not v >= 0 or not math.isfinite(v):
                _fail(name, v, "a finite number >= 0")
        if not _is_real(self.T_p) or not math.isfinite(self.T_p):
            _fail("T_p", self.T_p, "a finite number (N m)")
        if not _is_real(self.zeta_support) or not 0 <= self.zeta_support < 1:
            _fail("zeta_support", self.zeta_support, "[0, 1)")
        if not _is_real(self.alpha_n_deg) or not 0 < self.alpha_n_deg < 45:
            _fail("alpha_n_deg", self.alpha_n_deg, "(0, 45) deg")
        if not _is_real(self.beta_m_deg) or not 0 <= self.beta_m_deg < 60:
            _fail("beta_m_deg", self.beta_m_deg, "[0, 60) deg")
        if not _is_real(self.shaft_angle_deg) or not 0 < self.shaft_angle_deg < 180:
            _fail("shaft_angle_deg", self.shaft_angle_deg, "(0, 180) deg")
        if self.side not in ("drive", "coast"):
            _fail("side", self.side, "'drive' or 'coast'")
        if self.support not in SUPPORTS:
            _fail("support", self.support, "'parallel' or 'series'")
        if not isinstance(self.static_offset, bool):
            _fail("static_offset", self.static_offset, "true or false")
        for name in ("kh_cos", "kh_sin", "ste_cos", "ste_sin"):
            v = getattr(self, name)
            if (
                not isinstance(v, tuple)
                or len(v) > MAX_HARMONICS
                or not all(_is_real(c) and math.isfinite(c) for c in v)
            ):
                _fail(name, v, f"a tuple of at most {MAX_HARMONICS} finite numbers")
        kh_sum = sum(abs(c) for c in self.kh_cos) + sum(abs(c) for c in self.kh_sin)
        if kh_sum >= 1:
            _fail(
                "kh_cos/kh_sin",
                (self.kh_cos, self.kh_sin),
                "sum of absolute relative coefficients < 1 (mesh stiffness must stay positive)",
            )
        # Face width below the outer cone distance (else the mean cone distance is not positive).
        g_p = math.atan2(
            math.sin(math.radians(self.shaft_angle_deg)),
            self.z_g / self.z_p + math.cos(math.radians(self.shaft_angle_deg)),
        )
        r_e = self.module * self.z_p / (2 * math.sin(g_p))
        if self.face_width >= r_e:
            _fail("face_width", self.face_width, f"(0, {r_e:.6g}) m (below the outer cone distance)")

    def replace(self, **changes: Any) -> GearParams:
        """Return a copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], base: GearParams | None = None) -> GearParams:
        """Build from a mapping of field names to values; unknown keys are refused by name.

        String values (as from a command line ``KEY=VALUE``) are converted to the field's type;
        tuple fields take comma-separated numbers (an empty string is the empty tuple).
        """
        base = base or cls()
        known = {f.name: f for f in fields(cls)}
        changes: dict[str, Any] = {}
        for key, raw in values.items():
            if key not in known:
                raise KeyError(f"unknown gear parameter {key!r}; known: {', '.join(sorted(known))}")
            current = getattr(base, key)
            changes[key] = _convert(key, raw, current)
        return dataclasses.replace(base, **changes)


def _is_real(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _convert(key: str, raw: Any, current: Any) -> Any:
    if not isinstance(raw, str):
        return tuple(float(c) for c in raw) if isinstance(current, tuple) else raw
    text = raw.strip()
    try:
        if isinstance(current, tuple):
            return tuple(float(c) for c in text.split(",") if c.strip())
        if isinstance(current, bool):
            if text.lower() not in ("1", "true", "yes", "0", "false", "no"):
                raise ValueError
            return text.lower() in ("1", "true", "yes")
        if isinstance(current, int):
            return int(text)
        if isinstance(current, float):
            return float(text)
    except ValueError:
        raise ValueError(f"gear parameter {key}: cannot read {raw!r} as {type(current).__name__}") from None
    return text
