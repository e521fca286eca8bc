"""``python -m analysis.ensemble LABEL=RUN[,RUN...] ...`` — runs grouped into cases (a baseline,
its controls), each case a set of independent realizations (pours of different seeds, or
the same bed under different codes): per case and per realization, the window means over
periods ``--periods FIRST LAST`` of every rise measure of docs/MODEL.md §10.6 (the period
mean of H_c - H_bed, H_c above the tube's end at rest, the inventory rise of Eq. 29, the
outside bed's loss of Eq. 30, the rise at the drive's three phases of Eq. 31) and the grains
in the tube; then across the realizations of a case their mean, its standard error (the
standard deviation over the realizations / sqrt(n)) and n (a case of one realization says
so: no spread), and each run's cost per period and wall time for its periods as
its run.log records them. ``--figure PATH`` draws the per-period inventory rise and rise of
every case (mean of its realizations, the band its standard error)."""

import argparse
import re
import sys
from datetime import datetime
from pathlib import Path

import numpy as np
import pandas as pd

from .arithmetic import period_index, standard_error
from .load import load_run
from .phases import PHASES
from .rise import period_measures

MEASURES = {"rise [d]": "capillary_rise_mean", "H_c - z_rest [d]": "column_above_rest_mean",
            "inventory rise [d]": "inventory_rise_mean", "bed loss [d]": "bed_loss_mean",
            **{f"rise at {p} [d]": ("capillary_rise_phase", p) for p in PHASES}}

WINDOW_SPREAD = ("inventory rise [d]", "rise [d]", "rise at lowest [d]")  # shown ± their sd over the window

_CHECKPOINT = re.compile(r"^(\S+) checkpoint at sample (\d+) \(period (\d+)\)")
_SESSION = re.compile(r"^\S+ (start|resume|extend): ")


def per_period(run) -> pd.DataFrame:
    """One row per whole period: every entry of MEASURES [d] and the period's mean count of
    grains in the tube."""
    m, d, T = period_measures(run), run.diameter, run.period
    rows = {}
    for label, key in MEASURES.items():
        da = m[key[0]].sel(phase=key[1]) if isinstance(key, tuple) else m[key]
        rows[label] = da.values / d
    t = run.series.time.values
    k = period_index(t, T)
    n = run.series.tube_particles.values.astype(float)
    rows["grains in the tube"] = [n[k == j].mean() for j in range(m.sizes["period_start"])]
    out = pd.DataFrame(rows)
    out.insert(0, "period", np.arange(1, len(out) + 1))
    return out


def period_walls(run_dir: Path, up_to: int | None = None) -> dict[int, float]:
    """Each checkpointed whole period's wall time [s] in run.log: the time since the previous
    period's checkpoint in the same session, NaN for a period with none to measure from (the
    first, and the first after a resume); with ``up_to``, the periods 1..up_to only."""
    walls, last = {}, None
    for line in (Path(run_dir) / "run.log").read_text().splitlines():
        if _SESSION.match(line):
            last = None  # a (re)start: the next gap would hold the time the run stood stopped
            continue
        hit = _CHECKPOINT.match(line)
        if hit:
            k, t = int(hit.group(3)), datetime.fromisoformat(hit.group(1))
            if up_to is not None and k > up_to:
                continue
            gap = (t - last[1]).total_seconds() if last is not None and last[0] == k - 1 else float("nan")
            if np.isfinite(gap) or k not in walls:
                walls[k] = gap
            last = (k, t)
    return walls


def period_gaps(run_dir: Path, up_to: int | None = None) -> tuple[list[float], int]:
    """Wall times [s] between consecutive period checkpoints in run.log (``period_walls``), and
    how many periods have no previous checkpoint to measure from."""
    walls = period_walls(run_dir, up_to)
    gaps = [w for w in walls.values() if np.isfinite(w)]
    return gaps, len(walls) - len(gaps)


def steps_per_period(run) -> float:
    """Time steps in one period of the drive (the period over the run's dt; NaN without dt)."""
    return run.period / run.series.attrs.get("dt_s", float("nan"))


def seconds_per_period(run_dir: Path, gaps: tuple[list[float], int] | None = None) -> float:
    """Median wall time between consecutive checkpoints one period apart within one session of
    run.log [s] (a first period, which includes compiling, and a gap across a resume are not
    measured); NaN if there is no such gap. ``gaps``: ``period_gaps(run_dir)`` if already read."""
    gaps, _ = gaps or period_gaps(run_dir)
    return float(np.median(gaps)) if gaps else float("nan")


def wall_minutes(run_dir: Path, gaps: tuple[list[float], int] | None = None) -> float:
    """The wall time of the run's checkpointed periods [min]: the measured gaps between
    consecutive period checkpoints, and the median gap for each period that has no previous
    checkpoint (the first, whose start mixes in compiling, and the first after a resume, whose
    gap holds the time the run stood stopped); NaN if no gap is measured. ``gaps``: as in
    ``seconds_per_period``."""
    gaps, unmeasured = gaps or period_gaps(run_dir)
    return (sum(gaps) + unmeasured * float(np.median(gaps))) / 60.0 if gaps else float("nan")


def realization_row(run, first: int, last: int) -> dict:
    """Window means over periods first..last (1-based, inclusive) of one run, with the grains
    in the tube at t = 0, its cost per period and how far it got."""
    table = per_period(run)
    window = table[(table.period >= first) & (table.period <= last)]
    row = {"run": run.path.name, "periods done": len(table),
           "grains in the tube at t = 0": int(run.series.tube_particles.values[0])}
    if len(window) < last - first + 1:
        row.update({c: float("nan") for c in window.columns if c != "period"})
        row.update({f"{c} sd": float("nan") for c in WINDOW_SPREAD})
    else:
        row.update(window.drop(columns="period").mean().to_dict())
        row.update({f"{c} sd": float(window[c].std(ddof=1)) if len(window) > 1 else float("nan")
                    for c in WINDOW_SPREAD})
    gaps = period_gaps(run.path)
    sec = seconds_per_period(run.path, gaps)
    steps = steps_per_period(run)
    row.update({"wall per period [s]": sec, "wall [min]": wall_minutes(run.path, gaps), "steps/s": steps / sec,
                "particle-steps/s": steps * run.spec["particles"]["count"] / sec})
    return row


def case_summary(rows: pd.DataFrame) -> dict:
    """Mean and standard error of the mean (NaN for one realization) over the realizations,
    and their count."""
    values = rows.drop(columns=["run", "periods done", *(f"{c} sd" for c in WINDOW_SPREAD)],
                       errors="ignore").apply(pd.to_numeric)
    done = values.dropna(subset=["rise [d]"])
    out = {"realizations": len(done)}
    for c in ["rise [d]", "H_c - z_rest [d]", "inventory rise [d]", "bed loss [d]",
              *(f"rise at {p} [d]" for p in PHASES), "grains in the tube", "grains in the tube at t = 0"]:
        x = (values if c == "grains in the tube at t = 0" else done)[c].to_numpy(float)
        out[c] = (x.mean() if len(x) else float("nan"), standard_error(x))
    return out


def fmt(mean: float, sd: float, digits: int = 1) -> str:
    """'m ± s', or 'm (one realization)' where there is no spread."""
    if not np.isfinite(mean):
        return "–"
    return f"{mean:.{digits}f} ± {sd:.{digits}f}" if np.isfinite(sd) else f"{mean:.{digits}f} (one)"


def load_cases(specs: list[str]) -> dict[str, list]:
    """``LABEL=DIR[,DIR...]`` arguments as {label: [Run, ...]}."""
    cases = {}
    for item in specs:
        label, sep, dirs = item.partition("=")
        if not sep or not dirs:
            raise SystemExit(f"error: case {item!r}: expected LABEL=RUN_DIR[,RUN_DIR...]")
        cases[label] = [load_run(Path(p)) for p in dirs.split(",")]
    return cases


def markdown_tables(cases: dict[str, list], first: int, last: int) -> str:
    """The case table (mean ± sd over realizations) and the per-realization table."""
    per_run, summary = [], {}
    for label, runs in cases.items():
        rows = pd.DataFrame([realization_row(r, first, last) for r in runs])
        summary[label] = case_summary(rows)
        rows.insert(0, "case", label)
        per_run.append(rows)
    cols = ["realizations", "grains in the tube at t = 0", "grains in the tube", "inventory rise [d]",
            "bed loss [d]", "rise [d]", *(f"rise at {p} [d]" for p in PHASES), "H_c - z_rest [d]"]
    lines = [f"Periods {first}–{last}: mean over the realizations ± its standard error ('one': a single "
             "realization, no spread)\n",
             "| case | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    for label, s in summary.items():
        cells = [str(s["realizations"])] + [fmt(*s[c], digits=0 if c.startswith("grains") else 1) for c in cols[1:]]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    runs = pd.concat(per_run, ignore_index=True)
    rcols = ["case", "run", "periods done", "grains in the tube at t = 0", "grains in the tube",
             "inventory rise [d]", "bed loss [d]", "rise [d]", "rise at lowest [d]", "H_c - z_rest [d]",
             "wall per period [s]", "wall [min]", "steps/s", "particle-steps/s"]
    lines += ["", "Each realization (inventory rise, rise and rise at lowest: the window's mean ± the standard "
              "deviation of its period means: the run's own fluctuation, not a spread across realizations)\n",
              "| " + " | ".join(rcols) + " |", "|" + "---|" * len(rcols)]
    for _, row in runs.iterrows():
        cells = []
        for c in rcols:
            v = row[c]
            if isinstance(v, str):
                cells.append(v)
            elif not np.isfinite(v):
                cells.append("–")
            elif c in WINDOW_SPREAD:
                cells.append(fmt(v, row[f"{c} sd"]).replace(" (one)", ""))
            elif c in ("steps/s", "particle-steps/s", "grains in the tube", "grains in the tube at t = 0",
                       "periods done", "wall per period [s]", "wall [min]"):
                cells.append(f"{v:,.0f}")
            else:
                cells.append(f"{v:.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def fig_cases(cases: dict[str, list]):
    """Per period: the inventory rise and H_c - H_bed [d] of each case, the line the mean of
    its realizations, the band its standard error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), sharey=True)
    for k, (label, runs) in enumerate(cases.items()):
        tables = [per_period(r) for r in runs]
        n = min(len(t) for t in tables)
        if n == 0:
            continue
        for ax, col in zip(axes, ("inventory rise [d]", "rise [d]")):
            x = np.stack([t[col].to_numpy()[:n] for t in tables])
            p = np.arange(1, n + 1)
            ax.plot(p, x.mean(0), "o-", ms=3, color=f"C{k}", label=f"{label} ({len(runs)})")
            if len(runs) > 1:
                se = standard_error(x, axis=0)
                ax.fill_between(p, x.mean(0) - se, x.mean(0) + se, color=f"C{k}", alpha=0.25, lw=0)
    axes[0].set_title("inventory rise: grains gained by the tube (Eq. 29)")
    axes[1].set_title("period mean of $H_c - H_{bed}$")
    axes[0].set_ylabel("rise [d]")
    for ax in axes:
        ax.axhline(0, color="0.5", lw=0.8)
        ax.set_xlabel("period")
    axes[0].legend(loc="upper left", fontsize=8, title="case (realizations)")
    fig.tight_layout()
    return fig


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m analysis.ensemble", description=__doc__.split("\n\n")[0])
    p.add_argument("cases", nargs="+", help="LABEL=RUN_DIR[,RUN_DIR...]")
    p.add_argument("--periods", nargs=2, type=int, default=(16, 20), metavar=("FIRST", "LAST"),
                   help="the window of whole periods, 1-based and inclusive (default 16 20)")
    p.add_argument("--figure", type=Path, help="write the per-period figure to this file")
    args = p.parse_args(argv)
    if args.periods[0] < 1 or args.periods[1] < args.periods[0]:
        print(f"error: --periods {args.periods[0]} {args.periods[1]}: need 1 <= FIRST <= LAST", file=sys.stderr)
        return 2
    cases = load_cases(args.cases)
    print(markdown_tables(cases, *args.periods))
    if args.figure:
        fig_cases(cases).savefig(args.figure, dpi=130)
    return 0


if __name__ == "__main__":
    sys.exit(main())
