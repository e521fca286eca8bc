"""``python -m analysis.export RUN_DIR --format vtu|dump [--out DIR]``: a run's particles for
ParaView and OVITO.

- ``vtu``: one VTK XML unstructured grid per snapshot (``particles_NNNN.vtu``: a vertex per
  particle with radius, velocity, angular_velocity, id, contacts) and the walls at that
  moment (``walls_NNNN.vtu``: the silo's floor and side and the tube as surfaces, the tube
  where it stood), each series collected in a ``.pvd`` file that ParaView opens as one
  dataset over time. Surfaces are the walls' outlines (walls.json) revolved about the axis.
- ``dump``: a LAMMPS text dump (``particles.dump``, every snapshot a frame; columns id type
  x y z vx vy vz wx wy wz radius contacts) that OVITO reads with radius as the particles'
  radius.

Exit codes: 0 written, 2 bad input (not a run directory, no snapshots).
"""

import base64
import sys
from pathlib import Path

import numpy as np

from taichi_dem.cli import make_parser

from .load import load_run

VTK_VERTEX, VTK_QUAD, VTK_POLYGON = 1, 9, 7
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


def write_vtu(path: Path, points: np.ndarray, cells: list, cell_types: list, point_data: dict) -> None:
    """An UnstructuredGrid with ``cells`` (lists of point indices) of ``cell_types``."""
    connectivity = np.concatenate([np.asarray(c, dtype=np.int64) for c in cells]) if cells else np.zeros(0, np.int64)
    offsets = np.cumsum([len(c) for c in cells]).astype(np.int64)
    arrays = "".join(_array(name, v, 1 if v.ndim == 1 else v.shape[1]) for name, v in point_data.items())
    path.write_text(
        '<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt32">\n<UnstructuredGrid>\n'
        f'<Piece NumberOfPoints="{len(points)}" NumberOfCells="{len(cells)}">\n'
        f'<PointData>{arrays}</PointData>\n'
        f'<Points>{_array("Points", np.asarray(points, dtype=np.float64), 3)}</Points>\n'
        f'<Cells>{_array("connectivity", connectivity)}{_array("offsets", offsets)}'
        f'{_array("types", np.asarray(cell_types, dtype=np.uint8))}</Cells>\n'
        '</Piece>\n</UnstructuredGrid>\n</VTKFile>\n')


def write_pvd(path: Path, entries: list) -> None:
    """A ParaView collection: (time, file name) per step."""
    rows = "".join(f'<DataSet timestep="{t!r}" group="" part="0" file="{name}"/>\n' for t, name in entries)
    path.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n<Collection>\n'
                    f"{rows}</Collection>\n</VTKFile>\n")


def wall_surfaces(walls: list, shift: float, z_bottom: float, z_top: float):
    """(points, quads) of the walls' outlines (x >= 0 half) revolved about the z axis; the
    walls that move are shifted by ``shift`` along z; open ends (z None) run from
    ``z_bottom`` to ``z_top``."""
    angles = np.linspace(0.0, 2 * np.pi, SEGMENTS, endpoint=False)
    points, quads = [], []
    for wall in walls:
        dz = shift if wall["moves"] else 0.0
        for line in wall["outline"]:
            prof = [(abs(x), (z_bottom if k == 0 else z_top) if z is None else z + dz) for k, (x, z) in enumerate(line)
                    if x >= 0.0 or len(line) == 2]
            if len(line) == 2 and line[0][0] < 0 < line[1][0]:  # a line across the axis: from it outwards
                prof = [(0.0, prof[0][1]), (max(abs(line[0][0]), abs(line[1][0])), prof[1][1])]
            if not prof or all(x < 0 for x, _ in line):
                continue
            for (r0, z0), (r1, z1) in zip(prof[:-1], prof[1:]):
                base = len(points)
                for a in angles:
                    c, s = np.cos(a), np.sin(a)
                    points += [(r0 * c, r0 * s, z0), (r1 * c, r1 * s, z1)]
                for k in range(SEGMENTS):
                    m = (k + 1) % SEGMENTS
                    quads.append([base + 2 * k, base + 2 * k + 1, base + 2 * m + 1, base + 2 * m])
    return np.asarray(points, dtype=np.float64).reshape(-1, 3), quads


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
    ids = snaps["particle"].values.astype(np.int64)
    z_bottom = run.spec["silo"]["bottom"]
    z_top = z_bottom + run.spec["silo"]["height"]
    walls = run.walls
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
        write_vtu(out / name, arrays["x"], [[i] for i in range(len(ids))], [VTK_VERTEX] * len(ids), data)
        particles.append((t, name))
        shift = float(run.series.tube_z.sel(time=t, method="nearest")) - run.spec["tube"]["bottom"]
        pts, quads = wall_surfaces(walls, shift, z_bottom, z_top)
        wname = f"walls_{k:04d}.vtu"
        write_vtu(out / wname, pts, quads, [VTK_QUAD] * len(quads), {})
        surfaces.append((t, wname))
    write_pvd(out / "particles.pvd", particles)
    write_pvd(out / "walls.pvd", surfaces)
    return ["particles.pvd", "walls.pvd"] + [n for _, n in particles + surfaces]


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
        "walls, the tube where it stood) or OVITO (dump: a LAMMPS text dump with radius,\n"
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
