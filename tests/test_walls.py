"""Wall primitives: the tube's faces and rims, the silo's side, the moving rim, periodic
boundaries."""

import math

import numpy as np
import pytest

from taichi_dem.engine.core import Engine
from taichi_dem.engine.domain import Domain
from taichi_dem.engine.walls import AnnulusWall, CylinderWall, PlaneWall
from taichi_dem.model.constants import derive
from taichi_dem.model.drive import Drive

from conftest import spec_with

R_IN, R_OUT, Z_LO, Z_HI = 4.0e-3, 4.6e-3, 0.0, 0.02


def single(c, walls, lo=(-0.01, -0.01, -0.005), hi=(0.01, 0.01, 0.03)):
    return Engine(c, 1, (lo, hi), walls, skin=0.2 * c.radius, capacity=4)


def tube(c, amp=0.0, omega=0.0):
    return AnnulusWall((0.0, 0.0), R_IN, R_OUT, Z_LO, Z_HI, c.mu_s_pw, c.mu_r_pw, drive=Drive(a_sin=amp, omega=omega))


D0 = 2e-6  # imposed overlap [m]
S = math.sqrt(0.5)


@pytest.mark.parametrize("where, position, normal", [
    ("inner face", lambda r: (R_IN - r + D0, 0.0, 0.01), (-1.0, 0.0, 0.0)),
    ("outer face", lambda r: (0.0, R_OUT + r - D0, 0.01), (0.0, 1.0, 0.0)),
    ("lower rim", lambda r: (0.5 * (R_IN + R_OUT), 0.0, Z_LO - r + D0), (0.0, 0.0, -1.0)),
    ("upper rim", lambda r: (-0.5 * (R_IN + R_OUT), 0.0, Z_HI + r - D0), (0.0, 0.0, 1.0)),
    ("inner lower edge", lambda r: (R_IN - S * (r - D0), 0.0, Z_LO - S * (r - D0)), (-S, 0.0, -S)),
    ("outer lower edge", lambda r: (R_OUT + S * (r - D0), 0.0, Z_LO - S * (r - D0)), (S, 0.0, -S)),
])
def test_tube_contact_normal_and_force(where, position, normal):
    c = derive(spec_with("gravity=0"))
    eng = single(c, [tube(c)])
    eng.set_state(np.array([position(c.radius)]), consts=c)
    f = eng.state.f.to_numpy()[0]
    expected = c.rho_pw * D0**1.5  # elastic Hertz at rest (docs/MODEL.md §2)
    assert np.linalg.norm(f) == pytest.approx(expected, rel=1e-6), where
    np.testing.assert_allclose(f / np.linalg.norm(f), normal, atol=1e-9)


def test_no_contact_just_outside_each_face():
    c = derive(spec_with("gravity=0"))
    eng = single(c, [tube(c)])
    r = c.radius
    for p in ((R_IN - r - D0, 0, 0.01), (R_OUT + r + D0, 0, 0.01), (4.3e-3, 0, Z_LO - r - D0),
              (R_IN - S * (r + D0), 0, Z_LO - S * (r + D0))):
        eng.set_state(np.array([p]), consts=c)
        assert not eng.state.f.to_numpy().any(), p


def test_silo_side_wall_pushes_inward():
    c = derive(spec_with("gravity=0"))
    radius = 0.01
    eng = single(c, [CylinderWall((0.0, 0.0), radius, c.mu_s_pw, c.mu_r_pw)],
                 (-0.012, -0.012, -0.01), (0.012, 0.012, 0.01))
    p = (radius - c.radius + D0) * np.array([0.6, 0.8, 0.0])
    eng.set_state(p[None, :], consts=c)
    f = eng.state.f.to_numpy()[0]
    assert np.linalg.norm(f) == pytest.approx(c.rho_pw * D0**1.5, rel=1e-6)
    np.testing.assert_allclose(f / np.linalg.norm(f), [-0.6, -0.8, 0.0], atol=1e-9)


def test_silo_side_wall_no_contact_just_inside_and_on_the_axis():
    c = derive(spec_with("gravity=0"))
    radius = 0.01
    eng = single(c, [CylinderWall((0.0, 0.0), radius, c.mu_s_pw, c.mu_r_pw)],
                 (-0.012, -0.012, -0.01), (0.012, 0.012, 0.01))
    for p in ((radius - c.radius - D0) * np.array([0.6, 0.8, 0.0]), np.zeros(3)):
        eng.set_state(p[None, :], consts=c)
        assert not eng.state.f.to_numpy().any(), p


def test_centre_inside_the_tube_wall_is_pushed_out_through_the_nearest_face():
    c = derive(spec_with("gravity=0"))
    eng = single(c, [tube(c)])
    depth = 0.1e-3  # centre 0.1 mm inside the inner face
    eng.set_state(np.array([[R_IN + depth, 0.0, 0.01]]), consts=c)
    f = eng.state.f.to_numpy()[0]
    assert f[0] == pytest.approx(-c.rho_pw * (c.radius + depth) ** 1.5, rel=1e-6)  # toward the axis
    assert f[1] == 0.0 and f[2] == 0.0


@pytest.mark.parametrize("start", ["sine", "rest_lowest", "ramp"])
def test_particle_on_the_oscillating_rim_follows_it(start):
    c = derive(spec_with())
    amp, freq = 1.0e-3, 10.0  # Gamma = A w^2 / g = 0.40: the particle must not lift off
    vib = spec_with(f"vibration.amplitude={amp}", f"vibration.start={start}", "vibration.ramp_periods=0.5").vibration
    drive = Drive.of(vib)
    eng = single(c, [AnnulusWall((0.0, 0.0), R_IN, R_OUT, Z_LO, Z_HI, c.mu_s_pw, c.mu_r_pw, drive=drive)])
    z_eq = Z_HI + c.radius - (c.mass * c.gravity / c.rho_pw) ** (2.0 / 3.0)
    eng.set_state(np.array([[0.5 * (R_IN + R_OUT), 0.0, z_eq]]), consts=c)
    # start in phase: move with the rim's velocity at t = 0
    eng.state.v.from_numpy(np.array([[0.0, 0.0, drive.velocity(0.0)]]))
    gaps, vel_err = [], []
    for _ in range(50):
        eng.step(int(0.002 / c.dt))
        z_rim = Z_HI + drive.offset(eng.time)  # the device follows the host's law
        s = eng.state.get()
        gaps.append(s["x"][0, 2] - z_rim)
        vel_err.append(s["v"][0, 2] - drive.velocity(eng.time))
    # it stays on the rim: the gap is R minus an overlap that breathes with the
    # acceleration (well under 1% of R), and it moves with the rim
    assert np.ptp(gaps) < 0.01 * c.radius and min(gaps) > 0.98 * c.radius and max(gaps) < c.radius
    assert np.abs(vel_err).max() < 0.02 * drive.peak_speed
    assert eng.time > 0.99 / freq  # a whole period


def periodic_pair_engine(c, lx=0.01):
    dom = Domain((-lx / 2, -lx / 2, -0.005), (lx / 2, lx / 2, 0.005), (True, True, False))
    return Engine(c, 2, dom, [], skin=0.2 * c.radius, capacity=4), lx


def test_periodic_contact_across_the_boundary():
    c = derive(spec_with("gravity=0"))
    eng, lx = periodic_pair_engine(c)
    r = c.radius
    # two spheres touching across x = +-lx/2 with overlap D0
    x = np.array([[-lx / 2 + r - D0 / 2, 0.0, 0.0], [lx / 2 - r + D0 / 2, 0.0, 0.0]])
    eng.set_state(x, consts=c)
    f = eng.state.f.to_numpy()
    assert f[0, 0] == pytest.approx(c.rho_pp * D0**1.5, rel=1e-6)  # pushed toward +x
    assert np.array_equal(f[0], -f[1])


def test_periodic_pair_crosses_the_boundary_like_an_interior_pair():
    c = derive(spec_with("gravity=0"))
    r = c.radius
    runs = []
    for y0 in (0.01 / 2 - 3 * r, -3 * r):  # across the y boundary / in the interior
        eng, lx = periodic_pair_engine(c)
        # a touching pair drifting in y at 1 m/s, compressed and spinning
        x = np.array([[0.0, y0, 0.0], [2 * r - 4 * D0, y0 + 0.2 * r, 0.0]])
        v = np.array([[0.0, 1.0, 0.0], [-0.02, 1.0, 0.01]])
        w = np.array([[0.0, 0.0, 50.0], [10.0, 0.0, 0.0]])
        eng.set_state(x, v, w, consts=c)
        rel, touching = [], []
        for _ in range(60):
            eng.step(20)
            s = eng.state.get()
            assert np.all(np.abs(s["x"][:, :2]) <= lx / 2)  # wrapped into the cell
            d = s["x"][1] - s["x"][0]
            d[1] -= lx * round(d[1] / lx)
            rel.append(np.concatenate([d, s["v"][1] - s["v"][0], s["w"].ravel()]))
            touching.append(np.linalg.norm(d) < 2 * r)
        runs.append((np.array(rel), touching, s["x"][0, 1]))
    (a, ta, y_a), (b, tb, y_b) = runs
    assert y_a < 0 < y_b  # the first pair crossed the boundary (wrapped), the second did not
    assert ta == tb and ta[0]  # the contact exists and lives equally long in both
    np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-12)


def test_a_wall_of_an_unregistered_kind_is_refused_when_the_engine_is_built(paper_spec):
    """No kind falls through to another kind's code: an engine refuses a wall class that is
    not in WALL_KINDS, and one whose kind code names another class."""
    from dataclasses import dataclass

    from taichi_dem.engine.walls import WALL_KINDS

    c = derive(paper_spec)

    @dataclass
    class SphereWall(PlaneWall):  # a new shape, not registered
        kind = 99

    box = ((-0.01, -0.01, -0.01), (0.01, 0.01, 0.01))
    with pytest.raises(ValueError, match="not a registered wall kind"):
        Engine(c, 1, box, [SphereWall((0, 0, 0), (0, 0, 1), 0.5, 0.1)], skin=1e-4)

    @dataclass
    class Impostor(PlaneWall):  # claims the cylinder's code with the plane's function
        kind = CylinderWall.kind

    with pytest.raises(ValueError, match="not a registered wall kind"):
        Engine(c, 1, box, [Impostor((0, 0, 0), (0, 0, 1), 0.5, 0.1)], skin=1e-4)
    assert set(WALL_KINDS) == {PlaneWall.kind, CylinderWall.kind, AnnulusWall.kind}


def test_every_wall_kind_brings_contact_and_outline():
    """Each registered kind has its data (model/wall_shapes.py) and its device contact
    (engine/walls.py CONTACTS) under the same code, and no contact lacks its kind."""
    from taichi_dem.engine.walls import CONTACTS, WALL_KINDS

    assert set(CONTACTS) == set(WALL_KINDS)
    for code, cls in WALL_KINDS.items():
        assert cls.kind == code and callable(CONTACTS[code]) and callable(cls.outline) and callable(cls.as_struct)
    tube = AnnulusWall((0.0, 0.0), R_IN, R_OUT, Z_LO, Z_HI, 0.5, 0.1)
    rects = tube.outline(0.01)
    assert len(rects) == 2 and {round(abs(x), 9) for x, _ in rects[1]} == {round(R_IN, 9), round(R_OUT, 9)}
