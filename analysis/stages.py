"""Stage detection: periodic versus period-doubling motion of the column (docs/MODEL.md §10.2).

In sliding windows of ``window`` periods (an even number, at least 4), the column height at
each phase of the period (one phase per sample) is fitted across the window's periods k by
a constant, a linear trend and an alternation (Eq. 25b):

    H_c(k, phase) = c(phase) + b(phase) (k - k_mid) + a(phase) (-1)^k + residual

A rise linear or quadratic in k (an even window makes (-1)^k orthogonal to 1 and k²) leaves
``a`` alone, and so does a motion of period T. Odd and even periods differ by D = 2 rms(a)
(over the phases), with standard error s_D from the residual. A window is period-doubling
when D > ``tol`` and D > ``z`` s_D (the alternation is larger than the tolerance and is not
noise of the period-to-period kind), else periodic. z = 3 is near the two-sided 95 % point
of Student's t with the residual's 3 degrees of freedom (noise that offsets whole periods,
in the default window of 6 periods). A stage must last: a period-doubling window counts
only when the disjoint window right after it or right before it (``window`` periods away)
is period-doubling too; where the run holds neither (shorter than two windows around it),
persistence cannot be tested and the window's own kind stands (not "periodic" by default).
The first ``inertial_periods`` are the inertial stage; stages after the steady-state time
are terminal. A boundary between kinds is known to ± window/2
periods (a window that holds the switch may take either kind). The spectral powers P(f),
P(f/2) of the window (Eq. 25) are reported beside, not used.
"""

from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr

from .arithmetic import EPS, in_periods
from .phases import phase_grid, whole_periods

ROUND_OFF = 1e-9  # an alternation below this fraction of the window's rms is round-off
Z = 3.0  # standard errors an alternation must exceed (module docstring)


@dataclass
class Stage:
    name: str   # inertial | periodic rising | period-doubling rising | periodic terminal | period-doubling terminal
    start: float  # s
    end: float  # s
    uncertainty: float = 0.0  # s: the start is known to ± this

    def as_dict(self) -> dict:
        return asdict(self)


def spectral_power(t: np.ndarray, h: np.ndarray, freq: float) -> float:
    """|Σ (h - linear trend) e^{-2πi f t}|² / n² — power of h at ``freq`` in one window (Eq. 25)."""
    h = h - np.polyval(np.polyfit(t, h, 1), t)
    return float(np.abs(np.sum(h * np.exp(-2j * np.pi * freq * t))) ** 2 / len(t) ** 2)


def alternation(grid: np.ndarray) -> dict:
    """Eq. 25b on one window, ``grid`` (periods, phases): D, its standard error s_D, the
    rms of the T-periodic part c(phase) about its mean and of the residual [units of grid]."""
    n, m = grid.shape
    k = np.arange(n)
    design = np.column_stack([np.ones(n), k - 0.5 * (n - 1), (-1.0) ** k])
    coef, *_ = np.linalg.lstsq(design, grid, rcond=None)
    resid = grid - design @ coef
    var = float(np.sum(resid**2)) / (m * (n - 3))
    c_aa = float(np.linalg.inv(design.T @ design)[2, 2])
    return {"doubling_m": 2.0 * float(np.sqrt(np.mean(coef[2] ** 2))),
            "doubling_se_m": 2.0 * float(np.sqrt(c_aa * var)),
            "periodic_m": float(np.sqrt(np.mean((coef[0] - coef[0].mean()) ** 2))),
            "residual_m": float(np.sqrt(np.mean(resid**2)))}


def samples_per_period(da: xr.DataArray, period: float) -> int:
    """The series' samples per period (from its median sample spacing)."""
    return int(round(period / float(np.median(np.diff(da["time"].values)))))


def window_kinds(da: xr.DataArray, period: float, window: int = 6, tol: float = 0.0, z: float = Z) -> list[dict]:
    """Every window (start_s, end_s, kind, D and s_D as ``doubling_m``, ``doubling_se_m``,
    ``periodic_m``, ``residual_m``, ``power_f``, ``power_f2``), windows advancing by one
    period; none when the window is shorter than 4 periods."""
    if window % 2:
        raise ValueError("window must be an even number of periods")
    if window < 4:
        return []
    per = samples_per_period(da, period)
    grid = phase_grid(da, period, np.arange(per) / per)
    t, h = da["time"].values, da.values
    out = []
    for k in range(whole_periods(da, period) - window + 1):
        part = grid[k:k + window]
        fit = alternation(part)
        noise_floor = ROUND_OFF * float(np.sqrt(np.mean(part**2)))
        doubling = fit["doubling_m"] > max(tol, z * fit["doubling_se_m"], noise_floor)
        sel = in_periods(t, period, k, k + window)
        out.append({"start_s": k * period, "end_s": (k + window) * period,
                    "kind": "period-doubling" if doubling else "periodic", **fit,
                    "power_f": spectral_power(t[sel], h[sel], 1.0 / period),
                    "power_f2": spectral_power(t[sel], h[sel], 0.5 / period)})
    return out


def persistent_kinds(wins, window: int) -> list[str]:
    """The kind of each window (from ``window_kinds``, advancing by one period) once a
    stage is asked to last: period-doubling only if the disjoint window ``window`` periods
    later or earlier is period-doubling too; a window with neither in the run keeps its own
    kind (its persistence cannot be tested)."""
    doubling = [w["kind"] == "period-doubling" for w in wins]
    out = []
    for k, flag in enumerate(doubling):
        partners = [doubling[j] for j in (k - window, k + window) if 0 <= j < len(wins)]
        lasting = flag and (any(partners) or not partners)
        out.append("period-doubling" if lasting else "periodic")
    return out


def window_table(da: xr.DataArray, period: float, window: int = 6, tol: float = 0.0, z: float = Z) -> list[dict]:
    """Every window of ``window_kinds`` with the ratio P(f/2)/P(f) and its kind once the
    stage must last (for summary.json)."""
    wins = window_kinds(da, period, window, tol, z)
    lasting = persistent_kinds(wins, window)
    return [{**w, "ratio_f2_f": w["power_f2"] / w["power_f"] if w["power_f"] > 0 else None, "lasting_kind": last}
            for w, last in zip(wins, lasting)]


def detect_stages(da: xr.DataArray, period: float, window: int = 6, tol: float = 0.0, z: float = Z,
                  inertial_periods: float = 2.0, steady_time: float | None = None,
                  steady_uncertainty: float = 0.0) -> list[Stage]:
    """Labelled time intervals of the column-height signal ``da`` (module docstring), each
    with the uncertainty of its start: ± window/2 periods where the kind changes,
    ``steady_uncertainty`` where the terminal stage starts, 0 at the inertial stage's end.

    Each time after the inertial stage takes the lasting kind of the window centred on it;
    runs of equal kind are merged.
    """
    t_end = float(da["time"].values[-1])
    stages = [Stage("inertial", 0.0, min(inertial_periods * period, t_end))]
    wins = window_kinds(da, period, window, tol, z)
    if not wins:
        return stages
    centres = np.array([0.5 * (w["start_s"] + w["end_s"]) for w in wins])
    kinds = persistent_kinds(wins, window)
    t = inertial_periods * period
    while t < t_end - EPS * period:
        kind = kinds[int(np.argmin(np.abs(centres - (t + 0.5 * period))))]
        terminal = steady_time is not None and t >= steady_time - EPS * period
        name = f"{kind} {'terminal' if terminal else 'rising'}"
        end = min(t + period, t_end)
        if stages[-1].name == name:
            stages[-1].end = end
        else:
            previous = stages[-1].name.split()[0]
            switch = 0.5 * window * period if len(stages) > 1 and previous != kind else 0.0
            became_terminal = terminal and not stages[-1].name.endswith("terminal")
            stages.append(Stage(name, t, end, max(switch, steady_uncertainty if became_terminal else 0.0)))
        t += period
    return stages
