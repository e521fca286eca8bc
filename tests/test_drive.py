"""The drive's start options give the stated z(t) and v(t) (taichi_dem/model/drive.py)."""

import math

import numpy as np
import pytest

from taichi_dem.model.drive import Drive

from conftest import spec_with

A, F = 0.01242, 10.0
W = 2 * math.pi * F


def drive(start, ramp=2.0):
    return Drive.of(spec_with(f"vibration.amplitude={A}", f"vibration.frequency={F}",
                              f"vibration.start={start}", f"vibration.ramp_periods={ramp}",
                              "silo.height=0.4").vibration)


@pytest.mark.parametrize("start, z0, v0, zmin, zmax", [
    ("sine", 0.0, A * W, -A, A),
    ("rest_lowest", 0.0, 0.0, 0.0, 2 * A),
    ("ramp", 0.0, 0.0, -A, A),
])
def test_start_position_speed_and_stroke(start, z0, v0, zmin, zmax):
    d = drive(start)
    t = np.linspace(0.0, 5.0 / F, 20001)
    z = np.array([d.offset(s) for s in t])
    assert d.offset(0.0) == pytest.approx(z0, abs=1e-15)
    assert d.velocity(0.0) == pytest.approx(v0, abs=1e-12)
    assert z.min() == pytest.approx(zmin, rel=1e-4, abs=1e-9) and z.max() == pytest.approx(zmax, rel=1e-4)
    assert d.lowest == pytest.approx(-zmin) and d.highest == pytest.approx(zmax)


@pytest.mark.parametrize("start", ["sine", "rest_lowest", "ramp"])
def test_velocity_is_the_derivative_of_the_position(start):
    d = drive(start)
    h = 1e-7
    for t in np.linspace(1e-4, 4.0 / F, 37):
        numeric = (d.offset(t + h) - d.offset(t - h)) / (2 * h)
        assert d.velocity(t) == pytest.approx(numeric, rel=1e-5, abs=1e-7)


def test_ramp_grows_linearly_then_is_the_sine():
    d, sine = drive("ramp", ramp=2.0), drive("sine")
    for t in (0.25 / F, 1.25 / F):  # crests during the ramp: A t / t_ramp
        assert d.offset(t) == pytest.approx(A * t * F / 2.0 * math.sin(W * t), rel=1e-12)
    for t in np.linspace(2.0 / F, 5.0 / F, 11):
        assert d.offset(t) == pytest.approx(sine.offset(t), abs=1e-15)
        assert d.velocity(t) == pytest.approx(sine.velocity(t), abs=1e-12)


@pytest.mark.parametrize("start", ["sine", "rest_lowest", "ramp"])
def test_the_device_moves_the_tube_by_the_hosts_law(start):
    """The drive law has a host form (drive.py: the recorded tube_z, tube_vz) and a device
    form (walls.wall_motion: the contact kernels); both must give the same motion."""
    import taichi as ti

    from taichi_dem.engine.walls import AnnulusWall, Wall, wall_motion

    d = drive(start)
    times = np.linspace(0.0, 5.0 / F, 101)
    wall = Wall.field(shape=1)
    wall[0] = AnnulusWall((0.0, 0.0), 4e-3, 4.6e-3, 0.0, 0.1, 0.5, 0.1, drive=d).as_struct()
    t_in, s_in, c_in = (ti.field(ti.f64, times.size) for _ in range(3))
    dz, vz = ti.field(ti.f64, times.size), ti.field(ti.f64, times.size)
    t_in.from_numpy(times)
    s_in.from_numpy(np.array([d.phase(t)[0] for t in times]))
    c_in.from_numpy(np.array([d.phase(t)[1] for t in times]))

    @ti.kernel
    def motion():
        for k in range(times.size):
            a, v = wall_motion(wall[0], t_in[k], s_in[k], c_in[k])
            dz[k], vz[k] = a, v[2]

    motion()  # the same law from the same phase: the same bits
    np.testing.assert_array_equal(dz.to_numpy(), [d.offset(t) for t in times])
    np.testing.assert_array_equal(vz.to_numpy(), [d.velocity(t) for t in times])
