"""NetCDF4 files of runs, sweeps and continuations, written with h5netcdf alone (no xarray, no dask).

A run's process used to build an :class:`xarray.Dataset` only to write it: importing xarray (with
pandas) and the dask array module that xarray loads for any new dataset when dask is installed cost
~0.7 s of a 1.8 s warm native run (issue 23). The records are plain numpy arrays, so this module
writes them straight through h5netcdf, encoded as xarray encodes them by default, so that
``xarray.open_dataset(path, engine="h5netcdf")`` gives back what ``xarray.Dataset(data_vars, coords,
attrs)`` would have held (tested against ``Dataset.to_netcdf``, to the byte):

- float variables (data and coordinates) carry ``_FillValue = NaN`` of their dtype;
- booleans are stored as int8 with the attribute ``dtype = "bool"``;
- text (numpy unicode, or object arrays of ``str``) as variable-length UTF-8 strings;
- integers as they are; other object arrays, complex numbers and datetimes are refused;
- a coordinate that is not a dimension (``step_time`` along ``step``) is named in the ``coordinates``
  attribute of every data variable that has all its dimensions (sorted names, CF).

The bytes are built in memory (:func:`netcdf_bytes`): HDF5 on a full disk can crash the process
(:mod:`gearcosim.files`), so the caller writes the finished bytes atomically.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["netcdf_bytes"]

#: ``name -> (dims, data[, attrs])`` as :class:`xarray.Dataset` takes them (dims a name or a tuple of
#: names); a coordinate may also be given as its values alone (then its dimension is its name).
Variables = Mapping[str, Any]


def _normalise(name: str, spec: Any, coordinate: bool) -> tuple[tuple[str, ...], np.ndarray, dict]:
    """``(dims, array, attrs)`` of one variable given as xarray takes it."""
    if coordinate and not isinstance(spec, tuple):
        spec = ((name,), spec)
    if not isinstance(spec, tuple) or len(spec) not in (2, 3):
        raise TypeError(f"netcdf variable {name!r}: give (dims, data) or (dims, data, attrs), not {spec!r}")
    dims = (spec[0],) if isinstance(spec[0], str) else tuple(spec[0])
    data = np.asarray(spec[1])
    attrs = dict(spec[2]) if len(spec) == 3 else {}
    if "/" in name or any("/" in d for d in dims):
        raise ValueError(f"netcdf variable {name!r}: names may not contain '/' (dims {dims})")
    if data.ndim != len(dims):
        raise ValueError(f"netcdf variable {name!r}: {data.ndim}-d data for the dimensions {dims}")
    return dims, data, attrs


def _encoded(name: str, data: np.ndarray, attrs: dict) -> tuple[np.ndarray, Any, Any, dict]:
    """``(data, dtype, fillvalue, attrs)`` as stored: xarray's default encoding (module docstring)."""
    kind = data.dtype.kind
    if kind == "b":
        return data.astype(np.int8), np.int8, None, {**attrs, "dtype": "bool"}
    if kind == "f":
        return data, data.dtype, data.dtype.type(np.nan), attrs
    if kind in "iu":
        return data, data.dtype, None, attrs
    if kind == "U" or (kind == "O" and all(isinstance(x, str) for x in data.flat)):
        import h5py

        return data.astype(object), h5py.special_dtype(vlen=str), None, attrs
    raise TypeError(f"netcdf variable {name!r}: dtype {data.dtype} is not written (float, int, bool or str)")


def netcdf_bytes(
    data_vars: Variables, coords: Variables | None = None, attrs: Mapping | None = None
) -> memoryview:
    """The bytes of a NetCDF4 (HDF5) file holding ``data_vars`` and ``coords``, with global ``attrs``.

    Parameters
    ----------
    data_vars : mapping
        ``name -> (dims, data)`` or ``(dims, data, attrs)``, numpy-convertible data (SI units named in
        each variable's ``units`` attribute by the caller).
    coords : mapping, optional
        Coordinates in the same form, or ``name -> values`` for a dimension coordinate.
    attrs : mapping, optional
        Global attributes: str, int, float (or numpy scalars / 1-d arrays of them).

    Returns
    -------
    memoryview
        The file's bytes, those of ``xarray.Dataset(data_vars, coords, attrs).to_netcdf(engine=
        "h5netcdf")``.

    Raises
    ------
    ValueError, TypeError
        A dimension given two lengths, data whose rank differs from its dimensions, a '/' in a name,
        a dtype that is not float, int, bool or str.
    """
    import h5netcdf

    variables = {n: _normalise(n, s, False) for n, s in data_vars.items()}
    coord_vars = {n: _normalise(n, s, True) for n, s in (coords or {}).items()}
    clash = sorted(set(variables) & set(coord_vars))
    if clash:
        raise ValueError(f"netcdf: {clash} given both as data variables and as coordinates")
    every = {**variables, **coord_vars}  # xarray's order: the data variables, then the coordinates
    lengths: dict[str, int] = {}
    for name, (dims, data, _attrs) in every.items():
        for dim, n in zip(dims, data.shape, strict=True):
            if lengths.setdefault(dim, n) != n:
                raise ValueError(
                    f"netcdf variable {name!r}: dimension {dim!r} has length {n}, elsewhere {lengths[dim]}"
                )
    non_dim = [n for n, (dims, _d, _a) in coord_vars.items() if dims != (n,)]
    written: set[str] = set()
    with_coords: dict[str, dict] = {}
    for name, (dims, _data, var_attrs) in every.items():
        names = sorted(
            c for c in non_dim if name not in non_dim and name not in dims and set(every[c][0]) <= set(dims)
        )
        if names and "coordinates" not in var_attrs:
            var_attrs = {**var_attrs, "coordinates": " ".join(names)}
        if "coordinates" in var_attrs:
            written.update(str(var_attrs["coordinates"]).split())
        with_coords[name] = var_attrs
    global_attrs = dict(attrs or {})
    unattached = sorted(set(non_dim) - written)
    if unattached and "coordinates" not in global_attrs:
        global_attrs["coordinates"] = " ".join(unattached)
    buffer = io.BytesIO()
    # xarray's arguments; NETCDF4 is h5netcdf's default format (and before 1.7 its only one)
    with h5netcdf.File(buffer, mode="w", invalid_netcdf=None, decode_vlen_strings=True) as f:
        for key, value in global_attrs.items():
            f.attrs[key] = value
        for dim, n in lengths.items():
            f.dimensions[dim] = n
        for name, (dims, data, _attrs) in every.items():
            stored, dtype, fill, var_attrs = _encoded(name, data, with_coords[name])
            var = f.create_variable(name, dtype=dtype, dimensions=dims, fillvalue=fill)
            for key, value in var_attrs.items():
                var.attrs[key] = value
            var[...] = stored
    return buffer.getbuffer()
