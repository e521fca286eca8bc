"""Two runs of the same spec made by two versions of the code, side by side.

    python benchmarks/compare_runs.py RUN_A RUN_B [--diameter D]

For checking that an optimisation which changes the order of floating-point operations
leaves the physics alone: the runs agree bit for bit until round-off differences grow
(granular flow is chaotic), then only statistically. Prints the first sample that differs,
the largest difference of each time series, and the period means of the capillary rise
(in diameters) of both runs; one JSON line at the end.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import xarray as xr

SERIES = ("capillary_rise", "column_height", "bed_height", "kinetic_energy", "contacts")


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("run_a", type=Path)
    p.add_argument("run_b", type=Path)
    p.add_argument("--diameter", type=float, help="particle diameter [m] (default: from the spec)")
    args = p.parse_args(argv)
    a, b = (xr.load_dataset(r / "timeseries.nc") for r in (args.run_a, args.run_b))
    d = args.diameter or json.loads((args.run_a / "spec.json").read_text())["particles"]["diameter"]
    n = min(a.sizes["time"], b.sizes["time"])
    out = {"samples": n}
    for name in SERIES:
        x, y = a[name].values[:n], b[name].values[:n]
        diff = np.abs(x - y)
        differs = np.nonzero(diff > 0)[0]
        out[name] = {"first_differing_sample": int(differs[0]) if differs.size else None,
                     "max_abs_difference": float(np.nanmax(diff)), "mean_a": float(np.nanmean(x)),
                     "mean_b": float(np.nanmean(y))}
        print(f"{name:>16}: first difference at sample {out[name]['first_differing_sample']}, "
              f"max |a - b| {out[name]['max_abs_difference']:.3g} {a[name].attrs.get('units', '')}, "
              f"means {out[name]['mean_a']:.4g} / {out[name]['mean_b']:.4g}", file=sys.stderr)
    period = float(a.attrs["period_s"])
    k = np.floor((a["time"].values[:n] - a["time"].values[0]) / period).astype(int)
    rise_a, rise_b = a["capillary_rise"].values[:n] / d, b["capillary_rise"].values[:n] / d
    periods = [q for q in sorted(set(k.tolist())) if (k == q).sum() > 1]  # whole periods
    out["period_mean_rise_d"] = {"a": [float(np.nanmean(rise_a[k == q])) for q in periods],
                                 "b": [float(np.nanmean(rise_b[k == q])) for q in periods]}
    for q, ra, rb in zip(periods, *out["period_mean_rise_d"].values()):
        print(f"period {q + 1}: mean rise {ra:6.2f} d (a) {rb:6.2f} d (b)", file=sys.stderr)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
