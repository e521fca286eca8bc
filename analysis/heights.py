"""Column height, capillary rise and the approach to the steady state."""

import numpy as np
import xarray as xr


def period_average(da: xr.DataArray, period: float) -> xr.DataArray:
    """Mean of ``da`` over each whole period [kT, (k+1)T), indexed by the period's start
    time ``period_start`` [s] (incomplete last periods are dropped)."""
    t = da["time"].values
    k = np.floor(t / period + 1e-9).astype(int)
    full = int(np.floor(t[-1] / period + 1e-9))
    da = da.assign_coords(period_index=("time", k)).where(da["time"] < (full - 1e-6) * period, drop=True)
    out = da.groupby("period_index").mean()
    out = out.rename(period_index="period_start").assign_coords(period_start=out["period_index"].values * period)
    out["period_start"].attrs.update(units="s", long_name="start of the period")
    out.attrs.update(da.attrs)
    out.attrs["long_name"] = f"period mean of {da.attrs.get('long_name', da.name)}"
    return out


def steady_state(da: xr.DataArray, period: float, tol: float, tail_periods: int = 3) -> dict:
    """Steady value of ``da`` (e.g. the capillary rise) and when it is reached.

    The steady value is the mean of the last ``tail_periods`` period averages; the steady
    state is reached at the start of the first period from which every period average stays
    within ``tol`` (same unit as ``da``) of it. ``reached`` is False when only the tail
    itself qualifies (the run may not have reached a steady state yet).
    """
    avg = period_average(da, period)
    if avg.sizes["period_start"] < tail_periods:
        raise ValueError(f"need at least {tail_periods} whole periods, have {avg.sizes['period_start']}")
    vals = avg.values
    steady = float(vals[-tail_periods:].mean())
    inside = np.abs(vals - steady) <= tol
    first = len(vals)
    for k in range(len(vals) - 1, -1, -1):
        if not inside[k]:
            break
        first = k
    return {"value": steady, "time": float(avg["period_start"][first]) if first < len(vals) else float("nan"),
            "reached": bool(first < len(vals) - tail_periods), "period_averages": avg}
