"""``python -m analysis.tables RUN_DIR [RUN_DIR ...]`` — the tables docs/RESULTS.md quotes,
as Markdown: the set-up of each run in the dimensionless numbers that matter (tube/d, A/d,
immersion/A, floor clearance, silo/tube, Γ) with the measured initial bed; the per-period
rise with its spread (standard deviation over the period's samples, and the range) beside
the measures a column in flight cannot fool (docs/MODEL.md §10.6: the inventory rise, the
bed's loss, H_c above the tube's end at rest, the rise at fixed phases of the drive, and
two-period means); the values at each phase of each period; and block means."""

import argparse
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from .arithmetic import block_means as means_of_blocks
from .arithmetic import blocks, in_periods, whole_periods
from .load import load_run
from .phases import PHASES
from .rise import period_measures, run_rise_measures


def setup(run) -> dict:
    """Dimensionless set-up of a run from its spec and its measured initial bed and column."""
    sp, attrs = run.spec, run.series.attrs
    d = sp["particles"]["diameter"]
    vib, tube, silo = sp["vibration"], sp["tube"], sp["silo"]
    amp = vib["amplitude"]
    highest = 2 * amp if vib.get("start") == "rest_lowest" else amp
    bed = float(attrs.get("bed_surface_outside_m", float("nan")))
    omega = 2 * math.pi * vib["frequency"]
    inventory = run_rise_measures(run).attrs
    return {
        "d [mm]": d * 1e3, "particles": sp["particles"]["count"],
        "tube / d": tube["inner_diameter"] / d, "A / d": amp / d,
        "silo / tube": silo["diameter"] / tube["inner_diameter"],
        "Gamma = A w^2 / g": amp * omega**2 / sp["gravity"],
        "bed top at t = 0 [mm]": bed * 1e3,
        "immersion at rest / A": (bed - tube["bottom"]) / amp,
        "immersion at the top of the stroke [d]": (bed - tube["bottom"] - highest) / d,
        "floor clearance at the bottom of the stroke [d]": (tube["bottom"] - amp - silo["bottom"]) / d,
        "bulk packing fraction at t = 0": float(attrs.get("bed_packing_fraction", float("nan"))),
        "layering at t = 0": float(attrs.get("bed_layering", float("nan"))),
        "Q6 at t = 0": float(attrs.get("bed_q6", float("nan"))),
        "particles in the tube at t = 0": inventory["tube_particles_t0"],
        "column packing fraction at t = 0 (Eq. 29)": inventory["column_packing_fraction"],
        "particles in the outside bed at t = 0": inventory["bed_particles_t0"],
    }


def period_table(run) -> pd.DataFrame:
    """Per whole period: mean, standard deviation and range of the capillary rise [d], the
    mean column and bed heights and the bed's lowest [mm], the mean number of particles in
    the tube; the period means of H_c - z_rest, the inventory rise and the bed's loss, the
    rise at the drive's three phases [d], and the two-period means (this period and the
    next) of the rise and the inventory rise [d]."""
    s, T, d = run.series, run.period, run.diameter
    m = period_measures(run)
    t = s.time.values
    rows = []
    for k in range(whole_periods(t, T)):
        sel = in_periods(t, T, k, k + 1)
        rise = s.capillary_rise.values[sel] / d
        at = m.isel(period_start=k)
        rows.append({"period": k + 1, "rise mean [d]": rise.mean(), "rise sd [d]": rise.std(ddof=1),
                     "rise min [d]": rise.min(), "rise max [d]": rise.max(),
                     "H_c mean [mm]": s.column_height.values[sel].mean() * 1e3,
                     "bed mean [mm]": s.bed_height.values[sel].mean() * 1e3,
                     "bed min [mm]": s.bed_height.values[sel].min() * 1e3,
                     "particles in tube": s.tube_particles.values[sel].mean(),
                     "H_c - z_rest mean [d]": float(at.column_above_rest_mean) / d,
                     "inventory rise mean [d]": float(at.inventory_rise_mean) / d,
                     "bed loss mean [d]": float(at.bed_loss_mean) / d,
                     **{f"rise at {p} [d]": float(at.capillary_rise_phase.sel(phase=p)) / d for p in PHASES},
                     "rise 2T mean [d]": float(at.capillary_rise_mean_2T) / d,
                     "inventory rise 2T mean [d]": float(at.inventory_rise_mean_2T) / d})
    return pd.DataFrame(rows)


def phase_table(run) -> pd.DataFrame:
    """Per whole period and phase of the drive (lowest, rising mid-stroke, top): H_c - z_rest
    and the rise [d], the bed's height [mm], the inventory rise [d], and the two-period means
    (this period and the next) of H_c - z_rest, the rise and the inventory rise [d]."""
    m, d = period_measures(run), run.diameter
    rows = []
    for k in range(m.sizes["period_start"]):
        for p in PHASES:
            at = m.isel(period_start=k).sel(phase=p)
            rows.append({"period": k + 1, "phase": p, "H_c - z_rest [d]": float(at.column_above_rest_phase) / d,
                         "bed [mm]": float(at.bed_height_phase) * 1e3, "rise [d]": float(at.capillary_rise_phase) / d,
                         "inventory rise [d]": float(at.inventory_rise_phase) / d,
                         "H_c - z_rest 2T [d]": float(at.column_above_rest_phase_2T) / d,
                         "rise 2T [d]": float(at.capillary_rise_phase_2T) / d,
                         "inventory rise 2T [d]": float(at.inventory_rise_phase_2T) / d})
    return pd.DataFrame(rows)


BLOCK_MEASURES = ("inventory rise mean [d]", "bed loss mean [d]", "H_c - z_rest mean [d]",
                  *(f"rise at {p} [d]" for p in PHASES))


def block_means(table: pd.DataFrame, size: int) -> pd.DataFrame:
    """Means and standard deviations of the period means over blocks of ``size`` periods, the
    bed's mean and lowest height in the block and the mean number of particles in the tube;
    then the mean and standard deviation over the block of each of BLOCK_MEASURES."""
    table = table.sort_values("period")

    def mean(name):  # the last block may be incomplete; NaNs left out, as a table's are
        return means_of_blocks(table[name], size, partial=True, skipna=True)

    def each(name, reduce):
        with warnings.catch_warnings():  # a block of one period has no sd, one of NaNs no min: NaN
            warnings.simplefilter("ignore", RuntimeWarning)
            return [reduce(b) for b in blocks(table[name].to_numpy(float), size, partial=True)]

    periods = blocks(table["period"].to_numpy(), size, partial=True)
    out = pd.DataFrame({"first": [int(p.min()) for p in periods], "last": [int(p.max()) for p in periods],
                        "rise, mean of period means [d]": mean("rise mean [d]"),
                        "sd of period means [d]": each("rise mean [d]", lambda b: np.nanstd(b, ddof=1)),
                        "bed mean [mm]": mean("bed mean [mm]"), "bed min [mm]": each("bed min [mm]", np.nanmin),
                        "particles in tube": mean("particles in tube")})
    for name in BLOCK_MEASURES:
        short = name.replace(" mean [d]", "").replace(" [d]", "")
        out[f"{short}, mean [d]"] = mean(name)
        out[f"{short}, sd [d]"] = each(name, lambda b: np.nanstd(b, ddof=1))
    return out.rename_axis("period")


def markdown(df: pd.DataFrame, digits: int = 3) -> str:
    """A DataFrame as a Markdown table (floats to ``digits`` significant figures)."""
    def cell(v):
        if isinstance(v, (float, np.floating)):
            return "nan" if not np.isfinite(v) else f"{v:.{digits}g}" if abs(v) < 100 else f"{v:.0f}"
        return str(v)
    head = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m analysis.tables", description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--block", type=int, default=5, help="periods per block of the block means")
    args = p.parse_args(argv)
    runs = [load_run(r) for r in args.runs]
    rows = pd.DataFrame({r.name: setup(r) for r in runs})
    print(markdown(rows.rename_axis("quantity").reset_index()))
    for r in runs:
        table = period_table(r)
        print(f"\n### {r.name}: per period ({r.status.get('state')}, {len(table)} whole periods)\n")
        print(markdown(table))
        print(f"\n{r.name}: at fixed phases of the drive\n")
        print(markdown(phase_table(r)))
        print(f"\n{r.name}: blocks of {args.block} periods\n")
        print(markdown(block_means(table, args.block)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
