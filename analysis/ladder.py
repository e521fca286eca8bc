"""``python -m analysis.ladder --rung BASELINES [CONTROLS] [--rung ...] [--target 13.3]`` — a
convergence ladder in grain size (issue: toward the paper's own system): rungs of the same
silo, tube and drive with grains of different diameter d, each a baseline and its control
(comma-separated run directories or their digests: independent pours of the rung; a rung
whose control has not run gives its baseline's rows only), against tube/d.

Per rung: tube/d; the baseline's inventory rise (Eq. 29) and period-mean H_c − H_bed in mm
and in d, as means over ten-period blocks (``--block``); its stage sequence (the report's
detector, docs/MODEL.md §10.2) and the start of its first period-doubling stage with the
detector's uncertainty; the control's residual rise over the last ``--last`` periods by three
measures (inventory, period mean, at the drive's lowest point); the wall time per period,
particle-steps/s and the wall time of each run's periods (analysis.ensemble). Several pours
of a rung give the mean and its standard error.

The extrapolation to the paper's tube/d (``--target``, 13.3: an 8 mm tube and 0.6 mm grains)
is a least-squares line in d/tube (the grain size relative to the tube, which vanishes in
the continuum limit), weighted by the rungs' standard errors, with the standard error of the
line's value at the target from its covariance. The rungs' errors for the fit come from one
pour-to-pour variance pooled over the rungs with two pours or more (``pooled_errors``; the
table's ± stays each rung's own), counting each quantity's own pours (a pour without a
doubling stage, or a control short of the window, counts for none). With three rungs or more
the line is tested: its weighted residuals' χ² on n − 2 degrees of freedom against the
pours' variance on ν (an F test, ``line_test``), and the two estimates of that variance,
the pours' and the line's, are pooled for its error. Beside it the line through the finest two
rungs alone, the model's systematic. Without any spread (one pour a rung, or pours that agree)
the line's error comes from its residuals alone (none with two rungs), which the table says.
``--figure`` draws each quantity against tube/d with the line and its band.

``--at-target BASELINES [CONTROLS]``: runs of the system at the target (the paper-size runs),
left out of the fit, each quantity set against the line at their own tube/d, the difference
in units of the two errors combined; with ``--periods`` and ``--block 1`` a run of a few
periods is compared period by period, also as one row per period (``by_period``), a control
with the rungs' controls (AGAINST); drawn as black stars, and with ``--period-figure`` against
the period (``period_figure``, a row of panels per role).
"""

import argparse
import re
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from . import arithmetic, tables
from .arithmetic import EPS
from .ensemble import per_period, period_gaps, seconds_per_period, steps_per_period, wall_minutes
from .load import load_run


def tube_over_d(run) -> float:
    return run.spec["tube"]["inner_diameter"] / run.spec["particles"]["diameter"]


def block_means(table: pd.DataFrame, column: str, block: int) -> dict[str, float]:
    """Means of ``column`` over whole blocks of ``block`` periods ('1–10', '11–20', ...; '1', '2', ... for
    blocks of one period)."""
    means = arithmetic.block_means(table.sort_values("period")[column], block, skipna=True)
    starts = range(1, len(means) * block + 1, block)
    return {f"{start}" if block == 1 else f"{start}–{start + block - 1}": float(m) for start, m in zip(starts, means)}


def doubling_onset(stages: list) -> tuple[float, float]:
    """(start, uncertainty) [s] of the first period-doubling stage; NaNs if there is none."""
    for st in stages:
        if st.name.startswith("period-doubling"):
            return st.start, st.uncertainty
    return float("nan"), float("nan")


def mean_and_error(values) -> tuple[float, float]:
    """Mean and its standard error (NaN for one value)."""
    x = np.asarray([v for v in values if np.isfinite(v)], dtype=float)
    if not len(x):
        return float("nan"), float("nan")
    return float(x.mean()), float(arithmetic.standard_error(x))


def pooled_errors(pours, errors) -> tuple[np.ndarray, int]:
    """Standard errors of the rungs' means from one pour-to-pour variance pooled over every rung
    with two pours or more (each rung's variance n·error², weighted by its n − 1 degrees of
    freedom), and those degrees of freedom: with two or three pours a rung's own spread is
    itself uncertain (two pours that happen to agree would pin the line), and a rung of one pour
    gets an error too. NaNs where no rung has two pours; zeros where every pour agrees."""
    n = np.asarray(pours, dtype=float)
    e = np.asarray(errors, dtype=float)
    spread = (n >= 2) & np.isfinite(e)
    dof = int((n[spread] - 1).sum())
    if not dof:
        return np.full_like(n, np.nan), 0
    variance = float(((n[spread] - 1) * n[spread] * e[spread] ** 2).sum()) / dof
    with np.errstate(divide="ignore", invalid="ignore"):  # a rung of no pours for this quantity: NaN
        return np.where(n > 0, np.sqrt(variance / np.where(n > 0, n, 1)), np.nan), dof


def line_fit(tube_d, values, errors):
    """The least-squares line value = a + b · (d/tube) through the finite rungs: (coef, cov,
    chi², degrees of freedom n − 2). Weighted by 1/error² where every error is finite and
    positive: cov the fit's for those errors, chi² the weighted residuals'. Else unweighted:
    cov scaled by the residual variance (NaN with two rungs), chi² NaN. None with fewer than
    two rungs or one d/tube."""
    x = 1.0 / np.asarray(tube_d, dtype=float)
    y = np.asarray(values, dtype=float)
    e = np.asarray(errors, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    fit = arithmetic.line_fit(x[keep], y[keep], e[keep])
    return None if fit is None else tuple(fit)


def line_test(tube_d, values, errors, spread_dof: int | None = None) -> tuple[float, int, float]:
    """(chi², degrees of freedom n − 2, p) of the weighted line through three rungs or more:
    whether the rungs scatter about a straight line in d/tube as much as their errors allow
    (a small p: the line is not the model). Errors known (``spread_dof`` None): p from the χ²
    distribution. Errors from one variance estimated on ``spread_dof`` degrees of freedom
    (``pooled_errors``): chi²/(n − 2) is then the ratio of two estimates of that variance, p
    from the F distribution on (n − 2, spread_dof). NaNs where there is nothing to test."""
    from scipy import stats

    fit = line_fit(tube_d, values, errors)
    if fit is None or not fit[3] or not np.isfinite(fit[2]):
        return float("nan"), 0 if fit is None else fit[3], float("nan")
    chi2, ndof = fit[2], fit[3]
    p = stats.chi2.sf(chi2, ndof) if spread_dof is None else stats.f.sf(chi2 / ndof, ndof, spread_dof)
    return chi2, ndof, float(p)


def extrapolate(tube_d, values, errors, target: float, spread_dof: int | None = None) -> tuple[float, float]:
    """The line of ``line_fit`` at tube/d = ``target`` and its standard error from the fit's
    covariance. With errors from one variance estimated on ``spread_dof`` degrees of freedom
    the covariance is scaled by (spread_dof + chi²)/(spread_dof + n − 2): the pours' estimate
    of that variance pooled with the line's residuals'. With known errors (None), by
    max(1, chi²/(n − 2)) (the Particle Data Group's scale factor). NaN error with two rungs and
    no errors (the line is exact), NaN value with fewer."""
    fit = line_fit(tube_d, values, errors)
    if fit is None:
        return float("nan"), float("nan")
    coef, cov, chi2, ndof = fit
    scale = 1.0
    if ndof and np.isfinite(chi2):
        scale = (spread_dof + chi2) / (spread_dof + ndof) if spread_dof is not None else max(1.0, chi2 / ndof)
    at = np.array([1.0, 1.0 / target])
    return float(at @ coef), float(np.sqrt(float(at @ cov @ at) * scale))


def run_row(run, block: int, last: int, periods: int | None = None) -> dict:
    """One run's numbers: blocks of the baseline measures, the control measures over the last
    ``last`` whole periods, the stage sequence, the doubling onset and the cost; with
    ``periods``, over its first ``periods`` periods only (pours of different lengths compared
    over the same periods)."""
    from .report import run_stages

    table, d, T = per_period(run), run.diameter, run.period
    if periods is not None:
        table = table[table.period <= periods]
    row = {"run": run.path.name, "tube/d": tube_over_d(run), "d [mm]": d * 1e3, "periods": len(table)}
    for label, column in (("inventory rise", "inventory rise [d]"), ("rise", "rise [d]")):
        for blk, value in block_means(table, column, block).items():
            row[f"{label} {blk} T [d]"] = value
            row[f"{label} {blk} T [mm]"] = value * d * 1e3
    tail = table[table.period > len(table) - last]
    reached = len(tail) == last and (periods is None or len(table) == periods)  # a run still short of the window: none
    for label, column in (("inventory", "inventory rise [d]"), ("period mean", "rise [d]"),
                          ("lowest point", "rise at lowest [d]")):
        row[f"last {last} T, {label} [d]"] = float(tail[column].mean()) if reached else float("nan")
    stages = run_stages(run, d)[2]
    if periods is not None:  # the stages the whole run's detector found, cut at ``periods``
        end = periods * T
        stages = [replace(st, end=min(st.end, end)) for st in stages if st.start < end - EPS * T]
    onset, err = doubling_onset(stages)
    row["doubling from [T]"], row["± [T]"] = onset / T, err / T
    row["stages"] = ", ".join(f"{st.name} {st.start / T:.0f}–{st.end / T:.0f}" for st in stages)
    gaps = period_gaps(run.path, periods)
    sec = seconds_per_period(run.path, gaps)
    steps = steps_per_period(run)
    row["wall per period [s]"] = sec
    row["wall [min]"] = wall_minutes(run.path, gaps)
    row["particle-steps/s"] = steps * run.spec["particles"]["count"] / sec
    return row


def ladder(rungs: list[tuple[list, list]], block: int, last: int, periods: int | None = None) -> pd.DataFrame:
    """Per rung and role (baseline, control): the mean and standard error over its pours of
    every numeric entry of ``run_row``; the stage sequences joined."""
    rows = []
    for baselines, controls in rungs:
        for role, runs in (("baseline", baselines), ("control", controls)):
            if not runs:  # a rung whose control has not run
                continue
            per_run = pd.DataFrame([run_row(r, block, last, periods) for r in runs])
            out = {"role": role, "pours": len(runs), "runs": ", ".join(per_run["run"]),
                   "stages": " | ".join(per_run["stages"])}
            for column in per_run.columns.drop(["run", "stages"]):
                values = per_run[column].astype(float)
                out[column], out[column + " ±"] = mean_and_error(values)
                out[column + " n"] = int(np.isfinite(values).sum())  # the pours that have it
            rows.append(out)
    return pd.DataFrame(rows)


BLOCKS = ["inventory rise {blk} T [d]", "rise {blk} T [d]"]  # the rise, block by block
QUANTITIES = {"baseline": BLOCKS + ["doubling from [T]"],
              "control": ["last {last} T, inventory [d]", "last {last} T, period mean [d]",
                          "last {last} T, lowest point [d]"]}
# set against the line at the target: a control there also block by block (a run of a few periods
# is compared period by period with the rungs' controls before it reaches their last periods)
AGAINST = {"baseline": QUANTITIES["baseline"], "control": QUANTITIES["control"] + BLOCKS}


def quantity_columns(part: pd.DataFrame, role: str, last: int, names: dict = QUANTITIES) -> list[str]:
    """The columns of ``part`` (one role's rows of ``ladder``) that ``names`` (QUANTITIES or
    AGAINST) names for ``role``."""
    columns = []
    for name in names[role]:
        if "{blk}" in name:
            head, tail = name.split("{blk}")
            columns += [c for c in part.columns if c.startswith(head) and c.endswith(tail) and not c.endswith("±")]
        else:
            columns.append(name.format(last=last))
    return [c for c in columns if c in part]


def extrapolations(table: pd.DataFrame, target: float, block: int, last: int) -> pd.DataFrame:
    """Each quantity of QUANTITIES extrapolated to tube/d = target (``extrapolate``)."""
    rows = []
    for role in QUANTITIES:
        part = table[table.role == role]
        for column in quantity_columns(part, role, last):
            errors, dof = pooled_errors(part[column + " n"], part[column + " ±"])
            errors = pd.Series(errors, index=part.index)
            value, err = extrapolate(part["tube/d"], part[column], errors, target, dof)
            chi2, line_dof, p = line_test(part["tube/d"], part[column], errors, dof)
            finest = part[part[column].notna()].nlargest(2, "tube/d").index  # the model's systematic
            two = (extrapolate(part.loc[finest, "tube/d"], part.loc[finest, column], errors[finest], target, dof)
                   if line_dof else (float("nan"), float("nan")))
            rows.append({"role": role, "quantity": column, "rungs": int(part[column].notna().sum()),
                         f"at tube/d = {target:g}": value, "±": err, "dof": dof, "chi2": chi2,
                         "spread": bool(dof and np.nanmax(errors.where(part[column].notna())) > 0),
                         "line dof": line_dof, "p": p, "finest two": two[0], "finest two ±": two[1]})
    return pd.DataFrame(rows)


AGAINST_COLUMNS = ["role", "quantity", "tube/d", "pours", "run", "run ±", "line", "line ±", "difference [σ]"]


def against_the_line(table: pd.DataFrame, at: pd.DataFrame, last: int) -> pd.DataFrame:
    """Runs at the target (``at``: rows of ``ladder``, not in the fit) against the ladder's line
    at their own tube/d: per role and quantity (AGAINST), the runs' mean ± its standard error from the
    pours' variance pooled over the ladder's rungs (``pooled_errors``: a single pour gets one, as
    a rung's does), the line's value ± its error (``extrapolate`` with the pooled errors, as in
    ``extrapolations``), and their difference in units of the two errors combined (NaN where
    either is unknown); a run whose role no rung has (a control, no rung's control) gives none."""
    rows = []
    for _, run in at.iterrows():
        part = table[table.role == run.role]
        if part.empty:
            continue
        for column in quantity_columns(part, run.role, last, AGAINST):
            if column not in run or not np.isfinite(run[column]):
                continue
            n = part[column + " n"]
            errors, dof = pooled_errors(n, part[column + " ±"])
            line, line_err = extrapolate(part["tube/d"], part[column], pd.Series(errors, index=part.index),
                                         run["tube/d"], dof)
            variance = np.nanmax(errors**2 * n) if dof else float("nan")  # the same for every rung
            err = float(np.sqrt(variance / run[column + " n"]))
            sigma = np.hypot(err, line_err)
            rows.append({"role": run.role, "quantity": column, "tube/d": run["tube/d"], "pours": run.pours,
                         "run": run[column], "run ±": err, "line": line, "line ±": line_err,
                         "difference [σ]": (run[column] - line) / sigma if sigma > 0 else float("nan")})
    return pd.DataFrame(rows, columns=AGAINST_COLUMNS)  # none comparable: no rows, the same columns


def cell(value, err) -> str:
    if isinstance(value, str):
        return value
    if not np.isfinite(value):
        return "–"
    return f"{value:.3g} ± {err:.2g}" if np.isfinite(err) and err > 0 else f"{value:.3g}"


def difference_cell(r) -> str:
    """One row of ``against_the_line``: its difference in σ, or in the quantity's units where
    there is no error to compare with."""
    if np.isfinite(r["difference [σ]"]):
        return f"{r['difference [σ]']:+.1f} σ"
    return f"{r['run'] - r['line']:+.3g} (no error to compare with)" if np.isfinite(r["line"]) else "–"


def markdown_against(rows: pd.DataFrame) -> str:
    """``against_the_line``'s table as Markdown."""
    lines = ["| role | quantity | tube/d | pours | the run(s) | the ladder's line there | difference |",
             "|---|---|---|---|---|---|---|"]
    for _, r in rows.iterrows():
        lines.append(f"| {r['role']} | {r['quantity']} | {r['tube/d']:.3g} | {r['pours']} | "
                     f"{cell(r['run'], r['run ±'])} | {cell(r['line'], r['line ±'])} | {difference_cell(r)} |")
    return "\n".join(lines)


PER_PERIOD = re.compile(r"^(inventory rise|rise) (\d+) T \[d\]$")  # a block of one period ('--block 1')
PER_PERIOD_NAMES = {"inventory rise": "inventory rise", "rise": "period-mean rise"}


def one_period(rows: pd.DataFrame) -> pd.DataFrame:
    """``against_the_line``'s rows of one-period blocks, each with its ``measure`` (PER_PERIOD's
    'inventory rise' or 'rise') and ``period``, in the order of the period."""
    hits = rows["quantity"].map(PER_PERIOD.match)
    kept = rows[hits.map(bool).astype(bool)].copy()  # a boolean mask even where there are no rows
    kept["measure"] = [h.group(1) for h in hits if h]
    kept["period"] = [int(h.group(2)) for h in hits if h]
    return kept.sort_values("period", kind="stable")


def by_period(rows: pd.DataFrame) -> pd.DataFrame:
    """``against_the_line``'s rows of one role and one-period blocks as one row per period:
    the inventory rise and the period-mean rise, each with the line and the difference."""
    out = {}
    for _, r in one_period(rows).iterrows():
        name = PER_PERIOD_NAMES[r["measure"]]
        row = out.setdefault(r["period"], {"period": r["period"]})
        row.update({f"{name} [d]": cell(r["run"], r["run ±"]),
                    f"{name}: the line [d]": cell(r["line"], r["line ±"]),
                    f"{name}: difference": difference_cell(r)})
    columns = ["period"] + [f"{name}{part}" for name in PER_PERIOD_NAMES.values()
                            for part in (" [d]", ": the line [d]", ": difference")]
    return pd.DataFrame([out[k] for k in sorted(out)], columns=columns).fillna("–")  # a quantity a period lacks


def markdown(table: pd.DataFrame, extra: pd.DataFrame) -> str:
    numeric = [c for c in table.columns
               if not c.endswith((" ±", " n")) and c not in ("role", "runs", "stages", "pours")]
    lines = ["| role | pours | " + " | ".join(numeric) + " |", "|" + "---|" * (len(numeric) + 2)]
    for _, r in table.iterrows():
        lines.append(f"| {r['role']} | {r['pours']} | " + " | ".join(cell(r[c], r[c + ' ±']) for c in numeric) + " |")
    lines += ["", "Stages (each pour): " + "; ".join(f"tube/d {r['tube/d']:.3g} {r['role']}: {r['stages']}"
                                                   for _, r in table.iterrows()), ""]
    if len(extra):
        target = [c for c in extra.columns if c.startswith("at tube/d")][0]
        lines += [f"| role | quantity | rungs | {target} | the line's test | the finest two rungs' line |",
                  "|---|---|---|---|---|---|"]
        for _, r in extra.iterrows():
            residuals = f" and the line's residuals ({r['line dof']})" if r["line dof"] else ""
            note = (" (fewer than two rungs: no line)" if not np.isfinite(r[target])
                    else f" (the pours' spread pooled over the rungs ({r['dof']} dof){residuals})" if r["spread"]
                    else f" (no pours' spread: the line's residuals, {r['line dof']} dof)" if np.isfinite(r["±"])
                    else " (no pours' spread, or pours that agree, and two rungs: the line is exact, no uncertainty)")
            test = (f"χ² = {r['chi2']:.2g} on {r['line dof']} dof, p = {r['p']:.2g} (F test on ({r['line dof']}, "
                    f"{r['dof']}))" if np.isfinite(r["p"])
                    else "– (no pours' spread to test against)" if r["line dof"]
                    else "– (two rungs)" if np.isfinite(r[target]) else "–")
            lines.append(f"| {r['role']} | {r['quantity']} | {r['rungs']} | {cell(r[target], r['±'])}{note} | {test} | "
                         f"{cell(r['finest two'], r['finest two ±'])} |")
    return "\n".join(lines)


PAPER_DOUBLING_ONSET_T = 9.0  # the paper's periodic stage 2–9 T, then doubling (docs/MODEL.md §7)


def figure(table: pd.DataFrame, target: float, path: Path, block: int, last: int,
           at: pd.DataFrame | None = None, against: pd.DataFrame | None = None) -> None:
    """One panel per baseline block of the inventory rise, one with the control's three
    measures over its last periods, one with the doubling onset (the paper's 9 T drawn): each
    rung's mean ± its standard error (the onset's detector resolution beside it, thin grey),
    and the line in d/tube with its band (the pooled errors, ``extrapolate``); the runs at the
    target (``at``, not in the fit) as black stars, their errors those of ``against``
    (``against_the_line``'s rows for them)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("baseline", [c]) for c in table.columns if c.startswith("inventory rise") and c.endswith("[d]")]
    if (table.role == "control").any():
        panels.append(("control", [f"last {last} T, {m} [d]" for m in ("inventory", "period mean", "lowest point")]))
    if table["doubling from [T]"].notna().any():
        panels.append(("baseline", ["doubling from [T]"]))
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.4), squeeze=False)
    at = table.iloc[:0] if at is None else at
    compared = pd.DataFrame(columns=AGAINST_COLUMNS) if against is None else against
    far = max(table["tube/d"].max(), target, at["tube/d"].max() if len(at) else target)
    grid = np.linspace(min(table["tube/d"].min(), target) * 0.95, far * 1.05, 50)
    for ax, (role, columns) in zip(axes[0], panels):
        part = table[table.role == role]
        there = at[at.role == role]
        for k, column in enumerate(columns):
            if column in there and there[column].notna().any():  # its error as against_the_line gives it
                err = compared[(compared.role == role) & (compared.quantity == column)]["run ±"].fillna(0)
                ax.errorbar(there["tube/d"], there[column], yerr=err.to_numpy()[:1] if len(err) else None, fmt="*",
                            ms=10, color="k", capsize=3, label="at the target (not fitted)" if k == 0 else None)
        for k, column in enumerate(columns):
            shift = 1 + 0.01 * (k - (len(columns) - 1) / 2)  # side by side where a panel has several
            if column == "doubling from [T]":  # the detector's own resolution, a systematic: thin bars
                ax.errorbar(part["tube/d"], part[column], yerr=part["± [T]"].fillna(0), fmt="none", lw=0.8,
                            capsize=6, color="grey", label="the detector's ±")
            line = ax.errorbar(part["tube/d"] * shift, part[column], yerr=part[column + " ±"].fillna(0),
                               fmt="osd"[k], capsize=3,
                               label=column.split(", ")[-1].removesuffix(" [d]") if len(columns) > 1 else None)
            errors, dof = pooled_errors(part[column + " n"], part[column + " ±"])
            values, errs = np.array([extrapolate(part["tube/d"], part[column], errors, g, dof) for g in grid]).T
            ax.plot(grid, values, "-", lw=1, color=line[0].get_color())
            if np.isfinite(errs).any():
                ax.fill_between(grid, values - errs, values + errs, alpha=0.15, color=line[0].get_color())
        if columns == ["doubling from [T]"]:
            ax.axhline(PAPER_DOUBLING_ONSET_T, color="k", lw=0.8, ls=":", label="the paper")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
        ax.axvline(target, color="grey", lw=0.8, ls="--")
        ax.set_xlabel("tube / d")
        ax.set_title(f"{role}: {columns[0] if len(columns) == 1 else f'last {last} T [d]'}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def period_figure(table: pd.DataFrame, against: pd.DataFrame, path: Path) -> None:
    """The runs at the target against the ladder period by period (``--block 1``): per role
    (a row of panels each: the baseline, the control where one is at the target) and measure
    (the inventory rise, the period-mean rise), the line's value at the target with its band
    and the run(s) with their error against the period, each rung's own periods faint beside."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    periods = one_period(against)
    roles = [role for role in QUANTITIES if (periods.role == role).any()]
    fig, axes = plt.subplots(max(len(roles), 1), 2, figsize=(9, 3.6 * max(len(roles), 1)), squeeze=False)
    colours = {td: f"C{i}" for i, td in enumerate(sorted(table["tube/d"].unique()))}  # a rung's, in every row
    panels = [(ax, role, measure) for role, row in zip(roles, axes)
              for ax, measure in zip(row, ("inventory rise", "rise"))]
    for ax, role, measure in panels:
        rows = periods[(periods.role == role) & (periods.measure == measure)]
        if rows.empty:
            continue
        k = rows["period"].to_numpy()
        for _, rung in table[table.role == role].sort_values("tube/d").iterrows():
            columns = [f"{measure} {j} T [d]" for j in k]
            pours = f"{rung['pours']} pour{'s' * (rung['pours'] > 1)}"
            ax.plot(k, [rung.get(c, np.nan) for c in columns], "-o", ms=2, lw=0.8, alpha=0.5,
                    color=colours[rung["tube/d"]], label=f"tube/d {rung['tube/d']:.3g} ({pours})")
        ax.errorbar(k, rows["line"], yerr=rows["line ±"], fmt="-o", ms=3, color="crimson", alpha=0.6,
                    label=f"the line at tube/d {rows['tube/d'].iloc[0]:.3g}")  # bars: seen with one period too
        ax.fill_between(k, rows["line"] - rows["line ±"], rows["line"] + rows["line ±"], color="crimson", alpha=0.2)
        ax.errorbar(k, rows["run"], yerr=rows["run ±"].fillna(0), fmt="*", ms=9, color="k", capsize=3,
                    label="at the target (not fitted)")
        ax.set_xlabel("period")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylabel(f"{'period-mean rise' if measure == 'rise' else measure} [d]")
        ax.set_title(role, fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rung", nargs="+", action="append", required=True, metavar="RUNS",
                    help="BASELINES [CONTROLS]: comma-separated run directories (or digests) of one grain "
                         "size, its baselines and, where they have run, its controls")
    ap.add_argument("--target", type=float, default=13.3, help="tube/d to extrapolate to (the paper's: 13.3)")
    ap.add_argument("--at-target", nargs="+", default=None, metavar="RUNS",
                    help="BASELINES [CONTROLS] of the system at the target (the paper-size runs): not fitted, "
                         "set against the ladder's line at their tube/d")
    ap.add_argument("--block", type=int, default=10, help="periods per block of the baseline's rise")
    ap.add_argument("--last", type=int, default=5, help="the control's last periods")
    ap.add_argument("--periods", type=int, default=None,
                    help="use each run's first PERIODS periods only (blocks, the control's last periods)")
    ap.add_argument("--figure", type=Path, default=None)
    ap.add_argument("--period-figure", type=Path, default=None,
                    help="with --at-target and --block 1: the runs at the target against the line, period by period")
    args = ap.parse_args(argv)
    if any(len(r) > 2 for r in args.rung) or (args.at_target and len(args.at_target) > 2):
        ap.error("--rung and --at-target take BASELINES and at most one CONTROLS (comma-separated run directories)")
    if args.period_figure and not (args.at_target and args.block == 1):
        ap.error("--period-figure draws the runs at the target period by period: it needs --at-target and --block 1")
    def runs(group: str) -> list:
        return [load_run(Path(p)) for p in group.split(",") if p]

    try:
        rungs = [(runs(r[0]), runs(r[1]) if len(r) == 2 else []) for r in args.rung]
        target_runs = [(runs(g[0]), runs(g[1]) if len(g) == 2 else [])] if (g := args.at_target) else []
    except (FileNotFoundError, OSError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    table = ladder(rungs, args.block, args.last, args.periods)
    extra = extrapolations(table, args.target, args.block, args.last)
    print(markdown(table, extra))
    at = ladder(target_runs, args.block, args.last, args.periods) if target_runs else None
    against = None
    if at is not None:
        print("\nAt the target (not fitted):\n\n" + markdown(at, at.iloc[:0]) + "\n")
        against = against_the_line(table, at, args.last)
        print(markdown_against(against))
        for role in at.role:
            periods = by_period(against[against.role == role])
            if len(periods):
                print(f"\nPeriod by period ({role}):\n\n" + tables.markdown(periods))
    if args.figure:
        figure(table, args.target, args.figure, args.block, args.last, at, against)
        print(f"wrote {args.figure}")
    if args.period_figure:
        period_figure(table, against, args.period_figure)
        print(f"wrote {args.period_figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
