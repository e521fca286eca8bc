"""The convergence ladder's analysis (analysis/ladder.py): blocks, the doubling onset, the
extrapolation to the paper's tube/d, and the command on a run."""

import numpy as np
import pandas as pd
import pytest

from analysis import ladder
from analysis.stages import Stage


def test_the_line_in_d_over_tube_recovers_a_known_limit():
    tube_d = np.array([6.67, 8.0, 9.4])
    truth = lambda td: 120.0 - 300.0 / td  # noqa: E731  a rise that grows toward the continuum
    value, err = ladder.extrapolate(tube_d, truth(tube_d), [np.nan] * 3, 13.3)
    assert value == pytest.approx(truth(13.3), rel=1e-12) and err == pytest.approx(0.0, abs=1e-9)


def test_the_weighted_line_and_its_error_are_those_of_a_weighted_least_squares_fit():
    tube_d = np.array([6.67, 8.0, 9.4, 11.0])
    y = np.array([70.0, 80.0, 86.0, 95.0])
    e = np.array([2.0, 3.0, 1.5, 4.0])
    value, err = ladder.extrapolate(tube_d, y, e, 13.3)
    coef, cov = np.polyfit(1.0 / tube_d, y, 1, w=1.0 / e, cov="unscaled")
    at = np.array([1.0 / 13.3, 1.0])
    assert value == pytest.approx(at @ coef, rel=1e-10)
    assert err == pytest.approx(np.sqrt(at @ cov @ at), rel=1e-8)


def test_two_rungs_give_the_exact_line_without_an_error_and_one_gives_nothing():
    value, err = ladder.extrapolate([6.67, 8.0], [70.0, 80.0], [1.0, np.nan], 13.3)
    slope = (80.0 - 70.0) / (1 / 8.0 - 1 / 6.67)
    assert value == pytest.approx(70.0 + slope * (1 / 13.3 - 1 / 6.67)) and np.isnan(err)
    assert all(np.isnan(ladder.extrapolate([6.67], [70.0], [1.0], 13.3)))


def test_blocks_and_the_doubling_onset():
    table = pd.DataFrame({"period": np.arange(1, 24), "x": np.arange(1, 24, dtype=float)})
    assert ladder.block_means(table, "x", 10) == {"1–10": 5.5, "11–20": 15.5}  # 21–23: not a whole block
    stages = [Stage("inertial", 0.0, 0.2), Stage("periodic rising", 0.2, 0.5),
              Stage("period-doubling rising", 0.5, 2.0, 0.3)]
    assert ladder.doubling_onset(stages) == (0.5, 0.3)
    assert all(np.isnan(ladder.doubling_onset(stages[:2])))
    assert ladder.mean_and_error([1.0, 3.0]) == (2.0, 1.0) and np.isnan(ladder.mean_and_error([2.0])[1])


def test_the_command_on_one_rung_says_it_cannot_extrapolate(analysis_run, capsys, tmp_path):
    assert ladder.main(["--rung", str(analysis_run), str(analysis_run), "--block", "1", "--last", "1",
                        "--figure", str(tmp_path / "ladder.png")]) == 0
    out = capsys.readouterr().out
    assert "| baseline | 1 |" in out and "| control | 1 |" in out
    assert "fewer than two rungs" in out and (tmp_path / "ladder.png").stat().st_size > 0


def test_periods_cuts_a_longer_pour_to_the_others_length(analysis_run):
    """--periods compares pours of different lengths over the same periods: a run cut to
    fewer periods than it has gives the blocks and the control's tail of that cut."""
    run = ladder.load_run(analysis_run)
    full = ladder.run_row(run, 1, 1)
    cut = ladder.run_row(run, 1, 1, periods=0)
    assert full["periods"] == 1 and cut["periods"] == 0
    assert np.isfinite(full["last 1 T, inventory [d]"]) and np.isnan(cut["last 1 T, inventory [d]"])
    assert "inventory rise 1 T [d]" in full and "inventory rise 1 T [d]" not in cut


def test_a_rung_without_its_control_gives_its_baseline_only(analysis_run, capsys, tmp_path):
    assert ladder.main(["--rung", str(analysis_run), "--rung", str(analysis_run), str(analysis_run),
                        "--block", "1", "--last", "1", "--figure", str(tmp_path / "ladder.png")]) == 0
    out = capsys.readouterr().out
    assert out.count("| baseline | 1 |") == 2 and out.count("| control | 1 |") == 1
    assert ladder.main(["--rung", str(tmp_path / "absent")]) == 2
    assert "not a run directory" in capsys.readouterr().err


def test_the_pooled_errors_share_one_spread_and_give_a_single_pour_an_error():
    # rung A: two pours 70, 74 (sd 2.83, error 2); rung B: two pours that agree; rung C: one pour
    errors, dof = ladder.pooled_errors([2, 2, 1], [2.0, 0.0, np.nan])
    variance = (1 * 8.0 + 1 * 0.0) / 2  # each rung's n·error² = its sample variance, weighted by n - 1
    assert dof == 2
    assert np.allclose(errors, np.sqrt(variance / np.array([2, 2, 1])))
    assert all(np.isnan(ladder.pooled_errors([1, 1], [np.nan, np.nan])[0]))


def test_rungs_that_scatter_more_than_their_errors_widen_the_line_and_fail_its_test():
    """Three rungs off a straight line by much more than their errors: the line's error is the
    fit's scaled by sqrt(chi²/dof) (numpy's scaled covariance) and the test's p is small; rungs
    on the line within their errors keep the unscaled error and a large p."""
    tube_d = np.array([6.67, 8.0, 9.41])
    at = np.array([1.0 / 13.3, 1.0])
    off = np.array([72.0, 93.5, 96.0])
    e = np.array([1.0, 1.0, 1.0])
    value, err = ladder.extrapolate(tube_d, off, e, 13.3)
    coef, cov = np.polyfit(1.0 / tube_d, off, 1, w=1.0 / e, cov=True)
    assert value == pytest.approx(at @ coef) and err == pytest.approx(np.sqrt(at @ cov @ at), rel=1e-8)
    chi2, dof, p = ladder.line_test(tube_d, off, e)
    assert dof == 1 and chi2 > 30 and p < 1e-6
    on = 120.0 - 300.0 / tube_d + np.array([0.3, -0.5, 0.2])
    value, err = ladder.extrapolate(tube_d, on, e * 2, 13.3)
    coef, cov = np.polyfit(1.0 / tube_d, on, 1, w=1.0 / (e * 2), cov="unscaled")
    assert err == pytest.approx(np.sqrt(at @ cov @ at), rel=1e-8) and ladder.line_test(tube_d, on, e * 2)[2] > 0.5
    assert all(np.isnan(ladder.line_test(tube_d[:2], on[:2], e[:2])[::2]))


def test_a_four_rung_line_scales_by_chi2_per_degree_of_freedom():
    """Known errors, four rungs (two degrees of freedom): the scale factor is chi²/2, not chi²."""
    tube_d = np.array([6.67, 8.0, 9.41, 11.0])
    y = np.array([72.0, 93.5, 96.0, 112.0])
    e = np.ones(4)
    chi2, dof, p = ladder.line_test(tube_d, y, e)
    coef, cov = np.polyfit(1.0 / tube_d, y, 1, w=1.0 / e, cov="unscaled")
    at = np.array([1.0 / 13.3, 1.0])
    assert dof == 2 and chi2 / 2 > 1 and p == pytest.approx(np.exp(-chi2 / 2))  # the chi² law on 2 dof
    assert ladder.extrapolate(tube_d, y, e, 13.3)[1] == pytest.approx(np.sqrt(at @ cov @ at * chi2 / 2), rel=1e-8)


def test_errors_from_the_pours_spread_pool_it_with_the_lines_residuals_and_test_by_f():
    """Errors from one variance estimated on nu degrees of freedom: chi²/(n − 2) is an F ratio
    on (n − 2, nu), and the line's variance pools the two estimates, (nu + chi²)/(nu + n − 2)."""
    from scipy import stats

    tube_d = np.array([6.67, 8.0, 9.41])
    y = np.array([72.0, 93.5, 96.0])
    e = np.array([1.3, 1.3, 1.8])
    chi2, dof, p = ladder.line_test(tube_d, y, e, spread_dof=2)
    assert dof == 1 and p == pytest.approx(stats.f.sf(chi2, 1, 2)) and p > ladder.line_test(tube_d, y, e)[2]
    coef, cov = np.polyfit(1.0 / tube_d, y, 1, w=1.0 / e, cov="unscaled")
    at = np.array([1.0 / 13.3, 1.0])
    err = ladder.extrapolate(tube_d, y, e, 13.3, spread_dof=2)[1]
    assert err == pytest.approx(np.sqrt(at @ cov @ at * (2 + chi2) / 3), rel=1e-8)
    # a line the rungs sit on: the pooled estimate shrinks below the pours' own
    on = 120.0 - 300.0 / tube_d
    assert ladder.extrapolate(tube_d, on, e, 13.3, spread_dof=2)[1] == pytest.approx(np.sqrt(at @ cov @ at * 2 / 3))


def test_the_extrapolation_table_gives_the_line_test_and_the_finest_two_rungs_line():
    rise = "inventory rise 11–20 T [d]"
    table = pd.DataFrame({"role": "baseline", "tube/d": [6.67, 8.0, 9.41], "tube/d ±": np.nan, "tube/d n": 2,
                          "pours": [2, 2, 1], "doubling from [T]": [np.nan] * 3, "doubling from [T] ±": [np.nan] * 3,
                          "doubling from [T] n": 0, rise: [72.0, 93.5, 96.0], rise + " ±": [1.8, 0.4, np.nan],
                          rise + " n": [2, 2, 1]}, index=[5, 3, 9])  # labels, not positions, tie the rows
    row = ladder.extrapolations(table, 13.3, 10, 5).set_index("quantity").loc[rise]
    errors, nu = ladder.pooled_errors([2, 2, 1], [1.8, 0.4, np.nan])
    assert row["rungs"] == 3 and row["line dof"] == 1 and row["dof"] == nu == 2
    assert row["p"] == pytest.approx(ladder.line_test(table["tube/d"], table[rise], errors, 2)[2])
    assert (row["finest two"], row["finest two ±"]) == pytest.approx(
        ladder.extrapolate([8.0, 9.41], [93.5, 96.0], errors[1:], 13.3, 2))
    assert "F test on (1, 2)" in ladder.markdown(table.assign(runs="", stages=""),
                                                 ladder.extrapolations(table, 13.3, 10, 5))


def test_a_pour_without_the_quantity_does_not_count_for_it(analysis_run):
    """The pours of a quantity are those that have it: a control short of the window (NaN)
    is not a pour of its window's mean, though it is a pour of the rung."""
    run = ladder.load_run(analysis_run)
    table = ladder.ladder([([run, run], [])], 1, 1, periods=1)
    assert table.loc[0, "last 1 T, inventory [d] n"] == 2
    table = ladder.ladder([([run, run], [])], 1, 1, periods=2)
    assert table.loc[0, "pours"] == 2 and table.loc[0, "last 1 T, inventory [d] n"] == 0


def test_a_run_short_of_the_requested_periods_gives_no_control_window(analysis_run):
    """A control still running (fewer periods than --periods) must not pass its own last
    periods off as the ladder's window."""
    run = ladder.load_run(analysis_run)
    row = ladder.run_row(run, 1, 1, periods=2)
    assert row["periods"] == 1 and np.isnan(row["last 1 T, inventory [d]"])
    assert np.isfinite(ladder.run_row(run, 1, 1, periods=1)["last 1 T, inventory [d]"])


def test_a_rung_with_no_pours_of_a_quantity_gets_no_error():
    """A rung none of whose pours has the quantity (no doubling stage yet): NaN, no warning."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        errors, dof = ladder.pooled_errors([2, 2, 0], [1.0, 2.0, np.nan])
    assert dof == 2 and np.allclose(errors[:2], np.sqrt(5.0 / 2)) and np.isnan(errors[2])


def test_a_run_at_the_target_is_set_against_the_line_with_the_pooled_spread():
    """--at-target: a run left out of the fit is compared with the ladder's line at its own
    tube/d; a single pour gets its error from the rungs' pooled pour-to-pour variance."""
    truth = lambda td: 120.0 - 300.0 / td  # noqa: E731
    tube_d = np.array([6.67, 8.0, 9.4])
    col = "inventory rise 1 T [d]"
    table = pd.DataFrame({"role": "baseline", "pours": 2, "tube/d": tube_d, col: truth(tube_d),
                          col + " ±": 1.0, col + " n": 2})
    at = pd.DataFrame({"role": ["baseline"], "pours": [1], "tube/d": [40 / 3], col: [truth(40 / 3) + 3.0],
                       col + " ±": [np.nan], col + " n": [1]})
    row = ladder.against_the_line(table, at, 5).iloc[0]
    line, line_err = ladder.extrapolate(tube_d, truth(tube_d), [1.0] * 3, 40 / 3, 3)
    assert row["quantity"] == col and row["line"] == pytest.approx(truth(40 / 3)) and row["line ±"] == line_err
    assert row["run ±"] == pytest.approx(np.sqrt(2.0))  # variance n·error² = 2, over its one pour
    assert row["difference [σ]"] == pytest.approx(3.0 / np.hypot(np.sqrt(2.0), line_err))
    assert "+" in ladder.markdown_against(ladder.against_the_line(table, at, 5)).splitlines()[-1]


def test_the_command_prints_and_draws_the_runs_at_the_target(analysis_run, capsys, tmp_path):
    assert ladder.main(["--rung", str(analysis_run), "--at-target", str(analysis_run), "--block", "1",
                        "--figure", str(tmp_path / "ladder.png"),
                        "--period-figure", str(tmp_path / "periods.png")]) == 0
    out = capsys.readouterr().out
    assert "At the target (not fitted)" in out and "| baseline | inventory rise 1 T [d] |" in out
    assert "Period by period (baseline):" in out and "\n| 1 | " in out.split("Period by period")[1]
    assert (tmp_path / "ladder.png").stat().st_size > 0 and (tmp_path / "periods.png").stat().st_size > 0


def test_a_control_at_the_target_is_set_against_the_rungs_controls_not_their_baselines():
    """AGAINST: a control's one-period block is set against the line through the rungs'
    controls; a control at the target with no rung's control gives no rows."""
    tube_d = np.array([6.67, 8.0, 9.4])
    col = "inventory rise 1 T [d]"
    rungs = pd.DataFrame({"role": ["baseline"] * 3 + ["control"] * 3, "pours": 2, "tube/d": np.tile(tube_d, 2),
                          col: np.r_[30.0 - 100 / tube_d, -5.0 - 20 / tube_d], col + " ±": 0.5, col + " n": 2})
    at = pd.DataFrame({"role": ["baseline", "control"], "pours": 1, "tube/d": 13.3, col: [25.0, -6.0],
                       col + " ±": np.nan, col + " n": 1})
    rows = ladder.against_the_line(rungs, at, 5).set_index("role")
    controls = rungs[rungs.role == "control"]
    line, line_err = ladder.extrapolate(controls["tube/d"], controls[col], [0.5] * 3, 13.3, 3)
    assert rows.loc["control", "quantity"] == col and rows.loc["control", "line"] == pytest.approx(line)
    assert rows.loc["control", "line"] == pytest.approx(-5.0 - 20 / 13.3)  # the controls' own line
    assert rows.loc["baseline", "line"] == pytest.approx(30.0 - 100 / 13.3)
    assert ladder.against_the_line(rungs[rungs.role == "baseline"], at, 5).role.tolist() == ["baseline"]


def test_a_control_at_the_target_is_set_against_the_rungs_controls_period_by_period(analysis_run, capsys, tmp_path):
    """--at-target BASELINES CONTROLS: the control's one-period blocks against the line of the
    rungs' controls (AGAINST), a table of its own and a second row of panels."""
    run = str(analysis_run)
    assert ladder.main(["--rung", run, run, "--at-target", run, run, "--block", "1", "--last", "1",
                        "--period-figure", str(tmp_path / "periods.png")]) == 0
    out = capsys.readouterr().out
    assert "| control | inventory rise 1 T [d] |" in out and "| control | last 1 T, inventory [d] |" in out
    control = out.split("Period by period (control):")[1]
    assert "Period by period (baseline):" in out.split("Period by period (control):")[0] and "\n| 1 | " in control
    single = tmp_path / "single.png"
    assert ladder.main(["--rung", run, run, "--at-target", run, "--block", "1", "--period-figure", str(single)]) == 0
    from matplotlib.image import imread
    assert imread(tmp_path / "periods.png").shape[0] > 1.8 * imread(single).shape[0]  # two rows of panels, one


def test_the_period_figure_needs_runs_at_the_target_in_one_period_blocks(analysis_run, capsys, tmp_path):
    for extra in ([], ["--at-target", str(analysis_run)]):  # no runs at the target; blocks of ten
        with pytest.raises(SystemExit) as stop:
            ladder.main(["--rung", str(analysis_run), *extra, "--period-figure", str(tmp_path / "p.png")])
        assert stop.value.code == 2 and "--period-figure" in capsys.readouterr().err
    assert not (tmp_path / "p.png").exists()


def test_one_period_blocks_at_the_target_become_one_row_per_period():
    """by_period: the run's one-period blocks, its inventory and period-mean rise each with the
    line and the difference, one row per period in order; longer blocks are left out."""
    rows = pd.DataFrame({"role": "baseline", "quantity": ["rise 2 T [d]", "inventory rise 2 T [d]",
                                                          "inventory rise 1 T [d]", "inventory rise 1–10 T [d]"],
                         "run": [40.0, 9.0, 5.0, 7.0], "run ±": [2.0, 0.5, 0.5, 0.5],
                         "line": [44.0, 11.0, 4.0, 7.0], "line ±": [3.0, 0.5, 0.5, 0.5],
                         "difference [σ]": [-1.1, -2.8, 1.4, 0.0]})
    table = ladder.by_period(rows)
    assert list(table.period) == [1, 2]
    assert table.loc[1, "inventory rise [d]"] == "9 ± 0.5" and table.loc[1, "period-mean rise: difference"] == "-1.1 σ"
    assert table.loc[0, "inventory rise: the line [d]"] == "4 ± 0.5" and table.loc[0, "period-mean rise [d]"] == "–"
    assert ladder.tables.markdown(table).splitlines()[2].startswith("| 1 | 5 ± 0.5 | 4 ± 0.5 | +1.4 σ |")
    swapped = ladder.by_period(rows.iloc[[0, 2]].assign(**{"difference [σ]": np.nan, "run ±": np.nan}))
    assert list(swapped.columns) == list(table.columns)  # the same columns whichever measure comes first
    assert swapped.loc[1, "period-mean rise: difference"] == "-4 (no error to compare with)"


def test_nothing_comparable_at_the_target_gives_an_empty_comparison():
    """A run at the target with none of the ladder's quantities (shorter than its blocks): no
    rows, the same columns, and no one-period table."""
    table = pd.DataFrame({"role": ["baseline"], "pours": [2], "tube/d": [6.67], "inventory rise 1–10 T [d]": [5.0],
                          "inventory rise 1–10 T [d] ±": [1.0], "inventory rise 1–10 T [d] n": [2]})
    at = pd.DataFrame({"role": ["baseline"], "pours": [1], "tube/d": [13.3]})
    against = ladder.against_the_line(table, at, 5)
    assert list(against.columns) == ladder.AGAINST_COLUMNS and against.empty
    assert ladder.by_period(against[against.role == "baseline"]).empty
