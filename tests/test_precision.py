"""numerics.precision = mixed: velocities, forces, torques and contact history in float32 and
the contact law computed in float32; positions, contact geometry and integration in float64
(taichi_dem/engine/types.py, docs/MODEL.md §4). The physics must not change."""

import numpy as np
import pytest

from taichi_dem.engine.core import Engine
from taichi_dem.engine.walls import PlaneWall
from taichi_dem.experiment.impact import collide
from taichi_dem.model import theory
from taichi_dem.model.constants import derive

from conftest import spec_with

MIXED = "numerics.precision=mixed"
SPEEDS = (0.01, 0.03, 0.1, 0.3, 1.0, 2.0, 3.0)


@pytest.mark.gpu_scheme
@pytest.mark.parametrize("partner", ["particle", "wall"])
def test_mixed_restitution_within_half_a_percent_of_the_exact_integral(partner):
    spec = spec_with(MIXED)
    c = derive(spec)
    rho, m_eff = (c.rho_pp, c.mass / 2) if partner == "particle" else (c.rho_pw, c.mass)
    for v in SPEEDS:
        eps = collide(spec, partner, v)["restitution"]
        exact = theory.exact_restitution(v, rho, m_eff, c.damping_normal)
        assert eps == pytest.approx(exact, rel=5e-3), f"{partner} at {v} m/s"


@pytest.mark.gpu_scheme
def test_mixed_elastic_impact_returns_its_energy():
    spec = spec_with(MIXED, "material.restitution=1.0")
    for partner in ("particle", "wall"):
        assert collide(spec, partner, 1.0)["restitution"] == pytest.approx(1.0, abs=1e-3 / 2)  # energy: 1e-3


@pytest.mark.gpu_scheme
def test_mixed_sphere_at_rest_stays_at_rest():
    spec = spec_with(MIXED)
    c = derive(spec)
    r = c.radius
    floor = PlaneWall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), c.mu_s_pw, c.mu_r_pw)
    eng = Engine(c, 1, ([-20 * r, -20 * r, -2 * r], [20 * r, 20 * r, 4 * r]), [floor], skin=0.2 * r,
                 capacity=4, precision="mixed")
    assert eng.state.v.dtype != eng.state.x.dtype  # float32 velocities, float64 positions
    z_eq = r - (c.mass * c.gravity / c.rho_pw) ** (2.0 / 3.0)
    eng.set_state(np.array([[0.0, 0.0, z_eq]]), consts=c)
    eng.step(3000)
    start = eng.state.get()["x"][0].copy()
    eng.step(3000)
    s = eng.state.get()
    chatter = c.mu_r_pw * r * c.mass * c.gravity * c.dt / c.inertia
    assert np.abs(s["x"][0] - start).max() < 1e-9 * r
    assert np.abs(s["v"]).max() < chatter * r and np.abs(s["w"]).max() <= chatter


def test_mixed_halves_the_dynamic_fields():
    c = derive(spec_with())
    box = ([-0.01] * 3, [0.01] * 3)
    full = Engine(c, 1000, box, skin=1e-4).field_bytes()
    mixed = Engine(c, 1000, box, skin=1e-4, precision="mixed").field_bytes()
    assert mixed["state"] < full["state"] and mixed["neighbours"] < full["neighbours"]
    # v, w, f, t: 12 of the state's 18 float64 per particle become float32
    assert full["state"] - mixed["state"] == 1000 * 12 * 4


@pytest.mark.gpu_scheme
def test_mixed_contact_law_computes_in_float32():
    """One head-on pair, no gravity: its normal force is Eq. 3 evaluated in float32 operations
    (on the float64 overlap rounded once) to the bit, and at least one of the states is not
    float64 arithmetic rounded to float32 at the end (the law does not fall back to float64)."""
    spec = spec_with(MIXED)
    c = derive(spec)
    r = c.radius
    eng = Engine(c, 2, ([-4 * r, -4 * r, -4 * r], [4 * r, 4 * r, 4 * r]), skin=0.2 * r, capacity=4,
                 precision="mixed")
    eng.forces.gravity[None] = (0.0, 0.0, 0.0)
    f32 = np.float32
    float64_rounded = []
    for overlap, speed in ((1e-4, 0.3), (3e-4, -0.7), (1e-3, 0.05), (2e-5, 1.9), (7e-4, -0.2)):
        dist = 2 * r - overlap * r
        eng.set_state(np.array([[0.0, 0.0, 0.0], [dist, 0.0, 0.0]]),
                      v=np.array([[speed, 0.0, 0.0], [0.0, 0.0, 0.0]]), consts=c)
        fx = eng.state.get()["f"][1, 0]  # on the second particle, along +x: +F_n
        delta, vn = (r + r) - dist, -f32(speed)  # overlap in float64; v_b - v_a along en
        k_n = f32(c.hertz_factor) * np.sqrt(f32(0.5 * r) * f32(delta))
        expected = max(f32(0.0), k_n * f32(delta) + f32(1.5) * f32(c.damping_normal) * k_n * -vn)
        assert fx == expected, (overlap, speed)
        root64 = np.sqrt(0.5 * r * delta)
        exact = max(0.0, c.hertz_factor * root64 * delta + 1.5 * c.damping_normal * c.hertz_factor * root64 * speed)
        float64_rounded.append(fx == f32(exact))
    assert not all(float64_rounded)
