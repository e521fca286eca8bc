"""Values at fixed phases of the drive, period by period (docs/MODEL.md §10.6, Eq. 31).

The drive (taichi_dem/model/drive.py, Eq. 13) is z(t) = a_sin sin wt + a_cos (1 - cos wt)
= R sin(wt - theta) + a_cos with theta = atan2(a_cos, a_sin), so its lowest point, its
rising passage through the middle of the stroke and its top are at wt = theta - pi/2, theta
and theta + pi/2 (for the paper's sine start: t/T = 3/4, 0 and 1/4 of each period; the
middle of its stroke is its rest position, z = 0).
"""

import math
from types import SimpleNamespace

import numpy as np
import xarray as xr

from taichi_dem.model.drive import Drive  # pure Python: no Taichi

from . import arithmetic

PHASES = ("lowest", "mid_rising", "top")


def drive_phases(vibration: dict) -> dict[str, float]:
    """Fractions of the period [0, 1) at which the tube is lowest, rises through the middle
    of its stroke and is highest, from the spec's ``vibration`` section."""
    drive = Drive.of(SimpleNamespace(**vibration))
    base = math.atan2(drive.a_cos, drive.a_sin) / (2 * math.pi)
    return {name: (base + shift) % 1.0 for name, shift in zip(PHASES, (-0.25, 0.0, 0.25))}


def whole_periods(da: xr.DataArray, period: float) -> int:
    """Number of whole periods [kT, (k+1)T) the series ``da`` covers."""
    return arithmetic.whole_periods(da["time"].values, period)


def phase_grid(da: xr.DataArray, period: float, phases) -> np.ndarray:
    """(whole periods, phases): ``da`` at t = (k + phase) T, linearly interpolated between the
    two samples around it (exact where a sample falls on it)."""
    k = np.arange(whole_periods(da, period))
    times = (k[:, None] + np.asarray(phases, dtype=float)[None, :]) * period
    return np.interp(times, da["time"].values, da.values)


def phase_locked(da: xr.DataArray, period: float, phases: dict[str, float]) -> xr.DataArray:
    """``da`` at the named phases of every whole period (Eq. 31), indexed by the period's
    start ``period_start`` [s] and the phase's name ``phase``."""
    grid = phase_grid(da, period, list(phases.values()))
    out = xr.DataArray(grid, dims=("period_start", "phase"), name=da.name,
                       coords={"period_start": np.arange(grid.shape[0]) * period, "phase": list(phases)},
                       attrs={**da.attrs, "long_name": f"{da.attrs.get('long_name', da.name)}, at fixed phases "
                                                      "of the drive"})
    out["period_start"].attrs.update(units="s", long_name="start of the period")
    out["phase"].attrs.update(long_name="phase of the drive", units="1",
                              fraction_of_period=", ".join(f"{n}: {p:.4g}" for n, p in phases.items()))
    return out
