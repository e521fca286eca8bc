"""Radial profiles of the mean vertical velocity in the tube against (r/R_tube)², and
their spread: the standard error over the periods of a stage (each period's profile is one
sample), so a claim about a profile's shape can be weighed against it."""

import numpy as np
import xarray as xr

from . import arithmetic


def _pooled(profiles: xr.Dataset, periods: xr.DataArray) -> xr.DataArray:
    """Sample-weighted mean of the per-period profiles selected by the boolean ``periods``."""
    part = profiles.where(periods, drop=True)
    weights = part["samples"]
    return (part["mean_vz"].fillna(0) * weights).sum("period") / weights.sum("period")


def _starts_in(profiles: xr.Dataset, start: float, end: float) -> xr.DataArray:
    return (profiles.period_start >= start) & (profiles.period_start < end)


def radial_profile(profiles: xr.Dataset, start: float, end: float) -> xr.DataArray:
    """Sample-weighted mean of the per-period profiles whose period starts in [start, end)."""
    prof = _pooled(profiles, _starts_in(profiles, start, end))
    prof.attrs.update(units="m s-1", long_name=f"mean vertical velocity, {start:.3g}-{end:.3g} s")
    return prof


def _stage_selections(profiles: xr.Dataset, stages):
    """(stage name, boolean selection of the periods starting inside any interval of it)."""
    for name in dict.fromkeys(st.name for st in stages):
        sel = False
        for st in stages:
            if st.name == name:
                sel = sel | _starts_in(profiles, st.start, st.end)
        if int(np.sum(sel)) > 0:
            yield name, sel


def standard_error(per_period: xr.DataArray) -> xr.DataArray:
    """Standard error of the mean over ``period`` (NaN periods skipped; NaN below two)."""
    return arithmetic.standard_error(per_period, "period")


def _per_stage(profiles: xr.Dataset, stages, reduce, long_name: str) -> xr.DataArray:
    """``reduce(profiles, selection)`` for each stage name, along a ``stage`` dimension."""
    rows, names = [], []
    for name, sel in _stage_selections(profiles, stages):
        rows.append(reduce(profiles, sel))
        names.append(name)
    if not rows:
        raise ValueError("no whole period of the profiles lies inside any stage")
    out = xr.concat(rows, dim="stage").assign_coords(stage=("stage", names))
    out.attrs.update(units="m s-1", long_name=long_name)
    return out


def stage_profile_errors(profiles: xr.Dataset, stages) -> xr.DataArray:
    """Standard error over the periods of each stage of the per-period profiles, along
    ``stage`` (the same stages and order as ``stage_profiles``)."""
    return _per_stage(profiles, stages, lambda p, sel: standard_error(p["mean_vz"].where(sel, drop=True)),
                      "standard error over the stage's periods of the mean vertical velocity")


def stage_profiles(profiles: xr.Dataset, stages) -> xr.DataArray:
    """One profile per stage name (Stage objects; all intervals of a name pooled), along a
    ``stage`` dimension, weighted by samples."""
    return _per_stage(profiles, stages, _pooled, "mean vertical velocity in the tube")
