"""The criterion of docs/MODEL.md §7 on synthetic series of period means, each made so that
one rule decides it."""

import math

import numpy as np
import pytest

from analysis.verdict import RISES_ABOVE_D, WINDOW, judge

NOISE = np.array([0.3, -0.2, 0.1, -0.4, 0.2])  # zero mean, no trend: SE 0.12, SE_s 0.10


def test_the_window_is_the_last_five_whole_periods_and_the_verdict_names_them():
    v = judge(list(range(8)))  # periods 1..8 with means 0..7
    assert (v.first, v.last) == (4, 8)
    assert v.R == pytest.approx(5.0)
    assert v.SE == pytest.approx(np.std([3, 4, 5, 6, 7], ddof=1) / math.sqrt(WINDOW))
    assert v.s == pytest.approx(1.0) and v.SE_s == pytest.approx(0.0, abs=1e-12)
    assert judge(list(range(20))).first == 16


def test_a_control_that_loses_grains_drains():
    v = judge(np.r_[[3.0, 1.0, -2.0], -6.0 + NOISE])
    assert v.verdict == "drains" and v.does_not_rise and not v.still_climbing
    assert v.R + 2 * v.SE < 0


def test_a_gain_below_the_margin_holds_and_so_does_a_loss_within_its_error():
    assert judge(np.r_[[2.0, 2.0], RISES_ABOVE_D - 1.0 + NOISE]).verdict == "holds"
    assert judge(-0.1 + NOISE).verdict == "holds"  # R < 0 but R + 2 SE > 0
    assert judge(-0.1 + NOISE).does_not_rise


def test_a_gain_beyond_the_margin_by_two_errors_rises():
    v = judge(np.r_[[1.0, 4.0, 8.0], 12.0 + NOISE])
    assert v.verdict == "rises" and not v.does_not_rise
    assert not v.still_climbing  # a plateau above the margin


def test_a_gain_within_two_errors_of_the_margin_holds():
    wide = RISES_ABOVE_D + 1.0 + 3 * NOISE  # R = 6 d, SE = 0.39 d: R - 2 SE = 5.22 > 5: rises
    assert judge(wide).verdict == "rises"
    wider = RISES_ABOVE_D + 1.0 + 5 * NOISE  # SE 0.65 d: R - 2 SE = 4.70 < 5: holds
    assert judge(wider).verdict == "holds"


def test_a_steady_climb_is_still_climbing_whatever_its_level():
    climb = np.arange(5, dtype=float) + NOISE
    v = judge(-10.0 + climb)  # climbing back from a loss: drains by R, still climbing by s
    assert v.verdict == "drains" and v.still_climbing
    assert judge(20.0 + climb).still_climbing and judge(20.0 + climb).verdict == "rises"


def test_fewer_than_five_whole_periods_or_a_nan_in_the_window_is_refused():
    with pytest.raises(ValueError, match="at least 5 whole periods"):
        judge([1.0, 2.0, 3.0, 4.0])
    with pytest.raises(ValueError, match="finite"):
        judge([1.0, 2.0, 3.0, float("nan"), 4.0, 5.0])


def test_the_table_leaves_another_codes_digest_to_the_cross_check(tmp_path):
    from analysis.verdict import another_codes_digest, table

    lig = tmp_path / "X1_lig_k0"
    lig.mkdir()
    (lig / "liggghts_timeseries.csv").write_text("time,tube_particles\n0,1\n")
    assert another_codes_digest(lig) and not another_codes_digest(tmp_path)
    assert table([lig]).empty
    with pytest.raises(FileNotFoundError):  # a folder that is neither code's digest is an error
        table([tmp_path])
