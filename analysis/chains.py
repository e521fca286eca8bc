"""Force chains from contacts.nc (``output.contacts_in_snapshots``, docs/MODEL.md §10.5): the
network of one snapshot, how the walls carry the grains' weight, and a figure of the chains
in a slab through the axis."""

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.collections import LineCollection

from .figures import draw_walls


def load_contacts(run) -> xr.Dataset:
    path = run.path / "contacts.nc"
    if not path.exists():
        raise FileNotFoundError(f"{run.path}: no contacts.nc (the run needs output.contacts_in_snapshots)")
    return xr.load_dataset(path)


def network(contacts: xr.Dataset, k: int) -> xr.Dataset:
    """The contacts of the k-th record of contacts.nc (its runs of the pair and wall_contact dimensions)."""
    pair_end, wall_end = (np.concatenate([[0], np.cumsum(contacts[c].values)]) for c in ("pairs", "wall_contacts"))
    return contacts.isel(snapshot=k, pair=slice(pair_end[k], pair_end[k + 1]),
                         wall_contact=slice(wall_end[k], wall_end[k + 1]))


def lateral_period(run) -> float:
    """The periodic cell's side (periodic lateral control), else 0."""
    return 2.0 * run.series.attrs["lateral_reach_m"] if run.spec["controls"]["periodic_lateral"] else 0.0


def partner_points(x: np.ndarray, i: np.ndarray, j: np.ndarray, period: float) -> np.ndarray:
    """Where each pair's second centre is drawn: x_j, or its periodic image nearest x_i (so a
    pair touching across the cell's boundary is a short line, not one across the cell)."""
    shift = np.zeros((len(i), 3))
    if period > 0.0:
        shift[:, :2] = -period * np.round((x[j, :2] - x[i, :2]) / period)
    return x[j] + shift


def tube_wall_index(run) -> int:
    """The tube's place in walls.json (the wall the drive moves)."""
    return next(k for k, w in enumerate(run.walls) if w["kind"] == "AnnulusWall")


def wall_support(run, contacts: xr.Dataset) -> xr.Dataset:
    """Per snapshot of contacts.nc: the weight of the column (centres inside the tube, above
    its lower end), the vertical force the tube's wall exerts on the grains, the floor's
    normal force and the weight of all grains [N]."""
    g = run.series.attrs["gravity_m_s2"]
    r_in = run.series.attrs["tube_inner_radius_m"]
    mass = 4.0 / 3.0 * np.pi * run.snapshots.radius.values ** 3 * run.spec["particles"]["density"]
    tube = tube_wall_index(run)
    rows = {"column_weight": [], "tube_wall_force_z": [], "floor_normal_force": [], "weight": []}
    for k in range(contacts.sizes["snapshot"]):
        net = network(contacts, k)
        snap = run.snapshots.isel(snapshot=int(net.snapshot))
        lo = float(run.series.tube_z.sel(time=float(snap.time), method="nearest"))
        inside = (np.hypot(snap.x.values, snap.y.values) < r_in) & (snap.z.values >= lo)
        wall = net.wall_index.values
        rows["column_weight"].append(float(mass[inside].sum() * g))
        rows["tube_wall_force_z"].append(float(net.wall_force_z.values[wall == tube].sum()))
        rows["floor_normal_force"].append(float(net.wall_normal_force.values[wall == 0].sum()))
        rows["weight"].append(float(mass.sum() * g))
    out = xr.Dataset({name: ("snapshot", np.array(v)) for name, v in rows.items()},
                     coords={"snapshot": contacts.snapshot.values, "time": ("snapshot", contacts.time.values)})
    for name in rows:
        out[name].attrs.update(units="N")
    return out


def fig_force_chains(run, k: int = -1, slab: float | None = None):
    """The contact network of the k-th record of contacts.nc in the slab |y| < ``slab``
    (default 1.5 d): a line per pair with both centres in the slab, its width and colour by
    the normal force (both saturate at its 99th percentile); the walls' contacts as lines to
    their contact points."""
    contacts = load_contacts(run)
    k = k % contacts.sizes["snapshot"]
    net = network(contacts, k)
    snap = run.snapshots.isel(snapshot=int(net.snapshot))
    d = run.diameter
    slab = slab or 1.5 * d
    xyz = np.column_stack([snap.x.values, snap.y.values, snap.z.values])
    x = xyz[:, [0, 2]] * 1e3
    y = snap.y.values
    i, j = net.pair_i.values, net.pair_j.values
    keep = (np.abs(y[i]) < slab) & (np.abs(y[j]) < slab)
    p = net.wall_particle.values
    wall_keep = np.abs(y[p]) < slab
    ends = partner_points(xyz, i[keep], j[keep], lateral_period(run))[:, [0, 2]] * 1e3
    segs = np.concatenate([np.stack([x[i[keep]], ends], 1),
                           np.stack([x[p[wall_keep]], np.column_stack([net.wall_point_x.values[wall_keep],
                                                                      net.wall_point_z.values[wall_keep]]) * 1e3], 1)])
    force = np.concatenate([net.pair_normal_force.values[keep], net.wall_normal_force.values[wall_keep]])
    high = (float(np.percentile(force, 99)) if force.size else 0.0) or 1.0
    order = np.argsort(force)  # strongest on top
    fig, ax = plt.subplots(figsize=(4.2, 8.0), layout="constrained")
    lines = LineCollection(segs[order], linewidths=0.3 + 2.2 * np.minimum(force[order] / high, 1.0),
                           cmap="inferno_r", norm=plt.Normalize(0, high))
    lines.set_array(force[order])
    ax.add_collection(lines)
    fig.colorbar(lines, ax=ax, label="normal force [N]", shrink=0.7)
    shift = float(run.series.tube_z.sel(time=float(snap.time), method="nearest")) - run.spec["tube"]["bottom"]
    bottom = run.spec["silo"]["bottom"]
    top = float(np.nanmax(snap.z.values)) + 3 * d
    draw_walls(ax, run, bottom, top, shift, tube_colour="0.6")
    half = run.series.attrs["lateral_reach_m"] * 1e3
    ax.set_xlim(-half - 1, half + 1)
    ax.set_ylim(bottom * 1e3 - 1, top * 1e3)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(f"{run.name}\ncontacts in |y| < {slab * 1e3:.2g} mm, t/T = {float(snap.time) / run.period:.2f}",
                 fontsize=10)
    return fig


__all__ = ["load_contacts", "network", "lateral_period", "partner_points", "tube_wall_index", "wall_support",
           "fig_force_chains"]
