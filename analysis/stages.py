"""Stage detection: periodic versus period-doubling motion of the column (docs/MODEL.md §7).

In sliding windows of ``window`` periods (an even number, so that f and f/2 are exact
DFT frequencies of the window) the detrended column height has spectral power P(f) and
P(f/2); a window is period-doubling when P(f/2) > ratio · P(f). A stage must last: a
period-doubling window counts only when the disjoint window right after it or right
before it (``window`` periods away) is period-doubling too, so a single tall excursion,
which falls into overlapping windows only, is never a stage. The first
``inertial_periods`` are the inertial stage; stages after the steady-state time are
terminal.
"""

from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr


@dataclass
class Stage:
    name: str   # inertial | periodic rising | period-doubling rising | periodic terminal | period-doubling terminal
    start: float  # s
    end: float  # s

    def as_dict(self) -> dict:
        return asdict(self)


def spectral_power(t: np.ndarray, h: np.ndarray, freq: float) -> float:
    """|Σ (h - linear trend) e^{-2πi f t}|² / n² — power of h at ``freq`` in one window."""
    h = h - np.polyval(np.polyfit(t, h, 1), t)
    return float(np.abs(np.sum(h * np.exp(-2j * np.pi * freq * t))) ** 2 / len(t) ** 2)


def window_kinds(da: xr.DataArray, period: float, window: int = 4, ratio: float = 1.0):
    """(window start, window end, 'periodic' | 'period-doubling', P(f), P(f/2)) per window,
    windows advancing by one period."""
    if window % 2:
        raise ValueError("window must be an even number of periods")
    t, h = da["time"].values, da.values
    f = 1.0 / period
    out = []
    k = 0
    while (k + window) * period <= t[-1] + 1e-9 * period:
        sel = (t >= k * period - 1e-9 * period) & (t < (k + window) * period - 1e-9 * period)
        p1, p2 = spectral_power(t[sel], h[sel], f), spectral_power(t[sel], h[sel], f / 2)
        out.append((k * period, (k + window) * period, "period-doubling" if p2 > ratio * p1 else "periodic", p1, p2))
        k += 1
    return out


def persistent_kinds(wins, window: int) -> list[str]:
    """The kind of each window (from ``window_kinds``, advancing by one period) once a
    stage is asked to last: period-doubling only if the disjoint window ``window`` periods
    later or earlier is period-doubling too."""
    doubling = [w[2] == "period-doubling" for w in wins]
    out = []
    for k, flag in enumerate(doubling):
        after = k + window < len(wins) and doubling[k + window]
        before = k - window >= 0 and doubling[k - window]
        out.append("period-doubling" if flag and (after or before) else "periodic")
    return out


def window_table(da: xr.DataArray, period: float, window: int = 4, ratio: float = 1.0) -> list[dict]:
    """Every window's start and end [s], P(f), P(f/2), their ratio, its own kind and its
    kind once the stage must last (for summary.json)."""
    wins = window_kinds(da, period, window, ratio)
    lasting = persistent_kinds(wins, window)
    return [{"start_s": a, "end_s": b, "power_f": p1, "power_f2": p2,
             "ratio_f2_f": p2 / p1 if p1 > 0 else None, "kind": kind, "lasting_kind": last}
            for (a, b, kind, p1, p2), last in zip(wins, lasting)]


def detect_stages(da: xr.DataArray, period: float, window: int = 4, ratio: float = 1.0,
                  inertial_periods: float = 2.0, steady_time: float | None = None) -> list[Stage]:
    """Labelled time intervals of the column-height signal ``da`` (module docstring).

    Each time after the inertial stage takes the lasting kind of the window centred on it;
    runs of equal kind are merged.
    """
    t_end = float(da["time"].values[-1])
    stages = [Stage("inertial", 0.0, min(inertial_periods * period, t_end))]
    wins = window_kinds(da, period, window, ratio)
    if not wins:
        return stages
    centres = np.array([0.5 * (a + b) for a, b, *_ in wins])
    kinds = persistent_kinds(wins, window)
    t = inertial_periods * period
    while t < t_end - 1e-9 * period:
        kind = kinds[int(np.argmin(np.abs(centres - (t + 0.5 * period))))]
        phase = "terminal" if steady_time is not None and t >= steady_time - 1e-9 * period else "rising"
        name = f"{kind} {phase}"
        end = min(t + period, t_end)
        if stages[-1].name == name:
            stages[-1].end = end
        else:
            stages.append(Stage(name, t, end))
        t += period
    return stages
