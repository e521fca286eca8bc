"""Initial packings from files: sphere centres and radii [m] read from a run's NetCDF snapshots,
a CSV table or a LAMMPS/LIGGGHTS data file (atom_style sphere), written as CSV or LAMMPS data,
and checked against the silo-tube geometry. NumPy, netCDF4 and SciPy only (no Taichi)."""

import os
import re
from pathlib import Path

# as in writers.py: a run may be appending to the file being read
os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import netCDF4  # noqa: E402
import numpy as np  # noqa: E402

FORMATS = ("netcdf", "csv", "lammps")
_SUFFIX = {".nc": "netcdf", ".csv": "csv", ".data": "lammps", ".lmp": "lammps", ".dat": "lammps"}
_ATOMS = re.compile(r"^\s*Atoms\b", re.MULTILINE)


class PackingError(ValueError):
    """A packing file that cannot be read, or a packing that does not fit the system."""

    def __init__(self, source, reason: str):
        super().__init__(f"{source}: {reason}")


def read_packing(path, fmt: str = "auto", snapshot: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """Centres ``x`` (n, 3) and radii (n,) [m], float64, from ``path``.

    ``fmt``: 'auto' (by suffix: .nc netcdf, .csv csv, .data/.lmp/.dat lammps, else lammps if
    the text has an 'Atoms' section), 'netcdf', 'csv' or 'lammps'. ``snapshot`` (NetCDF only)
    picks the snapshot; negative counts from the end, the default is the last one.
    """
    path = Path(path)
    if not path.is_file():
        raise PackingError(path, "no such file")
    if fmt == "auto":
        fmt = _SUFFIX.get(path.suffix.lower())
        if fmt is None:
            if not _ATOMS.search(_text(path)):
                raise PackingError(path, "cannot tell the format from the suffix or the text; "
                                         f"give fmt as one of {FORMATS}")
            fmt = "lammps"
    if fmt not in FORMATS:
        raise PackingError(path, f"unknown format {fmt!r}; expected 'auto' or one of {FORMATS}")
    x, radius = {"netcdf": lambda: _read_netcdf(path, snapshot), "csv": lambda: _read_csv(path),
                 "lammps": lambda: _read_lammps(path)}[fmt]()
    if len(radius) == 0:
        raise PackingError(path, "no particles")
    bad = ~(np.isfinite(x).all(axis=1) & np.isfinite(radius))
    if bad.any():
        raise PackingError(path, f"{int(bad.sum())} particles have a NaN or infinite position or radius "
                                 f"(first: particle {int(np.argmax(bad))})")
    if (radius <= 0).any():
        raise PackingError(path, f"{int((radius <= 0).sum())} particles have a radius <= 0 "
                                 f"(first: particle {int(np.argmax(radius <= 0))})")
    return x, radius


def _text(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except OSError as err:
        raise PackingError(path, f"cannot read the file ({err.strerror})") from None


def _read_netcdf(path: Path, snapshot: int):
    try:
        ds = netCDF4.Dataset(path)
    except OSError as err:
        raise PackingError(path, f"not a readable NetCDF file ({err})") from None
    with ds:
        for name in ("x", "y", "z", "radius"):
            if name not in ds.variables:
                raise PackingError(path, f"no variable '{name}' (a snapshots.nc file has x, y, z (snapshot, particle) "
                                         "and radius (particle))")
        shapes = [ds[k].shape for k in "xyz"]
        if len(set(shapes)) != 1 or len(shapes[0]) != 2 or ds["radius"].shape != shapes[0][1:]:
            raise PackingError(path, f"x, y, z must share dims (snapshot, particle) and radius be (particle); "
                                     f"got shapes {shapes} and {ds['radius'].shape}")
        n = shapes[0][0]
        if not -n <= snapshot < n:
            raise PackingError(path, f"snapshot {snapshot} out of range: the file has {n} snapshots")
        x = np.stack([np.ma.filled(ds[k][snapshot, :].astype(np.float64), np.nan) for k in "xyz"], axis=1)
        radius = np.ma.filled(ds["radius"][:].astype(np.float64), np.nan)
    return x, radius


def _read_csv(path: Path):
    rows = [(k, line) for k, line in enumerate(_text(path).splitlines(), 1)
            if line.strip() and not line.lstrip().startswith("#")]
    if not rows:
        raise PackingError(path, "no header line")

    def split(line):
        return [f.strip() for f in line.split(",")] if "," in rows[0][1] else line.split()

    header = [h.lower() for h in split(rows[0][1])]
    size = "radius" if "radius" in header else "diameter"
    for name in ("x", "y", "z", size):
        if name not in header:
            what = "'radius' or 'diameter'" if name == size else f"'{name}'"
            raise PackingError(path, f"no {what} column (header: {', '.join(header)})")
    cols = [header.index(name) for name in ("x", "y", "z", size)]
    values = np.empty((len(rows) - 1, 4))
    for i, (k, line) in enumerate(rows[1:]):
        fields = split(line)
        if len(fields) != len(header):
            raise PackingError(path, f"line {k}: {len(fields)} fields, the header has {len(header)}")
        for j, c in enumerate(cols):
            try:
                values[i, j] = float(fields[c])
            except ValueError:
                raise PackingError(path, f"line {k}: {header[c]} = {fields[c]!r} is not a number") from None
    radius = values[:, 3] if size == "radius" else 0.5 * values[:, 3]
    return values[:, :3].copy(), radius


def _read_lammps(path: Path):
    """atom_style sphere: 'id type diameter density x y z [ix iy iz]'; image flags and density ignored."""
    lines = _text(path).splitlines()[1:]  # the first line is the title
    n_atoms, section, has_atoms, atoms = None, None, False, []
    for k, raw in enumerate(lines, 2):
        line, _, comment = raw.partition("#")
        line = line.strip()
        if not line:
            continue
        if line[0].isalpha():  # a section keyword: Atoms, Velocities, Masses, ...
            section = line
            has_atoms |= section == "Atoms"
            if section == "Atoms" and comment.strip() not in ("", "sphere"):
                raise PackingError(path, f"line {k}: Atoms section of atom_style '{comment.strip()}', expected sphere")
        elif section is None:
            m = re.fullmatch(r"(\d+)\s+atoms", line)
            if m:
                n_atoms = int(m.group(1))
        elif section == "Atoms":
            atoms.append((k, line.split()))
    if n_atoms is None:
        raise PackingError(path, "no 'N atoms' line in the header")
    if not has_atoms:
        raise PackingError(path, "no Atoms section")
    if len(atoms) != n_atoms:
        raise PackingError(path, f"the Atoms section has {len(atoms)} lines, the header says {n_atoms} atoms")
    ids, values = np.empty(n_atoms, np.int64), np.empty((n_atoms, 4))
    for i, (k, fields) in enumerate(atoms):
        if len(fields) not in (7, 10):
            raise PackingError(path, f"line {k}: {len(fields)} fields, expected 7 (id type diameter density x y z) "
                                     "or 10 (with image flags)")
        try:
            ids[i] = int(fields[0])
            values[i] = [float(f) for f in (fields[2], *fields[4:7])]
        except ValueError:
            raise PackingError(path, f"line {k}: not a number in {' '.join(fields)!r}") from None
    order = np.argsort(ids, kind="stable")
    if (np.diff(ids[order]) == 0).any():
        raise PackingError(path, f"atom-ID {ids[order][np.argmax(np.diff(ids[order]) == 0)]} appears twice")
    values = values[order]
    return values[:, 1:].copy(), 0.5 * values[:, 0]


def _checked(x, radius):
    x, radius = np.asarray(x, dtype=np.float64), np.asarray(radius, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3 or radius.shape != (len(x),):
        raise ValueError(f"x must be (n, 3) and radius (n,); got {x.shape} and {radius.shape}")
    return x, radius


def write_csv(path, x, radius) -> None:
    """Write columns x,y,z,radius [m] with %.17g, so that read_packing gives back the same floats."""
    x, radius = _checked(x, radius)
    np.savetxt(path, np.column_stack([x, radius]), fmt="%.17g", delimiter=",", header="x,y,z,radius", comments="")


def write_lammps_data(path, x, radius, density, box_lo, box_hi) -> None:
    """Write a LAMMPS/LIGGGHTS data file, atom_style sphere (ids 1..n, type 1), SI units:
    ``density`` [kg m-3] (scalar or per particle), box corners ``box_lo``, ``box_hi`` [m]."""
    x, radius = _checked(x, radius)
    density = np.broadcast_to(np.asarray(density, dtype=np.float64), radius.shape)
    head = ["LAMMPS data file (atom_style sphere, SI units) written by taichi_dem", "",
            f"{len(x)} atoms", "1 atom types", ""]
    head += [f"{lo:.17g} {hi:.17g} {a}lo {a}hi" for lo, hi, a in zip(box_lo, box_hi, "xyz")]
    head += ["", "Atoms # sphere", ""]
    atoms = [f"{i} 1 {2.0 * r:.17g} {rho:.17g} {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}"
             for i, (p, r, rho) in enumerate(zip(x, radius, density), 1)]
    Path(path).write_text("\n".join(head + atoms) + "\n")


def validate_packing(x, radius, geo, diameter, count, max_overlap=0.05, source="packing") -> None:
    """PackingError unless the packing fits the system ``geo`` (taichi_dem.model.geometry.Geometry):
    ``count`` particles of diameter ``diameter`` [m], finite, inside the silo (or periodic cell),
    clear of the tube wall at rest, and no pair overlapping by max_overlap·diameter or more."""
    from scipy.spatial import cKDTree

    x, radius = _checked(x, radius)
    n, tol = len(x), max_overlap * diameter
    if n != count:
        raise PackingError(source, f"{n} particles, but particles.count is {count}")
    rel = np.abs(radius - 0.5 * diameter) / (0.5 * diameter)
    bad = ~(rel <= 1e-6)
    if bad.any():
        i = int(np.argmax(np.nan_to_num(rel, nan=np.inf)))
        raise PackingError(source, f"{int(bad.sum())} of {n} radii differ from particles.diameter/2 = "
                                   f"{0.5 * diameter:.6g} m by more than 1e-6 relative (worst: particle {i}, "
                                   f"radius {radius[i]:.6g} m)")
    bad = ~np.isfinite(x).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise PackingError(source, f"{int(bad.sum())} of {n} particles have a non-finite position "
                                   f"(first: particle {i}, x = {x[i].tolist()})")
    r, z, rho = radius, x[:, 2], np.hypot(x[:, 0], x[:, 1])
    lo = geo.bottom - tol
    _check(source, lo - (z - r), z - r, "z - r", f"reach below the silo bottom (z - r >= {lo:.6g} m required)")
    _check(source, z + r - geo.top, z + r, "z + r", f"reach above the silo top (z + r <= {geo.top:.6g} m required)")
    if geo.periodic:
        m, h = np.abs(x[:, :2]).max(axis=1), geo.half_width
        _check(source, m - (h + 1e-12), m, "max(|x|, |y|)",
               f"lie outside the periodic cell (|x|, |y| <= {h:.6g} m required)")
    else:
        reach, lim = rho + r, geo.silo_radius + tol
        _check(source, reach - lim, reach, "hypot(x, y) + r",
               f"reach outside the silo wall (hypot(x, y) + r <= {lim:.6g} m required)")
    sd = geo.tube_wall_distance(x)  # < 0 inside the wall
    _check(source, (r - tol) - sd, sd, "signed distance from the centre to the wall",
           f"lie inside the tube wall (r in [{geo.tube_r_in:.6g}, {geo.tube_r_out:.6g}] m, z in "
           f"[{geo.tube_z_lo:.6g}, {geo.tube_z_hi:.6g}] m; distance >= radius - {max_overlap:g} d required)")
    if n < 2:
        return
    reach = 2.0 * r.max()
    if geo.periodic:
        side = 2.0 * geo.half_width
        p = x - [-geo.half_width, -geo.half_width, z.min()]
        p[:, :2] = np.mod(p[:, :2], side)
        p[:, :2][p[:, :2] >= side] = 0.0  # mod can round up to the side itself
        tree = cKDTree(p, boxsize=[side, side, 2.0 * (np.ptp(z) + 2.0 * reach)])
    else:
        tree = cKDTree(x)
    pairs = tree.query_pairs(r=reach, output_type="ndarray")
    if len(pairs) == 0:
        return
    d = x[pairs[:, 0]] - x[pairs[:, 1]]
    if geo.periodic:
        d[:, :2] -= side * np.round(d[:, :2] / side)
    overlap = r[pairs[:, 0]] + r[pairs[:, 1]] - np.linalg.norm(d, axis=1)
    bad = overlap >= tol
    if bad.any():
        k = int(np.argmax(overlap))
        i, j = pairs[k]
        raise PackingError(source, f"{int(bad.sum())} pairs overlap by max_overlap = {max_overlap:g} d or more "
                                   f"(worst: particles {i} and {j} overlap by {overlap[k]:.6g} m = "
                                   f"{overlap[k] / diameter:.3g} d)")


def _check(source, excess, value, name, what):
    """PackingError when any ``excess`` [m] is > 0: how many particles, and the worst one's ``name``."""
    bad = excess > 0
    if bad.any():
        i = int(np.argmax(excess))
        raise PackingError(source, f"{int(bad.sum())} of {excess.size} particles {what}; worst: particle {i} "
                                   f"with {name} = {value[i]:.6g} m")
