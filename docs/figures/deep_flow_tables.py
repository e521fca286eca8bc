"""The flow tables of docs/RESULTS.md ("The flow") from a deep-baseline run directory:
the column's mean v_z per annulus in the tube frame and the wall layer's lag behind the
centre, the lab frame at fixed heights, and the roll around the tube wall's lower edge; means
and standard errors over two-period blocks (the period doubling's own period).

    python docs/figures/deep_flow_tables.py RUN_DIR [--window A B ...] [--block N]

``--window A B`` (repeatable) replaces the windows 2–20, 20–40, 40–70 T of the column
table; ``--block N`` sets the blocks' length in periods (2 by default, the doubling's period;
1 for a periodic stage).
"""

import argparse

import numpy as np

import analysis as an
from analysis.arithmetic import block_means, standard_error
from analysis.flow import frame_fields, load_fields

WINDOWS = ((2, 20), (20, 40), (40, 70))


def blocks(values: np.ndarray, size: int = 2) -> np.ndarray:
    """Means over consecutive whole blocks of ``size`` periods (axis 0)."""
    return block_means(values, size)


def fmt(b: np.ndarray) -> str:
    return ", ".join(f"{m:.1f} ± {e:.1f}" for m, e in zip(b.mean(0), standard_error(b, axis=0)))


def main(run_dir: str, windows=WINDOWS, size: int = 2) -> None:
    run = an.load_run(run_dir)
    T, d = run.period, run.diameter
    r_in, amplitude = run.series.attrs["tube_inner_radius_m"], run.spec["vibration"]["amplitude"]
    fields = load_fields(run)
    for frame, above in (("tube", 0.0), ("lab", run.spec["tube"]["bottom"] + amplitude)):
        f = frame_fields(fields, frame)
        start = f.period_start.values / T
        n = f.particle_samples.where((f.r < r_in) & (f.z > above) & (f.particle_samples > 50))
        vz = ((f.mean_vz * n).sum("z") / n.sum("z")).values[:, :3] * 1e3  # the tube's three annuli [mm/s]
        print(f"{frame} frame, column mean v_z per annulus [mm/s], z > {above * 1e3:.2f} mm:")
        for a, b in windows:
            bl = blocks(vz[(start >= a) & (start < b)], size)
            lag = bl[:, 2] - bl[:, 0]
            print(f"  {a}-{b} T ({len(bl)} blocks of {size} T): {fmt(bl)}; wall layer - centre "
                  f"{lag.mean():.1f} ± {standard_error(lag):.1f}")
    f = frame_fields(fields, "tube")
    start = f.period_start.values / T
    print("tube frame, under the tube's end, 40-70 T, annuli 3.1 to 8.1 mm [mm/s]:")
    for lo, hi in ((-3, 0), (-8, -3), (-15, -8)):
        cells = (f.z > lo * d) & (f.z < hi * d) & (f.particle_samples > 50)
        for comp in ("mean_vr", "mean_vz"):
            flux = (f.packing_fraction * f[comp]).where(cells).mean("z").values[:, 2:7] * 1e3
            print(f"  {-hi}-{-lo} d, phi {comp[5:]}: {fmt(blocks(flux[(start >= 40) & (start < 70)]))}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir")
    ap.add_argument("--window", nargs=2, type=float, action="append", metavar=("A", "B"),
                    help="a window of the column table, in periods (repeatable)")
    ap.add_argument("--block", type=int, default=2, help="periods per block (default 2)")
    args = ap.parse_args()
    main(args.run_dir, [tuple(w) for w in args.window] if args.window else WINDOWS, args.block)
