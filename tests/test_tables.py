"""analysis.tables: the per-period and block tables docs/RESULTS.md quotes, on a run."""

import subprocess
import sys

import numpy as np
import pytest

from analysis import load_run
from analysis.tables import block_means, period_table, setup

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


def test_tables_command_prints_the_setup_and_the_blocks(analysis_run):
    res = subprocess.run([sys.executable, "-m", "analysis.tables", str(analysis_run), "--block", "2"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "| silo / tube |" in res.stdout and "bed min [mm]" in res.stdout and "blocks of 2 periods" in res.stdout
