"""The resources of the standalone damper FMU (:mod:`gearcosim.builtin.standalone`): the shipped
surrogates packed as ``.gcsur`` files, and the elastic rings as ``.gcsring`` files, in the layouts the C
sources read (``gcs_ersfd_surrogate.h``, ``gcs_ersfd_ring.h``)."""

from __future__ import annotations

import dataclasses
import hashlib
import os
import struct
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "PackedSurrogate",
    "RingSet",
    "pack_ring",
    "pack_surrogate",
    "pack_surrogates",
    "parse_ring_set",
    "ring_sets",
    "surrogate_sources",
]


# ------------------------------------------------------------------------------------------------
# surrogates as resources
# ------------------------------------------------------------------------------------------------
_SUR_MAGIC = b"GCSSUR1\0"
_SUR_VERSION = 1
_META = ("L", "mu", "h_boss", "c1", "c2", "boss_width", "Rj", "t", "E", "theta0", "eps_limit")


@dataclass(frozen=True)
class PackedSurrogate:
    """One surrogate as a ``.gcsur`` resource: file name, bytes and a JSON-able description."""

    name: str
    data: bytes
    info: dict[str, Any]


def pack_surrogate(path: str | os.PathLike) -> PackedSurrogate:
    """Read a trained surrogate file (``.npz``, checked by ``ersfd.surrogate.load``) into a resource.

    Parameters
    ----------
    path : path-like
        A surrogate saved by ``ERSFDSurrogate.save`` (shipped in ``ersfd/data`` or trained by
        ``gearcosim surrogate train`` into the cache).
    """
    from ersfd import surrogate as ersfd_surrogate  # numba inside: imported where used, as elsewhere

    path = Path(path)
    sur = ersfd_surrogate.load(path)
    p = sur.params
    packed = np.ascontiguousarray(sur.packed(), dtype="<f8")
    geo = np.ascontiguousarray(sur.geometry_array(), dtype="<f8")  # the h_min geometry (the h_min_nb layout)
    meta = [float(getattr(p, n)) for n in _META]
    meta += [float(p.n_boss), float(sur.grid.n_theta), float(sur.grid.n_z), float(sur.eps_max)]
    for label, text in (("film", sur.film), ("feed_holes", p.feed_holes)):
        if len(text.encode()) >= 16:
            raise ValueError(f"{path}: {label} {text!r} is longer than 15 bytes")
    head = struct.pack(
        "<8sIIQQ16s16s80s",
        _SUR_MAGIC,
        _SUR_VERSION,
        len(meta),
        packed.size,
        geo.size,
        sur.film.encode(),
        p.feed_holes.encode(),
        sur.hash.encode(),
    )
    body = head + struct.pack(f"<{len(meta)}d", *meta) + packed.tobytes() + geo.tobytes()
    info = {
        "file": f"{path.stem}.gcsur",
        "source": path.name,
        "hash": sur.hash,
        "film": sur.film,
        "grid": [sur.grid.n_theta, sur.grid.n_z],
        "eps_max": sur.eps_max,
        "params": {f: getattr(p, f) for f in (*_META, "n_boss", "feed_holes")},
    }
    return PackedSurrogate(f"{path.stem}.gcsur", body + struct.pack("<I", zlib.crc32(body)), info)


def surrogate_sources(extra: Iterable[str | os.PathLike] = ()) -> list[Path]:
    """The surrogate files to ship: ``extra`` (in order, duplicates once), then every ``ersfd/data/*.npz``.

    The given files come first: the FMU takes the first surrogate of its index trained for an
    instance's parameters, and :func:`_pack_all` keeps the first of two with one identity, so a given
    file trained for the parameters of a shipped one is the one used (a scenario naming a surrogate
    gets that file, not the shipped one).
    """
    from ersfd import surrogate as ersfd_surrogate

    files: list[Path] = []
    for p in map(Path, extra):
        if not p.is_file():
            raise FileNotFoundError(f"surrogate file not found: {p}")
        if p.resolve() not in {f.resolve() for f in files}:
            files.append(p)
    given = {f.resolve() for f in files}
    return files + [f for f in sorted(ersfd_surrogate.DATA_DIR.glob("*.npz")) if f.resolve() not in given]


def pack_surrogates(paths: Sequence[Path]) -> list[PackedSurrogate]:
    out: list[PackedSurrogate] = []
    for path in paths:
        packed = pack_surrogate(path)
        if any(o.info["hash"] == packed.info["hash"] for o in out):
            continue  # the same trained surrogate twice
        if any(o.name == packed.name for o in out):
            stem = packed.name[: -len(".gcsur")]
            packed = PackedSurrogate(f"{stem}_{packed.info['hash'][:12]}.gcsur", packed.data, packed.info)
            packed.info["file"] = packed.name
        out.append(packed)
    return out


# ------------------------------------------------------------------------------------------------
# elastic rings as resources
# ------------------------------------------------------------------------------------------------
_RING_MAGIC = b"GCSRNG1\0"
_RING_VERSION = 1
#: The meta block of a ``.gcsring`` file: the ERSFDParams fields of ``_META``, then the grid, the ring.
_RING_META = (*_META, "n_boss", "n_theta", "n_z", "n_per", "density", "inertia", "k_contact", "interference")
_RING_EXTRA_FORMAT = 1


@dataclass(frozen=True)
class RingSet:
    """The parameters a packed elastic ring is for: the damper geometry, the film grid, the ring's nodes per
    boss gap (the film is ``2pi``, the ring has its mass, density 7850 kg/m^3: the Python FMU's)."""

    params: Any  # ersfd.ERSFDParams
    grid: Any  # ersfd.Grid
    n_per: int = 4
    file_name: str = ""  # set by ring_sets where the plain name is taken

    @property
    def name(self) -> str:
        """The resource's file name: ``ersfd_ring_hboss<h>mm_nper<n>.gcsring``, with a digest of the
        parameters before the suffix where another ring of the build has that name."""
        return self.file_name or f"ersfd_ring_hboss{self.params.h_boss * 1e3:.2f}mm_nper{self.n_per}.gcsring"

    @property
    def digest(self) -> str:
        """A digest of what the ring is packed for (parameters, grid, n_per)."""
        return hashlib.sha256(repr((self.params, self.grid, self.n_per)).encode()).hexdigest()[:12]


def parse_ring_set(text: str) -> RingSet:
    """A :class:`RingSet` from ``KEY=VALUE,...`` (``gearcosim build-fmus --ring``): the
    :class:`ersfd.ERSFDParams` fields in SI units (``h_boss=0.00018``, ``c1``, ``n_boss``, ...), the grid
    ``n_theta``, ``n_z`` (default: the model's) and ``n_per`` (default 4); the others at their defaults.

    Raises
    ------
    ValueError
        A key that is none of these, a value that is not a number, or parameters ``ERSFDParams`` refuses.
    """
    import dataclasses

    from ersfd import ERSFD, ERSFDParams, Grid

    fields = {f.name: f for f in dataclasses.fields(ERSFDParams)}
    params: dict[str, Any] = {}
    grid = {"n_theta": ERSFD.default_grid.n_theta, "n_z": ERSFD.default_grid.n_z}
    n_per = 4
    for item in filter(None, (t.strip() for t in text.split(","))):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep:
            raise ValueError(f"--ring {text!r}: {item!r} is not KEY=VALUE")
        try:
            if key == "feed_holes":
                params[key] = value.strip()
            elif key in ("n_boss", "n_theta", "n_z", "n_per"):
                number = float(value)
                if number != int(number):
                    raise ValueError
                if key == "n_boss":
                    params[key] = int(number)
                elif key == "n_per":
                    n_per = int(number)
                else:
                    grid[key] = int(number)
            elif key in fields:
                params[key] = float(value)
            else:
                allowed = ", ".join([*fields, "n_theta", "n_z", "n_per"])
                raise KeyError(key)
        except KeyError:
            raise ValueError(f"--ring {text!r}: {key!r} is not one of {allowed}") from None
        except ValueError:
            raise ValueError(f"--ring {text!r}: {key} = {value!r} is not a number of its kind") from None
    if not 1 <= n_per <= 8:
        raise ValueError(f"--ring {text!r}: n_per = {n_per} must be an integer in [1, 8]")
    try:
        return RingSet(ERSFDParams(**params), Grid(grid["n_theta"], grid["n_z"]), n_per)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--ring {text!r}: {exc}") from None


def pack_ring(ring: RingSet) -> PackedSurrogate:
    """The elastic ring of ``ring`` as a ``.gcsring`` resource (little-endian): magic ``GCSRNG1``, format
    version, sizes, film and feed holes, the meta block (:data:`_RING_META`, SI), the float64 array of
    :func:`ersfd.ring_nb.pack`, the extra block the C ring needs besides it (the axial mode shapes and the
    outer film's force weights for the outputs, the cavities' unit damping ``S_c`` of the cheap bound,
    ``M^-1/2``; ``gcs_ersfd_ring.h`` lists the layout), CRC-32 of everything before it.

    Parameters
    ----------
    ring : RingSet
        The damper parameters, grid and ``n_per`` (``k_contact`` and ``interference`` are packed at their
        defaults: the FMU sets them at load).
    """
    from ersfd import elastic_ring

    rp = elastic_ring.ElasticRingParams(n_per=int(ring.n_per))
    model = elastic_ring.ElasticERSFD(ring.params, rp, grid=ring.grid, film="2pi")
    packed = np.ascontiguousarray(model.packed(), dtype="<f8")
    arr, sc = model.host_parts()
    head = [
        _RING_EXTRA_FORMAT,
        arr["phi_inner"].shape[1],
        arr["phi_outer"].shape[1],
        sc["p_scale_inner"],
        sc["p_scale_outer"],
        arr["cavity_unit"].shape[0],
        sc["omega2_closed"],
        0.0,
    ]
    extra = np.concatenate(
        [
            np.asarray(head, dtype=float),
            arr["phi_inner"].ravel(),
            arr["phi_outer"].ravel(),
            arr["cos_outer"],
            arr["sin_outer"],
            arr["cavity_unit"].ravel(),
            arr["M_isqrt"].ravel(),
        ]
    ).astype("<f8")
    p = ring.params
    meta = [float(getattr(p, n)) for n in _META]
    meta += [float(p.n_boss), float(ring.grid.n_theta), float(ring.grid.n_z), float(rp.n_per)]
    meta += [float(rp.density), 1.0, float(rp.k_contact), float(rp.interference)]
    head_bytes = struct.pack(
        "<8sIIQQ16s16s",
        _RING_MAGIC,
        _RING_VERSION,
        len(meta),
        packed.size,
        extra.size,
        b"2pi",
        p.feed_holes.encode(),
    )
    body = head_bytes + struct.pack(f"<{len(meta)}d", *meta) + packed.tobytes() + extra.tobytes()
    info = {
        "file": ring.name,
        "film": "2pi",
        "grid": [ring.grid.n_theta, ring.grid.n_z],
        "n_per": int(ring.n_per),
        "n_nodes": int(model.n_nodes),
        "params": {f: getattr(p, f) for f in (*_META, "n_boss", "feed_holes")},
    }
    return PackedSurrogate(ring.name, body + struct.pack("<I", zlib.crc32(body)), info)


def ring_sets(packed_surrogates: Sequence[PackedSurrogate], extra: Iterable[RingSet] = ()) -> list[RingSet]:
    """The elastic rings to ship: one per geometry and grid of the shipped surrogates (``n_per`` 4), then
    ``extra`` (duplicates once)."""
    from ersfd import ERSFDParams, Grid

    out: list[RingSet] = []
    wanted = [
        RingSet(ERSFDParams(**dict(s.info["params"])), Grid(*s.info["grid"]), 4) for s in packed_surrogates
    ]
    for ring in (*wanted, *extra):
        ring = dataclasses.replace(ring, file_name="")
        if any(o.digest == ring.digest for o in out):
            continue  # the same ring twice
        if any(o.name == ring.name for o in out):
            ring = dataclasses.replace(
                ring, file_name=ring.name.replace(".gcsring", f"_{ring.digest}.gcsring")
            )
        out.append(ring)
    return out
