"""analysis.tables: the per-period and block tables docs/RESULTS.md quotes, on a run."""

import subprocess
import sys

import numpy as np
import pytest

from analysis import load_run
from analysis.rise import run_rise_measures
from analysis.tables import block_means, period_table, phase_table, setup

from conftest import ROOT


def test_period_table_is_the_period_of_the_series(analysis_run):
    run = load_run(analysis_run)
    table = period_table(run)
    assert list(table["period"]) == [1]  # 1.2 periods: one whole period
    s, T, d = run.series, run.period, run.diameter
    sel = s.time.values < T * (1 - 1e-9)
    row = table.iloc[0]
    assert row["rise mean [d]"] == pytest.approx(float(np.mean(s.capillary_rise.values[sel])) / d, rel=1e-12)
    assert row["bed min [mm]"] == pytest.approx(float(s.bed_height.values[sel].min()) * 1e3, rel=1e-12)
    assert row["bed min [mm]"] <= row["bed mean [mm]"]
    assert row["rise min [d]"] <= row["rise mean [d]"] <= row["rise max [d]"]
    blocks = block_means(table, 5)
    assert blocks["bed min [mm]"].iloc[0] == row["bed min [mm]"]
    assert setup(run)["silo / tube"] == pytest.approx(run.spec["silo"]["diameter"] / run.spec["tube"]["inner_diameter"])


def test_rise_measures_in_the_tables_are_the_runs(analysis_run):
    """The inventory rise from the run's own counts, H_c above the tube's end at rest, the
    rise at the drive's top (the sine start: T/4, between samples 12 and 13 of 50), and no
    two-period mean in a run of one whole period."""
    run = load_run(analysis_run)
    s, T, d = run.series, run.period, run.diameter
    assert "bed_particles" in s and s.bed_particles.attrs["units"] == "1"
    m = run_rise_measures(run)
    sel = s.time.values < T * (1 - 1e-9)
    n = s.tube_particles.values.astype(float)
    gained = (n[sel] - n[0]).mean() * float(s.column_height[0] - s.tube_z[0]) / n[0]
    row = period_table(run).iloc[0]
    assert row["inventory rise mean [d]"] == pytest.approx(gained / d, rel=1e-12, abs=1e-12)
    assert row["H_c - z_rest mean [d]"] == pytest.approx(
        float(np.mean(s.column_height.values[sel] - run.spec["tube"]["bottom"])) / d, rel=1e-12)
    assert 0 < m.attrs["column_packing_fraction"] < 0.75
    assert np.isnan(row["rise 2T mean [d]"])
    top = np.interp(0.25 * T, s.time.values, s.capillary_rise.values)
    assert row["rise at top [d]"] == pytest.approx(top / d, rel=1e-12)
    phases = phase_table(run)
    assert list(phases["phase"]) == ["lowest", "mid_rising", "top"]
    assert phases.set_index("phase").loc["top", "rise [d]"] == pytest.approx(top / d, rel=1e-12)


def test_tables_command_prints_the_setup_and_the_blocks(analysis_run):
    res = subprocess.run([sys.executable, "-m", "analysis.tables", str(analysis_run), "--block", "2"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "| silo / tube |" in res.stdout and "bed min [mm]" in res.stdout and "blocks of 2 periods" in res.stdout
    assert "at fixed phases of the drive" in res.stdout and "inventory rise, mean [d]" in res.stdout
