"""The initial bed: random pouring gives a random bed, the lattice a crystal (the thresholds
are those of poured frictional spheres and can fail: the lattice fill fails them)."""

import numpy as np
import pytest

from taichi_dem.experiment.filling import fill, insertion
from taichi_dem.model.geometry import Geometry

from conftest import REGISTRY, load_spec

QUICK = REGISTRY / "quick" / "quick_baseline.json"
# 5,000 spheres of 1.2 mm, 20 mm silo; floor at -20 mm so that the bulk (4 d above the floor
# to 2 d below the tube's end, 2 d from the side wall) holds about 1,500 particles
DEEP_BELOW = ["silo.bottom=-0.02", "silo.height=0.26"]

# Poured frictional spheres: between random loose (about 0.55) and random close packing
# (0.64); the lattice fill gave 0.67 with layers 0.6 d apart (layering 0.57 - 0.84).
PACKING_RANGE = (0.54, 0.635)
MAX_LAYERING = 0.3
MAX_Q6 = 0.15


@pytest.fixture(scope="module")
def beds(cache_dir):
    out = {}
    for method in ("random", "lattice"):
        spec = load_spec(QUICK, DEEP_BELOW + [f"filling.method={method}"])
        out[method] = fill(spec, cache_dir)
    return out


def test_random_insertion_places_no_overlaps_and_no_wall_contacts():
    spec = load_spec(QUICK)
    geo = Geometry.of(spec)
    x = insertion(spec, geo, 3000)
    d = spec.particles.diameter
    from scipy.spatial import cKDTree

    assert not cKDTree(x).query_pairs(d * (1 - 1e-12))
    r = np.hypot(x[:, 0], x[:, 1])
    assert (r <= geo.silo_radius - d / 2).all() and (x[:, 2] >= geo.bottom + d / 2).all()
    gap_r = np.maximum(np.maximum(geo.tube_r_in - r, r - geo.tube_r_out), 0.0)
    gap_z = np.maximum(geo.tube_z_lo - x[:, 2], 0.0)  # the tube's top is far above
    assert (np.hypot(gap_r, gap_z) >= d / 2).all()  # clear of the tube's faces, rim and edges
    assert (gap_z > 0).any() and (x[:, 2] > geo.tube_z_lo).any()  # below and beside the tube
    np.testing.assert_array_equal(x, insertion(spec, geo, 3000))  # seeded


def test_a_periodic_cell_of_twice_the_side_has_four_times_the_area_and_its_own_packings():
    """controls.periodic_cell_side (the twice-side periodic control of docs/RESULTS.md): the
    cell's half side and area scale, insertion fills the wider cell, the spec refuses the
    field without periodic boundaries, and its packings have keys of their own while the
    default leaves every earlier key as it was."""
    from taichi_dem.experiment.filling import cache_key

    one = load_spec(QUICK, ["controls.periodic_lateral=true"])
    two = load_spec(QUICK, ["controls.periodic_lateral=true", "controls.periodic_cell_side=2",
                            "particles.count=30000"])  # four times the particles: the same bed height
    g1, g2 = Geometry.of(one), Geometry.of(two)
    assert g2.half_width == pytest.approx(2 * g1.half_width) and g2.lateral_reach == g2.half_width
    assert g2.cross_section == pytest.approx(4 * g1.cross_section)
    assert g1.cross_section == np.pi * g1.silo_radius**2  # the default: exactly the silo's area
    assert g1.cross_section == pytest.approx((2 * g1.half_width) ** 2)
    x = insertion(two, g2, 3000)
    assert np.abs(x[:, :2]).max() > g1.half_width and np.abs(x[:, :2]).max() <= g2.half_width
    with pytest.raises(Exception, match="periodic_cell_side"):
        load_spec(QUICK, ["controls.periodic_cell_side=2", "particles.count=30000"])
    explicit = load_spec(QUICK, ["controls.periodic_lateral=true", "controls.periodic_cell_side=1"])
    wider = load_spec(QUICK, ["controls.periodic_lateral=true", "controls.periodic_cell_side=1.5",
                               "particles.count=12000"])
    assert cache_key(one) == cache_key(explicit) != cache_key(wider)


def test_poured_random_bed_is_random(beds):
    bed = beds["random"]
    assert int(bed["bed_bulk_particles"]) > 1000
    assert PACKING_RANGE[0] <= float(bed["bed_packing_fraction"]) <= PACKING_RANGE[1]
    assert float(bed["bed_layering"]) < MAX_LAYERING
    assert float(bed["bed_q6"]) < MAX_Q6


def test_lattice_fill_fails_the_same_thresholds(beds):
    bed = beds["lattice"]
    crystal = (float(bed["bed_packing_fraction"]) > PACKING_RANGE[1] or float(bed["bed_layering"]) >= MAX_LAYERING
               or float(bed["bed_q6"]) >= MAX_Q6)
    assert crystal, {k: float(v) for k, v in bed.items() if k.startswith("bed_")}


def test_levelled_surfaces_inside_and_outside_agree(beds):
    bed = beds["random"]
    d = 0.0012
    assert abs(float(bed["bed_surface_inside_m"]) - float(bed["bed_surface_outside_m"])) < 2 * d


def test_a_packing_file_starts_the_bed(tmp_path, cache_dir):
    """A settled packing written to CSV and to a LAMMPS data file and read back by
    filling.method = file gives the same bed, within the brief settling's creep."""
    from taichi_dem.experiment.packing_files import write_csv, write_lammps_data

    from conftest import TINY

    spec = load_spec(TINY)
    bed = fill(spec, cache_dir)
    d = spec.particles.diameter
    write_csv(tmp_path / "bed.csv", bed["x"], bed["radius"])
    geo = Geometry.of(spec)
    write_lammps_data(tmp_path / "bed.data", bed["x"], bed["radius"], spec.particles.density,
                      (-geo.silo_radius, -geo.silo_radius, geo.bottom), (geo.silo_radius, geo.silo_radius, geo.top))
    for name in ("bed.csv", "bed.data"):
        again = fill(load_spec(TINY, ["filling.method=file", f"filling.file={tmp_path / name}", "filling.level=false"]),
                     tmp_path / f"cache-{name}")
        moved = np.linalg.norm(again["x"] - bed["x"], axis=1)
        assert np.median(moved) < 0.01 * d and moved.max() < 0.5 * d, name


def test_a_bad_packing_file_is_refused_naming_the_field(tmp_path, cache_dir):
    from taichi_dem.experiment.filling import FillError
    from taichi_dem.experiment.packing_files import write_csv

    from conftest import TINY

    spec = load_spec(TINY)
    x = fill(spec, cache_dir)["x"].copy()
    x[1] = x[0] + [0.2 * spec.particles.diameter, 0.0, 0.0]  # a deep overlap
    write_csv(tmp_path / "bad.csv", x, np.full(len(x), 0.5 * spec.particles.diameter))
    bad = load_spec(TINY, ["filling.method=file", f"filling.file={tmp_path / 'bad.csv'}", "filling.level=false"])
    with pytest.raises(FillError, match=r"filling.file: .*overlap"):
        fill(bad, tmp_path / "cache")


def test_a_state_file_starts_the_bed_as_it_is(tmp_path, cache_dir):
    """filling.method = state: the x, v, w of an .npz (here a cached packing of the quick
    baseline), not settled, every contact history empty; a state of another size is refused
    naming filling.file."""
    from taichi_dem.experiment.filling import FillError, check_inputs

    source = fill(load_spec(QUICK), cache_dir)
    path = tmp_path / "state.npz"
    at_rest = np.zeros_like(source["v"])  # at rest, the t = 0 force evaluation slips no contact
    np.savez(path, x=source["x"], v=at_rest, w=at_rest, radius=source["radius"])
    spec = load_spec(QUICK, ["filling.method=state", f"filling.file={path}"])
    check_inputs(spec)
    start = fill(spec, tmp_path / "unused_cache")
    np.testing.assert_array_equal(start["x"], source["x"])  # as given: not settled
    np.testing.assert_array_equal(start["v"], at_rest)
    assert source["contact_history"].any()  # the cached bed's own history is not carried over
    assert not start["contact_history"].any() and not start["wall_history"].any()
    assert not (tmp_path / "unused_cache").exists() or not list((tmp_path / "unused_cache").iterdir())
    assert "bed_surface_inside_m" in start
    np.savez(path, x=source["x"][:-1])
    with pytest.raises(FillError, match="filling.file"):
        check_inputs(spec)
