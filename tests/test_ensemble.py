"""analysis.ensemble: cases of realizations, their window means and spread, and the cost per period."""

import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from analysis import load_run
from analysis.ensemble import (
    case_summary,
    fmt,
    per_period,
    period_gaps,
    realization_row,
    seconds_per_period,
    wall_minutes,
)
from analysis.tables import period_table

from conftest import ROOT


def test_window_means_are_the_period_table_and_identical_realizations_have_no_spread(analysis_run, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(analysis_run, copy)
    runs = [load_run(analysis_run), load_run(copy)]
    table = period_table(runs[0]).iloc[0]
    row = realization_row(runs[0], 1, 1)
    assert row["rise [d]"] == pytest.approx(table["rise mean [d]"], rel=1e-12)
    assert row["inventory rise [d]"] == pytest.approx(table["inventory rise mean [d]"], rel=1e-12, abs=1e-12)
    assert row["rise at top [d]"] == pytest.approx(table["rise at top [d]"], rel=1e-12)
    assert row["grains in the tube"] == pytest.approx(table["particles in tube"], rel=1e-12)
    assert np.isnan(row["rise [d] sd"])  # one period: no fluctuation over the window to give
    summary = case_summary(pd.DataFrame([realization_row(r, 1, 1) for r in runs]))
    assert summary["realizations"] == 2
    assert summary["rise [d]"] == pytest.approx((row["rise [d]"], 0.0), abs=1e-12)
    assert np.isnan(case_summary(pd.DataFrame([row]))["rise [d]"][1])  # one realization: no spread


def test_a_window_past_the_run_is_empty_not_a_shorter_mean(analysis_run):
    run = load_run(analysis_run)
    assert len(per_period(run)) == 1
    row = realization_row(run, 1, 2)
    assert np.isnan(row["rise [d]"]) and row["periods done"] == 1
    assert case_summary(pd.DataFrame([row]))["realizations"] == 0


def test_seconds_per_period_is_the_median_gap_between_period_checkpoints(tmp_path):
    (tmp_path / "run.log").write_text(
        "2026-01-01T00:00:00 start: x\n"
        "2026-01-01T00:05:00 checkpoint at sample 100 (period 1)\n"   # compiling and pouring: ignored
        "2026-01-01T00:07:00 checkpoint at sample 200 (period 2)\n"
        "2026-01-01T01:00:00 start: resumed\n"
        "2026-01-01T01:02:10 checkpoint at sample 300 (period 3)\n"   # after a resume: not a gap
        "2026-01-01T01:04:20 checkpoint at sample 400 (period 4)\n")
    assert seconds_per_period(tmp_path) == 125.0  # median of 120 and 130 s
    # measured gaps 120 + 130 s; periods 1 and 3 have no previous checkpoint: 125 s (median) each
    assert wall_minutes(tmp_path) == pytest.approx((120 + 130 + 2 * 125) / 60)
    # the first three periods only (a longer run compared over the others' length): one gap, 120 s
    assert period_gaps(tmp_path, up_to=3) == ([120.0], 2)
    assert wall_minutes(tmp_path, period_gaps(tmp_path, up_to=3)) == pytest.approx(3 * 120 / 60)
    assert fmt(1.25, float("nan")) == "1.2 (one)" and fmt(3.0, 0.5) == "3.0 ± 0.5"


def test_ensemble_command(analysis_run, tmp_path):
    fig = tmp_path / "cases.png"
    res = subprocess.run([sys.executable, "-m", "analysis.ensemble", f"tiny={analysis_run},{analysis_run}",
                          "--periods", "1", "1", "--figure", str(fig)], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    assert "| tiny | 2 |" in res.stdout and fig.stat().st_size > 0
    bad = subprocess.run([sys.executable, "-m", "analysis.ensemble", "tiny", "--periods", "3", "1"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "FIRST <= LAST" in bad.stderr and "Traceback" not in bad.stderr
    bad = subprocess.run([sys.executable, "-m", "analysis.ensemble", "tiny"], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    assert bad.returncode != 0 and "LABEL=RUN_DIR" in bad.stderr and "Traceback" not in bad.stderr


def test_spread_is_the_standard_error_across_realizations():
    cols = ["rise [d]", "H_c - z_rest [d]", "inventory rise [d]", "bed loss [d]", "rise at lowest [d]",
            "rise at mid_rising [d]", "rise at top [d]", "grains in the tube", "grains in the tube at t = 0"]
    rows = pd.DataFrame([{"run": "a", "periods done": 20, **dict.fromkeys(cols, 10.0)},
                         {"run": "b", "periods done": 20, **dict.fromkeys(cols, 14.0)},
                         {"run": "c", "periods done": 20, **dict.fromkeys(cols, 18.0)}])
    mean, se = case_summary(rows)["inventory rise [d]"]
    assert mean == pytest.approx(14.0) and se == pytest.approx(4.0 / np.sqrt(3))  # sd 4 over 3 realizations


def test_a_realization_carries_the_standard_deviation_of_its_window(monkeypatch, tmp_path):
    """Each realization's window mean comes with the sd of its period means (its own
    fluctuation), and the case table still takes its ± across realizations."""
    from types import SimpleNamespace

    import xarray as xr

    import analysis.ensemble as ens

    values = np.array([-10.0, -12.0, -19.0, -18.0, -20.0, -19.5])
    table = pd.DataFrame({"period": np.arange(1, 7), **{c: values for c in ens.MEASURES},
                          "grains in the tube": np.full(6, 200.0)})
    monkeypatch.setattr(ens, "per_period", lambda run: table)
    (tmp_path / "run.log").write_text("2026-01-01T00:00:00 start: x\n")
    series = xr.Dataset({"tube_particles": ("time", [845, 200])}, attrs={"dt_s": 1e-5})
    run = SimpleNamespace(path=tmp_path, series=series, period=0.1, spec={"particles": {"count": 100}})
    row = ens.realization_row(run, 3, 6)
    assert row["inventory rise [d]"] == pytest.approx(values[2:].mean())
    assert row["inventory rise [d] sd"] == pytest.approx(values[2:].std(ddof=1))
    summary = ens.case_summary(pd.DataFrame([row]))
    assert summary["realizations"] == 1 and np.isnan(summary["inventory rise [d]"][1])
