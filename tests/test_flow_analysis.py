"""Pooling the fields over a stage (analysis/flow.py): sample-weighted means, the packing
fraction's mean over periods, standard errors over periods."""

import numpy as np
import pytest
import xarray as xr

from analysis.flow import frame_fields, pool_periods, stage_fields
from analysis.stages import Stage


def fields(values_vz, samples, phi, temperature=None, occupied=None):
    """A fields.nc-like dataset: periods x one cell, lab and tube frame alike."""
    p = len(values_vz)
    ds = xr.Dataset(coords={"period": np.arange(p), "z": [0.001], "z_tube": [0.002], "r": [0.0005]})
    ds["period_start"] = ("period", 0.1 * np.arange(p))
    for suffix, zdim in (("", "z"), ("_tube_frame", "z_tube")):
        shape = (p, 1, 1)
        ds["particle_samples" + suffix] = (("period", zdim, "r"), np.reshape(samples, shape))
        ds["packing_fraction" + suffix] = (("period", zdim, "r"), np.reshape(phi, shape))
        for name in ("mean_vr", "mean_vtheta"):
            ds[name + suffix] = (("period", zdim, "r"), np.zeros(shape))
        ds["granular_temperature" + suffix] = (("period", zdim, "r"),
                                               np.reshape(np.zeros(p) if temperature is None else temperature, shape))
        ds["occupied_samples" + suffix] = (("period", zdim, "r"),
                                           np.reshape(np.zeros(p, int) if occupied is None else occupied, shape))
        ds["mean_vz" + suffix] = (("period", zdim, "r"), np.reshape(values_vz, shape))
    return ds


def test_pooling_weights_by_samples_and_gives_the_spread():
    ds = frame_fields(fields([1.0, 4.0, np.nan], [300, 100, 0], [0.5, 0.7, 0.0]), "lab")
    pooled = pool_periods(ds, ds.period < 2)
    assert pooled.mean_vz.item() == pytest.approx((300 * 1.0 + 100 * 4.0) / 400)
    assert pooled.packing_fraction.item() == pytest.approx(0.6)
    assert pooled.mean_vz_se.item() == pytest.approx(np.std([1.0, 4.0], ddof=1) / np.sqrt(2))
    assert int(pooled.periods) == 2
    one = pool_periods(ds, ds.period == 0)
    assert np.isnan(one.mean_vz_se.item())  # one period: no spread


def test_stages_pool_their_own_periods_in_the_tube_frame():
    ds = frame_fields(fields([1.0, 2.0, 3.0, 5.0], [10, 10, 10, 10], [0.5] * 4), "tube")
    assert "z" in ds.dims and ds.attrs["frame"] == "tube"
    by = stage_fields(ds, [Stage("a", 0.0, 0.2), Stage("b", 0.2, 0.4)])
    assert list(by.stage.values) == ["a", "b"]
    np.testing.assert_allclose(by.mean_vz.values.ravel(), [1.5, 4.0])


def test_temperature_pools_by_its_degrees_of_freedom():
    """Eq. 28 over the stage: sum of fluctuations over sum of (n - 1); a period whose cell
    never held two particles at once (T NaN, no degrees of freedom) counts for nothing."""
    # period 0: 10 particle samples at 4 occupied samples (6 dof), T = 2; period 1: 3 at 3 (0 dof)
    ds = frame_fields(fields([0.0, 0.0], [10, 3], [0.1, 0.1], temperature=[2.0, np.nan], occupied=[4, 3]), "lab")
    assert pool_periods(ds, ds.period < 2).granular_temperature.item() == pytest.approx(2.0)
    ds = frame_fields(fields([0.0, 0.0], [10, 12], [0.1, 0.1], temperature=[2.0, 5.0], occupied=[4, 2]), "lab")
    assert pool_periods(ds, ds.period < 2).granular_temperature.item() == pytest.approx((6 * 2.0 + 10 * 5.0) / 16)


def test_pairs_across_the_periodic_boundary_are_drawn_to_the_image():
    from analysis.chains import partner_points

    x = np.array([[0.0099, 0.0, 0.0], [-0.0099, 0.0005, 0.001], [0.001, 0.002, 0.003]])
    ends = partner_points(x, np.array([0, 0]), np.array([1, 2]), 0.02)
    np.testing.assert_allclose(ends[0], [0.0101, 0.0005, 0.001], rtol=0, atol=1e-15)  # the image, next to x_0
    assert np.array_equal(ends[1], x[2])  # an ordinary pair: the centre itself, to the bit
    assert np.array_equal(partner_points(x, np.array([0]), np.array([1]), 0.0)[0], x[1])  # no period
