"""``python -m analysis.report RUN_DIR [RUN_DIR ...] [--out DIR]`` — every figure as PNG
and a ``summary.json`` per run (steady rise and inventory rise from two-period means, stage
intervals with the uncertainty of their boundaries, the rise measures of docs/MODEL.md §10.6
per period, tracer accelerations and phase lags, profile extremes), plus a comparison
figure when several runs are given.
Default output: ``RUN_DIR/report`` (one run) or ``report/`` (several). A sweep directory
(with ``sweep.json``) gives the final rise against each sweep axis instead."""

import json
import math
import sys
from pathlib import Path

import xarray as xr

from taichi_dem.apps.cli import make_parser

from .arithmetic import whole_periods
from .figures import fig_column_height, fig_comparison, fig_profiles, fig_rise_measures, fig_snapshot, fig_tracers
from .flow import convection_figures
from .heights import steady_state
from .load import load_run, load_runs, run_labels
from .phases import drive_phases
from .profiles import stage_profile_errors, stage_profiles
from .rise import period_measures, run_rise_measures
from .stages import Z, detect_stages, window_table
from .tracers import acceleration_phases, oscillation_amplitude, phase_lag, tracer_kinematics

TRACER_WINDOW = (5.0, 15.0)  # periods: the paper's window of Fig. 3 (with the tracer set chosen by its start)


def _num(x):
    x = float(x)
    return None if math.isnan(x) else x


def _steady(st) -> dict | None:
    """summary.json's entry of a steady_state result."""
    if st is None:
        return None
    return {"value_m": st["value"], "time_s": st["time"], "time_uncertainty_s": st["uncertainty"],
            "reached": st["reached"], "tolerance_m": st["tolerance"], "drift_m": _num(st["drift"]),
            "averaged_over": "two-period means, windows advancing by one period",
            "tail_periods": st["tail_periods"]}


def rise_summary(run, measures) -> dict:
    """summary.json's rise measures (docs/MODEL.md §10.6): the t = 0 counts and packing,
    the drive's phases, and per period the period means, the values at the phases and the
    two-period means [m]."""
    periods = []
    for k in range(measures.sizes["period_start"]):
        at = measures.isel(period_start=k)
        row = {"period": k + 1}
        for name in measures.data_vars:
            v = at[name]
            row[name + "_m"] = ({str(p): _num(v.sel(phase=p)) for p in v.phase.values} if "phase" in v.dims
                                else _num(v))
        periods.append(row)
    return {**{k: _num(v) for k, v in measures.attrs.items()},
            "phases": drive_phases(run.spec["vibration"]), "per_period": periods}


def run_stages(run, tol: float) -> tuple:
    """The steady state of the capillary rise (None before 4 periods), the detector's window
    [periods] and the stages of the column height, with ``tol`` [m] as in ``summarize``."""
    T, s = run.period, run.series
    whole = whole_periods(s.time.values, T)
    steady = steady_state(s.capillary_rise, T, tol) if whole >= 4 else None
    window = 6 if whole >= 8 else 4
    reached = steady is not None and steady["reached"]
    stages = detect_stages(s.column_height, T, window=window, tol=tol,
                           steady_time=steady["time"] if reached else None,
                           steady_uncertainty=steady["uncertainty"] if reached else 0.0)
    return steady, window, stages


def summarize(run, tol=None) -> tuple:
    """Summary dict, stages, profiles and rise measures of one run; ``tol`` [m] (default
    one diameter) is the steady state's tolerance and the odd-even difference that counts
    as period doubling."""
    T, d = run.period, run.diameter
    tol = d if tol is None else tol
    s = run.series
    whole = whole_periods(s.time.values, T)
    measures = period_measures(run) if whole >= 1 else None
    steady, window, stages = run_stages(run, tol)
    steady_inventory = steady_state(run_rise_measures(run).inventory_rise, T, tol) if whole >= 4 else None
    tracers = [] if run.tracers is None else [tracer_summary(run, k, whole) for k in run.tracers.tracer.values]
    summary = {
        "run": run.name, "status": run.status.get("state"), "periods": float(s.time[-1]) / T,
        "period_s": T, "diameter_m": d,
        "capillary_rise_final_m": _num(s.capillary_rise[-1]),
        "capillary_rise_max_m": _num(s.capillary_rise.max()),
        "capillary_rise_last_period_mean_m": _num(s.capillary_rise.where(s.time >= s.time[-1] - T).mean()),
        "capillary_rise_last_two_periods_mean_m": _num(s.capillary_rise.where(s.time >= s.time[-1] - 2 * T).mean())
        if whole >= 2 else None,
        "steady_state": _steady(steady), "steady_state_inventory_rise": _steady(steady_inventory),
        "rise_measures": None if measures is None else rise_summary(run, measures),
        "regime": run.series.attrs.get("regime"),
        "stage_rule": {"window_periods": window, "doubling_tolerance_m": tol, "z": Z,
                       "boundary_uncertainty_s": 0.5 * window * T},
        "stages": [st.as_dict() for st in stages],
        "stage_windows": window_table(s.column_height, T, window, tol) if whole >= window else [],
        "tracers": tracers,
    }
    if run.profiles.sizes["period"]:
        pooled = stages if whole > 2 else [type(stages[0])("all", 0.0, float(s.time[-1]))]
        profs = stage_profiles(run.profiles, pooled)
        errors = stage_profile_errors(run.profiles, pooled)
        summary["profiles"] = {str(n): {"r2": [float(v) for v in profs.r2.values],
                                        "mean_vz_m_s": [_num(v) for v in profs.sel(stage=n).values],
                                        "standard_error_m_s": [_num(v) for v in errors.sel(stage=n).values]}
                               for n in profs.stage.values}
    else:
        profs = errors = None
    return summary, stages, (profs, errors), measures


def tracer_summary(run, k, whole: int) -> dict:
    """Accelerations, oscillation amplitude and phase lag of tracer ``k``, from the start of
    its set (or, for the first set, from 2 T on for the amplitude) to the end."""
    T = run.period
    chosen = float(run.tracers.tracer_period.sel(tracer=k)) * T if "tracer_period" in run.tracers else 0.0
    tr = run.tracers.sel(tracer=[k]).sel(time=slice(chosen, None))
    out = {"tracer": int(k), "set_period": chosen / T, "z0_m": float(tr.tracer_z0.values[0]),
           "mean_down_acceleration_g": None, "mean_up_acceleration_g": None,
           "oscillation_amplitude_m": None, "phase_lag_periods": None}
    if tr.sizes["time"] < 3:  # a set the run has not reached (stopped before its period): nothing to measure
        return out
    kin = tracer_kinematics(tr)
    acc = acceleration_phases(kin.acceleration)
    span = whole_periods(tr.time.values, T, start=chosen)
    start = chosen + (min(2.0, span - 1) * T if chosen == 0.0 else 0.0)
    out["mean_down_acceleration_g"] = _num(acc.down.values[0])
    out["mean_up_acceleration_g"] = _num(acc.up.values[0])
    if span >= 1 and whole >= 1:
        out["oscillation_amplitude_m"] = _num(oscillation_amplitude(kin.displacement, T, start=start).values[0])
        tube = run.series.tube_z.sel(time=tr.time)
        out["phase_lag_periods"] = _num(phase_lag(tr.z, tube, T).values[0])
    return out


def report_run(run_dir: Path, out: Path) -> dict:
    run = load_run(run_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary, stages, (profs, errors), measures = summarize(run)
    written = []
    window = TRACER_WINDOW if summary["periods"] >= TRACER_WINDOW[1] else None
    figures, left_out = [], []  # a digest (analysis.digest) has no snapshots or tracers
    for name, data, source, draw in (
            ("fig1_snapshot", run.snapshots, "snapshots.nc", lambda: fig_snapshot(run)),
            ("fig2_column_height", run.series, "timeseries.nc", lambda: fig_column_height(run, stages)),
            ("fig3_tracers", run.tracers, "tracers.nc", lambda: fig_tracers(run, window))):
        if data is None:
            left_out.append(f"{name} (no {source}: a digest)")
        else:
            figures.append((name, draw()))
    if profs is not None:
        figures.append(("fig4_profiles", fig_profiles(profs, run, errors)))
    figures += convection_figures(run, stages)
    if measures is not None:
        figures.append(("fig6_rise_measures", fig_rise_measures(run, measures, stages)))
    for name, fig in figures:
        path = out / f"{name}.png"
        fig.savefig(path)
        written.append(path.name)
        fig.clf()
    summary["figures"] = written
    if left_out:
        summary["figures_left_out"] = left_out
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def report_sweep(sweep_dir: Path, out: Path) -> int:
    """Final rise against each axis of a sweep: one PNG per axis and sweep_summary.json."""
    import matplotlib.pyplot as plt

    from .sweep import final_rise, load_sweep

    ds = load_sweep(sweep_dir)
    first = json.loads((sweep_dir / "sweep.json").read_text())["runs"][0]["run_id"]
    period = load_run(sweep_dir / first).period
    rise = final_rise(ds, period).compute()
    axes = json.loads(ds.attrs["axes"])
    out.mkdir(parents=True, exist_ok=True)
    for axis in axes:
        fig, ax = plt.subplots(figsize=(6, 4))
        others = [a for a in axes if a != axis]
        series = rise.stack(other=others) if others else rise.expand_dims(other=[""])
        for k in range(series.sizes["other"]):
            line = series.isel(other=k)
            label = ", ".join(f"{a}={line[a].item()}" for a in others) if others else None
            ax.plot(line[axis], line * 1e3, "o-", label=label)
        ax.set_xlabel(f"{axis} (spec units: SI)")
        ax.set_ylabel("capillary rise, last period [mm]")
        ax.set_title(f"sweep {ds.attrs['sweep']}")
        if others:
            ax.legend(loc="best")
        fig.tight_layout()
        fig.savefig(out / f"sweep_{axis}.png")
        plt.close(fig)
    summary = {"sweep": ds.attrs["sweep"], "axes": axes,
               "final_rise_m": rise.to_dataframe(name="rise").reset_index().to_dict(orient="records")}
    (out / "sweep_summary.json").write_text(json.dumps(summary, indent=2, default=float))
    print(f"{sweep_dir}: wrote {out}")
    return 0


def main(argv=None) -> int:
    import matplotlib

    matplotlib.use("Agg")  # files only: no window, whatever the machine's default backend
    p = make_parser(
        "analysis.report", "report",
        "Every figure as PNG (fig1_snapshot, fig2_column_height, fig3_tracers, fig4_profiles,\n"
        "fig5_convection_*, fig6_rise_measures) and a summary.json per run (steady rise and\n"
        "inventory rise, stage intervals with their uncertainty, the rise measures per period,\n"
        "tracer accelerations, amplitudes and phase lags, profile extremes), plus\n"
        "comparison_rise.png when several runs are given. A sweep directory (with sweep.json)\n"
        "gives the final rise against each sweep axis instead (sweep_<axis>.png,\n"
        "sweep_summary.json).",
        examples=[("runs/quick_baseline", "figures and summary.json into runs/quick_baseline/report"),
                  ("runs/quick_baseline runs/quick_frictionless_silo --out report",
                   "both runs, each in report/<label>, and comparison_rise.png"),
                  ("runs/sweeps/tube_diameter_quick", "the final rise against each axis of a sweep")],
        exit_codes=[(0, "the report was written"), (2, "bad input: a directory that holds no run")])
    p.add_argument("runs", nargs="+", type=Path, help="run directories (or one sweep directory)")
    p.add_argument("--out", type=Path,
                   help="output directory (default RUN_DIR/report for one run, report/ for several)")
    args = p.parse_args(argv)
    if len(args.runs) == 1 and (args.runs[0] / "sweep.json").exists():
        return report_sweep(args.runs[0], args.out or args.runs[0] / "report")
    for r in args.runs:
        if not (r / "timeseries.nc").exists():
            print(f"error: {r}: not a run directory (no timeseries.nc)", file=sys.stderr)
            return 2
    single = len(args.runs) == 1
    base = args.out or (args.runs[0] / "report" if single else Path("report"))
    runs = [load_run(r) for r in args.runs]
    labels = run_labels(runs)
    summaries = []
    for r, label in zip(args.runs, labels):
        target = base if single else base / label
        summaries.append(report_run(r, target))
        print(f"{r}: wrote {target}")
        for name in summaries[-1].get("figures_left_out", []):
            print(f"{r}: left out {name}")
    if not single:
        inventory = xr.concat([run_rise_measures(r).inventory_rise for r in runs], dim="run", join="outer")
        fig = fig_comparison(load_runs(args.runs, labels), runs[0].period, inventory.assign_coords(run=labels))
        fig.savefig(base / "comparison_rise.png")
        (base / "summary.json").write_text(json.dumps({"runs": summaries}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
