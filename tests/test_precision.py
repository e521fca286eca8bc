"""numerics.precision = mixed: velocities, forces, torques and contact history in float32,
positions and arithmetic in float64 (taichi_dem/types.py). The physics must not change."""

import numpy as np
import pytest

from taichi_dem import theory
from taichi_dem.collision import collide
from taichi_dem.constants import derive
from taichi_dem.engine import Engine
from taichi_dem.walls import PlaneWall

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
