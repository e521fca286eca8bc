"""The contact network (taichi_dem/recording/contact_network.py): a settled bed's wall forces carry
its weight, every touching pair is listed once with the law's force, and taking the
network changes nothing of the run."""

import numpy as np
import pytest

from taichi_dem.experiment.filling import fill
from taichi_dem.experiment.system import build_engine, set_vibration
from taichi_dem.model.constants import derive
from taichi_dem.model.spec import load_spec
from taichi_dem.recording.contact_network import ContactNetwork

from conftest import TINY

SETTLE_STEPS = 6000  # after the filling's settling: the bed's kinetic energy falls below 1e-9 J


def settled(cache_dir, frictionless_silo=False):
    """The tiny system's poured bed (the session's cached packing), tube still, after
    SETTLE_STEPS more steps; with ``frictionless_silo``, the silo's floor and side wall lose
    their friction first (control a, no drive)."""
    spec = load_spec(TINY, ["controls.frictionless_silo=both", "vibration.amplitude=0"] if frictionless_silo else [])
    c = derive(spec)
    start = fill(spec, cache_dir)
    eng = build_engine(spec, vibrating=False, consts=c)
    eng.restore({**start, "steps": np.int64(0), "last_rebuild": np.int64(0)})
    if frictionless_silo:
        set_vibration(eng, spec, c, on=True)  # the control's walls; the drive's amplitude is 0
    eng.refresh_forces()
    eng.step(SETTLE_STEPS)
    return spec, eng


@pytest.fixture(scope="module")
def frictional(cache_dir):
    spec, eng = settled(cache_dir)
    return spec, eng, ContactNetwork(eng)


def jammed(seed=4):
    """A block of 600 spheres on a jittered simple cubic lattice of spacing 0.99 d above the
    floor, moving at random (no pouring: cheap on any backend), in the tiny system."""
    spec = load_spec(TINY)
    c = derive(spec)
    d = spec.particles.diameter
    rng = np.random.default_rng(seed)
    g = np.arange(-4, 4) * 0.99 * d
    X, Y, Z = np.meshgrid(g, g, spec.silo.bottom + 0.55 * d + np.arange(10) * 0.99 * d, indexing="ij")
    x = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1)[:600] + rng.uniform(-0.003, 0.003, (600, 3)) * d
    eng = build_engine(spec, n=len(x), vibrating=False, consts=c)
    eng.set_state(x, v=rng.normal(0, 0.05, x.shape), consts=c)
    eng.step(20)
    return spec, eng


def test_wall_forces_carry_the_weight_of_a_settled_bed(frictional):
    """Vertical balance: the walls' forces (floor, side wall's friction, tube) sum to the weight,
    within 2 %: the settling bed's residual motion (kinetic energy below 1e-3 of its weight
    times d) leaves accelerations of about a per cent of g (measured: 0.1-0.4 % on the CPU's
    pour, 1.2 % on Vulkan's)."""
    spec, eng, net = frictional
    st = eng.get_state()
    out = net.take(st)
    weight = st["mass"].sum() * spec.gravity
    assert 0.5 * (st["mass"] * (st["v"] ** 2).sum(1)).sum() < 1e-3 * weight * spec.particles.diameter
    assert out["wall_force"][:, 2].sum() == pytest.approx(weight, rel=0.02)
    assert out["wall_normal_force"][out["wall_index"] == 0].sum() > 0.5 * weight  # the floor carries most


def test_floor_alone_carries_the_weight_with_a_frictionless_silo(cache_dir):
    """Control a's walls: the floor's normal forces carry the weight but what the tube's wall,
    still frictional, holds (1.5 % here) and the residual motion; within 3 %."""
    spec, eng = settled(cache_dir, frictionless_silo=True)
    st = eng.get_state()
    out = ContactNetwork(eng).take(st)
    weight = st["mass"].sum() * spec.gravity
    floor, side = out["wall_index"] == 0, out["wall_index"] == 1
    assert out["wall_normal_force"][floor].sum() == pytest.approx(weight, rel=0.03)
    np.testing.assert_allclose(out["wall_tangential_force"][floor | side], 0.0, atol=1e-12)
    np.testing.assert_allclose(out["wall_force"][floor][:, 2], out["wall_normal_force"][floor], rtol=1e-12)


@pytest.mark.gpu_scheme
def test_pairs_listed_once_with_the_laws_force():
    spec, eng = jammed()
    net = ContactNetwork(eng)
    st = eng.get_state()
    out = net.take(st)
    i, j = out["pair_i"], out["pair_j"]
    assert np.all(i < j) and len(set(zip(i, j))) == len(i)  # each pair once
    assert len(i) * 2 == eng.contact_counts(st).sum()  # every touching pair
    d = np.linalg.norm(st["x"][j] - st["x"][i], axis=1)
    delta = st["radius"][i] + st["radius"][j] - d
    assert np.all(delta > 0)
    c = derive(spec)
    # docs/MODEL.md Eq. 3: F_n = max(0, k_n delta + (3/2) A_n k_n d(delta)/dt), k_n = rho sqrt(R_eff delta)
    en = (st["x"][j] - st["x"][i]) / d[:, None]
    k_n = c.hertz_factor * np.sqrt(0.5 * st["radius"][i] * delta)
    delta_dot = -np.einsum("ij,ij->i", st["v"][j] - st["v"][i], en)
    law = np.maximum(0.0, k_n * delta + 1.5 * c.damping_normal * k_n * delta_dot)
    np.testing.assert_allclose(out["pair_normal_force"], law, rtol=1e-9, atol=1e-12 * law.max())
    assert np.all(out["pair_tangential_force"] <= spec.friction.particle_particle.sliding
                  * out["pair_normal_force"] * (1 + 1e-9) + 1e-15)  # Coulomb


@pytest.mark.gpu_scheme
def test_taking_the_network_changes_nothing():
    """150 steps with the network taken every 50, then the same 150 from the same state without."""
    _, eng = jammed()
    start = eng.get_state()
    net = ContactNetwork(eng)
    for _ in range(3):
        eng.step(50)
        net.take(eng.get_state())
    sb = eng.get_state()
    eng.restore(start)  # bitwise continuation (tests/test_run.py's kill and resume)
    eng.step(150)
    sa = eng.get_state()
    for key in ("x", "v", "w", "contact_history", "wall_history"):
        assert np.array_equal(sa[key], sb[key]), key
