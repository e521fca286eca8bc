"""Engine-wide invariants: history across rebuilds, Newton's third law, determinism,
and loud failures for overflow, particles leaving the domain and NaN."""

import numpy as np
import pytest

from taichi_dem.engine.core import Engine
from taichi_dem.engine.neighbors import ContactOverflowError, DomainError
from taichi_dem.engine.walls import PlaneWall
from taichi_dem.experiment.packing import fcc_block
from taichi_dem.model.constants import derive

from conftest import spec_with

N = 300


def box_walls(c, lo, hi):
    mu_s, mu_r = c.mu_s_pw, c.mu_r_pw
    return [PlaneWall((lo[0], 0, 0), (1, 0, 0), mu_s, mu_r), PlaneWall((hi[0], 0, 0), (-1, 0, 0), mu_s, mu_r),
            PlaneWall((0, lo[1], 0), (0, 1, 0), mu_s, mu_r), PlaneWall((0, hi[1], 0), (0, -1, 0), mu_s, mu_r),
            PlaneWall((0, 0, lo[2]), (0, 0, 1), mu_s, mu_r), PlaneWall((0, 0, hi[2]), (0, 0, -1), mu_s, mu_r)]


def dense_cluster(c, seed, speed=0.05, box=40.0):
    """N slightly overlapping spheres in the middle of a closed box, random velocities and
    spins with zero total momentum."""
    d = 2 * c.radius
    lo, hi = np.array([-box * d] * 3), np.array([box * d] * 3)
    x = fcc_block(N, d, (-4 * d, -4 * d), (4 * d, 4 * d), -4 * d, spacing=0.995, jitter=0.002, seed=seed)
    rng = np.random.default_rng(seed)
    v = rng.normal(0, speed, (N, 3))
    v -= v.mean(axis=0)
    w = rng.normal(0, speed / c.radius, (N, 3))
    return x, v, w, (lo, hi)


def make_engine(c, domain, **kw):
    return Engine(c, N, domain, box_walls(c, *domain), skin=0.1 * 2 * c.radius, capacity=24, **kw)


@pytest.mark.gpu_scheme
def test_history_survives_rebuilds():
    c = derive(spec_with())  # a bed under gravity in a tight box: contacts persist
    x, v, w, dom = dense_cluster(c, seed=1, speed=0.1, box=4.5)
    runs = {}
    for label, every in (("every step", 1), ("trigger", None)):
        eng = make_engine(c, dom, rebuild_every=every)
        eng.set_state(x, v, w, consts=c)
        eng.step(1500)
        runs[label] = (eng.get_state(), eng.nlist.rebuilds)
    a, b = runs["every step"][0], runs["trigger"][0]
    assert runs["every step"][1] == 1501 and 2 < runs["trigger"][1] < 200
    assert np.abs(a["contact_history"]).max() > 0  # tangential springs were loaded
    for key in ("x", "v", "w"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-12, atol=1e-18)


@pytest.mark.gpu_scheme
def test_momentum_conserved_without_gravity():
    c = derive(spec_with("gravity=0"))
    x, v, w, dom = dense_cluster(c, seed=2, speed=0.2)
    eng = make_engine(c, dom)
    eng.set_state(x, v, w, consts=c)
    m = eng.state.get()["mass"][:, None]
    p0 = (m * v).sum(axis=0)
    scale = (m * np.abs(v)).sum()
    for _ in range(10):
        eng.step(200)
        s = eng.get_state()
        assert not s["wall_history"].any() and np.abs(s["x"]).max() < 30 * c.radius  # no wall touched
        assert np.abs((m * s["v"]).sum(axis=0) - p0).max() < 1e-14 * scale
    assert (eng.get_state()["contact_count"] > 0).any()


@pytest.mark.gpu_scheme
def test_same_spec_same_seed_bitwise_identical():
    c = derive(spec_with())
    states = []
    for _ in range(2):
        x, v, w, dom = dense_cluster(c, seed=3, box=6.0)
        eng = make_engine(c, dom)
        eng.set_state(x, v, w, consts=c)
        eng.step(800)
        states.append(eng.get_state())
    for key in states[0]:
        assert np.array_equal(states[0][key], states[1][key]), key


def test_contact_overflow_is_loud():
    c = derive(spec_with("gravity=0"))
    x, v, w, dom = dense_cluster(c, seed=4)
    eng = Engine(c, N, dom, skin=0.2 * c.radius, capacity=6)
    with pytest.raises(ContactOverflowError, match="contact_capacity"):
        eng.set_state(x, v, w, consts=c)


def test_leaving_the_domain_and_nan_are_loud():
    c = derive(spec_with("gravity=0"))
    r = c.radius
    eng = Engine(c, 2, ([-10 * r] * 3, [10 * r] * 3), skin=0.2 * r, capacity=4)
    eng.set_state(np.array([[0.0, 0.0, 0.0], [5 * r, 0, 0]]), np.array([[100.0, 0, 0], [0, 0, 0]]), consts=c)
    with pytest.raises(DomainError, match="left the domain"):
        eng.step(100)
    eng.set_state(np.array([[0.0, 0.0, 0.0], [5 * r, 0, 0]]), np.array([[np.nan, 0, 0], [0, 0, 0]]), consts=c)
    with pytest.raises(DomainError, match="non-finite"):
        eng.step(1)


def test_force_refresh_moves_nothing():
    """Forces of the current state (the step kernel with no kick and no drift) change only f
    and t: positions and velocities stay bitwise the same."""
    c = derive(spec_with("gravity=0"))
    x, v, w, domain = dense_cluster(c, seed=3)
    eng = make_engine(c, domain)
    eng.set_state(x, v, w, consts=c)
    before = eng.state.get()
    eng.state.f.fill(0.0)
    eng.refresh_forces()
    after = eng.state.get()
    for key in ("x", "v", "w"):
        np.testing.assert_array_equal(after[key], before[key])
    assert np.abs(after["f"]).max() > 0.0  # the forces are there again


def test_a_wall_is_replaced_only_by_one_of_its_kind():
    c = derive(spec_with())
    lo, hi = np.array([-0.01] * 3), np.array([0.01] * 3)
    eng = Engine(c, 1, (lo, hi), [PlaneWall((0, 0, -0.01), (0, 0, 1), c.mu_s_pw, c.mu_r_pw)],
                 skin=0.2 * c.radius, capacity=4)
    eng.set_wall(0, PlaneWall((0, 0, -0.009), (0, 0, 1), c.mu_s_pw, c.mu_r_pw))
    from taichi_dem.engine.walls import CylinderWall
    with pytest.raises(ValueError, match="wall 0"):
        eng.set_wall(0, CylinderWall((0.0, 0.0), 0.009, c.mu_s_pw, c.mu_r_pw))


def test_state_now_reads_again_whenever_the_state_changes():
    """The run's cached read of the state (VibratedRun.state_now) follows the engine's
    revision, not its step count: a new state or a restored one at the same step count is
    read again, and two reads with nothing between them are one."""
    from types import SimpleNamespace

    from taichi_dem.apps.run import VibratedRun

    c = derive(spec_with("gravity=0"))
    x, v, w, domain = dense_cluster(c, seed=4)
    eng = make_engine(c, domain)
    run = SimpleNamespace(engine=eng, _state=None, _state_revision=None)

    def read():
        return VibratedRun.state_now(run)

    eng.set_state(x, v, w, consts=c)
    first = read()
    assert read() is first
    shifted = x + 0.1 * c.radius
    eng.set_state(shifted, v, w, consts=c)  # another state, at step 0 again
    np.testing.assert_array_equal(read()["x"], eng.state.get()["x"])
    before = read()
    eng.step(1)  # a step alone
    assert read()["steps"] == before["steps"] + 1
    eng.step(19)
    other = eng.get_state()  # a state at step 20 of the shifted start
    eng.set_state(x, v, w, consts=c)
    eng.step(20)
    assert read()["steps"] == 20
    eng.restore(other)  # same step count, another state
    np.testing.assert_array_equal(read()["x"], other["x"])
