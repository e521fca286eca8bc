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

from .variables import DEFINITIONS, FILE_ATTRS, FILES, VARIABLE_ATTRS, of_file  # noqa: E402


class RecordFile:
    """A NetCDF file with one unlimited record dimension ``record_dim`` plus fixed dims.

    ``layout`` is its rows of the variable table (variables.py); variables whose dims lack the
    record dimension are static and written once with ``write_static``.
    """

    def __init__(self, path: Path, record_dim: str, fixed_dims: dict, layout: list, attrs: dict):
        self.path, self.record_dim = Path(path), record_dim
        if not self.path.exists():
            with netCDF4.Dataset(self.path, "w") as ds:
                ds.createDimension(record_dim, None)
                for name, size in fixed_dims.items():
                    ds.createDimension(name, size)
                for v in layout:
                    var = ds.createVariable(v.name, np.dtype(v.dtype), v.dims)
                    var.units, var.long_name = v.units, v.long_name
                    if v.name in DEFINITIONS:
                        var.definition = DEFINITIONS[v.name]
                    var.setncatts(VARIABLE_ATTRS.get((v.file, v.name), {}))
                ds.setncatts(attrs)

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

    def write_static(self, **values) -> None:
        with netCDF4.Dataset(self.path, "a") as ds:
            for name, val in values.items():
                ds[name][:] = val

    def append(self, **values) -> None:
        """Append one record (arrays for the fixed dims, scalars otherwise); a failed open
        (a reader in the way) is retried for a few seconds."""
        for attempt in range(20):
            try:
                ds = netCDF4.Dataset(self.path, "a")
                break
            except OSError:
                if attempt == 19:
                    raise
                time.sleep(0.25)
        with ds:
            k = len(ds.dimensions[self.record_dim])
            for name, val in values.items():
                ds[name][k, ...] = val
            ds.sync()

    def truncate(self, n: int) -> None:
        """Keep the first ``n`` records (used on resume: drop what followed the checkpoint)."""
        if len(self) <= n:
            return
        tmp = self.path.with_suffix(".tmp.nc")
        with netCDF4.Dataset(self.path) as src, netCDF4.Dataset(tmp, "w") as dst:
            dst.setncatts({a: src.getncattr(a) for a in src.ncattrs()})
            for name, dim in src.dimensions.items():
                dst.createDimension(name, None if dim.isunlimited() else len(dim))
            for name, var in src.variables.items():
                out = dst.createVariable(name, var.dtype, var.dimensions)
                out.setncatts({a: var.getncattr(a) for a in var.ncattrs()})
                if var.dimensions and var.dimensions[0] == self.record_dim:
                    out[:n, ...] = var[:n, ...]
                else:
                    out[:] = var[:]
        os.replace(tmp, self.path)


def open_outputs(run_dir: Path, n_tracers: int, n_bins: int, n_particles: int, attrs: dict) -> dict:
    """The run's four record files (created if absent), laid out by the variable table."""
    sizes = {"tracer": n_tracers, "r2": n_bins, "particle": n_particles}
    return {file: RecordFile(run_dir / f"{file}.nc", record, {d: sizes[d] for d in fixed}, of_file(file),
                             {**attrs, **FILE_ATTRS.get(file, {})})
            for file, (record, fixed) in FILES.items()}
