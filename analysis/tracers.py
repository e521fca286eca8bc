"""Tracer kinematics: displacement, velocity, acceleration, phase lag, acceleration phases."""

import numpy as np
import xarray as xr

from .arithmetic import in_periods, whole_periods

GRAVITY_ATTR = "gravity_m_s2"  # the run's g, an attribute of its files (analysis.load sets it on older runs)


def tracer_kinematics(tracers: xr.Dataset) -> xr.Dataset:
    """Vertical displacement z - z0 [m], velocity v_z [m/s] and acceleration dv_z/dt
    [m/s²] (central differences of the recorded velocity) of every tracer; the run's g
    travels along as the acceleration's attribute ``gravity_m_s2``."""
    acc = tracers["vz"].differentiate("time")
    out = xr.Dataset({"displacement": tracers["z"] - tracers["tracer_z0"], "velocity": tracers["vz"],
                      "acceleration": acc})
    out["displacement"].attrs.update(units="m", long_name="vertical displacement of the tracer")
    out["velocity"].attrs.update(units="m s-1", long_name="vertical velocity of the tracer")
    out["acceleration"].attrs.update(units="m s-2", long_name="vertical acceleration of the tracer")
    if GRAVITY_ATTR in tracers.attrs:
        out["acceleration"].attrs[GRAVITY_ATTR] = tracers.attrs[GRAVITY_ATTR]
    return out


def phase_lag(signal: xr.DataArray, reference: xr.DataArray, period: float) -> xr.DataArray:
    """Phase of ``signal``'s component at f = 1/T behind ``reference``'s, in periods
    (0 ≤ lag < 1); over whole periods of the common time axis."""
    t = reference["time"].values
    n = whole_periods(t, period, start=t[0])
    sel = in_periods(t, period, 0, n, start=t[0])
    basis = np.exp(-2j * np.pi * t[sel] / period)
    ref = np.angle(np.sum(reference.values[sel] * basis))
    sig = signal.isel(time=np.nonzero(sel)[0])
    ang = xr.apply_ufunc(lambda a: np.angle(np.sum(a * basis, axis=-1)), sig, input_core_dims=[["time"]])
    lag = ((ref - ang) / (2 * np.pi)) % 1.0
    lag.attrs.update(units="1", long_name="phase lag behind the tube, in periods")
    return lag


def acceleration_phases(acceleration: xr.DataArray, g: float | None = None) -> xr.Dataset:
    """Mean downward and upward acceleration over the phases of a cycle, in units of the
    run's g (``g``, else the acceleration's ``gravity_m_s2`` attribute): ``down`` is the mean
    of a over samples with a < 0 (decelerated rise and accelerated fall), ``up`` over samples
    with a > 0 (decelerated fall and accelerated rise)."""
    if g is None:
        if GRAVITY_ATTR not in acceleration.attrs:
            raise ValueError(f"acceleration_phases: give g, or an acceleration with the attribute {GRAVITY_ATTR}")
        g = float(acceleration.attrs[GRAVITY_ATTR])
    a = acceleration
    down = -a.where(a < 0).mean("time") / g
    up = a.where(a > 0).mean("time") / g
    out = xr.Dataset({"down": down, "up": up})
    out["down"].attrs.update(units="1", long_name="mean downward acceleration / g")
    out["up"].attrs.update(units="1", long_name="mean upward acceleration / g")
    return out


def oscillation_amplitude(displacement: xr.DataArray, period: float, start: float = 0.0) -> xr.DataArray:
    """Mean over whole periods from ``start`` of half the range (max - min) of the signal
    within each period: the oscillation amplitude without the net drift."""
    t = displacement["time"].values
    n = whole_periods(t, period, start=start)
    halves = []
    for k in range(n):
        sel = in_periods(t, period, k, k + 1, start=start)
        part = displacement.isel(time=np.nonzero(sel)[0])
        halves.append(0.5 * (part.max("time") - part.min("time")))
    if not halves:
        raise ValueError("no whole period after start")
    out = xr.concat(halves, dim="period").mean("period")
    out.attrs.update(units=displacement.attrs.get("units", "m"),
                     long_name="oscillation amplitude (mean half range per period)")
    return out
