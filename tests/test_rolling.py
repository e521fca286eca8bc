"""Rolling resistance (PHYSICS.md §2, directional constant torque, model A) on a plane."""

import numpy as np
import pytest

from taichi_dem.constants import derive
from taichi_dem.engine import Engine
from taichi_dem.walls import PlaneWall


def sphere_on_floor(c):
    r = c.radius
    floor = PlaneWall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), c.mu_s_pw, c.mu_r_pw)
    eng = Engine(c, 1, ([-20 * r, -20 * r, -2 * r], [20 * r, 20 * r, 4 * r]), [floor],
                 skin=0.2 * r, capacity=4)
    z_eq = r - (c.mass * c.gravity / c.rho_pw) ** (2.0 / 3.0)  # static Hertz overlap
    return eng, z_eq


def test_rolling_sphere_decelerates_at_five_sevenths_mu_r_g(paper_spec):
    c = derive(paper_spec)
    eng, z_eq = sphere_on_floor(c)
    v0 = 0.05
    eng.set_state(np.array([[0.0, 0.0, z_eq]]), np.array([[v0, 0.0, 0.0]]),
                  np.array([[0.0, v0 / c.radius, 0.0]]), consts=c)
    t, vx, wy = [], [], []
    for _ in range(40):
        eng.step(100)
        s = eng.state.get()
        t.append(eng.time)
        vx.append(s["v"][0, 0])
        wy.append(s["w"][0, 1])
    slope = np.polyfit(t, vx, 1)[0]
    assert slope == pytest.approx(-5.0 / 7.0 * c.mu_r_pw * c.gravity, rel=0.01)
    # it rolls without slipping all along
    np.testing.assert_allclose(np.array(wy) * c.radius, vx, rtol=1e-3)


def test_sphere_at_rest_stays_at_rest(paper_spec):
    c = derive(paper_spec)
    eng, z_eq = sphere_on_floor(c)
    x0 = np.array([[0.0, 0.0, z_eq]])
    eng.set_state(x0, w=np.array([[0.0, 1.0, 0.0]]), consts=c)  # a small spin to stop
    eng.step(3000)
    start = eng.state.get()["x"][0].copy()
    # model A's chatter: omega flips sign each step with amplitude ~ mu_r R F_n dt / I
    chatter = c.mu_r_pw * c.radius * c.mass * c.gravity * c.dt / c.inertia
    w_max, v_max = 0.0, 0.0
    for _ in range(2000):
        eng.step(1)
        s = eng.state.get()
        w_max = max(w_max, np.abs(s["w"]).max())
        v_max = max(v_max, np.abs(s["v"]).max())
    drift = np.abs(eng.state.get()["x"][0] - start).max()
    assert w_max <= chatter
    assert v_max <= chatter * c.radius
    assert drift < 1e-3 * chatter * c.radius * 2000 * c.dt  # no net creep from the chatter
