"""Packing files (taichi_dem.experiment.packing_files): round trips, parsing of foreign files, errors, and
the check of a packing against the silo-tube geometry."""

from dataclasses import replace

import netCDF4
import numpy as np
import pytest

from taichi_dem.experiment.packing_files import (
    PackingError,
    read_packing,
    validate_packing,
    write_csv,
    write_lammps_data,
)
from taichi_dem.model.geometry import Geometry

D = 0.001  # particle diameter [m]
GEO = Geometry(silo_radius=0.01, half_width=0.5 * np.sqrt(np.pi / 4) * 0.02, tube_r_in=0.004, tube_r_out=0.0046,
               tube_z_lo=0.0, tube_z_hi=0.1, bottom=-0.03, top=0.2, periodic=False)
PERIODIC = replace(GEO, periodic=True)


def random_floats(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.01, 0.01, (n, 3)), rng.uniform(1e-4, 1e-3, n)


def write_snapshots(path, xs, radius, drop=()):
    """A snapshots.nc in the layout of writers.open_outputs, one snapshot per array in ``xs``."""
    with netCDF4.Dataset(path, "w") as ds:
        ds.createDimension("snapshot", None)
        ds.createDimension("particle", len(radius))
        for name, dims in [("snapshot", ("snapshot",)), ("time", ("snapshot",)), ("particle", ("particle",)),
                           ("radius", ("particle",))] + [(k, ("snapshot", "particle")) for k in
                                                         ("x", "y", "z", "vx", "vy", "vz")]:
            if name not in drop:
                ds.createVariable(name, np.float64 if name not in ("snapshot", "particle") else np.int64, dims)
        if "radius" not in drop:
            ds["particle"][:], ds["radius"][:] = np.arange(len(radius)), radius
        for k, x in enumerate(xs):
            ds["snapshot"][k], ds["time"][k] = k, 0.1 * k
            for j, name in enumerate("xyz"):
                if name not in drop:
                    ds[name][k, :] = x[:, j]
            for name in ("vx", "vy", "vz"):
                ds[name][k, :] = 0.0


def test_csv_round_trip_is_exact(tmp_path):
    x, r = random_floats(50)
    write_csv(tmp_path / "p.csv", x, r)
    x2, r2 = read_packing(tmp_path / "p.csv")
    assert np.array_equal(x2, x) and np.array_equal(r2, r)
    assert x2.dtype == r2.dtype == np.float64 and x2.shape == (50, 3)


def test_lammps_round_trip_is_exact(tmp_path):
    x, r = random_floats(50, seed=1)
    write_lammps_data(tmp_path / "p.data", x, r, 2500.0, (-0.01, -0.01, -0.01), (0.01, 0.01, 0.01))
    text = (tmp_path / "p.data").read_text()
    assert "50 atoms" in text and "Atoms # sphere" in text
    x2, r2 = read_packing(tmp_path / "p.data")
    assert np.array_equal(x2, x) and np.array_equal(r2, r)
    # no known suffix: recognised by its Atoms section
    (tmp_path / "packing").write_text(text)
    x3, r3 = read_packing(tmp_path / "packing")
    assert np.array_equal(x3, x) and np.array_equal(r3, r)


def test_netcdf_reads_the_last_snapshot_by_default(tmp_path):
    (x0, r), (x1, _) = random_floats(40, seed=2), random_floats(40, seed=3)
    path = tmp_path / "snapshots.nc"
    write_snapshots(path, [x0, x1], r)
    x, radius = read_packing(path)
    assert np.array_equal(x, x1) and np.array_equal(radius, r)
    assert np.array_equal(read_packing(path, snapshot=0)[0], x0)
    assert np.array_equal(read_packing(path, fmt="netcdf", snapshot=-2)[0], x0)
    with pytest.raises(PackingError, match="snapshot 2 out of range"):
        read_packing(path, snapshot=2)


def test_netcdf_without_a_variable_names_it(tmp_path):
    x, r = random_floats(10)
    write_snapshots(tmp_path / "s.nc", [x], r, drop=("radius",))
    with pytest.raises(PackingError, match="no variable 'radius'") as err:
        read_packing(tmp_path / "s.nc")
    assert "s.nc" in str(err.value)


LAMMPS = """LIGGGHTS data file from another code

3 atoms
1 atom types

-0.01 0.01 xlo xhi
-0.01 0.01 ylo yhi
-0.03 0.2 zlo zhi

Masses

1 1.0

Atoms # sphere

3 1 0.002 2500 0.003 0.0 0.01 0 0 0
1 1 0.001 2500 0.001 0.002 -0.005 0 0 1
2 1 0.0015 2500 -0.002 0.0 0.0 1 0 0  # a comment

Velocities

1 0.0 0.0 0.1 0 0 0
2 0.0 0.0 0.2 0 0 0
3 0.0 0.0 0.3 0 0 0
"""


def test_lammps_with_other_sections_and_image_flags_is_sorted_by_id(tmp_path):
    (tmp_path / "in.lmp").write_text(LAMMPS)
    x, r = read_packing(tmp_path / "in.lmp")
    assert np.array_equal(x, [[0.001, 0.002, -0.005], [-0.002, 0.0, 0.0], [0.003, 0.0, 0.01]])
    assert np.array_equal(r, [0.0005, 0.00075, 0.001])


@pytest.mark.parametrize("edit, reason", [
    (lambda t: t.replace("3 atoms", "4 atoms"), "3 lines, the header says 4 atoms"),
    (lambda t: t.replace("3 atoms\n", ""), "no 'N atoms' line"),
    (lambda t: t.replace("0.003 0.0 0.01", "0.003 abc 0.01"), "not a number"),
    (lambda t: t.replace("0.003 0.0 0.01", "0.003 nan 0.01"), "NaN"),
    (lambda t: t.replace("Atoms # sphere", "Atoms # atomic"), "atom_style 'atomic'"),
    (lambda t: t.replace("2 1 0.0015", "1 1 0.0015"), "atom-ID 1 appears twice"),
])
def test_malformed_lammps_raises_packing_error(tmp_path, edit, reason):
    (tmp_path / "bad.data").write_text(edit(LAMMPS))
    with pytest.raises(PackingError, match=reason) as err:
        read_packing(tmp_path / "bad.data")
    assert "bad.data" in str(err.value)


def test_csv_with_diameter_comments_and_extra_columns(tmp_path):
    (tmp_path / "p.csv").write_text("# from another code\nID, X, Y, Z, VX, Diameter\n"
                                    "7, 0.001, 0.002, 0.003, 9.0, 0.001\n# mid comment\n8, -1e-3, 0, 0.5, 0, 0.002\n")
    x, r = read_packing(tmp_path / "p.csv")
    assert np.array_equal(x, [[0.001, 0.002, 0.003], [-0.001, 0.0, 0.5]])
    assert np.array_equal(r, [0.0005, 0.001])


@pytest.mark.parametrize("text, reason", [
    ("x,y,radius\n0,0,1\n", "no 'z' column"),
    ("x,y,z,vx\n0,0,1,0\n", "no 'radius' or 'diameter' column"),
    ("x,y,z,radius\n0,0,1,zero\n", "line 2: radius = 'zero' is not a number"),
    ("x,y,z,radius\n0,0,1\n", "line 2: 3 fields"),
    ("x,y,z,radius\n0,nan,1,1\n", "NaN"),
    ("x,y,z,radius\n0,0,1,-1\n", "radius <= 0"),
    ("x,y,z,radius\n", "no particles"),
])
def test_malformed_csv_raises_packing_error(tmp_path, text, reason):
    (tmp_path / "bad.csv").write_text(text)
    with pytest.raises(PackingError, match=reason) as err:
        read_packing(tmp_path / "bad.csv")
    assert "bad.csv" in str(err.value)


def test_missing_or_unreadable_files(tmp_path):
    with pytest.raises(PackingError, match="gone.csv: no such file"):
        read_packing(tmp_path / "gone.csv")
    (tmp_path / "junk.nc").write_text("not netcdf")
    with pytest.raises(PackingError, match="junk.nc: not a readable NetCDF file"):
        read_packing(tmp_path / "junk.nc")
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(PackingError, match="cannot tell the format"):
        read_packing(tmp_path / "notes.txt")


def random_packing(n, seed=0):
    """``n`` non-overlapping spheres of diameter D placed at random in the silo, clear of the tube."""
    rng = np.random.default_rng(seed)
    r, accepted = 0.5 * D, np.empty((0, 3))
    while len(accepted) < n:
        rho, phi = (GEO.silo_radius - r) * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
        p = np.array([rho * np.cos(phi), rho * np.sin(phi), rng.uniform(GEO.bottom + r, 0.01)])
        dr = max(GEO.tube_r_in - rho, rho - GEO.tube_r_out, 0.0)
        dz = max(GEO.tube_z_lo - p[2], 0.0)
        if (dr == 0 and dz == 0) or np.hypot(dr, dz) < r:
            continue
        if len(accepted) == 0 or np.linalg.norm(accepted - p, axis=1).min() >= D:
            accepted = np.vstack([accepted, p])
    return accepted, np.full(n, r)


def test_a_good_packing_passes():
    x, r = random_packing(300)
    assert ((x[:, 2] > 0) & (np.hypot(x[:, 0], x[:, 1]) < GEO.tube_r_in)).any()  # some inside the tube's bore
    validate_packing(x, r, GEO, D, 300)


@pytest.mark.parametrize("overlap, ok", [(0.04, True), (0.1, False)])
def test_pair_overlap(overlap, ok):
    x, r = random_packing(100)
    x[0], x[1] = [0, 0, 0.15], [(1 - overlap) * D, 0, 0.15]  # in the tube's bore, above the rest
    if ok:
        validate_packing(x, r, GEO, D, 100)
    else:
        with pytest.raises(PackingError, match=r"1 pairs overlap .*particles 0 and 1 overlap by .* = 0\.1 d"):
            validate_packing(x, r, GEO, D, 100, source="p.csv")


def test_overlap_across_the_periodic_boundary():
    h = PERIODIC.half_width
    x = np.array([[h - 0.3 * D, 0, -0.02], [-h + 0.3 * D, 0, -0.02], [0.0, 0.0, -0.02]])
    r = np.full(3, 0.5 * D)
    validate_packing(x, r, GEO, D, 3)  # walled: far apart
    with pytest.raises(PackingError, match="overlap by .* = 0.4 d"):
        validate_packing(x, r, PERIODIC, D, 3)
    x[0, 0] = h + 1e-6
    with pytest.raises(PackingError, match="outside the periodic cell"):
        validate_packing(x, r, PERIODIC, D, 3)


@pytest.mark.parametrize("move, reason", [
    ([0.0099, 0, -0.02], r"1 of 300 particles reach outside the silo wall .* = 0\.0104 m"),
    ([0.0043, 0, 0.05], r"1 of 300 particles lie inside the tube wall"),
    ([0.0039, 0, 0.05], r"1 of 300 particles lie inside the tube wall"),  # in the bore, overlapping the wall
    ([0.0, 0, -0.0302], r"1 of 300 particles reach below the silo bottom .* = -0\.0307 m"),
    ([0.0, 0, 0.1998], r"1 of 300 particles reach above the silo top"),
])
def test_a_particle_outside_the_walls_fails(move, reason):
    x, r = random_packing(300)
    x[0] = move
    with pytest.raises(PackingError, match=reason):
        validate_packing(x, r, GEO, D, 300)


def test_count_diameter_and_finite_positions():
    x, r = random_packing(50)
    with pytest.raises(PackingError, match="50 particles, but particles.count is 51"):
        validate_packing(x, r, GEO, D, 51)
    r[7] *= 1.01
    with pytest.raises(PackingError, match=r"1 of 50 radii differ from particles.diameter/2 .*particle 7"):
        validate_packing(x, r, GEO, D, 50)
    r[7], x[3, 1] = 0.5 * D, np.nan
    with pytest.raises(PackingError, match="1 of 50 particles have a non-finite position"):
        validate_packing(x, r, GEO, D, 50)
