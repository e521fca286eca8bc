"""The rise measures of docs/MODEL.md §10.6 on synthetic series with known answers: the
inventory rise (Eq. 29), the bed's loss (Eq. 30), the drive's phases and the phase-locked
values (Eq. 31) with their two-period means (Eq. 32). No Taichi, no engine."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

import analysis as an
from taichi_dem.model.drive import Drive

T, S, D = 0.1, 40, 6e-4  # period [s], samples per period, grain diameter [m]
R_IN, REST, FLOOR = 4e-3, 0.0, -0.03  # tube's inner radius, its end at rest, the floor [m]


def series(tube_z, column, bed, n_tube, n_bed=None):
    """A time series as the run writes it (SI units), one sample per entry."""
    t = np.arange(len(column)) * T / S
    ds = xr.Dataset({"tube_z": ("time", tube_z), "column_height": ("time", column), "bed_height": ("time", bed),
                     "tube_particles": ("time", np.asarray(n_tube, dtype=np.int64))},
                    coords={"time": t}, attrs={"tube_inner_radius_m": R_IN})
    ds["capillary_rise"] = ds.column_height - ds.bed_height
    if n_bed is not None:
        ds["bed_particles"] = ("time", np.asarray(n_bed, dtype=np.int64))
    return ds


def test_a_column_lifted_rigidly_has_no_inventory_rise():
    lift = 0.012 * np.sin(2 * np.pi * np.arange(2 * S) / S).clip(0)  # the column thrown up with the tube
    ds = series(REST + lift, 0.03 + lift, np.full(2 * S, 0.03), np.full(2 * S, 1500), np.full(2 * S, 20000))
    m = an.rise_measures(ds, D, REST, FLOOR)
    assert float(ds.capillary_rise.max()) == pytest.approx(0.012, rel=1e-3)  # H_c - H_bed is fooled
    assert np.all(m.inventory_rise.values == 0.0) and np.all(m.bed_loss.values == 0.0)
    np.testing.assert_allclose(m.column_above_rest, 0.03 + lift)


def test_grains_added_at_the_tube_end_raise_it_by_their_height():
    n0, length = 1500, 0.03  # grains and height [m] of the column at t = 0
    added, bed0, bed_height = 90, 20000, 0.03
    ds = series(np.zeros(3), [length, length, length], [bed_height] * 3, [n0, n0 + added, n0 + added],
                [bed0, bed0 - added, bed0 - added])
    m = an.rise_measures(ds, D, REST, FLOOR)
    np.testing.assert_allclose(m.inventory_rise, [0.0, added * length / n0, added * length / n0], rtol=1e-12)
    np.testing.assert_allclose(m.bed_loss, [0.0, added * (bed_height - FLOOR) / bed0, added * (bed_height - FLOOR)
                                            / bed0], rtol=1e-12)
    phi = n0 * math.pi * D**3 / 6 / (math.pi * R_IN**2 * length)  # Eq. 29's packing fraction
    assert m.attrs["column_packing_fraction"] == pytest.approx(phi, rel=1e-12)
    assert m.inventory_rise[1] == pytest.approx(added * math.pi * D**3 / 6 / (phi * math.pi * R_IN**2), rel=1e-12)


def test_a_run_without_bed_particles_has_no_bed_loss():
    ds = series(np.zeros(2), [0.03, 0.031], [0.03, 0.03], [1500, 1510])
    m = an.rise_measures(ds, D, REST, FLOOR)
    assert np.isnan(m.bed_loss).all() and math.isnan(m.attrs["bed_particles_t0"])
    assert m.inventory_rise[1] == pytest.approx(10 * 0.03 / 1500)


@pytest.mark.parametrize("start", ["sine", "rest_lowest", "ramp"])
def test_drive_phases_are_the_drives_lowest_mid_rising_and_top(start):
    vib = {"amplitude": 0.01242, "frequency": 10.0, "start": start, "ramp_periods": 2.0}
    phases = an.drive_phases(vib)
    drive = Drive.of(SimpleNamespace(**vib))
    t = (10 + np.linspace(0, 1, 100_001)) / vib["frequency"]  # a period after any ramp
    z = np.array([drive.offset(x) for x in t])
    v = np.array([drive.velocity(x) for x in t])
    frac = (t * vib["frequency"]) % 1.0
    assert phases["lowest"] == pytest.approx(frac[np.argmin(z)], abs=1e-4)
    assert phases["top"] == pytest.approx(frac[np.argmax(z)], abs=1e-4)
    assert phases["mid_rising"] == pytest.approx(frac[np.argmax(v)], abs=1e-4)
    if start == "sine":
        assert phases == {"lowest": 0.75, "mid_rising": 0.0, "top": 0.25}


def doubled(t):
    """A known motion of period 2T on a slow rise (Eq. 31's values are this at t = (k + phase) T)."""
    return 0.02 + 1e-3 * t / T + 5e-3 * np.sin(2 * np.pi * t / T) + 2e-3 * np.sin(np.pi * t / T)


def test_phase_locked_values_of_a_doubled_series_are_exact():
    t = np.arange(0, 8 * T + 1e-12, T / S)  # 40 samples a period: every drive phase on a sample
    da = xr.DataArray(doubled(t), coords={"time": t}, dims="time", name="column_height", attrs={"units": "m"})
    phases = {"lowest": 0.75, "mid_rising": 0.0, "top": 0.25}
    got = an.phase_locked(da, T, phases)
    assert got.dims == ("period_start", "phase") and got.sizes["period_start"] == 8
    k = np.arange(8)
    for name, p in phases.items():
        np.testing.assert_allclose(got.sel(phase=name), doubled((k + p) * T), rtol=0, atol=1e-15)
    # the two-period mean removes the alternation exactly: the rise and the period-T part remain
    pairs = an.pair_mean(got)
    for name, p in phases.items():
        expect = 0.02 + 1e-3 * (k[:-1] + p + 0.5) + 5e-3 * np.sin(2 * np.pi * p)
        np.testing.assert_allclose(pairs.sel(phase=name), expect, rtol=0, atol=1e-15)
    assert got.attrs["units"] == "m"


def test_phase_locked_values_between_samples_are_interpolated():
    t = np.arange(0, 4 * T + 1e-12, T / 50)  # 50 samples a period: the top (1/4) falls between two
    da = xr.DataArray(doubled(t), coords={"time": t}, dims="time")
    got = an.phase_locked(da, T, {"top": 0.25})
    exact = doubled((np.arange(4) + 0.25) * T)
    # linear interpolation of a sine between samples T/50 apart: error <= (2 pi / 50)^2 / 8 of its amplitude
    assert np.max(np.abs(got.sel(phase="top").values - exact)) <= (2 * np.pi / 50) ** 2 / 8 * 7e-3
    line = xr.DataArray(3.0 * t, coords={"time": t}, dims="time")  # piecewise linear: exact
    np.testing.assert_allclose(an.phase_locked(line, T, {"top": 0.25}).values[:, 0], 3.0 * (np.arange(4) + 0.25) * T,
                               rtol=1e-12)
