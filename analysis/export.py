"""``python -m analysis.export RUN_DIR --format vtu|dump [--out DIR]``: a run's particles for
ParaView and OVITO.

- ``vtu``: one VTK XML unstructured grid per snapshot (``particles_NNNN.vtu``: a vertex per
  particle with radius, velocity, angular_velocity, id, contacts) and the walls at that
  moment (``walls_NNNN.vtu``: the silo's floor and side and the tube as surfaces, the tube
  where it stood), each series collected in a ``.pvd`` file that ParaView opens as one
  dataset over time. Surfaces are the walls' outlines (walls.json) revolved about the axis.
  If the run holds its contact network (contacts.nc, ``output.contacts_in_snapshots``), the
  force chains too (``contacts_NNNN.vtu`` in ``contacts.pvd``): a line per contact, between
  the two centres or from the centre to the wall's contact point, with cell data
  normal_force, tangential_force [N] and wall (-1 for a particle pair, else the wall's place
  in walls.json); colour by normal_force (Tube filter for thickness).
- ``dump``: a LAMMPS text dump (``particles.dump``, every snapshot a frame; columns id type
  x y z vx vy vz wx wy wz radius contacts) that OVITO reads with radius as the particles'
  radius.

Exit codes: 0 written, 2 bad input (not a run directory, no snapshots).
"""

import base64
import sys
from pathlib import Path

import numpy as np

from taichi_dem.apps.cli import make_parser

from .chains import lateral_period, partner_points
from .load import load_run

VTK_VERTEX, VTK_LINE, VTK_QUAD = 1, 3, 9
SEGMENTS = 48  # around the axis, for revolved wall surfaces


def _array(name: str, values: np.ndarray, components: int = 1) -> str:
    """A binary (base64, UInt32 header) VTK XML DataArray."""
    values = np.ascontiguousarray(values)
    kind = {"f": "Float64", "i": "Int64", "u": "UInt8"}[values.dtype.kind]
    values = values.astype({"Float64": "<f8", "Int64": "<i8", "UInt8": "u1"}[kind])
    raw = values.tobytes()
    data = base64.b64encode(np.uint32(len(raw)).tobytes() + raw).decode()
    return (f'<DataArray type="{kind}" Name="{name}" NumberOfComponents="{components}" '
            f'format="binary">{data}</DataArray>')


def write_vtu(path: Path, points: np.ndarray, connectivity: np.ndarray, offsets: np.ndarray, cell_type: int,
              point_data: dict, cell_data: dict | None = None) -> None:
    """An UnstructuredGrid of cells of one ``cell_type`` given as VTK's connectivity and offsets."""
    arrays = "".join(_array(name, v, 1 if v.ndim == 1 else v.shape[1]) for name, v in point_data.items())
    cells = "".join(_array(name, v, 1 if v.ndim == 1 else v.shape[1]) for name, v in (cell_data or {}).items())
    path.write_text(
        '<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt32">\n<UnstructuredGrid>\n'
        f'<Piece NumberOfPoints="{len(points)}" NumberOfCells="{len(offsets)}">\n'
        f'<PointData>{arrays}</PointData>\n<CellData>{cells}</CellData>\n'
        f'<Points>{_array("Points", np.asarray(points, dtype=np.float64), 3)}</Points>\n'
        f'<Cells>{_array("connectivity", np.asarray(connectivity, dtype=np.int64))}'
        f'{_array("offsets", np.asarray(offsets, dtype=np.int64))}'
        f'{_array("types", np.full(len(offsets), cell_type, dtype=np.uint8))}</Cells>\n'
        '</Piece>\n</UnstructuredGrid>\n</VTKFile>\n')


def write_pvd(path: Path, entries: list) -> None:
    """A ParaView collection: (time, file name) per step."""
    rows = "".join(f'<DataSet timestep="{t!r}" group="" part="0" file="{name}"/>\n' for t, name in entries)
    path.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n<Collection>\n'
                    f"{rows}</Collection>\n</VTKFile>\n")


def _profile(line, z_bottom: float, z_top: float) -> list:
    """The (r, z) profile to revolve of one outline polyline (walls.py ``outline``): a line
    across the axis (the floor) from the axis outwards, the mirror half (x <= 0) none, open
    ends (z None) from ``z_bottom`` (first point) to ``z_top``."""
    xs = [x for x, _ in line]
    if min(xs) < 0.0 < max(xs):
        line = [(0.0, line[0][1]), (max(abs(x) for x in xs), line[-1][1])]
    elif max(xs) <= 0.0:
        return []
    return [(x, (z_bottom if k == 0 else z_top) if z is None else z) for k, (x, z) in enumerate(line)]


def wall_surfaces(walls: list, z_bottom: float, z_top: float):
    """(points, quads, moving) of the walls' outlines revolved about the z axis, at rest;
    ``moving`` marks the points of the walls the drive moves."""
    angles = np.linspace(0.0, 2 * np.pi, SEGMENTS, endpoint=False)
    ring = np.column_stack([np.cos(angles), np.sin(angles)])
    points, quads, moving = [], [], []
    for wall in walls:
        for line in wall["outline"]:
            prof = _profile(line, z_bottom, z_top)
            for (r0, z0), (r1, z1) in zip(prof[:-1], prof[1:]):
                base = sum(len(p) for p in points)
                seg = np.empty((2 * SEGMENTS, 3))
                seg[0::2, :2], seg[0::2, 2] = r0 * ring, z0
                seg[1::2, :2], seg[1::2, 2] = r1 * ring, z1
                points.append(seg)
                moving.append(np.full(len(seg), bool(wall["moves"])))
                k = np.arange(SEGMENTS)
                m = (k + 1) % SEGMENTS
                quads.append(base + np.column_stack([2 * k, 2 * k + 1, 2 * m + 1, 2 * m]))
    if not points:
        return np.zeros((0, 3)), np.zeros((0, 4), dtype=np.int64), np.zeros(0, dtype=bool)
    return np.concatenate(points), np.concatenate(quads), np.concatenate(moving)


def snapshot_arrays(snap) -> dict:
    """Positions and the per-particle quantities of one snapshot (a Dataset row)."""
    x = np.column_stack([snap[k].values for k in ("x", "y", "z")])
    out = {"x": x, "velocity": np.column_stack([snap[k].values for k in ("vx", "vy", "vz")])}
    if "wx" in snap:  # runs written before snapshots held them have neither
        out["angular_velocity"] = np.column_stack([snap[k].values for k in ("wx", "wy", "wz")])
        out["contacts"] = snap["contacts"].values.astype(np.int64)
    return out


def export_vtu(run, out: Path) -> list:
    snaps = run.snapshots
    radius = snaps["radius"].values
    n = radius.size
    ids = snaps["particle"].values.astype(np.int64)
    z_bottom = run.spec["silo"]["bottom"]
    z_top = z_bottom + run.spec["silo"]["height"]
    wall_points, quads, moving = wall_surfaces(run.walls, z_bottom, z_top)  # at rest, once
    particles, surfaces = [], []
    for k in range(snaps.sizes["snapshot"]):
        snap = snaps.isel(snapshot=k)
        t = float(snap.time)
        arrays = snapshot_arrays(snap)
        data = {"radius": radius, "velocity": arrays["velocity"], "id": ids}
        for name in ("angular_velocity", "contacts"):
            if name in arrays:
                data[name] = arrays[name]
        name = f"particles_{k:04d}.vtu"
        write_vtu(out / name, arrays["x"], np.arange(n), np.arange(1, n + 1), VTK_VERTEX, data)
        particles.append((t, name))
        pts = wall_points.copy()
        pts[moving, 2] += float(run.series.tube_z.sel(time=t, method="nearest")) - run.spec["tube"]["bottom"]
        wname = f"walls_{k:04d}.vtu"
        write_vtu(out / wname, pts, quads.ravel(), 4 * np.arange(1, len(quads) + 1), VTK_QUAD, {})
        surfaces.append((t, wname))
    write_pvd(out / "particles.pvd", particles)
    write_pvd(out / "walls.pvd", surfaces)
    chains = export_contacts(run, out) if (run.path / "contacts.nc").exists() else []
    return ["particles.pvd", "walls.pvd"] + (["contacts.pvd"] if chains else []) + [
        n for _, n in particles + surfaces + chains]


def contact_lines(snap, net, period: float = 0.0) -> tuple:
    """(points, connectivity, cell data) of one snapshot's contact network: the particle
    centres, then the wall contact points, then the periodic images of partners across the
    cell's boundary (``period``: the periodic cell's side, 0 for a silo); a line per pair,
    then one per wall contact."""
    x = np.column_stack([snap[k].values for k in ("x", "y", "z")])
    wall_points = np.column_stack([net[f"wall_point_{c}"].values for c in "xyz"])
    n, m = len(x), len(wall_points)
    i, j = net.pair_i.values, net.pair_j.values
    ends = partner_points(x, i, j, period)
    across = np.nonzero(np.any(ends != x[j], axis=1))[0]
    second = j.copy()
    second[across] = n + m + np.arange(len(across))
    pairs = np.column_stack([i, second])
    walls = np.column_stack([net.wall_particle.values, n + np.arange(m)])
    data = {"normal_force": np.concatenate([net.pair_normal_force.values, net.wall_normal_force.values]),
            "tangential_force": np.concatenate([net.pair_tangential_force.values, net.wall_tangential_force.values]),
            "wall": np.concatenate([np.full(len(pairs), -1, dtype=np.int64), net.wall_index.values.astype(np.int64)])}
    points = np.concatenate([x, wall_points, ends[across]])
    return points, np.concatenate([pairs, walls]).astype(np.int64), data


def export_contacts(run, out: Path) -> list:
    """contacts_NNNN.vtu per snapshot of contacts.nc (module docstring); [(time, file)]."""
    import xarray as xr

    net = xr.load_dataset(run.path / "contacts.nc")
    pair_end, wall_end = (np.concatenate([[0], np.cumsum(net[c].values)]) for c in ("pairs", "wall_contacts"))
    written = []
    for k in range(net.sizes["snapshot"]):
        number = int(net.snapshot.values[k])
        part = net.isel(pair=slice(pair_end[k], pair_end[k + 1]), wall_contact=slice(wall_end[k], wall_end[k + 1]))
        points, lines, data = contact_lines(run.snapshots.isel(snapshot=number), part, lateral_period(run))
        name = f"contacts_{number:04d}.vtu"
        write_vtu(out / name, points, lines.ravel(), 2 * np.arange(1, len(lines) + 1), VTK_LINE, {}, data)
        written.append((float(net.time.values[k]), name))
    write_pvd(out / "contacts.pvd", written)
    return written


def export_dump(run, out: Path) -> list:
    snaps = run.snapshots
    radius = snaps["radius"].values
    n = radius.size
    reach = float(run.series.attrs["lateral_reach_m"])
    z_bottom = float(run.spec["silo"]["bottom"])
    z_top = z_bottom + float(run.spec["silo"]["height"])
    periodic = run.spec["controls"]["periodic_lateral"]
    bounds = "pp pp ff" if periodic else "ff ff ff"
    with open(out / "particles.dump", "w") as f:
        for k in range(snaps.sizes["snapshot"]):
            snap = snaps.isel(snapshot=k)
            a = snapshot_arrays(snap)
            cols = [np.arange(1, n + 1), np.ones(n, dtype=np.int64), a["x"], a["velocity"]]
            names = "id type x y z vx vy vz"
            if "angular_velocity" in a:
                cols.append(a["angular_velocity"])
                names += " omegax omegay omegaz"
            cols.append(radius)
            names += " radius"
            if "contacts" in a:
                cols.append(a["contacts"])
                names += " contacts"
            f.write(f"ITEM: TIMESTEP\n{k}\nITEM: TIME\n{float(snap.time)!r}\nITEM: NUMBER OF ATOMS\n{n}\n"
                    f"ITEM: BOX BOUNDS {bounds}\n{-reach!r} {reach!r}\n{-reach!r} {reach!r}\n"
                    f"{z_bottom!r} {z_top!r}\nITEM: ATOMS {names}\n")
            table = np.column_stack([np.asarray(c, dtype=np.float64) for c in cols])
            ints = {0, 1} | ({table.shape[1] - 1} if "contacts" in a else set())
            fmt = ["%d" if c in ints else "%.17g" for c in range(table.shape[1])]
            np.savetxt(f, table, fmt=fmt)
    return ["particles.dump"]


def main(argv=None) -> int:
    p = make_parser(
        "analysis.export", "export",
        "A run's snapshots for ParaView (vtu: a .pvd time series of .vtu particles and of the\n"
        "walls, the tube where it stood, and the force chains if the run holds contacts.nc) or\n"
        "OVITO (dump: a LAMMPS text dump with radius,\n"
        "velocity, angular velocity and contacts per particle).",
        examples=[("runs/quick_baseline --format vtu", "particles.pvd and walls.pvd in runs/quick_baseline/export-vtu"),
                  ("runs/quick_baseline --format dump --out dump/", "dump/particles.dump for OVITO")],
        exit_codes=[(0, "written"), (2, "bad input: not a run directory, or no snapshots yet")])
    p.add_argument("run_dir", type=Path, help="a run directory (with snapshots.nc)")
    p.add_argument("--format", choices=("vtu", "dump"), required=True,
                   help="vtu: ParaView (.pvd of .vtu files, particles and walls); dump: a LAMMPS dump for OVITO")
    p.add_argument("--out", type=Path, help="output folder (default RUN_DIR/export-FORMAT)")
    args = p.parse_args(argv)
    try:
        run = load_run(args.run_dir)
    except FileNotFoundError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if run.snapshots.sizes.get("snapshot", 0) == 0:
        print(f"error: {args.run_dir}: no snapshots yet", file=sys.stderr)
        return 2
    out = args.out or args.run_dir / f"export-{args.format}"
    out.mkdir(parents=True, exist_ok=True)
    written = (export_vtu if args.format == "vtu" else export_dump)(run, out)
    print(f"wrote {len(written)} files to {out} ({written[0]} ...)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
