"""Two codes' ensembles of one control, period by period: docs/CROSSCHECK.md's two-code tables.

Each ensemble is a list of runs (our run directories or digests, LIGGGHTS or LAMMPS work
directories; `validation/damping/compare.py` reads them alike) started from one bed
(`validation/ensemble_starts.py`). For every whole period the grains in the tube (period
mean, and at t = kT) are given as the ensemble's mean ± its standard deviation across the
starts, the gain over the t = 0 count in %, and the two ensembles' difference in units of
its standard error (Welch: sqrt(s_a²/n_a + s_b²/n_b)); periods that both ensembles ran.
Then every start's verdict by docs/MODEL.md §7's criterion, from its inventory rise (Eq. 29).

    python validation/ensemble_compare.py "ours=DIR,DIR,DIR" "LIGGGHTS=DIR,DIR,DIR" \
        [--figure PNG] [--periods P]
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent / "damping"))
from compare import at_period_starts, period_means, read_series  # noqa: E402


def ensemble(values) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard deviation (ddof 1; 0 for one start) across starts, per column."""
    v = np.asarray(values, dtype=float)
    sd = v.std(axis=0, ddof=1) if len(v) > 1 else np.zeros(v.shape[1])
    return v.mean(axis=0), sd


def separation(a, b) -> np.ndarray:
    """(mean_a - mean_b) / sqrt(s_a²/n_a + s_b²/n_b), per column; where both spreads are 0,
    0 for equal means (t = 0: one bed), else ±inf."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    (ma, sa), (mb, sb) = ensemble(a), ensemble(b)
    se = np.sqrt(sa**2 / len(a) + sb**2 / len(b))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(se > 0, (ma - mb) / se, np.where(ma == mb, 0.0, np.inf * np.sign(ma - mb)))


def counts(dirs, periods: int | None) -> tuple[np.ndarray, np.ndarray]:
    """(period means, counts at t = kT) of the grains in the tube, one row per start, columns
    t = 0 and periods 1..P (P: the fewest whole periods among the starts, or ``periods``)."""
    series = [read_series(Path(d)) for d in dirs]
    means = [period_means(s)["tube_particles"] for s in series]
    at_k = [at_period_starts(s) for s in series]
    n = min(len(m) for m in means) if periods is None else periods + 1
    if any(len(m) < n for m in means):
        raise ValueError(f"a start of {dirs} has fewer than {n - 1} whole periods")
    return np.array([m[:n] for m in means]), np.array([k[:n] for k in at_k])


def markdown(groups: dict, periods: int | None = None) -> str:
    """The table: rows per ensemble (period mean and t = kT) and, for two ensembles, their
    separation in standard errors."""
    data = {label: counts(dirs, periods) for label, dirs in groups.items()}
    n = min(m.shape[1] for m, _ in data.values())
    periods = " | ".join(f"period {p}" for p in range(1, n))
    head = f"| ensemble (starts) | t = 0 | {periods} | gain by period {n - 1} |"
    lines = [head, "|" + "---|" * (n + 2)]
    for label, (pm, kt) in data.items():
        for name, v in (("period mean", pm[:, :n]), ("at t = kT", kt[:, :n])):
            mean, sd = ensemble(v)
            gain = 100 * (v[:, -1] / v[:, 0] - 1)
            g_mean, g_sd = ensemble(gain[:, None])
            cells = [f"{m:.0f} ± {s:.0f}" for m, s in zip(mean, sd)]
            lines.append(f"| {label} ({len(v)}): {name} | " + " | ".join(cells)
                         + f" | {g_mean[0]:+.1f} ± {g_sd[0]:.1f} % |")
    if len(data) == 2:
        (la, (a, _)), (lb, (b, _)) = data.items()
        z = separation(a[:, :n], b[:, :n])
        lines.append(f"| {la} − {lb}, period means [SE] | " + " | ".join(f"{x:+.1f}" for x in z) + " | |")
    return "\n".join(lines)


def inventory_rise_d(s: dict, period_means) -> np.ndarray:
    """The period means of the inventory rise h_inv/d (docs/MODEL.md Eq. 29) from the period
    means of the grains in the tube, [N(0), N_1, N_2, ...]: (N_k - N(0)) (H_c(0) - z_lo(0)) /
    (N(0) d), with z_lo(0) the tube's end at rest (the drive starts there)."""
    n = np.asarray(period_means, dtype=float)
    return (n[1:] - n[0]) * (s["column_height"][0] - s["tube_bottom"]) / (n[0] * s["d"])


def verdicts(groups: dict, periods: int | None = None) -> str:
    """docs/MODEL.md §7's criterion (analysis.verdict.judge) on every start of every ensemble,
    from its inventory rise over the last five whole periods compared."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from analysis.verdict import judge  # noqa: PLC0415

    lines = ["| ensemble | start | window [T] | R ± SE [d] | s ± SE_s [d/T] | verdict |", "|---|---|---|---|---|---|"]
    for label, dirs in groups.items():
        means, _ = counts(dirs, periods)
        for d, m in zip(dirs, means):
            v = judge(inventory_rise_d(read_series(Path(d)), m))
            verdict = v.verdict + (", still climbing" if v.still_climbing else "")
            lines.append(f"| {label} | {Path(d).name} | {v.first}–{v.last} | {v.R:.1f} ± {v.SE:.1f} | "
                         f"{v.s:+.2f} ± {v.SE_s:.2f} | {verdict} |")
    return "\n".join(lines)


def figure(groups: dict, out: Path) -> None:
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, ax = plt.subplots(figsize=(7, 4.2), constrained_layout=True)
    for k, (label, dirs) in enumerate(groups.items()):
        for j, d in enumerate(dirs):
            s = read_series(Path(d))
            ax.plot(s["time"] / s["T"], s["tube_particles"], color=f"C{k}", lw=0.5, alpha=0.5,
                    label=f"{label}, every sample" if j == 0 else None)
        pm, _ = counts(dirs, None)
        mean, sd = ensemble(pm)
        x = np.r_[0.0, np.arange(1, len(mean)) - 0.5]
        ax.errorbar(x, mean, yerr=sd, fmt="o-", color=f"C{k}", ms=4, capsize=3,
                    label=f"{label}: period means, mean ± sd of {len(dirs)} starts")
    ax.set(xlabel="t / T", ylabel="grains in the tube (r < r_in, above its end)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.savefig(out, dpi=130)
    print(f"wrote {out}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("groups", nargs="+", help="LABEL=DIR,DIR,...: one ensemble")
    ap.add_argument("--periods", type=int, default=None, help="periods compared (default: all that every start ran)")
    ap.add_argument("--figure", type=Path, default=None)
    args = ap.parse_args(argv)
    try:
        groups = {}
        for g in args.groups:
            label, _, dirs = g.partition("=")
            if not dirs:
                raise ValueError(f"{g!r}: expected LABEL=DIR,DIR,...")
            groups[label] = dirs.split(",")
        print(markdown(groups, args.periods))
        print()
        print(verdicts(groups, args.periods))
        if args.figure is not None:
            figure(groups, args.figure)
    except (OSError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
