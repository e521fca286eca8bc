"""The analysis's shared arithmetic, each piece once: whole periods of a time array and the
samples of a span of periods, block means, the standard error of a mean, and the straight
line with the standard error of its slope. Every module of analysis/ (and the scripts of
docs/figures/ and validation/ that repeat it) calls these, so that a period, a block or an
error means one thing everywhere.

Times are counted in periods with a tolerance of EPS periods: a sample written at t = kT
carries the rounding of the steps that reached it (k T as a sum of dt's), so t / T may come
out as k - 1e-15, and a bare floor would put the sample that opens period k into period k - 1
and count a run that ended exactly at kT one period short. EPS is far above that rounding and
far below a sample's spacing (T / 50 and finer), so it moves no sample that is not on a
boundary. Where a caller used another tolerance (1e-6 periods), it passes ``eps``.
"""

from typing import NamedTuple

import numpy as np

EPS = 1e-9  # periods: the tolerance of a time on a period's boundary (module docstring)


def period_index(t, period: float, start: float = 0.0, eps: float = EPS) -> np.ndarray:
    """The period each time falls in, floor((t - start) / T + eps): 0 for [start, start + T),
    1 for the next, ... (a time within eps periods below a boundary counts as on it)."""
    return np.floor((np.asarray(t) - start) / period + eps).astype(int)


def whole_periods(t, period: float, start: float = 0.0, eps: float = EPS) -> int:
    """The whole periods [start + kT, start + (k + 1)T) that the times ``t`` (an array, read at
    its last value, or the end time itself) cover from ``start``: floor((t_end - start) / T + eps)."""
    end = float(np.asarray(t).reshape(-1)[-1])
    return int(np.floor((end - start) / period + eps))


def in_periods(t, period: float, first: float, last: float, start: float = 0.0, eps: float = EPS,
               closed: bool = False) -> np.ndarray:
    """Which times lie in periods ``first`` to ``last`` from ``start``: start + first T <= t <
    start + last T, each bound moved down by eps periods (a sample on a boundary opens the
    period after it); ``closed``: the upper bound kept, moved up by eps (t <= start + last T)."""
    t = np.asarray(t)
    low = t >= start + first * period - eps * period
    if closed:
        return low & (t <= start + last * period + eps * period)
    return low & (t < start + last * period - eps * period)


def blocks(values, size: int, partial: bool = False) -> list:
    """Consecutive blocks of ``size`` entries of ``values`` along its first axis (periods 1..size,
    size+1..2 size, ...); an incomplete last block only with ``partial``."""
    x = np.asarray(values)
    count = -(-len(x) // size) if partial else len(x) // size
    return [x[j * size:(j + 1) * size] for j in range(count)]


def block_means(values, size: int, partial: bool = False, skipna: bool = False) -> np.ndarray:
    """The mean of each block of ``blocks`` (along the first axis): the period means' means over
    blocks of ``size`` periods, each block one sample of a slow signal (docs/MODEL.md §10.6).
    ``skipna``: NaNs left out (NaN for a block of NaNs only), else a NaN makes its block's NaN."""
    out = []
    for b in blocks(np.asarray(values, dtype=float), size, partial):
        if skipna:
            ok = ~np.isnan(b)
            with np.errstate(divide="ignore", invalid="ignore"):
                out.append(np.where(ok, b, 0.0).sum(0) / ok.sum(0))
        else:
            out.append(b.mean(0))
    return np.array(out) if out else np.empty((0, *np.shape(values)[1:]))


def standard_error(x, axis=None):
    """The standard error of a mean, s / sqrt(n) with s the standard deviation (ddof 1) of the
    n values; NaN below two values. A NumPy array (or list): over ``axis`` (None: all values),
    a NaN counts as a value (and gives NaN). An xarray DataArray: over the dimension ``axis``
    names, NaNs skipped (n counts the others). It is the ± of every mean over periods,
    realizations or pours in the docs, and the SE of docs/MODEL.md §7's criterion."""
    if hasattr(x, "dims"):  # xarray
        n = x.count(axis)
        return (x.std(axis, ddof=1) / np.sqrt(n)).where(n >= 2)
    x = np.asarray(x, dtype=float)
    n = x.size if axis is None else x.shape[axis]
    if n < 2:
        return np.float64("nan") if axis is None or x.ndim == 1 else np.full(np.delete(x.shape, axis), np.nan)
    return x.std(axis=axis, ddof=1) / np.sqrt(n)


class Line(NamedTuple):
    """A least-squares straight line y = a + b x (``line_fit``)."""

    coef: np.ndarray  # (a, b)
    cov: np.ndarray  # their covariance, 2 x 2
    chi2: float  # the weighted residuals' chi²; NaN unweighted
    ndof: int  # degrees of freedom, n - 2

    @property
    def slope(self) -> float:
        return float(self.coef[1])

    @property
    def slope_se(self) -> float:
        """The slope's standard error, sqrt(cov[1, 1])."""
        return float(np.sqrt(self.cov[1, 1]))


def line_fit(x, y, errors=None, centred: bool = False) -> Line | None:
    """The least-squares line y = a + b x, its covariance, chi² and n - 2 degrees of freedom;
    None with fewer than two points or one x. Weighted by 1 / error² where ``errors`` are all
    finite and positive (cov the fit's for those errors, chi² the weighted residuals'); else
    unweighted, cov scaled by the residual variance (NaN with two points), chi² NaN.

    ``centred`` (unweighted only): b = sum dx (y - mean y) / sum dx², dx = x - mean x, and
    var b = sum residual² / (n - 2) / sum dx², the closed form of docs/MODEL.md §7's slope
    s ± SE_s; else from the normal equations' inverse (the ladder's line in d/tube, docs/MODEL.md
    §10.2's extrapolation). The two agree to rounding; each caller keeps the one it was
    written with, so that the numbers it made are made again to the last digit."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(x) < 2 or np.ptp(x) == 0:
        return None
    ndof = len(x) - 2
    if centred:
        if errors is not None:
            raise ValueError("line_fit: the centred form is unweighted, give no errors")
        mean = float(y.mean())
        dx = x - x.mean()
        sxx = float((dx**2).sum())
        b = float((dx * (y - mean)).sum() / sxx)
        resid = y - (mean + b * dx)
        var = float((resid**2).sum()) / ndof if ndof else float("nan")  # the residual variance
        var_b = var / sxx
        xm = float(x.mean())
        cov = np.array([[var / len(x) + xm**2 * var_b, -xm * var_b], [-xm * var_b, var_b]])
        return Line(np.array([mean - b * xm, b]), cov, float("nan"), ndof)
    e = np.full_like(x, np.nan) if errors is None else np.asarray(errors, dtype=float)
    a = np.c_[np.ones_like(x), x]
    weighted = bool(np.all(np.isfinite(e) & (e > 0)))
    w = 1.0 / e**2 if weighted else np.ones_like(x)
    cov = np.linalg.inv(a.T @ (a * w[:, None]))
    coef = cov @ (a.T @ (w * y))
    resid = y - a @ coef
    chi2 = float(w @ resid**2) if weighted else float("nan")
    if not weighted:  # the residual variance stands for the unknown errors
        cov = cov * float(resid @ resid) / ndof if ndof else np.full_like(cov, np.nan)
    return Line(coef, cov, chi2, ndof)
