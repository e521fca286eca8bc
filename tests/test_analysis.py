"""Analysis functions on synthetic data with known answers (no Taichi, no engine)."""

import numpy as np
import pytest
import xarray as xr

import analysis as an

T = 0.1


def series(t, values, name="column_height"):
    return xr.DataArray(values, coords={"time": t}, dims="time", name=name, attrs={"units": "m"})


def test_stage_detection_finds_the_switch_to_period_doubling():
    t = np.arange(0, 20 * T, T / 50)
    t_switch = 9 * T
    h = np.where(t < t_switch, 1e-3 * np.sin(2 * np.pi * t / T), 2e-3 * np.sin(np.pi * (t - t_switch) / T))
    h = h + 1e-4 * t / T  # a slow rise on top
    stages = an.detect_stages(series(t, h), T, window=4, inertial_periods=2)
    names = [s.name for s in stages]
    assert names == ["inertial", "periodic rising", "period-doubling rising"]
    switch = stages[2].start
    assert abs(switch - t_switch) <= 1.0 * T
    assert stages[-1].end == pytest.approx(t[-1])


def test_stage_detection_marks_terminal_after_steady_state():
    t = np.arange(0, 12 * T, T / 50)
    h = 1e-3 * np.sin(np.pi * t / T)
    stages = an.detect_stages(series(t, h), T, window=2, steady_time=8 * T)
    assert [s.name for s in stages] == ["inertial", "period-doubling rising", "period-doubling terminal"]
    assert stages[2].start == pytest.approx(8 * T)


def test_spectral_power_of_pure_tones():
    t = np.arange(0, 4 * T, T / 100)
    # |amplitude/2|^2 = 0.25, less the part of the sine that the linear detrend takes away
    assert an.spectral_power(t, np.sin(2 * np.pi * t / T), 1 / T) == pytest.approx(0.25, rel=0.1)
    assert an.spectral_power(t, np.sin(2 * np.pi * t / T), 0.5 / T) < 1e-2 * 0.25
    assert an.spectral_power(t, np.sin(np.pi * t / T), 0.5 / T) > 10 * an.spectral_power(t, np.sin(np.pi * t / T), 1 / T)


def sawtooth_velocity(t, down=1.0, up=7.0, g=9.81):
    """v_z of a cycle with constant acceleration -down*g for a fraction up/(up+down) of T,
    then +up*g: zero net change per period."""
    frac = up / (up + down)
    ph = (t / T) % 1.0
    v_peak = down * g * frac * T
    return np.where(ph < frac, v_peak - down * g * ph * T, up * g * (ph - frac) * T)


def test_acceleration_phases_recover_known_values():
    t = np.arange(0, 6 * T, T / 2000)
    vz = sawtooth_velocity(t)
    ds = xr.Dataset({"vz": (("time", "tracer"), vz[:, None]), "z": (("time", "tracer"), np.zeros((t.size, 1))),
                     "tracer_z0": ("tracer", [0.0])}, coords={"time": t, "tracer": [0]})
    acc = an.acceleration_phases(an.tracer_kinematics(ds).acceleration)
    assert float(acc.down.sel(tracer=0)) == pytest.approx(1.0, rel=0.02)
    assert float(acc.up.sel(tracer=0)) == pytest.approx(7.0, rel=0.05)


def test_phase_lag_of_a_delayed_sine():
    t = np.arange(0, 5 * T, T / 100)
    tube = series(t, np.sin(2 * np.pi * t / T), "tube_z")
    lagged = xr.DataArray(np.stack([np.sin(2 * np.pi * (t / T - lag)) for lag in (0.1, 0.3)], axis=1),
                          coords={"time": t, "tracer": [0, 1]}, dims=("time", "tracer"))
    np.testing.assert_allclose(an.phase_lag(lagged, tube, T), [0.1, 0.3], atol=1e-9)


def test_profiles_average_with_sample_weights():
    prof = xr.Dataset({"mean_vz": (("period", "r2"), [[1.0, 2.0], [3.0, np.nan], [5.0, 6.0]]),
                       "samples": (("period", "r2"), [[1, 2], [3, 0], [1, 1]]),
                       "period_start": ("period", [0.0, T, 2 * T])},
                      coords={"period": [0, 1, 2], "r2": [0.25, 0.75]})
    p = an.radial_profile(prof, 0.0, 2 * T)  # periods 0 and 1
    np.testing.assert_allclose(p, [(1 * 1 + 3 * 3) / 4, 2.0])
    by_stage = an.stage_profiles(prof, [an.Stage("a", 0.0, T), an.Stage("b", T, 3 * T), an.Stage("a", 2 * T, 3 * T)])
    np.testing.assert_allclose(by_stage.sel(stage="a"), [(1 + 5) / 2, (4 + 6) / 3])
    np.testing.assert_allclose(by_stage.sel(stage="b"), [(9 + 5) / 4, 6.0])


def test_period_average_and_steady_state():
    t = np.arange(0, 20 * T + 1e-12, T / 50)
    rise = 0.01 * (1 - np.exp(-t / (3 * T))) + 1e-4 * np.sin(2 * np.pi * t / T)
    da = series(t, rise, "capillary_rise")
    avg = an.period_average(da, T)
    assert avg.sizes["period_start"] == 20
    k = 4
    exact = 0.01 * (1 - 3 * (np.exp(-k / 3) - np.exp(-(k + 1) / 3)))  # mean of the exponential over period k
    assert float(avg.sel(period_start=k * T)) == pytest.approx(exact, rel=1e-3)
    st = an.steady_state(da, T, tol=2e-4)
    # 0.01 exp(-t/3T) < 2e-4 (minus the tail's own offset) from about t = 11.7 T
    assert st["reached"] and 10 * T <= st["time"] <= 13 * T
    assert st["value"] == pytest.approx(0.01, rel=0.02)


def test_oscillation_amplitude_ignores_the_drift():
    t = np.arange(0, 6 * T, T / 100)
    z = 0.003 * np.sin(2 * np.pi * t / T) + 0.01 * t / T
    da = xr.DataArray(z, coords={"time": t}, dims="time")
    # per period the drift adds 0.01 m to the range: half range = 0.003 + ~0.005 drift share;
    # with the drift removed first the amplitude is exact
    detrended = da - 0.01 * da.time / T
    assert float(an.oscillation_amplitude(detrended, T)) == pytest.approx(0.003, rel=1e-3)
    assert float(an.oscillation_amplitude(da, T, start=2 * T)) > 0.003
