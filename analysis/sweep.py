"""Sweeps: every run of a sweep directory in one dataset indexed by the sweep's axes."""

import json
from pathlib import Path

import numpy as np
import xarray as xr

from .arithmetic import EPS


def load_sweep(path, complete_only: bool = True) -> xr.Dataset:
    """Open the time series of every run of a sweep directory lazily (dask-backed) into one
    dataset whose dimensions are the sweep's axes (dotted spec paths, e.g.
    ``tube.inner_diameter``) and time. Runs that are not complete are left out (NaN)
    unless ``complete_only`` is False."""
    path = Path(path)
    index = json.loads((path / "sweep.json").read_text())
    axes = index["axes"]
    parts, points = [], []
    for run in index["runs"]:
        ts = path / run["run_id"] / "timeseries.nc"
        if (complete_only and run.get("state") != "complete") or not ts.exists():
            continue
        ds = xr.open_dataset(ts, chunks={})
        parts.append(ds.expand_dims(run=[run["run_id"]]))
        points.append([run["point"][a] for a in axes])
    if not parts:
        raise ValueError(f"{path}: no complete run")
    ds = xr.concat(parts, dim="run", join="outer")
    for k, axis in enumerate(axes):
        ds = ds.assign_coords({axis: ("run", np.array([p[k] for p in points]))})
    ds = ds.set_index(run=axes).unstack("run") if len(axes) > 1 else ds.swap_dims(run=axes[0])
    for axis in axes:
        ds[axis].attrs.update(long_name=f"sweep axis {axis}", units="spec units (SI)")
    ds.attrs = {"sweep": index["name"], "axes": json.dumps(axes), "Conventions": "CF-1.8"}  # not one run's
    return ds


def final_rise(ds: xr.Dataset, period: float) -> xr.DataArray:
    """Mean capillary rise over the last whole period of every run."""
    last = ds["time"].max().item()
    sel = ds["capillary_rise"].where(ds["time"] > last - period + EPS * period)
    out = sel.mean("time")
    out.attrs.update(units="m", long_name="capillary rise, mean over the last period")
    return out
