"""Analysis functions on synthetic data with known answers (no Taichi, no engine)."""

import numpy as np
import pytest
import xarray as xr

import analysis as an

T = 0.1


def series(t, values, name="column_height"):
    return xr.DataArray(values, coords={"time": t}, dims="time", name=name, attrs={"units": "m"})


@pytest.mark.parametrize("window", [4, 6])
def test_stage_detection_finds_the_switch_to_period_doubling(window):
    t = np.arange(0, 26 * T, T / 50)  # a stage lasts two disjoint windows: 17 T of doubling
    t_switch = 9 * T
    h = np.where(t < t_switch, 1e-3 * np.sin(2 * np.pi * t / T), 2e-3 * np.sin(np.pi * (t - t_switch) / T))
    h = h + 1e-4 * t / T  # a slow rise on top
    stages = an.detect_stages(series(t, h), T, window=window, inertial_periods=2)
    names = [s.name for s in stages]
    assert names == ["inertial", "periodic rising", "period-doubling rising"]
    switch = stages[2]
    assert switch.uncertainty == pytest.approx(0.5 * window * T)  # the boundary's stated uncertainty
    assert abs(switch.start - t_switch) <= switch.uncertainty  # holds the true switch
    assert stages[1].uncertainty == 0.0  # the inertial stage ends at 2 T by definition
    assert stages[-1].end == pytest.approx(t[-1])


def test_one_tall_excursion_is_not_a_stage():
    t = np.arange(0, 20 * T, T / 50)
    h = 1e-3 * np.sin(2 * np.pi * t / T)
    bump = (t >= 10 * T) & (t < 11 * T)
    h = h + np.where(bump, 6e-3 * np.sin(np.pi * (t - 10 * T) / T), 0.0)  # one excursion, 1 T long
    da = series(t, h)
    table = an.window_table(da, T, window=4)
    assert any(w["ratio_f2_f"] > 1 for w in table)  # P(f/2) > P(f) alone would call it one
    names = [s.name for s in an.detect_stages(da, T, window=4, inertial_periods=2)]
    assert names == ["inertial", "periodic rising"]
    assert all(w["lasting_kind"] == "periodic" for w in table)
    assert table[10]["ratio_f2_f"] == pytest.approx(table[10]["power_f2"] / table[10]["power_f"])


def test_stage_detection_marks_terminal_after_steady_state():
    t = np.arange(0, 12 * T, T / 50)
    h = 1e-3 * np.sin(np.pi * t / T)
    stages = an.detect_stages(series(t, h), T, window=4, steady_time=8 * T, steady_uncertainty=T)
    assert [s.name for s in stages] == ["inertial", "period-doubling rising", "period-doubling terminal"]
    assert stages[2].start == pytest.approx(8 * T)
    assert stages[2].uncertainty == pytest.approx(T)  # the steady state's, not a switch of kind


def test_spectral_power_of_pure_tones():
    t = np.arange(0, 4 * T, T / 100)
    # |amplitude/2|^2 = 0.25, less the part of the sine that the linear detrend takes away
    assert an.spectral_power(t, np.sin(2 * np.pi * t / T), 1 / T) == pytest.approx(0.25, rel=0.1)
    assert an.spectral_power(t, np.sin(2 * np.pi * t / T), 0.5 / T) < 1e-2 * 0.25
    doubled = np.sin(np.pi * t / T)
    assert an.spectral_power(t, doubled, 0.5 / T) > 10 * an.spectral_power(t, doubled, 1 / T)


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
                     "tracer_z0": ("tracer", [0.0])}, coords={"time": t, "tracer": [0]},
                    attrs={"gravity_m_s2": 9.81})
    acc = an.acceleration_phases(an.tracer_kinematics(ds).acceleration)
    assert float(acc.down.sel(tracer=0)) == pytest.approx(1.0, rel=0.02)
    assert float(acc.up.sel(tracer=0)) == pytest.approx(7.0, rel=0.05)
    # in units of the run's g, not of a number typed in: the same motion under Mars's g
    mars = an.acceleration_phases(an.tracer_kinematics(ds.assign_attrs(gravity_m_s2=3.71)).acceleration)
    assert float(mars.down.sel(tracer=0)) == pytest.approx(9.81 / 3.71, rel=0.02)
    bare = ds.copy()
    bare.attrs = {}
    with pytest.raises(ValueError, match="gravity_m_s2"):
        an.acceleration_phases(an.tracer_kinematics(bare).acceleration)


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


def test_profile_standard_error_over_a_stage_periods():
    rows = np.array([[1.0, 2.0], [3.0, 2.5], [5.0, np.nan], [7.0, 3.0]])
    prof = xr.Dataset({"mean_vz": (("period", "r2"), rows), "samples": (("period", "r2"), np.ones((4, 2), int)),
                       "period_start": ("period", np.arange(4) * T)},
                      coords={"period": np.arange(4), "r2": [0.25, 0.75]})
    err = an.stage_profile_errors(prof, [an.Stage("a", 0.0, 3 * T), an.Stage("b", 3 * T, 4 * T)])
    # stage a: periods 0-2: bin 0 {1, 3, 5}: s = 2, se = 2/sqrt(3); bin 1 {2, 2.5} (NaN skipped)
    np.testing.assert_allclose(err.sel(stage="a"), [2 / np.sqrt(3), np.std([2.0, 2.5], ddof=1) / np.sqrt(2)])
    assert np.isnan(err.sel(stage="b")).all()  # one period: no spread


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


# -- stages and steady state under period doubling (docs/MODEL.md §10.2) ----------------------

D = 6e-4  # m: a grain diameter of the synthetic series
S = 50  # samples per period


def doubled_steady(periods=40, onset=20, alternation=8 * D):
    """A rise that grows to 130 d by ``onset`` periods and stays, while odd and even periods
    differ by ``alternation`` (a period-mean offset plus a waveform of period 2T) throughout,
    with the tube's period-T oscillation on top."""
    t = np.arange(0, periods * T + 1e-12, T / S)
    k = np.floor(t / T + 1e-9).astype(int)
    level = 130 * D * np.minimum(t / (onset * T), 1.0)
    odd_even = 0.5 * alternation * (-1.0) ** k * (1 + 0.5 * np.sin(2 * np.pi * t / T))
    return t, level + odd_even + 10 * D * np.sin(2 * np.pi * t / T)


def test_steady_state_of_a_doubled_series_from_two_period_means():
    t, h = doubled_steady()
    da = series(t, h, "capillary_rise")
    per_period = an.period_average(da, T).values
    assert np.ptp(per_period[-10:]) > 7 * D  # single periods never settle within 1 d
    st = an.steady_state(da, T, tol=D)
    assert st["reached"] and st["tolerance"] == D and st["uncertainty"] == T
    assert st["value"] == pytest.approx(130 * D, abs=1e-12)
    assert abs(st["time"] - 20 * T) <= st["uncertainty"]  # steady from 20 T on
    assert abs(st["drift"]) < 1e-12
    np.testing.assert_allclose(st["two_period_averages"].values[20:], 130 * D, atol=1e-12)


def test_a_growing_series_is_never_steady():
    t = np.arange(0, 40 * T + 1e-12, T / S)
    for slope in (0.2, 0.5, 2.0):  # d per period; at 0.2 the last 5 periods stay within 1 d
        da = series(t, slope * D * t / T + 10 * D * np.sin(2 * np.pi * t / T), "capillary_rise")
        st = an.steady_state(da, T, tol=D)
        assert not st["reached"], slope


def test_periodic_series_has_no_doubling_and_a_doubled_one_its_exact_odd_even_difference():
    t = np.arange(0, 30 * T + 1e-12, T / S)
    periodic = 1e-3 * np.sin(2 * np.pi * t / T) + 3e-4 * np.sin(4 * np.pi * t / T) + 2e-4 * t / T
    wins = an.window_kinds(series(t, periodic), T)
    assert {w["kind"] for w in wins} == {"periodic"}
    assert max(w["doubling_m"] for w in wins) < 1e-15
    b = 5e-4  # H_c(k, phase) alternates by b sin(pi phase): odd - even = 2 b sin(pi phase), rms sqrt(2) b
    doubled = periodic + b * np.sin(np.pi * t / T)
    wins = an.window_kinds(series(t, doubled), T)
    assert {w["kind"] for w in wins} == {"period-doubling"}
    np.testing.assert_allclose([w["doubling_m"] for w in wins], np.sqrt(2) * b, rtol=1e-9)
    assert [s.name for s in an.detect_stages(series(t, doubled), T)] == ["inertial", "period-doubling rising"]
    assert {w["kind"] for w in an.window_kinds(series(t, doubled), T, tol=2 * b)} == {"periodic"}  # below tol


def test_a_doubling_too_short_to_test_its_persistence_keeps_its_kind():
    """8 periods, windows of 6: no window has a disjoint partner in the run, so persistence
    cannot be tested; a clear alternation is period-doubling, not periodic by default."""
    t = np.arange(0, 8 * T + 1e-12, T / S)
    doubled = 1e-3 * np.sin(2 * np.pi * t / T) + 5e-4 * np.sin(np.pi * t / T) + 2e-4 * t / T
    assert {w["lasting_kind"] for w in an.window_table(series(t, doubled), T)} == {"period-doubling"}
    assert [s.name for s in an.detect_stages(series(t, doubled), T)] == ["inertial", "period-doubling rising"]
    plain = 1e-3 * np.sin(2 * np.pi * t / T) + 2e-4 * t / T
    assert [s.name for s in an.detect_stages(series(t, plain), T)] == ["inertial", "periodic rising"]


def test_a_growing_noisy_staircase_is_not_period_doubling():
    """Grains entering by random amounts once a period: P(f/2) > P(f) in many windows, but
    the alternation is not consistent over the window, so no lasting doubling."""
    t = np.arange(0, 40 * T + 1e-12, T / S)
    k = np.floor(t / T + 1e-9).astype(int)
    steps = np.cumsum(np.random.default_rng(7).normal(0.0, 5e-4, k.max() + 1))
    h = 2e-4 * np.sin(2 * np.pi * t / T) + 0.01 * (1 - np.exp(-t / (8 * T))) + steps[k]
    table = an.window_table(series(t, h), T)
    spectral = [{"kind": "period-doubling" if w["ratio_f2_f"] > 1 else "periodic"} for w in table]
    assert "period-doubling" in an.persistent_kinds(spectral, 6)  # P(f/2) > P(f) would make it a stage
    assert all(w["lasting_kind"] == "periodic" for w in table)
    assert [s.name for s in an.detect_stages(series(t, h), T)] == ["inertial", "periodic rising"]


def test_stage_boundary_of_a_growing_doubling_series_and_its_steady_terminal_stage():
    t, h = doubled_steady(periods=50, onset=30)
    k = np.floor(t / T + 1e-9).astype(int)
    h = np.where(k < 12, h - 0.5 * 8 * D * (-1.0) ** k * (1 + 0.5 * np.sin(2 * np.pi * t / T)), h)  # doubles from 12 T
    da = series(t, h)
    st = an.steady_state(da, T, tol=D)
    stages = an.detect_stages(da, T, tol=D, steady_time=st["time"], steady_uncertainty=st["uncertainty"])
    assert [s.name for s in stages] == ["inertial", "periodic rising", "period-doubling rising",
                                        "period-doubling terminal"]
    assert abs(stages[2].start - 12 * T) <= stages[2].uncertainty == pytest.approx(3 * T)
    assert abs(stages[3].start - 30 * T) <= stages[3].uncertainty == pytest.approx(T)  # steady from 30 T


def test_a_tracer_set_the_run_has_not_reached_is_reported_as_unmeasured(analysis_run):
    """A run stopped before a tracer set's period (the paper-size run's sets at 5 and 20 T after
    a few periods): that set's summary holds no numbers, and the report does not fail."""
    from analysis.report import summarize, tracer_summary

    run = an.load_run(analysis_run)
    k = int(run.tracers.tracer.values[0])
    run.tracers["tracer_period"] = run.tracers.tracer_period.where(run.tracers.tracer != k, 5.0)
    out = tracer_summary(run, k, 1)
    assert out["set_period"] == 5.0 and out["mean_up_acceleration_g"] is None and out["phase_lag_periods"] is None
    assert any(t["mean_up_acceleration_g"] is not None for t in summarize(run)[0]["tracers"])
