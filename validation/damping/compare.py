"""Grains in the tube, H_c and the outside bed period by period, for runs of our engine (run
directories) and of LAMMPS (validation/lammps/crosscheck.py work directories), side by side:
the table and figure of docs/CROSSCHECK.md, "The frictionless control".

    python validation/damping/compare.py --panel "TITLE;LABEL=DIR;LABEL=DIR" [--panel ...] \
        [--fig PNG] [--table MD]

A DIR holding timeseries.nc is ours (samples every T/100), one holding lammps_timeseries.csv
or liggghts_timeseries.csv is LAMMPS's or LIGGGHTS's (every T/50; validation/lammps,
validation/liggghts). The period means are means over each period's samples; t = 0 is
the first sample; the grains are also counted at t = kT, the drive's phase of t = 0 (the end
of period k); "gained" is the last value over the t = 0 count.
"""

import argparse
import os
import sys
import textwrap
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the working tree's analysis

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

KEYS = ("tube_particles", "column_height", "bed_height")


def read_series(path: Path) -> dict:
    """time, tube_particles, column_height, bed_height (SI), the period T, the grain diameter d
    and the tube's end at rest (tube_bottom) of a run."""
    if (path / "timeseries.nc").is_file():
        import xarray as xr  # noqa: PLC0415
        with xr.open_dataset(path / "timeseries.nc") as ds:
            out = {k: np.asarray(ds[k].values, float) for k in ("time", *KEYS)}
        import json  # noqa: PLC0415
        spec = json.loads((path / "spec.json").read_text())
    elif csvs := [p for p in (path / "lammps_timeseries.csv", path / "liggghts_timeseries.csv") if p.is_file()]:
        data = np.genfromtxt(csvs[0], delimiter=",", names=True)
        out = {k: np.asarray(data[k], float) for k in ("time", *KEYS)}
        import json  # noqa: PLC0415
        spec = json.loads((path / "meta.json").read_text())["spec"]
    else:
        raise FileNotFoundError(f"{path}: no timeseries.nc (ours), lammps_ or liggghts_timeseries.csv")
    out["T"] = 1.0 / spec["vibration"]["frequency"]
    out["d"], out["tube_bottom"] = spec["particles"]["diameter"], spec["tube"]["bottom"]
    if not out["time"].size or out["time"][-1] < out["T"]:
        raise ValueError("not one whole period yet")
    return out


def period_means(s: dict) -> dict:
    """{key: [value at t = 0, mean of period 1, 2, ...]} over whole periods only."""
    from analysis.arithmetic import whole_periods  # noqa: PLC0415  (xarray only where it is needed)

    t, T = s["time"], s["T"]
    n = whole_periods(t, T, eps=1e-6)
    out = {}
    for k in KEYS:
        vals = [float(s[k][0])]
        for p in range(n):
            sel = (t > p * T + 1e-9) & (t <= (p + 1) * T + 1e-9)
            vals.append(float(np.nanmean(s[k][sel])))
        out[k] = vals
    return out


def at_period_starts(s: dict) -> list:
    """Grains in the tube at t = kT, k = 0, 1, ...: the drive's phase of t = 0 (phase-locked)."""
    from analysis.arithmetic import whole_periods  # noqa: PLC0415  (xarray only where it is needed)

    t, T = s["time"], s["T"]
    n = whole_periods(t, T, eps=1e-6)
    return [float(s["tube_particles"][int(np.argmin(np.abs(t - k * T)))]) for k in range(n + 1)]


def table(panels) -> str:
    lines = []
    for title, runs in panels:
        lines += [f"**{title}**", ""]
        n = max(len(period_means(s)["tube_particles"]) for _, s in runs)
        head = "| run | t = 0 | " + " | ".join(f"k = {p}" for p in range(1, n)) + " | gained |"
        lines += [head, "|" + "---|" * (n + 2)]
        for label, s in runs:
            pm = period_means(s)
            g = pm["tube_particles"]
            cells = [f"{g[0]:.0f}"] + [f"{v:.0f}" for v in g[1:]] + [""] * (n - len(g))
            lines.append(f"| {label}: grains, period mean | " + " | ".join(cells)
                         + f" | {100 * (g[-1] / g[0] - 1):+.0f} % |")
            k = at_period_starts(s)
            cells = [f"{v:.0f}" for v in k] + [""] * (n - len(k))
            lines.append(f"| {label}: grains at t = kT | " + " | ".join(cells)
                         + f" | {100 * (k[-1] / k[0] - 1):+.0f} % |")
            for key, name in (("column_height", "H_c"), ("bed_height", "bed")):
                v = pm[key]
                cells = [f"{1e3 * x:.1f}" for x in v] + [""] * (n - len(v))
                lines.append(f"| {label}: {name} [mm] | " + " | ".join(cells) + " | |")
        lines.append("")
    return "\n".join(lines)


def figure(panels, path: Path) -> None:
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    cols = min(2, len(panels))
    rows = -(-len(panels) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6.5 * cols, 4.6 * rows), sharey=True, squeeze=False)
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax, (title, runs) in zip(axes.flat, panels):
        for k, (label, s) in enumerate(runs):
            color = f"C{k}"
            ax.plot(s["time"] / s["T"], s["tube_particles"], color=color, lw=0.7, alpha=0.6)
            g = period_means(s)["tube_particles"]
            ax.plot(np.arange(len(g)) + np.r_[0.0, [-0.5] * (len(g) - 1)], g, "o-", color=color, ms=4,
                    label=label)
        ax.set_title("\n".join(textwrap.wrap(title, 70)), fontsize=9)
        ax.set_xlabel("t / T")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    for ax in axes[:, 0]:
        ax.set_ylabel("grains in the tube (r < r_in, above its end)")
    fig.suptitle("Grains in the tube: lines every sample, dots the period means (at t = 0 the first sample)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    print(f"wrote {path}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--panel", action="append", required=True, help="TITLE;LABEL=DIR;LABEL=DIR...")
    ap.add_argument("--fig", type=Path, default=None)
    ap.add_argument("--table", type=Path, default=None, help="write the table (Markdown) here, else print it")
    args = ap.parse_args(argv)
    panels = []
    for spec in args.panel:
        title, *runs = spec.split(";")
        series = []
        for label, path in (r.split("=", 1) for r in runs):
            try:
                series.append((label, read_series(Path(path))))
            except (OSError, ValueError, KeyError, IndexError) as err:  # not run (yet), or no whole period
                print(f"left out: {label} ({path}: {err})", file=sys.stderr)
        panels.append((title, series))
    text = table(panels)
    if args.table:
        args.table.write_text(text)
        print(f"wrote {args.table}")
    else:
        print(text)
    if args.fig:
        figure(panels, args.fig)


if __name__ == "__main__":
    main()
