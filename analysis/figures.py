"""Figures of the paper's families (Figs. 1–4) and of baseline versus controls; one
function each, returning the matplotlib Figure."""

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import EllipseCollection

from .arithmetic import EPS
from .heights import period_average
from .tracers import tracer_kinematics

plt.rcParams.update({"font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11, "legend.fontsize": 9,
                     "figure.dpi": 110, "savefig.dpi": 110})
STAGE_COLOURS = {"inertial": "#dddddd", "periodic rising": "#cfe3f7", "period-doubling rising": "#f9d9b8",
                 "periodic terminal": "#d5edd0", "period-doubling terminal": "#f3c6d1"}


def shade_stages(ax, stages, period):
    """Each stage shaded in its colour, the uncertainty of its start hatched."""
    seen = set()
    for st in stages:
        ax.axvspan(st.start / period, st.end / period, color=STAGE_COLOURS.get(st.name, "#eeeeee"), zorder=0,
                   label=None if st.name in seen else st.name)
        if st.uncertainty > 0:
            ax.axvspan((st.start - st.uncertainty) / period, (st.start + st.uncertainty) / period, fill=False,
                       hatch="//", edgecolor="0.6", lw=0, zorder=0,
                       label=None if "boundary" in seen else "stage boundary, uncertainty")
            seen.add("boundary")
        seen.add(st.name)


def draw_walls(ax, run, bottom: float, top: float, shift: float = 0.0, tube_colour: str = "0.3",
               tube_label: str | None = None) -> list:
    """The walls as their classes outline themselves in the plane y = 0 (walls.json), in mm:
    fixed walls as lines, the moving tube filled and raised by ``shift``; open ends run from
    ``bottom`` to ``top`` [m]. Returns (patch, z at rest [m]) of each moving fill, for
    animations that move it."""
    fills = []
    for wall in run.walls:
        for line in wall["outline"]:
            xs = [p[0] * 1e3 for p in line]
            zs = np.array([(bottom if k == 0 else top) if p[1] is None else p[1] for k, p in enumerate(line)])
            if wall["moves"]:
                patch = ax.fill(xs, (zs + shift) * 1e3, color=tube_colour, label=None if fills else tube_label)[0]
                fills.append((patch, zs))
            else:
                ax.plot(xs, zs * 1e3, color="0.2", lw=2)
    return fills


def fig_snapshot(run, index=-1, slab=None):
    """Fig. 1: vertical cross-section (|y| < slab, default one diameter) of a snapshot,
    coloured by v_z, with the tube drawn at its position."""
    snap = run.snapshots.isel(snapshot=index)
    d = run.diameter
    slab = slab or d
    x, y, z, vz = (snap[k].values for k in ("x", "y", "z", "vz"))
    sel = np.abs(y) < slab
    t = float(snap.time)
    fig, ax = plt.subplots(figsize=(5.5, 6.5))
    lim = max(0.05, float(np.nanpercentile(np.abs(vz[sel]), 95))) if sel.any() else 0.05
    # discs drawn to scale: the slice of each sphere by the plane y = 0 is not needed here,
    # the full diameter shows the packing
    sc = EllipseCollection(np.full(sel.sum(), d * 1e3), np.full(sel.sum(), d * 1e3), np.zeros(sel.sum()),
                           units="xy", offsets=np.column_stack([x[sel] * 1e3, z[sel] * 1e3]),
                           offset_transform=ax.transData, cmap="coolwarm", edgecolors="0.4", linewidths=0.2)
    sc.set_array(vz[sel])
    sc.set_clim(-lim, lim)
    ax.add_collection(sc)
    fig.colorbar(sc, ax=ax, label="$v_z$ [m/s]", shrink=0.8)
    half = run.series.attrs["lateral_reach_m"]
    shift = float(run.series.tube_z.sel(time=t, method="nearest")) - run.spec["tube"]["bottom"]
    bottom = run.spec["silo"]["bottom"]
    top = float(np.nanmax(z)) * 1e3 + 5
    periodic = run.spec["controls"]["periodic_lateral"]
    draw_walls(ax, run, bottom, top * 1e-3, shift, tube_label="tube")
    if periodic:
        for sgn in (-1, 1):
            ax.plot([sgn * half * 1e3] * 2, [bottom * 1e3, top], color="0.5", lw=1, ls=":")
    ax.set_xlim(-half * 1e3 - 1, half * 1e3 + 1)
    ax.set_ylim(bottom * 1e3 - 1, top)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_aspect("equal")
    ax.set_title(f"{run.name}: slice |y| < {slab * 1e3:.2g} mm at t/T = {t / run.period:.2f}")
    ax.legend(loc="upper right")
    fig.tight_layout()
    return fig


def fig_column_height(run, stages=()):
    """Fig. 2: column height H_c and outside bed height versus t/T, stages shaded."""
    s, T = run.series, run.period
    fig, ax = plt.subplots(figsize=(10, 4))
    shade_stages(ax, stages, T)
    ax.plot(s.time / T, s.column_height * 1e3, lw=1.0, color="C0", label="$H_c$ (inside the tube)")
    ax.plot(s.time / T, s.bed_height * 1e3, lw=1.0, color="C1", label="bed outside the tube")
    if s.time[-1] >= T:
        avg = period_average(s.column_height, T)
        ax.plot((avg.period_start + 0.5 * T) / T, avg * 1e3, "ko", ms=4, label="$H_c$, period mean")
    ax.set_xlabel("t / T")
    ax.set_ylabel("height z [mm]")
    ax.set_title(f"{run.name}: column height")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    fig.tight_layout()
    return fig


def tracer_set_for(run, start_period: float) -> int:
    """The latest tracer set chosen at or before ``start_period`` (0 without sets)."""
    tr = run.tracers
    if "tracer_period" not in tr:
        return 0
    periods = np.unique(tr.tracer_period.values)
    return int(np.nonzero(periods <= start_period + EPS)[0][-1])


def fig_tracers(run, t_range=None, tracer_set=None):
    """Fig. 3: tracer displacement and velocity versus t/T, with the tube's motion; the
    tracers of one set (default: the latest chosen by the start of ``t_range``), whose
    members span the column at the moment the set was chosen."""
    T = run.period
    tracers = run.tracers
    if "tracer_set" in tracers:
        chosen = tracer_set if tracer_set is not None else tracer_set_for(run, t_range[0] if t_range else 0.0)
        tracers = tracers.where(tracers.tracer_set == chosen, drop=True)
    kin = tracer_kinematics(tracers)
    if t_range is not None:
        kin = kin.sel(time=slice(t_range[0] * T, t_range[1] * T))
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    tt = kin.time / T
    for k in kin.tracer.values:
        z0 = float(tracers.tracer_z0.sel(tracer=k)) * 1e3
        a1.plot(tt, kin.displacement.sel(tracer=k) * 1e3, lw=1, label=f"tracer {k} ($z_0$ = {z0:.1f} mm)")
        a2.plot(tt, kin.velocity.sel(tracer=k), lw=1)
    tube = run.series.sel(time=kin.time)
    a1.plot(tt, tube.tube_z * 1e3, "k--", lw=0.8, label="tube (lower end)")
    a2.plot(tt, tube.tube_vz, "k--", lw=0.8, label="tube")
    a1.set_ylabel("$z - z_0$ [mm]")
    a2.set_ylabel("$v_z$ [m/s]")
    a2.set_xlabel("t / T")
    a1.set_title(f"{run.name}: tracer particles")
    a1.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    fig.tight_layout()
    return fig


def fig_profiles(profiles_by_stage, run=None, errors=None):
    """Fig. 4: mean vertical velocity in the tube versus (r/R_tube)², one line per stage,
    with error bars of one standard error over the stage's periods when ``errors`` is given."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for name in profiles_by_stage.stage.values:
        prof = profiles_by_stage.sel(stage=name)
        err = None if errors is None else errors.sel(stage=name) * 1e3
        ax.errorbar(prof.r2, prof * 1e3, yerr=err, fmt="o-", capsize=3, label=str(name))
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("$(r / R_{tube})^2$")
    ax.set_ylabel(r"$\langle v_z \rangle$ [mm/s]")
    title = f"{run.name if run else ''}: radial velocity profile".strip(": ")
    ax.set_title(title + (" (bars: 1 s.e. over periods)" if errors is not None else ""))
    ax.legend(loc="best", title="stage")
    fig.tight_layout()
    return fig


def fig_comparison(series_by_run, period, inventory_by_run=None):
    """Capillary rise (period means) of several runs, e.g. baseline versus controls; with
    ``inventory_by_run`` (the inventory rise, Eq. 29, along ``run``) a second panel of its
    period means."""
    panels = 1 if inventory_by_run is None else 2
    fig, axes = plt.subplots(1, panels, figsize=(7 * panels, 4), squeeze=False)
    ax = axes[0, 0]
    for k, name in enumerate(series_by_run.run.values):
        colour = f"C{k}"
        rise = series_by_run.capillary_rise.sel(run=name).dropna("time")
        ax.plot(rise.time / period, rise * 1e3, lw=0.6, alpha=0.4, color=colour)
        if rise.time[-1] >= period:
            avg = period_average(rise, period)
            ax.plot((avg.period_start + 0.5 * period) / period, avg * 1e3, "o-", color=colour, label=str(name))
        if inventory_by_run is not None:
            inv = inventory_by_run.sel(run=name).dropna("time")
            if inv.sizes["time"] and inv.time[-1] >= period:
                avg = period_average(inv, period)
                axes[0, 1].plot((avg.period_start + 0.5 * period) / period, avg * 1e3, "o-", color=colour,
                                label=str(name))
    for a in axes[0]:
        a.axhline(0, color="0.5", lw=0.8)
        a.set_xlabel("t / T")
        a.legend(loc="best")
    ax.set_ylabel("capillary rise $H_c - H_{bed}$ [mm]")
    ax.set_title("capillary rise (lines: samples, dots: period means)")
    if panels == 2:
        axes[0, 1].set_ylabel("inventory rise [mm]")
        axes[0, 1].set_title("inventory rise: grains gained (period means)")
    fig.tight_layout()
    return fig


def fig_rise_measures(run, measures, stages=()):
    """The rise measures of docs/MODEL.md §10.6 per period, in diameters: (top) the period
    mean of H_c - H_bed, the rise at the drive's three phases, the inventory rise and the
    bed's loss; (bottom) H_c above the tube's end at rest, at the three phases; markers per
    period, lines the two-period means. ``measures``: analysis.rise.period_measures(run)."""
    T, d = run.period, run.diameter
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    x = (measures.period_start + 0.5 * T) / T
    for ax in (a1, a2):
        shade_stages(ax, stages, T)
    lines = [("capillary_rise_mean", "$H_c - H_{bed}$, period mean", "k"),
             ("inventory_rise_mean", "inventory rise (grains gained)", "C3"),
             ("bed_loss_mean", "bed's loss (its own count)", "C5")]
    for name, label, colour in lines:
        a1.plot(x, measures[name] / d, "o", ms=3, color=colour, label=label)
        a1.plot(x + 0.5, measures[f"{name}_2T"] / d, "-", lw=1, color=colour)
    for k, phase in enumerate(measures.phase.values):
        colour = f"C{k}"
        a1.plot(x, measures.capillary_rise_phase.sel(phase=phase) / d, "s", ms=3, mfc="none", color=colour,
                label=f"$H_c - H_{{bed}}$ at {phase}")
        a2.plot(x, measures.column_above_rest_phase.sel(phase=phase) / d, "s", ms=3, mfc="none", color=colour,
                label=f"at {phase}")
        a2.plot(x + 0.5, measures.column_above_rest_phase_2T.sel(phase=phase) / d, "-", lw=1, color=colour)
    a1.axhline(0, color="0.5", lw=0.8)
    a1.set_ylabel("rise [d]")
    a1.set_title(f"{run.name}: rise measures (markers: per period, lines: two-period means)")
    a2.set_ylabel("$H_c - z_{rest}$ [d]")
    a2.set_xlabel("t / T")
    a2.set_title("column height above the tube's lower end at rest")
    for ax in (a1, a2):
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    fig.tight_layout()
    return fig
