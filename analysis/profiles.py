"""Radial profiles of the mean vertical velocity in the tube against (r/R_tube)²."""

import xarray as xr


def radial_profile(profiles: xr.Dataset, start: float, end: float) -> xr.DataArray:
    """Sample-weighted mean of the per-period profiles whose period starts in [start, end)."""
    sel = profiles.where((profiles.period_start >= start) & (profiles.period_start < end), drop=True)
    weights = sel["samples"]
    prof = (sel["mean_vz"].fillna(0) * weights).sum("period") / weights.sum("period")
    prof.attrs.update(units="m s-1", long_name=f"mean vertical velocity, {start:.3g}-{end:.3g} s")
    return prof


def stage_profiles(profiles: xr.Dataset, stages) -> xr.DataArray:
    """One profile per stage name (Stage objects; all intervals of a name pooled), along a
    ``stage`` dimension, weighted by samples."""
    rows, names = [], []
    for name in dict.fromkeys(st.name for st in stages):
        sel = False
        for st in stages:
            if st.name == name:
                sel = sel | ((profiles.period_start >= st.start) & (profiles.period_start < st.end))
        if int(sel.sum()) == 0:
            continue
        part = profiles.where(sel, drop=True)
        w = part["samples"]
        rows.append((part["mean_vz"].fillna(0) * w).sum("period") / w.sum("period"))
        names.append(name)
    if not rows:
        raise ValueError("no whole period of the profiles lies inside any stage")
    out = xr.concat(rows, dim="stage").assign_coords(stage=("stage", names))
    out.attrs.update(units="m s-1", long_name="mean vertical velocity in the tube")
    return out
