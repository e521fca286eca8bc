"""Rise measures that a column in flight cannot fool (docs/MODEL.md §10.6): the inventory
rise (Eq. 29), the outside bed's loss (Eq. 30), H_c above the tube's end at rest, and all
of them per period, at fixed phases of the drive (Eq. 31) and as two-period means (Eq. 32).

A column thrown up with the tube stands above where it left for the whole flight, so its
H_c - H_bed rises without one grain entering the tube; the tube's count of grains does not.
"""

import math

import numpy as np
import xarray as xr

from .heights import pair_mean, period_average
from .phases import drive_phases, phase_locked


def _attrs(units: str, long_name: str) -> dict:
    return {"units": units, "long_name": long_name}


def rise_measures(series: xr.Dataset, diameter: float, tube_rest: float, floor: float) -> xr.Dataset:
    """Per sample: ``column_above_rest`` H_c - z_rest, ``inventory_rise`` (Eq. 29) and
    ``bed_loss`` (Eq. 30; NaN for a run written before ``bed_particles`` existed) [m].

    ``tube_rest``: z of the tube's lower end at rest (spec ``tube.bottom``), ``floor``: the
    silo's floor (``silo.bottom``). The column's packing fraction and both heights per grain
    are measured at t = 0 (attributes)."""
    n_tube = series["tube_particles"].astype(float)
    length = float(series["column_height"][0] - series["tube_z"][0])  # the column at t = 0
    per_grain = length / float(n_tube[0])
    r_in = series.attrs["tube_inner_radius_m"]
    packing = float(n_tube[0]) * math.pi * diameter**3 / 6.0 / (math.pi * r_in**2 * length)
    out = xr.Dataset(coords={"time": series["time"]})
    out["column_above_rest"] = (series["column_height"] - tube_rest).assign_attrs(
        _attrs("m", "column height above the tube's lower end at rest, H_c - z_rest"))
    out["inventory_rise"] = ((n_tube - n_tube[0]) * per_grain).assign_attrs(
        _attrs("m", "inventory rise: grains gained by the tube times the column's height per grain at t = 0"))
    if "bed_particles" in series:
        n_bed = series["bed_particles"].astype(float)
        bed_per_grain = float(series["bed_height"][0] - floor) / float(n_bed[0])
        loss = (n_bed[0] - n_bed) * bed_per_grain
    else:
        bed_per_grain = float("nan")
        loss = xr.full_like(n_tube, np.nan)
    out["bed_loss"] = loss.assign_attrs(
        _attrs("m", "bed loss: grains lost by the outside bed times its height per grain at t = 0"))
    out.attrs.update(tube_particles_t0=float(n_tube[0]), column_length_t0_m=length, column_packing_fraction=packing,
                     height_per_grain_column_m=per_grain, height_per_grain_bed_m=bed_per_grain,
                     bed_particles_t0=float(series["bed_particles"][0]) if "bed_particles" in series else float("nan"))
    return out


def run_rise_measures(run) -> xr.Dataset:
    """``rise_measures`` of a loaded run (analysis.load.Run)."""
    return rise_measures(run.series, run.diameter, run.spec["tube"]["bottom"], run.spec["silo"]["bottom"])


PHASE_LOCKED = ("column_above_rest", "bed_height", "capillary_rise", "inventory_rise")
PERIOD_MEANS = ("capillary_rise", "column_above_rest", "inventory_rise", "bed_loss")


def period_measures(run) -> xr.Dataset:
    """Per whole period (``period_start``): the period means of PERIOD_MEANS and, on a
    ``phase`` dimension, the values of PHASE_LOCKED at the drive's lowest point, rising
    mid-stroke and top; each also as ``<name>_2T``, the two-period mean of periods k and k + 1
    (NaN in the last period) [m]."""
    T = run.period
    measures = run_rise_measures(run)
    series = measures.assign(capillary_rise=run.series["capillary_rise"], bed_height=run.series["bed_height"])
    phases = drive_phases(run.spec["vibration"])
    out = xr.Dataset()
    for name in PERIOD_MEANS:
        out[f"{name}_mean"] = period_average(series[name], T)
    for name in PHASE_LOCKED:
        out[f"{name}_phase"] = phase_locked(series[name], T, phases)
    for name in list(out.data_vars):
        out[f"{name}_2T"] = pair_mean(out[name]).reindex(period_start=out["period_start"])
    out.attrs.update(measures.attrs)
    return out
