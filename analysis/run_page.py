"""``python -m analysis.run_page RUN_DIR [--figures DIR --prefix NAME]`` — one run on one
Markdown page, for a run of a few periods that has no ensemble yet (the paper-size run): its
set-up in the dimensionless numbers (analysis.tables), one row per whole period (grains in the
tube, H_c and the outside bed, the rise's period mean and spread, the inventory rise of Eq. 29,
the rise at the drive's lowest point, the period's wall time from run.log and its
particle-steps/s), the stage detector's output (docs/MODEL.md §10.2: the stages with the
uncertainty of their starts, and each window's odd–even difference D against its tolerance
and noise) and the run's cost. With ``--figures``, the column-height figure (the stages
shaded) and the rise-measures figure are written there as PREFIX_fig2_column_height.png and
PREFIX_fig6_rise_measures.png and linked. A digest (analysis.digest) serves as its run."""

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from taichi_dem.apps.cli import EXIT_BAD_INPUT, make_parser

from .ensemble import period_walls, seconds_per_period, steps_per_period
from .figures import fig_column_height, fig_rise_measures
from .load import load_run
from .report import summarize
from .tables import markdown, period_table, setup

PERIOD_COLUMNS = {"period": "period", "particles in tube": "grains in the tube", "H_c mean [mm]": "H_c [mm]",
                  "bed mean [mm]": "outside bed [mm]", "rise mean [d]": "rise, mean [d]",
                  "rise sd [d]": "rise, sd [d]", "inventory rise mean [d]": "inventory rise [d]",
                  "rise at lowest [d]": "rise at lowest [d]"}


def period_rows(run) -> pd.DataFrame:
    """PERIOD_COLUMNS of analysis.tables' per-period table, each period's wall time [s] (NaN
    where run.log has no previous checkpoint to measure from) and its particle-steps/s."""
    table = period_table(run)[list(PERIOD_COLUMNS)].rename(columns=PERIOD_COLUMNS)
    walls = period_walls(run.path)
    table["wall [s]"] = [walls.get(int(k), float("nan")) for k in table.period]
    table["M particle-steps/s"] = steps_per_period(run) * run.spec["particles"]["count"] / table["wall [s]"] / 1e6
    return table


def stage_lines(summary: dict, period: float) -> list[str]:
    """The detector's stages and windows as Markdown."""
    rule = summary["stage_rule"]
    lines = [f"Stages (window {rule['window_periods']} periods, odd–even tolerance "
             f"{rule['doubling_tolerance_m'] * 1e3:.3g} mm, z = {rule['z']:g}; a start is known to "
             f"± {rule['boundary_uncertainty_s'] / period:g} T):", ""]
    lines += [f"- {st['name']}: {st['start'] / period:.0f}–{st['end'] / period:.0f} T"
              + (f" (start ± {st['uncertainty'] / period:.2g} T)" if st["uncertainty"] else "")
              for st in summary["stages"]]
    windows = pd.DataFrame(summary["stage_windows"])
    if len(windows):
        table = pd.DataFrame({
            "window [T]": [f"{a / period:.0f}–{b / period:.0f}" for a, b in zip(windows.start_s, windows.end_s)],
            "kind": windows.kind, "D [mm]": windows.doubling_m * 1e3, "s_D [mm]": windows.doubling_se_m * 1e3,
            "periodic part [mm]": windows.periodic_m * 1e3, "residual [mm]": windows.residual_m * 1e3,
            "P(f/2) / P(f)": windows.ratio_f2_f, "lasting kind": windows.lasting_kind})
        lines += ["", "Each window of the detector (D: the odd–even difference of Eq. 25b, s_D its standard "
                  "error; the kind is period-doubling where D exceeds both the tolerance and z s_D):", "",
                  markdown(table)]
    else:
        lines += ["", f"(fewer than {rule['window_periods']} whole periods: no window to classify)"]
    return lines


def page(run, figures: Path | None = None, prefix: str = "") -> str:
    """The run's page as Markdown; with ``figures``, its two figures written there."""
    summary, stages, _, measures = summarize(run)
    T = run.period
    rows = period_rows(run)
    sec = seconds_per_period(run.path)
    measured = int(rows["wall [s]"].notna().sum())
    numbers = setup(run)
    n = run.spec["particles"]["count"]
    title = run.spec.get("name", run.name)
    lines = [f"## {title}: {summary['periods']:.2f} periods ({summary['status']})", "",
             markdown(pd.DataFrame({"quantity": list(numbers), run.name: list(numbers.values())})), "",
             "### Per period", "", markdown(rows), "",
             f"Cost: {sec:.0f} s per period (the median of the {measured} measured period{'s' * (measured > 1)}), "
             f"{steps_per_period(run) * n / sec:.3g} particle-steps/s ({steps_per_period(run):.0f} steps a period, "
             f"{n:,} particles)." if np.isfinite(sec) else "Cost: no period's wall time measured in run.log.", "",
             "### Stages", "", *stage_lines(summary, T)]
    if figures is not None:
        figures.mkdir(parents=True, exist_ok=True)
        drawn = [("fig2_column_height", fig_column_height(run, stages))]
        if measures is not None:
            drawn.append(("fig6_rise_measures", fig_rise_measures(run, measures, stages)))
        lines += ["", "### Figures", ""]
        for name, fig in drawn:
            path = figures / f"{prefix}_{name}.png"
            fig.savefig(path)
            lines.append(f"![{name}]({path.name})")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = make_parser("analysis.run_page", "run page", __doc__.split("\n\n")[0].split("— ")[1],
                    examples=[("results/paper_size_s0 --figures docs/figures --prefix paper_size",
                               "the paper-size run's page on stdout, its figures in docs/figures")],
                    exit_codes=[(0, "written"), (2, "bad input: not a run directory")])
    p.add_argument("run", type=Path, help="a run directory or its digest")
    p.add_argument("--figures", type=Path, default=None, help="write the figures into this folder")
    p.add_argument("--prefix", default="run", help="the figures' file-name prefix")
    args = p.parse_args(argv)
    try:
        run = load_run(args.run)
    except (FileNotFoundError, OSError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(page(run, args.figures, args.prefix), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
