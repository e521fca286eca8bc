"""One run on one page (analysis/run_page.py): the per-period rows, their wall times from
run.log, the stages and the figures."""

import numpy as np
import pytest

from analysis import run_page
from analysis.ensemble import period_walls
from analysis.load import load_run


def test_period_walls_measure_within_a_session_only(tmp_path):
    (tmp_path / "run.log").write_text(
        "2026-12-24T10:00:00 start: x on cpu, 4 periods, into RUN\n"
        "2026-12-24T10:01:00 checkpoint at sample 100 (period 1)\n"
        "2026-12-24T10:03:30 checkpoint at sample 200 (period 2)\n"
        "2026-12-24T10:03:40 checkpoint at sample 206 (period 2.06)\n"
        "2026-12-24T11:00:00 resume: x on cpu, 4 periods, into RUN\n"
        "2026-12-24T11:02:00 checkpoint at sample 300 (period 3)\n"
        "2026-12-24T11:04:10 checkpoint at sample 400 (period 4)\n")
    walls = period_walls(tmp_path)
    assert list(walls) == [1, 2, 3, 4] and np.isnan(walls[1]) and np.isnan(walls[3])
    assert walls[2] == 150.0 and walls[4] == 130.0
    assert list(period_walls(tmp_path, up_to=2)) == [1, 2]


def test_the_page_of_a_run(analysis_run, tmp_path):
    run = load_run(analysis_run)
    rows = run_page.period_rows(run)
    assert list(rows.period) == [1]  # 1.2 periods: one whole period
    assert rows["grains in the tube"].iloc[0] > 0 and np.isnan(rows["wall [s]"].iloc[0])  # the first: compiling
    text = run_page.page(run, tmp_path, "tiny")
    assert "### Per period" in text and "### Stages" in text and "- inertial: 0–" in text
    assert "no window to classify" in text  # one period: shorter than the detector's window
    for name in ("tiny_fig2_column_height.png", "tiny_fig6_rise_measures.png"):
        assert (tmp_path / name).stat().st_size > 0 and f"]({name})" in text


def test_the_command_says_what_is_wrong_with_a_missing_run(tmp_path, capsys):
    assert run_page.main([str(tmp_path / "absent")]) == 2
    assert capsys.readouterr().err.startswith("error:")


def test_the_rows_follow_the_per_period_table(analysis_run):
    run = load_run(analysis_run)
    rows = run_page.period_rows(run)
    assert rows["rise, mean [d]"].iloc[0] == pytest.approx(
        run_page.period_table(run)["rise mean [d]"].iloc[0])
