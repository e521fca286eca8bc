"""The coarse-grained fields (taichi_dem/recording/field_grid.py) on synthetic states with known answers:
a uniform lattice gives its packing fraction, a solid-body rotation and a uniform lift give
their velocity fields, and the temperature is the within-cell variance; the tube frame
shifts heights and velocities by the tube's; the device's sums equal an exact fixed-point
computation in numpy to the bit (so the order of the atomics cannot matter)."""

import math

import numpy as np
import pytest
import taichi as ti

from taichi_dem.model.geometry import Geometry
from taichi_dem.model.spec import load_spec
from taichi_dem.recording.field_grid import QUANTUM, FieldGrid

from conftest import REGISTRY

pytestmark = pytest.mark.gpu_scheme

SPEC = load_spec(REGISTRY / "quick" / "quick_baseline.json")
GEO = Geometry.of(SPEC)
D = SPEC.particles.diameter
R = 0.5 * D
SPACING = 0.2 * D  # lattice points per cell: about (1 / 0.2)^2 x 5 x the cell's width in d
LAYERS = 8  # cells of the lattice in z
OMEGA, LIFT = 30.0, 0.2  # solid-body rotation [rad/s] and uniform vertical velocity [m/s]
TUBE_LO, TUBE_VZ = GEO.tube_z_lo + 0.003, 0.05


def lattice():
    """A simple cubic lattice of spacing SPACING filling the disc r < lateral reach, LAYERS
    cells high from the floor (points off every cell edge)."""
    g = np.arange(-GEO.lateral_reach, GEO.lateral_reach, SPACING) + 0.5 * SPACING
    z = GEO.bottom + (np.arange(int(round(LAYERS * D / SPACING))) + 0.5) * SPACING
    X, Y, Z = np.meshgrid(g, g, z, indexing="ij")
    p = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1)
    return p[np.hypot(p[:, 0], p[:, 1]) < GEO.lateral_reach]


def binned(p, vel, samples=2):
    grid = FieldGrid(GEO, R, 1.0, 0.01, 0.01)
    n = len(p)
    x, v = ti.Vector.field(3, ti.f64, n), ti.Vector.field(3, ti.f64, n)
    x.from_numpy(p)
    v.from_numpy(vel)
    for _ in range(samples):
        grid.sample(x, v, n, TUBE_LO, TUBE_VZ)
    return grid, grid.take()


@pytest.fixture(scope="module")
def rotating():
    p = lattice()
    vel = np.stack([-OMEGA * p[:, 1], OMEGA * p[:, 0], np.full(len(p), LIFT)], 1)
    grid, out = binned(p, vel)
    return p, vel, grid, out


def test_uniform_lattice_gives_its_packing_fraction(rotating):
    p, _vel, grid, out = rotating
    phi = out["lab"]["packing_fraction"][:LAYERS]
    exact = 4.0 / 3.0 * math.pi * R**3 / SPACING**3
    assert grid.nr >= 5 and np.all(phi > 0)
    np.testing.assert_allclose(phi, exact, rtol=0.03)  # each annulus: the lattice's discreteness only
    cells = math.pi * GEO.lateral_reach**2 * grid.dz
    area_weight = np.diff(np.arange(grid.nr + 1) ** 2) / grid.nr**2  # annuli of equal width
    np.testing.assert_allclose((phi * area_weight).sum(1), len(p) / LAYERS * 4.0 / 3.0 * math.pi * R**3 / cells,
                               rtol=1e-12)  # each layer's volume, exactly
    assert np.all(out["lab"]["packing_fraction"][LAYERS:] == 0)  # nothing above


def test_solid_body_rotation_gives_its_velocity_field(rotating):
    p, _vel, grid, out = rotating
    lab = out["lab"]
    r = np.hypot(p[:, 0], p[:, 1])
    kr = np.floor(r / grid.dr).astype(int)
    kz = np.floor((p[:, 2] - GEO.bottom) / grid.dz).astype(int)
    for q in range(grid.nr):
        sel = (kz == 2) & (kr == q)
        np.testing.assert_allclose(lab["mean_vtheta"][2, q], OMEGA * r[sel].mean(), rtol=1e-9)
        # the within-cell variance of v_theta = OMEGA r, unbiased, a third of it
        np.testing.assert_allclose(lab["granular_temperature"][2, q], OMEGA**2 * r[sel].var(ddof=1) / 3,
                                   rtol=1e-6)
    np.testing.assert_allclose(lab["mean_vr"][:LAYERS], 0.0, atol=1e-12)
    np.testing.assert_allclose(lab["mean_vz"][:LAYERS], LIFT, rtol=0, atol=QUANTUM)
    assert np.isnan(lab["mean_vz"][LAYERS:]).all()  # empty cells: no mean


def test_uniform_flow_has_no_temperature():
    p = lattice()
    _grid, out = binned(p, np.tile([0.0, 0.0, LIFT], (len(p), 1)))
    np.testing.assert_allclose(out["lab"]["granular_temperature"][:LAYERS], 0.0, atol=1e-9)
    np.testing.assert_allclose(out["tube"]["mean_vz"][np.isfinite(out["tube"]["mean_vz"])], LIFT - TUBE_VZ,
                               rtol=0, atol=QUANTUM)  # to the fixed point's unit


def test_tube_frame_is_the_lab_frame_shifted(rotating):
    p, _vel, grid, out = rotating
    coords = grid.coordinates()
    zt = p[:, 2] - TUBE_LO
    kz = np.floor((zt - grid.z0[1]) / grid.dz).astype(int)
    counts = np.bincount(kz, minlength=grid.nz[1])
    np.testing.assert_array_equal(out["tube"]["particle_samples"].sum(1), 2 * counts)
    assert coords["z_tube"][0] - 0.5 * grid.dz == pytest.approx(GEO.bottom - (GEO.tube_z_lo + 0.01))
    assert coords["z_tube"][-1] + 0.5 * grid.dz >= GEO.top - (GEO.tube_z_lo - 0.01)


def exact_fields(p, vel, grid, frame, samples=2):
    """Eqs. 26-28 in numpy from the same fixed-point integers, for ``samples`` equal samples."""
    r = np.hypot(p[:, 0], p[:, 1])
    vr = (p[:, 0] * vel[:, 0] + p[:, 1] * vel[:, 1]) / r
    vt = (p[:, 0] * vel[:, 1] - p[:, 1] * vel[:, 0]) / r
    z, vz = (p[:, 2], vel[:, 2]) if frame == 0 else (p[:, 2] - TUBE_LO, vel[:, 2] - TUBE_VZ)
    kr = np.floor(r / grid.dr).astype(int)
    kz = np.floor((z - grid.z0[frame]) / grid.dz).astype(int)
    cell = kz * grid.nr + kr
    ncell = grid.nz[frame] * grid.nr
    n = np.bincount(cell, minlength=ncell)
    sums = {}
    for name, val in (("vr", vr), ("vtheta", vt), ("vz", vz), ("v2", vr * vr + vt * vt + vz * vz)):
        fixed = np.floor(val / QUANTUM + 0.5).astype(np.int64)
        total = np.zeros(ncell, np.int64)
        np.add.at(total, cell, fixed)  # integers: exact
        sums[name] = total.astype(np.float64) * QUANTUM
    out = {}
    with np.errstate(invalid="ignore", divide="ignore"):
        fluct = np.zeros(ncell)
        for _ in range(samples):  # the device's fold, sample after sample
            fluct += np.where(n > 0, sums["v2"] - (sums["vr"] ** 2 + sums["vtheta"] ** 2 + sums["vz"] ** 2) / n, 0.0)
        for name in ("vr", "vtheta", "vz"):
            total = np.zeros(ncell)
            for _ in range(samples):
                total += np.where(n > 0, sums[name], 0.0)
            out["mean_" + name] = total / (samples * n)
        dof = samples * n - samples * (n > 0)
        out["granular_temperature"] = np.where(dof > 0, np.maximum(fluct, 0.0) / (3.0 * dof), np.nan)
    out["particle_samples"] = samples * n
    return {k: v.reshape(grid.nz[frame], grid.nr) for k, v in out.items()}


def test_device_sums_equal_exact_fixed_point(rotating):
    """Integer sums are exact in any order: every field of both frames equals numpy's to the bit."""
    p, vel, grid, out = rotating
    for f, frame in enumerate(("lab", "tube")):
        expected = exact_fields(p, vel, grid, f)
        for name, val in expected.items():
            got = out[frame][name]
            assert np.array_equal(got, val, equal_nan=True), (frame, name)


def test_a_cell_of_single_particles_has_no_temperature():
    """One particle per cell and sample: no fluctuation about its own mean, so T is NaN, not 0."""
    p = np.array([[0.1 * D, 0.0, GEO.bottom + 0.5 * D], [0.1 * D, 0.0, GEO.bottom + 3.5 * D]])
    _grid, out = binned(p, np.array([[0.0, 0.1, 0.3], [0.2, 0.0, -0.1]]))
    lab = out["lab"]
    assert lab["particle_samples"][0, 0] == 2 and lab["occupied_samples"][0, 0] == 2
    assert np.isnan(lab["granular_temperature"][0, 0])
    assert lab["mean_vz"][0, 0] == pytest.approx(0.3, abs=QUANTUM)


def test_state_and_restore_continue_the_period():
    p = lattice()[::7]
    vel = np.random.default_rng(3).normal(0, 0.1, (len(p), 3))
    grid, whole = binned(p, vel, samples=3)
    n = len(p)
    x, v = ti.Vector.field(3, ti.f64, n), ti.Vector.field(3, ti.f64, n)
    x.from_numpy(p)
    v.from_numpy(vel)
    first = FieldGrid(GEO, R, 1.0, 0.01, 0.01)
    first.sample(x, v, n, TUBE_LO, TUBE_VZ)
    saved = first.state()
    second = FieldGrid(GEO, R, 1.0, 0.01, 0.01)
    second.restore(saved)
    for _ in range(2):
        second.sample(x, v, n, TUBE_LO, TUBE_VZ)
    resumed = second.take()
    for frame in whole:
        for name, val in whole[frame].items():
            assert np.array_equal(val, resumed[frame][name], equal_nan=True), (frame, name)
