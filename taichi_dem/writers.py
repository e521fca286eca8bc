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

# name: (units, long_name) of every variable the run writes
VARIABLES = {
    "time": ("s", "simulated time since the vibration started"),
    "tube_z": ("m", "z of the tube's lower end"),
    "tube_vz": ("m s-1", "vertical velocity of the tube"),
    "column_height": ("m", "z of the free surface of the granular column inside the tube"),
    "bed_height": ("m", "z of the free surface of the bed outside the tube"),
    "capillary_rise": ("m", "column_height - bed_height"),
    "tube_mean_vz": ("m s-1", "mean vertical velocity of the particles inside the tube"),
    "tube_particles": ("1", "number of particles inside the tube"),
    "kinetic_energy": ("J", "translational plus rotational kinetic energy of all particles"),
    "contacts": ("1", "number of particle-particle contacts"),
    "tracer_id": ("1", "particle index of the tracer"),
    "tracer_z0": ("m", "z of the tracer when its set was chosen"),
    "tracer_set": ("1", "tracer set of the tracer (sets are chosen at the periods tracer_set_period)"),
    "tracer_period": ("1", "period at whose start the tracer's set was chosen"),
    "x": ("m", "x position"), "y": ("m", "y position"), "z": ("m", "z position"),
    "vx": ("m s-1", "x velocity"), "vy": ("m s-1", "y velocity"), "vz": ("m s-1", "z velocity"),
    "period_start": ("s", "start of the period over which the profile is averaged"),
    "r2": ("1", "area-weighted bin centre of (r / R_tube)^2; bins of equal width in r, at least one diameter"),
    "tracer": ("1", "tracer number, bottom to top"),
    "period": ("1", "period number (0 = first period of the vibration)"),
    "snapshot": ("1", "snapshot number"),
    "mean_vz": ("m s-1", "mean vertical velocity of the tube's particles in the bin over the period"),
    "samples": ("1", "particle samples in the bin over the period"),
    "radius": ("m", "particle radius"),
    "particle": ("1", "particle index"),
}


DEFINITIONS = {
    "column_height": "surface: the z below which all but half a close-packed monolayer of the "
                     "region's particles lie, plus one radius; region: r < tube inner radius, "
                     "at any height (below the tube's end when the column sinks there)",
    "bed_height": "surface as for column_height; region: r > tube outer radius",
}


class RecordFile:
    """A NetCDF file with one unlimited record dimension ``record_dim`` plus fixed dims.

    ``layout`` maps variable -> (dims tuple, dtype); variables whose dims lack the record
    dimension are static and written once with ``write_static``.
    """

    def __init__(self, path: Path, record_dim: str, fixed_dims: dict, layout: dict, attrs: dict):
        self.path, self.record_dim = Path(path), record_dim
        if not self.path.exists():
            with netCDF4.Dataset(self.path, "w") as ds:
                ds.createDimension(record_dim, None)
                for name, size in fixed_dims.items():
                    ds.createDimension(name, size)
                for name, (dims, dtype) in layout.items():
                    var = ds.createVariable(name, dtype, dims)
                    var.units, var.long_name = VARIABLES[name]
                    if name in DEFINITIONS:
                        var.definition = DEFINITIONS[name]
                ds.setncatts(attrs)

    def __len__(self) -> int:
        with netCDF4.Dataset(self.path) as ds:
            return len(ds.dimensions[self.record_dim])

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
    """The run's four record files (created if absent)."""
    f8, i8 = np.float64, np.int64
    series = {k: (("time",), f8) for k in ("time", "tube_z", "tube_vz", "column_height", "bed_height",
                                          "capillary_rise", "tube_mean_vz", "kinetic_energy")}
    series.update(tube_particles=(("time",), i8), contacts=(("time",), i8))
    tracers = {"time": (("time",), f8), "tracer": (("tracer",), i8), "tracer_id": (("tracer",), i8),
               "tracer_z0": (("tracer",), f8), "tracer_set": (("tracer",), i8), "tracer_period": (("tracer",), f8)}
    tracers.update({k: (("time", "tracer"), f8) for k in ("x", "y", "z", "vx", "vy", "vz")})
    profiles = {"period": (("period",), i8), "period_start": (("period",), f8), "r2": (("r2",), f8),
                "mean_vz": (("period", "r2"), f8), "samples": (("period", "r2"), i8)}
    snaps = {"snapshot": (("snapshot",), i8), "time": (("snapshot",), f8), "particle": (("particle",), i8),
             "radius": (("particle",), f8)}
    snaps.update({k: (("snapshot", "particle"), f8) for k in ("x", "y", "z", "vx", "vy", "vz")})
    return {
        "timeseries": RecordFile(run_dir / "timeseries.nc", "time", {}, series, attrs),
        "tracers": RecordFile(run_dir / "tracers.nc", "time", {"tracer": n_tracers}, tracers, attrs),
        "profiles": RecordFile(run_dir / "profiles.nc", "period", {"r2": n_bins}, profiles, attrs),
        "snapshots": RecordFile(run_dir / "snapshots.nc", "snapshot", {"particle": n_particles}, snaps, attrs),
    }
