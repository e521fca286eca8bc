"""NetCDF4 writers: append records along an unlimited dimension while the run goes, every
variable with ``units`` and ``long_name`` (CF style). Files are synced after each write, so
``xarray.open_dataset`` reads them at any moment. No Taichi here."""

import os
import time
from pathlib import Path

# A reader (xarray, ncdump) may hold a file open while the run appends: HDF5's file
# locking would make the writer's open fail. Every append opens, writes, syncs and closes.
os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import netCDF4  # noqa: E402
import numpy as np  # noqa: E402

from .variables import COMPRESSED, DEFINITIONS, FILE_ATTRS, FILES, PACKED, VARIABLE_ATTRS, of_file  # noqa: E402

PACK_MAX = 32766  # packed int16 values span -PACK_MAX..PACK_MAX (clear of netCDF's fill values)
MISSING = {"f8": np.nan, "f4": np.float32(np.nan), "i8": -1, "i4": -1, "i2": -32768}  # fill of a variable added later


class RecordFile:
    """A NetCDF file with one unlimited record dimension ``record_dim`` plus fixed dims.

    ``layout`` is its rows of the variable table (variables.py); variables whose dims lack the
    record dimension are static and written once with ``write_static``. A fixed dimension of
    size None is ragged (unlimited): each record appends its run of it, whose length a count
    variable (attribute ``sample_dimension``) holds (CF contiguous ragged array). An existing
    file (a run continued by a version with new variables) gains the variables it lacks,
    with a ``_FillValue`` that its earlier records hold, so that readers see them missing.
    """

    def __init__(self, path: Path, record_dim: str, fixed_dims: dict, layout: list, attrs: dict,
                 compress: bool = False, packing: dict | None = None):
        self.path, self.record_dim = Path(path), record_dim
        self.packing = packing or {}  # variable -> (lo, hi): CF-packed int16 spanning [lo, hi]
        if not self.path.exists():
            with netCDF4.Dataset(self.path, "w") as ds:
                ds.createDimension(record_dim, None)
                for name, size in fixed_dims.items():
                    ds.createDimension(name, size)
                for v in layout:
                    self._create(ds, v, compress, packing=self.packing.get(v.name))
                ds.setncatts(attrs)
        else:
            with netCDF4.Dataset(self.path) as ds:
                missing = [v for v in layout if v.name not in ds.variables]
            if missing:
                with netCDF4.Dataset(self.path, "a") as ds:
                    for v in missing:
                        var = self._create(ds, v, compress, fill_value=MISSING[v.dtype],
                                           packing=self.packing.get(v.name))
                        var.comment = "added when the run was continued: earlier records hold the fill value"

    @staticmethod
    def _create(ds, v, compress: bool, fill_value=None, packing=None):
        """Variable ``v`` of the table in ``ds``, with its attributes; ``packing`` (lo, hi): an
        int16 variable CF-packed to span [lo, hi] (scale_factor, add_offset; resolution
        (hi - lo) / 65534, so a value is stored within half of that)."""
        var = ds.createVariable(v.name, np.dtype(v.dtype), v.dims, zlib=compress, complevel=4, fill_value=fill_value)
        if packing is not None:
            lo, hi = packing
            var.scale_factor = np.float32((hi - lo) / (2 * PACK_MAX))
            var.add_offset = np.float32(0.5 * (lo + hi))
            var.clipped_values = np.int64(0)
        var.units, var.long_name = v.units, v.long_name
        if v.name in DEFINITIONS:
            var.definition = DEFINITIONS[v.name]
        var.setncatts(VARIABLE_ATTRS.get((v.file, v.name), {}))
        return var

    def __len__(self) -> int:
        with netCDF4.Dataset(self.path) as ds:
            return len(ds.dimensions[self.record_dim])

    def read(self, name: str) -> np.ndarray:
        with netCDF4.Dataset(self.path) as ds:
            return np.asarray(ds[name][:])

    def add_history(self, line: str) -> None:
        """Append a line to the global ``history`` attribute (CF: one line per process)."""
        with netCDF4.Dataset(self.path, "a") as ds:
            old = ds.getncattr("history") if "history" in ds.ncattrs() else ""
            ds.setncattr("history", f"{old}\n{line}" if old else line)

    def set_attrs(self, **attrs) -> None:
        """Add global attributes."""
        with netCDF4.Dataset(self.path, "a") as ds:
            ds.setncatts(attrs)

    def write_static(self, **values) -> None:
        with netCDF4.Dataset(self.path, "a") as ds:
            for name, val in values.items():
                ds[name][:] = val

    def append(self, **values) -> None:
        """Append one record (arrays for the fixed dims, scalars otherwise; a variable on a
        ragged dimension takes the record's run of it); a failed open (a reader in the way)
        is retried for a few seconds."""
        for attempt in range(20):
            try:
                ds = netCDF4.Dataset(self.path, "a")
                break
            except OSError:
                if attempt == 19:
                    raise
                time.sleep(0.25)
        with ds:
            start = {name: len(dim) for name, dim in ds.dimensions.items()}  # before this record
            for name, val in values.items():
                if "scale_factor" in ds[name].ncattrs():
                    val = self._clip(ds[name], np.asarray(val))
                dim = ds[name].dimensions[0]
                if dim == self.record_dim:
                    ds[name][start[dim], ...] = val
                elif len(val):
                    ds[name][start[dim]:start[dim] + len(val)] = val
            ds.sync()

    @staticmethod
    def _clip(var, val: np.ndarray) -> np.ndarray:
        """Values of a packed variable held within its range (never wrapped around); how
        many were clipped adds to its ``clipped_values``."""
        half = float(var.scale_factor) * PACK_MAX
        lo, hi = float(var.add_offset) - half, float(var.add_offset) + half
        out = np.clip(val, lo, hi)
        clipped = int(np.count_nonzero(out != val))
        if clipped:
            var.clipped_values = np.int64(var.clipped_values + clipped)
        return out

    def truncate(self, n: int) -> None:
        """Keep the first ``n`` records, and their runs of the ragged dimensions (used on
        resume: drop what followed the checkpoint)."""
        if len(self) <= n:
            return
        tmp = self.path.with_suffix(".tmp.nc")
        with netCDF4.Dataset(self.path) as src, netCDF4.Dataset(tmp, "w") as dst:
            keep = {self.record_dim: n}
            for var in src.variables.values():
                if "sample_dimension" in var.ncattrs():
                    keep[var.sample_dimension] = int(np.sum(var[:n]))
            dst.setncatts({a: src.getncattr(a) for a in src.ncattrs()})
            for name, dim in src.dimensions.items():
                dst.createDimension(name, None if dim.isunlimited() else len(dim))
            for name, var in src.variables.items():
                filters = var.filters() or {}
                out = dst.createVariable(name, var.dtype, var.dimensions, zlib=bool(filters.get("zlib")),
                                         complevel=filters.get("complevel") or 4)
                out.setncatts({a: var.getncattr(a) for a in var.ncattrs()})
                first = var.dimensions[0] if var.dimensions else None
                if first in keep:
                    if keep[first]:
                        out[:keep[first], ...] = var[:keep[first], ...]
                else:
                    out[:] = var[:]
        os.replace(tmp, self.path)


def open_outputs(run_dir: Path, files, sizes: dict, attrs: dict, ranges: dict | None = None) -> dict:
    """The run's record files ``files`` (names of the variable table's files; created if
    absent), laid out by the table; ``sizes``: the fixed dimensions' sizes (ragged ones: None);
    ``ranges``: (file, variable) -> (lo, hi) of each of the table's PACKED variables."""
    ranges = ranges or {}
    return {file: RecordFile(run_dir / f"{file}.nc", FILES[file][0],
                             {d: None if size is None else sizes[d] for d, size in FILES[file][1].items()},
                             of_file(file), {**attrs, **FILE_ATTRS.get(file, {})}, compress=file in COMPRESSED,
                             packing={name: ranges[(f, name)] for f, name in PACKED if f == file})
            for file in files}
