"""The phenomenon itself, slow: run with -m slow (about 20 minutes on 2 cores).

- The deep case (registry/deep/baseline.json, docs/RESULTS.md): over a short window of 3
  periods the column must stand above the outside bed (period-mean rise at least 2 d in
  every period) and H_c must be defined at every sample.
- The shallow reduced case (registry/reduced/): the baseline's column must climb at least
  5 diameters above the outside bed within 6 periods; with frictionless silo walls it
  must not rise (period mean at most 1 d over the last three periods).
"""

import numpy as np
import pytest

import analysis as an

from conftest import REGISTRY, run_cli

pytestmark = pytest.mark.slow


def rise_in_diameters(run_dir):
    run = an.load_run(run_dir)
    return (an.period_average(run.series.capillary_rise, run.period) / run.diameter).values


def test_deep_column_rises_above_the_outside_bed(tmp_path, cache_dir):
    res = run_cli("--out", str(tmp_path / "deep"), "--set", "vibration.periods=3", "--set", "output.tracer_periods=[0]",
                  spec=REGISTRY / "deep" / "baseline.json")
    assert res.returncode == 0, res.stderr
    assert np.isfinite(an.load_run(tmp_path / "deep").series.column_height).all()
    assert rise_in_diameters(tmp_path / "deep").min() >= 2.0


def test_capillary_rise_in_baseline_and_none_without_wall_friction(tmp_path, cache_dir):
    periods = "vibration.periods=6"
    for name in ("baseline", "frictionless_silo"):
        res = run_cli("--out", str(tmp_path / name), "--set", periods, spec=REGISTRY / "reduced" / f"{name}.json")
        assert res.returncode == 0, res.stderr
    base = rise_in_diameters(tmp_path / "baseline")
    control = rise_in_diameters(tmp_path / "frictionless_silo")
    assert base[-1] >= 5.0 and base[-1] > base[1]
    assert control[-3:].max() <= 1.0


def test_mixed_precision_deep_bed_agrees_with_float64(tmp_path, cache_dir):
    """numerics.precision = mixed against float64 on the deep case, two periods each from
    their own pour (the packing cache keeps the precision apart): the same bed and flow, and
    the column rising in both. Measured (0.3.1, the law in float32): KE, contacts and tube
    counts 0.8 %, 0.2 % and 2.0 % apart (tolerances below: 15 %, 3 %, 5 %); rise per
    period 19.0, 21.9 d (float64) and 17.9, 15.5 d (mixed), means 20.4 and 16.7 d: two beds
    poured apart differ as much (the baseline's rise moves by 4 to 13 d from period to
    period in its first periods, docs/RESULTS.md)."""
    runs = {}
    for precision in ("float64", "mixed"):
        out = tmp_path / precision
        res = run_cli("--out", str(out), "--set", "vibration.periods=2", "--set", "output.tracer_periods=[0]",
                      "--set", f"numerics.precision={precision}", spec=REGISTRY / "deep" / "baseline.json")
        assert res.returncode == 0, res.stderr
        runs[precision] = an.load_run(out)
    a, b = (runs[p].series for p in ("float64", "mixed"))
    for var, tol in (("kinetic_energy", 0.15), ("contacts", 0.03), ("tube_particles", 0.05)):
        assert float(b[var].mean()) == pytest.approx(float(a[var].mean()), rel=tol), var
    d = runs["float64"].diameter
    rise_a, rise_b = (rise_in_diameters(tmp_path / p) for p in ("float64", "mixed"))
    assert rise_a.min() >= 2.0 and rise_b.min() >= 2.0, (rise_a, rise_b)  # the column rises in both
    assert abs(rise_b.mean() - rise_a.mean()) < 0.25 * rise_a.mean(), (rise_a, rise_b)
    assert abs(float(a.bed_height.mean() - b.bed_height.mean())) < d
