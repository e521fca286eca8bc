"""Rolling resistance (docs/MODEL.md §2, directional constant torque, model A) on a plane."""

import numpy as np
import pytest

from taichi_dem.engine.core import Engine
from taichi_dem.engine.walls import PlaneWall
from taichi_dem.model.constants import derive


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


# -- model C: the elastic-plastic spring-dashpot (contact.rolling = spring_dashpot) ----------

import taichi as ti  # noqa: E402

from taichi_dem.engine.contact_law import ContactLaw  # noqa: E402

from conftest import spec_with  # noqa: E402


def spring_dashpot(damping=0.0):
    spec = spec_with("contact.rolling=spring_dashpot", f"contact.rolling_damping={damping}")
    return spec, derive(spec), ContactLaw.of(spec)


@ti.data_oriented
class RollingProbe:
    """One sphere-wall contact held at a fixed overlap and a fixed relative spin: the law's
    rolling torque over ``steps`` steps (the history carried from step to step)."""

    def __init__(self, law, steps):
        self.law, self.steps = law, steps
        self.torque = ti.Vector.field(3, ti.f64, steps)
        self.hist = ti.Vector.field(law.history_width, ti.f64, ())

    @ti.kernel
    def run(self, delta: ti.f64, spin: ti.f64, r: ti.f64, mass: ti.f64, inertia: ti.f64, mu_r: ti.f64,
            dt: ti.f64):
        en = ti.Vector([0.0, 0.0, -1.0])
        w = ti.Vector([0.0, spin, 0.0])
        ti.loop_config(serialize=True)
        for k in range(self.steps):
            record = self.law.record(en=en, delta=delta, vc=ti.Vector([0.0, 0.0, 0.0]), w_rel=w, r_i=r,
                                     r_j=0.0, r_eff=r, m_eff=mass, i_eff=inertia, mu_s=0.0, mu_r=mu_r,
                                     dt=dt, inv_dt=1.0 / dt)
            _fn, _ft, mr, h = self.law.force(record, self.hist[None])
            self.hist[None] = h
            self.torque[k] = mr


def test_spring_dashpot_torque_grows_as_a_spring_then_holds_at_the_limit():
    spec, c, law = spring_dashpot()
    law.set_constants(c)
    r = c.radius
    delta = 1e-3 * r
    spin = 20.0  # rad/s about y
    probe = RollingProbe(law, 400)
    probe.run(delta, spin, r, c.mass, c.inertia, c.mu_r_pw, c.dt)
    m = probe.torque.to_numpy()[:, 1]
    k_n = c.hertz_factor * np.sqrt(r * delta)  # secant Hertz stiffness rho sqrt(delta)
    k_r = c.rolling_stiffness * k_n * (c.mu_r_pw * r) ** 2
    limit = c.mu_r_pw * r * k_n * delta  # mu_r R_eff F_el
    steps = np.arange(1, 401)
    spring = -k_r * spin * c.dt * steps
    below = np.abs(spring) < limit
    assert below.sum() > 20 and (~below).sum() > 20  # the probe sees both regimes
    np.testing.assert_allclose(m[below], spring[below], rtol=1e-12)
    np.testing.assert_allclose(m[~below], -limit, rtol=1e-12)
    assert np.allclose(probe.torque.to_numpy()[:, [0, 2]], 0.0)


def test_spring_dashpot_damping_acts_below_the_limit_only():
    spec, c, law = spring_dashpot(damping=0.5)
    law.set_constants(c)
    r, delta, spin = c.radius, 1e-3 * c.radius, 20.0
    probe = RollingProbe(law, 400)
    probe.run(delta, spin, r, c.mass, c.inertia, c.mu_r_pw, c.dt)
    m = probe.torque.to_numpy()[:, 1]
    k_n = c.hertz_factor * np.sqrt(r * delta)
    k_r = c.rolling_stiffness * k_n * (c.mu_r_pw * r) ** 2
    limit = c.mu_r_pw * r * k_n * delta
    spring = -k_r * spin * c.dt * np.arange(1, 401)
    below = np.abs(spring) < limit
    dashpot = -2.0 * 0.5 * np.sqrt(c.inertia * k_r) * spin
    np.testing.assert_allclose(m[below], spring[below] + dashpot, rtol=1e-12)
    np.testing.assert_allclose(m[~below], -limit, rtol=1e-12)


def test_spring_dashpot_rolling_sphere_decelerates_at_five_sevenths_mu_r_g():
    spec, c, law = spring_dashpot()
    r = c.radius
    floor = PlaneWall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), c.mu_s_pw, c.mu_r_pw)
    eng = Engine(c, 1, ([-20 * r, -20 * r, -2 * r], [20 * r, 20 * r, 4 * r]), [floor],
                 skin=0.2 * r, capacity=4, law=law)
    z_eq = r - (c.mass * c.gravity / c.rho_pw) ** (2.0 / 3.0)
    v0 = 0.05
    eng.set_state(np.array([[0.0, 0.0, z_eq]]), np.array([[v0, 0.0, 0.0]]),
                  np.array([[0.0, v0 / r, 0.0]]), consts=c)
    t, vx = [], []
    for _ in range(40):
        eng.step(100)
        t.append(eng.time)
        vx.append(eng.state.get()["v"][0, 0])
    slope = np.polyfit(t[5:], vx[5:], 1)[0]  # once the spring is at its limit
    assert slope == pytest.approx(-5.0 / 7.0 * c.mu_r_pw * c.gravity, rel=0.01)


def test_spring_dashpot_sphere_at_rest_has_no_chatter():
    """Model A's sign-flip chatter (test_sphere_at_rest_stays_at_rest) is absent: a spin is
    stopped by the spring, the sphere rocks elastically, the dashpot damps the rocking, and
    the sphere comes to rest far below model A's chatter level, without creep."""
    spec, c, law = spring_dashpot(damping=1.0)
    r = c.radius
    floor = PlaneWall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), c.mu_s_pw, c.mu_r_pw)
    eng = Engine(c, 1, ([-20 * r, -20 * r, -2 * r], [20 * r, 20 * r, 4 * r]), [floor],
                 skin=0.2 * r, capacity=4, law=law)
    z_eq = r - (c.mass * c.gravity / c.rho_pw) ** (2.0 / 3.0)
    eng.set_state(np.array([[0.0, 0.0, z_eq]]), w=np.array([[0.0, 1.0, 0.0]]), consts=c)
    eng.step(30000)
    start = eng.state.get()["x"][0].copy()
    chatter = c.mu_r_pw * r * c.mass * c.gravity * c.dt / c.inertia
    w_max = 0.0
    for _ in range(200):
        eng.step(10)
        w_max = max(w_max, np.abs(eng.state.get()["w"]).max())
    assert w_max < 0.1 * chatter
    assert np.abs(eng.state.get()["x"][0] - start).max() < 1e-6 * r


def test_the_spec_offers_exactly_the_registered_sub_models():
    import typing

    from taichi_dem.engine.contact_models import KINDS, MODELS
    from taichi_dem.model.spec import Contact

    for kind in KINDS:
        assert set(typing.get_args(Contact.model_fields[kind].annotation)) == set(MODELS[kind])
    with pytest.raises(ValueError, match="contact.rolling"):
        ContactLaw(rolling="model_z")
