"""The verdict on a control (docs/MODEL.md §7, "Does a control rise?"): drains, holds or
rises, and whether it is still climbing, from the period means of its inventory rise
(Eq. 29) over the last five whole periods it ran. The criterion was fixed before the runs it
judges were read, so that a run can fail the paper's "does not rise".

    python -m analysis.verdict results/* [--figure controls.png]

prints the table of every control among the runs given (baselines are left out), with the
system's sizes counted in grains (gap to the silo wall, bed top, immersion of the tube), and
draws the tube's grains against time for each of them.
"""

import argparse
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from taichi_dem.model.geometry import Geometry  # no Taichi
from taichi_dem.model.spec import RunSpec

from .arithmetic import line_fit, standard_error
from .load import load_run
from .rise import period_measures

WINDOW = 5  # the last whole periods the verdict reads
RISES_ABOVE_D = 5.0  # a control rises if its mean gain over the window is above this many d, beyond 2 SE


@dataclass(frozen=True)
class Verdict:
    """The criterion applied to one series of period means of the inventory rise [d]."""

    first: int  # the window's first and last whole period (1-based, as the docs count them)
    last: int
    R: float  # mean inventory rise over the window [d]
    SE: float  # its standard error from the window's period means [d]
    s: float  # slope of the period means over the window [d per period]
    SE_s: float  # its standard error [d per period]
    verdict: str  # "drains", "holds" or "rises"
    still_climbing: bool

    @property
    def does_not_rise(self) -> bool:
        """The paper's "does not rise": drains or holds."""
        return self.verdict != "rises"


def judge(period_means) -> Verdict:
    """Apply the criterion to the period means of periods 1, 2, ... [d]: R ± SE and the
    least-squares slope s ± SE_s over the last WINDOW; drains if R + 2 SE < 0, rises if
    R - 2 SE > RISES_ABOVE_D, holds otherwise; still climbing if s - 2 SE_s > 0."""
    m = np.asarray(period_means, dtype=float)
    if m.ndim != 1 or len(m) < WINDOW or not np.all(np.isfinite(m[-WINDOW:])):
        raise ValueError(f"the verdict needs at least {WINDOW} whole periods with finite means, got {m.tolist()}")
    y = m[-WINDOW:]
    x = np.arange(len(m) - WINDOW + 1, len(m) + 1, dtype=float)
    R, SE = float(y.mean()), float(standard_error(y))
    line = line_fit(x, y, centred=True)
    s, SE_s = line.slope, line.slope_se
    verdict = "drains" if R + 2 * SE < 0 else "rises" if R - 2 * SE > RISES_ABOVE_D else "holds"
    return Verdict(int(x[0]), int(x[-1]), R, SE, s, SE_s, verdict, s - 2 * SE_s > 0)


def inventory_period_means(run) -> np.ndarray:
    """The period means of the inventory rise of a loaded run, whole periods only [d]."""
    return period_measures(run)["inventory_rise_mean"].values / run.diameter


def is_control(spec: dict) -> bool:
    """A control of docs/MODEL.md §5: a frictionless silo or periodic lateral boundaries."""
    controls = spec.get("controls", {})
    return controls.get("frictionless_silo", "none") != "none" or bool(controls.get("periodic_lateral", False))


def system_in_grains(run) -> dict:
    """The sizes a control is compared by: grain size [mm], the gap from the tube's outer
    wall to the silo wall (or the periodic cell's edge) [d], the bed top at t = 0 [mm] and
    the tube's end under it at the top of the stroke [d]."""
    spec = RunSpec.model_validate(run.spec)
    geo, d = Geometry.of(spec), run.diameter
    vib = spec.vibration
    top_of_stroke = spec.tube.bottom + (2 * vib.amplitude if vib.start == "rest_lowest" else vib.amplitude)
    bed_top = float(run.series["bed_height"][0])
    return {"d_mm": d * 1e3, "gap_d": (geo.lateral_reach - geo.tube_r_out) / d,
            "bed_top_mm": bed_top * 1e3, "immersion_d": (bed_top - top_of_stroke) / d}


def control_row(path: Path) -> dict | None:
    """One row of the table for the run at ``path``, or None for a baseline."""
    run = load_run(path)
    if not is_control(run.spec):
        return None
    v = judge(inventory_period_means(run))
    return {"run": path.name, **system_in_grains(run), "seed": run.spec["numerics"]["seed"],
            **asdict(v), "does_not_rise": v.does_not_rise}


def another_codes_digest(path: Path) -> bool:
    """A LIGGGHTS or LAMMPS run's digest (validation/liggghts/control.py digest): compared
    with this code's in docs/CROSSCHECK.md, not a row of this code's table."""
    return not (path / "timeseries.nc").exists() and any(
        (path / f"{code}_timeseries.csv").exists() for code in ("liggghts", "lammps"))


def our_runs(paths) -> list[Path]:
    """This code's runs and digests among ``paths``, in the order of their names."""
    return sorted((p for p in map(Path, paths) if not another_codes_digest(p)), key=lambda p: p.name)


def table(paths) -> pd.DataFrame:
    """The verdict on every control of this code among ``paths``, in the order of their names."""
    rows = [r for r in map(control_row, our_runs(paths)) if r is not None]
    return pd.DataFrame(rows)


def markdown(t: pd.DataFrame) -> str:
    """The table as the docs print it."""
    head = ["run", "d [mm]", "gap [d]", "bed top [mm]", "immersion [d]", "seed", "window [T]",
            "R ± SE [d]", "s ± SE_s [d/T]", "verdict"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in t.to_dict("records"):
        verdict = r["verdict"] + (", still climbing" if r["still_climbing"] else "")
        lines.append(f"| {r['run']} | {r['d_mm']:.2f} | {r['gap_d']:.1f} | {r['bed_top_mm']:.1f} | "
                     f"{r['immersion_d']:.1f} | {r['seed']} | {r['first']}–{r['last']} | "
                     f"{r['R']:.1f} ± {r['SE']:.1f} | {r['s']:+.2f} ± {r['SE_s']:.2f} | {verdict} |")
    return "\n".join(lines)


def figure(paths, out: Path) -> None:
    """The inventory rise [d] of every control among ``paths`` against t/T, one line each
    (the criterion's windows shaded), into ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .rise import run_rise_measures

    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    for path in our_runs(paths):
        run = load_run(path)
        if not is_control(run.spec):
            continue
        rise = run_rise_measures(run)["inventory_rise"] / run.diameter
        v = judge(inventory_period_means(run))
        t = rise["time"].values / run.period
        line, = ax.plot(t, rise.values, lw=0.8, label=f"{path.name} ({run.diameter * 1e3:g} mm): {v.verdict}"
                        + (", still climbing" if v.still_climbing else ""))
        ax.axvspan(v.first - 1, v.last, color=line.get_color(), alpha=0.04, lw=0)
    ax.axhline(0, color="k", lw=0.5)
    ax.axhline(RISES_ABOVE_D, color="k", lw=0.5, ls=":")
    ax.set(xlabel="t / T", ylabel="inventory rise [d]",
           title="every control: grains gained by the tube (Eq. 29), in grain diameters")
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run directories or digests (baselines are left out)")
    ap.add_argument("--figure", type=Path, default=None, help="also draw every control's inventory rise into this file")
    args = ap.parse_args(argv)
    try:
        t = table(args.runs)
    except (FileNotFoundError, OSError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if t.empty:
        print("error: none of the runs given is a control", file=sys.stderr)
        return 2
    print(markdown(t))
    if args.figure is not None:
        figure(args.runs, args.figure)
    return 0


if __name__ == "__main__":
    sys.exit(main())
