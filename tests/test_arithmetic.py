"""analysis/arithmetic.py, the analysis's shared arithmetic, on inputs whose answers are known
by hand; and that no copy of it is left in the modules that call it."""

import math
import re

import numpy as np
import pytest
import xarray as xr

from analysis import arithmetic as ar
from analysis import ladder

from conftest import ROOT

T = 0.1  # 0.7 / 0.1 is 6.999999999999999 in floating point: the reason for EPS


def test_a_time_on_a_boundary_within_rounding_opens_the_next_period():
    assert math.floor(0.7 / T) == 6  # the bare floor loses a period
    assert ar.period_index(0.7, T) == 7
    assert list(ar.period_index([0.0, 0.05, 0.1, 0.15, 0.7, 0.75], T)) == [0, 0, 1, 1, 7, 7]
    assert ar.period_index(0.75, T, start=0.05) == 7
    assert ar.period_index(0.7 - 1e-6, T) == 6  # a sample 1e-5 periods before the boundary is not on it


def test_whole_periods_of_a_time_array_or_its_end():
    assert ar.whole_periods(0.7, T) == 7 and ar.whole_periods(np.array([0.0, 0.35, 0.7]), T) == 7
    assert ar.whole_periods(0.69, T) == 6 and ar.whole_periods(0.0, T) == 0
    assert ar.whole_periods(xr.DataArray([0.0, 0.25]).values, T) == 2
    assert ar.whole_periods([0.05, 0.4, 0.75], T, start=0.05) == 7  # from a tracer set's start
    short = 3 * T - 5e-7 * T  # 5e-7 periods short of 3 T
    assert ar.whole_periods(short, T) == 2 and ar.whole_periods(short, T, eps=1e-6) == 3


def test_a_span_of_periods_holds_each_sample_once_and_the_boundary_sample_opens_the_next():
    t = np.arange(151) * (T / 50)  # 50 samples a period, sample 50 on t = T (within rounding)
    first, second = ar.in_periods(t, T, 0, 1), ar.in_periods(t, T, 1, 2)
    assert first.sum() == 50 and not first[50] and second[50] and second.sum() == 50
    assert not (first & second).any()
    k = ar.period_index(t, T)
    for j in range(3):
        assert np.array_equal(ar.in_periods(t, T, j, j + 1), k == j)
    assert ar.in_periods(t, T, 0, 3).sum() == 150  # the last sample, t = 3 T, opens period 4
    assert ar.in_periods(t, T, 0, 1, closed=True).sum() == 51  # the end sample kept
    assert ar.in_periods(t, T, 0, 1, start=T).sum() == 50 and ar.in_periods(t, T, 0, 1, start=T)[50]


def test_blocks_and_their_means():
    periods = np.arange(1.0, 24.0)  # periods 1..23
    assert [len(b) for b in ar.blocks(periods, 10)] == [10, 10]
    assert [len(b) for b in ar.blocks(periods, 10, partial=True)] == [10, 10, 3]
    assert list(ar.block_means(periods, 10)) == [5.5, 15.5]
    assert list(ar.block_means(periods, 10, partial=True)) == [5.5, 15.5, 22.0]
    assert list(ar.block_means(periods, 1)) == list(periods)
    two = np.arange(10.0).reshape(5, 2)  # blocks along the first axis, columns apart
    assert ar.block_means(two, 2).tolist() == [[1.0, 2.0], [5.0, 6.0]]
    assert ar.block_means(two, 6).shape == (0, 2) and ar.block_means(periods, 30).shape == (0,)


def test_block_means_skip_nans_only_when_told():
    x = [1.0, np.nan, 3.0, 4.0, np.nan, np.nan]
    skipped = ar.block_means(x, 2, skipna=True)
    assert skipped[0] == 1.0 and skipped[1] == 3.5 and np.isnan(skipped[2])
    kept = ar.block_means(x, 2)
    assert np.isnan(kept[0]) and kept[1] == 3.5


def test_standard_error_of_a_mean():
    assert ar.standard_error([1.0, 3.0]) == pytest.approx(1.0)  # s = sqrt(2), n = 2
    assert ar.standard_error([1.0, 2.0, 3.0, 4.0, 5.0]) == pytest.approx(math.sqrt(0.5))  # s² = 2.5, n = 5
    assert np.isnan(ar.standard_error([2.0])) and np.isnan(ar.standard_error([]))
    assert np.isnan(ar.standard_error([1.0, np.nan, 3.0]))  # NumPy: a NaN is a value
    assert ar.standard_error(np.array([[1.0, 10.0], [3.0, 14.0]]), axis=0) == pytest.approx([1.0, 2.0])
    assert np.isnan(ar.standard_error(np.ones((1, 3)), axis=0)).all()
    da = xr.DataArray([[1.0, 5.0], [3.0, np.nan], [np.nan, np.nan]], dims=("period", "r"))
    se = ar.standard_error(da.T, "period")  # xarray: NaNs skipped, fewer than two values NaN
    assert se.dims == ("r",) and se[0] == pytest.approx(1.0) and np.isnan(se[1])


def test_a_straight_line_and_its_slope_error_by_hand():
    x, y = np.array([0.0, 1.0, 2.0]), np.array([0.0, 2.0, 1.0])
    for centred in (True, False):  # mean 1, slope 1/2, residuals -1/2, 1, -1/2: variance 1.5 on 1 dof
        line = ar.line_fit(x, y, centred=centred)
        assert line.coef == pytest.approx([0.5, 0.5]) and line.ndof == 1 and np.isnan(line.chi2)
        assert line.slope == pytest.approx(0.5) and line.slope_se == pytest.approx(math.sqrt(0.75))
        assert line.cov == pytest.approx(np.array([[1.25, -0.75], [-0.75, 0.75]]))
    known = ar.line_fit(x, y, np.ones(3))  # errors known: chi² the residuals', cov not scaled by them
    assert known.chi2 == pytest.approx(1.5) and known.cov[1, 1] == pytest.approx(0.5)
    exact = ar.line_fit(np.arange(5.0), 2.0 + 3.0 * np.arange(5.0), centred=True)
    assert exact.slope == pytest.approx(3.0) and exact.slope_se == pytest.approx(0.0, abs=1e-12)
    two = ar.line_fit([1.0, 2.0], [1.0, 3.0])
    assert two.slope == pytest.approx(2.0) and two.ndof == 0 and np.isnan(two.cov).all()
    assert ar.line_fit([1.0], [1.0]) is None and ar.line_fit([2.0, 2.0], [1.0, 3.0]) is None
    with pytest.raises(ValueError, match="unweighted"):
        ar.line_fit(x, y, np.ones(3), centred=True)


def test_the_two_forms_of_the_line_agree_to_rounding():
    rng = np.random.default_rng(3)
    x = np.arange(16.0, 21.0)
    y = 5.0 + rng.normal(size=5)
    a, b = ar.line_fit(x, y, centred=True), ar.line_fit(x, y)
    assert a.coef == pytest.approx(b.coef, rel=1e-9) and a.cov == pytest.approx(b.cov, rel=1e-9)


def test_the_ladder_line_is_the_shared_line_in_d_over_tube():
    tube_d, values, errors = [6.67, 8.0, 9.41, np.nan], [10.0, 8.0, 7.0, 1.0], [0.5, 0.4, 0.6, 0.1]
    coef, cov, chi2, ndof = ladder.line_fit(tube_d, values, errors)
    line = ar.line_fit(1.0 / np.array(tube_d[:3]), values[:3], errors[:3])
    assert np.array_equal(coef, line.coef) and np.array_equal(cov, line.cov) and (chi2, ndof) == (line.chi2, 1)


COPIES = {  # the arithmetic written out again, as it was before analysis/arithmetic.py
    "whole periods": re.compile(r"floor\([^\n]*/ *(T|period)\b[^\n]*[+-] *1e-\d"),
    "a tolerance in periods": re.compile(r"1e-9 \* *(T|period)\b"),
    "a standard error": re.compile(r"std\([^\n]*ddof=1\)[^\n]*/ *(np|math)\.sqrt"),
    "block means by reshape": re.compile(r"reshape\([^\n]*\)\.mean\(1\)"),
}


def test_no_copy_of_the_shared_arithmetic_is_left():
    files = [*ROOT.glob("analysis/*.py"), *ROOT.glob("docs/figures/*.py"), *ROOT.glob("validation/**/*.py")]
    found = [f"{p.relative_to(ROOT)}:{n}: {name}" for p in files if p.name != "arithmetic.py"
             for n, line in enumerate(p.read_text().splitlines(), 1)
             for name, pattern in COPIES.items() if pattern.search(line)]
    assert not found, "\n".join(found)


def test_the_cross_check_counts_the_periods_it_began_in_one_place():
    """validation/lammps/crosscheck.py needs numpy and matplotlib only, so it keeps its own
    ceil(t_max / T - 1e-9), once; it begins the periods a series reaches into."""
    text = (ROOT / "validation/lammps/crosscheck.py").read_text()
    assert len(re.findall(r"math\.ceil\([^\n]*/ *T\b[^\n]*- *1e-9", text)) == 1
    import importlib.util
    spec = importlib.util.spec_from_file_location("crosscheck", ROOT / "validation/lammps/crosscheck.py")
    cc = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cc)
    assert cc.periods_begun([0.0, 0.25], T) == 3 and cc.periods_begun([0.0, 0.3], T) == 3  # 0.3 / 0.1 < 3
    assert cc.periods_begun(np.array([0.0, 0.7, 0.2]), T) == 7 and cc.periods_begun([0.0, 0.3 + 1e-8], T) == 4
