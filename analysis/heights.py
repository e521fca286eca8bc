"""Column height, capillary rise and the approach to the steady state (docs/MODEL.md §10.2)."""

import numpy as np
import xarray as xr

from .arithmetic import EPS, in_periods, period_index, whole_periods


def period_average(da: xr.DataArray, period: float) -> xr.DataArray:
    """Mean of ``da`` over each whole period [kT, (k+1)T), indexed by the period's start
    time ``period_start`` [s] (incomplete last periods are dropped)."""
    t = da["time"].values
    k = period_index(t, period)
    full = whole_periods(t, period)
    kept = in_periods(t, period, 0, full, eps=1e-6)  # the incomplete last period's samples dropped
    da = da.assign_coords(period_index=("time", k)).where(da["time"].copy(data=kept), drop=True)
    out = da.groupby("period_index").mean()
    out = out.rename(period_index="period_start").assign_coords(period_start=out["period_index"].values * period)
    out["period_start"].attrs.update(units="s", long_name="start of the period")
    out.attrs.update(da.attrs)
    out.attrs["long_name"] = f"period mean of {da.attrs.get('long_name', da.name)}"
    return out


def pair_mean(per_period: xr.DataArray) -> xr.DataArray:
    """Two-period means (Eq. 32): the mean of periods k and k + 1 of a per-period series
    (along ``period_start``), indexed by period k's start; one fewer than the periods. A
    motion of period 2T has constant two-period means."""
    a, b = per_period.isel(period_start=slice(None, -1)), per_period.isel(period_start=slice(1, None))
    out = 0.5 * (a + b.assign_coords(period_start=a["period_start"]))
    out.attrs.update(per_period.attrs)
    out.attrs["long_name"] = f"two-period mean of {per_period.attrs.get('long_name', per_period.name)}"
    return out.rename(per_period.name)


def two_period_average(da: xr.DataArray, period: float) -> xr.DataArray:
    """Mean of ``da`` over [kT, (k+2)T) for every whole pair of periods, windows advancing
    by one period, indexed by k T."""
    return pair_mean(period_average(da, period))


def steady_state(da: xr.DataArray, period: float, tol: float, tail_periods: int = 4, min_periods: int = 6) -> dict:
    """Steady value of ``da`` (e.g. the capillary rise) and when it is reached, from
    two-period means, so that a motion of period 2T can be steady (docs/MODEL.md §10.2).

    The steady value is the mean over the last ``tail_periods`` (even) whole periods. The
    steady state starts with the earliest two-period window from which (i) every window's
    mean stays within ``tol`` (same unit as ``da``) of it and (ii) the linear drift of those
    means, fitted from that window's start to the end of the last whole period, is at most
    ``tol``. The time is that window's start, known to ± T (a window spans 2T and they advance
    by T). ``reached`` is True only if the steady interval lasts at least ``min_periods``
    periods: by default the tail and one two-period window before it (a steady growth passes
    (i) and (ii) over an interval of about ``tol`` / its slope only).
    """
    if tail_periods < 2 or tail_periods % 2:
        raise ValueError(f"tail_periods must be an even number >= 2, got {tail_periods}")
    avg = period_average(da, period)
    periods = avg.sizes["period_start"]
    if periods < tail_periods:
        raise ValueError(f"need at least {tail_periods} whole periods, have {periods}")
    pairs = pair_mean(avg)
    vals, starts = pairs.values, pairs["period_start"].values
    end = periods * period
    steady = float(avg.values[-tail_periods:].mean())
    inside = np.abs(vals - steady) <= tol
    first, drift = len(vals), float("nan")
    for k in range(len(vals) - 1, -1, -1):
        if not inside[k]:
            break
        change = np.polyfit(starts[k:], vals[k:], 1)[0] * (end - starts[k]) if len(vals) - k >= 2 else 0.0
        if abs(change) <= tol:
            first, drift = k, float(change)
    time = float(starts[first]) if first < len(vals) else float("nan")
    return {"value": steady, "time": time, "uncertainty": period, "tolerance": tol, "drift": drift,
            "reached": bool(end - time >= min_periods * period - EPS * period), "tail_periods": tail_periods,
            "min_periods": min_periods, "two_period_averages": pairs, "period_averages": avg}
