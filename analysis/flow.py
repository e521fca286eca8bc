"""The coarse-grained flow of fields.nc (taichi_dem/recording/field_grid.py, docs/MODEL.md §10.3): fields
pooled over a stage's periods with their spread, and the convection figure.

A stage's field pools its periods sample-weighted: the packing fraction is the mean over
the periods, a mean velocity the sum of (period mean x particle samples) over the sum of
samples, the granular temperature likewise with its degrees of freedom (particle samples
less occupied samples, Eq. 28), so that the pooled value is Eq. 28 over the stage. The
spread is the standard error of the per-period values over the stage's periods (each
period one sample), NaN where fewer than two periods sampled the cell. The figure
draws the solids' flux phi * (v_r, v_z): in a steady flow it is divergence-free, so a
closed circulation of it is a convection roll.
"""

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from .arithmetic import standard_error
from .profiles import _stage_selections
from .stages import Stage

FRAME_SUFFIX = {"lab": "", "tube": "_tube_frame"}
VELOCITIES = ("mean_vr", "mean_vtheta", "mean_vz")


def load_fields(run) -> xr.Dataset:
    """fields.nc of a run (a ``Run`` or its directory)."""
    path = getattr(run, "path", run)
    return xr.load_dataset(path / "fields.nc")


def frame_fields(fields: xr.Dataset, frame: str = "tube") -> xr.Dataset:
    """One frame's fields under the lab frame's names, on a z coordinate (tube frame: the
    height above the tube's lower end)."""
    suffix = FRAME_SUFFIX[frame]
    names = ("particle_samples", "occupied_samples", "packing_fraction", *VELOCITIES, "granular_temperature")
    ds = xr.Dataset({name: fields[name + suffix] for name in names if name + suffix in fields}, attrs=fields.attrs)
    ds["period_start"] = fields["period_start"]
    if frame == "tube":
        ds = ds.rename({"z_tube": "z"})
    ds.attrs["frame"] = frame
    return ds


def pool_periods(ds: xr.Dataset, periods) -> xr.Dataset:
    """The fields of the selected periods pooled (module docstring), with ``mean_vz_se`` and
    ``packing_fraction_se``, their standard errors over the periods."""
    part = ds.where(periods, drop=True)
    n = part["particle_samples"].fillna(0)
    total = n.sum("period")
    out = xr.Dataset(attrs=ds.attrs)
    out["particle_samples"] = total
    out["packing_fraction"] = part["packing_fraction"].mean("period")
    for name in VELOCITIES:
        out[name] = (part[name].fillna(0) * n).sum("period") / total.where(total > 0)
    temperature = part["granular_temperature"]
    if "occupied_samples" in part:  # Eq. 28's degrees of freedom
        dof = n - part["occupied_samples"].fillna(0)
    else:  # files written before they held them: weighted by samples where defined
        dof = n.where(temperature.notnull(), 0)
    dof_total = dof.sum("period")
    out["granular_temperature"] = (temperature.fillna(0) * dof).sum("period") / dof_total.where(dof_total > 0)
    for name in ("mean_vz", "packing_fraction"):
        out[name + "_se"] = standard_error(part[name], "period")
    out["periods"] = int(part.sizes["period"])
    return out


def stage_fields(ds: xr.Dataset, stages) -> xr.Dataset:
    """The fields pooled over each stage (a ``stage`` dimension), in the stages' order."""
    pooled, names = [], []
    for name, sel in _stage_selections(ds, stages):
        pooled.append(pool_periods(ds, sel))
        names.append(name)
    return xr.concat(pooled, dim="stage").assign_coords(stage=("stage", names))


def _tube_outline(ax, run, frame: str, z_shift: float):
    """The tube's wall in the (r, z) half-plane [mm]: a grey band from its lower end up."""
    r_in, r_out = run.series.attrs["tube_inner_radius_m"], run.series.attrs["tube_outer_radius_m"]
    lo = 0.0 if frame == "tube" else run.spec["tube"]["bottom"] - z_shift
    ax.fill_between([r_in * 1e3, r_out * 1e3], lo * 1e3, 1e6, color="0.35", zorder=3, label="tube wall")


def fig_convection(run, by_stage: xr.Dataset, z_range=None, min_samples: int = 50):
    """Per stage (columns), in the (r, z) half-plane: the packing fraction (top row) and the
    solids' flux (bottom row): its vertical component phi v_z in colour (red up, blue down;
    each panel's scale symmetric at its 95th percentile) and its direction phi (v_r, v_z) as
    arrows of one length (every other cell in z, at most about 40 rows), where the flux
    exceeds a twentieth of that scale. Cells with fewer than ``min_samples`` particle samples are left blank."""
    frame = by_stage.attrs.get("frame", "tube")
    r, z = by_stage.r.values * 1e3, by_stage.z.values * 1e3
    dr, dz = (r[1] - r[0]) if len(r) > 1 else 1.0, z[1] - z[0]
    r_edges, z_edges = np.append(r - 0.5 * dr, r[-1] + 0.5 * dr), np.append(z - 0.5 * dz, z[-1] + 0.5 * dz)
    span = (z_range[1] - z_range[0]) * 1e3 if z_range is not None else z[-1] - z[0]
    stride = max(2 * max(1, int(round(dr / dz))), int(round(span / dz / 40)))  # at most ~40 rows of arrows
    nst = by_stage.sizes["stage"]
    fig, axes = plt.subplots(2, nst, figsize=(2.9 * nst + 1.6, 9.0), sharey=True, sharex=True, squeeze=False,
                             layout="constrained")
    R, Z = np.meshgrid(r, z)
    for k in range(nst):
        st = by_stage.isel(stage=k)
        ok = st.particle_samples.values >= min_samples
        phi = st.packing_fraction.values
        fr, fz = (np.where(ok, phi * st[v].values, np.nan) for v in ("mean_vr", "mean_vz"))
        top, bottom = axes[0, k], axes[1, k]
        dens = top.pcolormesh(r_edges, z_edges, phi, cmap="Greys", vmin=0.0, vmax=0.75, shading="flat")
        lim = float(np.nanpercentile(np.abs(fz), 95)) if np.isfinite(fz).any() else 1.0
        flux = bottom.pcolormesh(r_edges, z_edges, fz * 1e3, cmap="RdBu_r", vmin=-lim * 1e3, vmax=lim * 1e3,
                                 shading="flat")
        size = np.hypot(fr, fz)
        show = (size > 0.05 * lim)[::stride]
        ur, uz = ((a / size)[::stride][show] * 0.8 * dr for a in (fr, fz))
        bottom.quiver(R[::stride][show], Z[::stride][show], ur, uz, angles="xy", scale_units="xy", scale=1.0,
                      width=0.006, headwidth=3.5, headlength=3.5, headaxislength=3, color="k", zorder=4)
        fig.colorbar(flux, ax=bottom, location="bottom", shrink=0.9, label="$\\phi\\,v_z$ [mm/s]")
        top.set_title(f"{st.stage.item()}\n({int(st.periods)} periods)", fontsize=10)
        for ax in (top, bottom):
            _tube_outline(ax, run, frame, 0.0)
            ax.set_xlim(0, r_edges[-1])
            if z_range is not None:
                ax.set_ylim(z_range[0] * 1e3, z_range[1] * 1e3)
    for ax in axes[1]:
        ax.set_xlabel("r [mm]")
    label = "height above the tube's lower end [mm]" if frame == "tube" else "z [mm]"
    for ax in axes[:, 0]:
        ax.set_ylabel(label)
    fig.colorbar(dens, ax=axes[0, :], label="packing fraction", shrink=0.9)
    fig.suptitle(f"{run.name}, {frame} frame: packing fraction (top), solids' flux (bottom)", fontsize=11)
    return fig


def convection_figures(run, stages) -> list:
    """[(name, figure)] of the convection figure in the tube's and the lab's frame, pooled by
    ``stages`` (one "whole run" stage for a run shorter than three periods), from the floor to
    five diameters above the column's highest surface; [] without fields.nc or a whole period."""
    if not (run.path / "fields.nc").exists():
        return []
    fields = load_fields(run)
    if fields.sizes["period"] == 0:
        return []
    end = float(run.series.time[-1])
    if end < 3 * run.period:
        stages = [Stage("whole run", 0.0, end)]
    top = float(np.nanmax(run.series.column_height.values)) + 5 * run.diameter
    bottom, rest = run.spec["silo"]["bottom"], run.spec["tube"]["bottom"]
    out = []
    for frame, shift in (("tube", rest), ("lab", 0.0)):
        by_stage = stage_fields(frame_fields(fields, frame), stages)
        out.append((f"fig5_convection_{frame}", fig_convection(run, by_stage, (bottom - shift, top - shift))))
    return out


__all__ = ["load_fields", "frame_fields", "pool_periods", "stage_fields", "fig_convection", "convection_figures"]
