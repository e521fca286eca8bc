"""Single impacts through the engine's kernels against exact theory (docs/MODEL.md §2–3)."""

import numpy as np
import pytest

from taichi_dem.experiment.impact import collide
from taichi_dem.model import theory
from taichi_dem.model.constants import derive

from conftest import spec_with

pytestmark = pytest.mark.gpu_scheme  # also run on Vulkan (tests/test_vulkan.py)

SPEEDS = (0.01, 0.03, 0.1, 0.3, 1.0, 2.0, 3.0)


def partner_mass_stiffness(c, partner):
    return (c.rho_pp, c.mass / 2) if partner == "particle" else (c.rho_pw, c.mass)


def test_restitution_at_reference_speed(paper_spec):
    out = collide(paper_spec, "particle", 1.0)
    assert out["restitution"] == pytest.approx(paper_spec.material.restitution, rel=0.01)


@pytest.mark.parametrize("partner", ["particle", "wall"])
def test_restitution_matches_exact_collision_integral(paper_spec, partner):
    c = derive(paper_spec)
    rho, m_eff = partner_mass_stiffness(c, partner)
    for v in SPEEDS:
        engine = collide(paper_spec, partner, v)["restitution"]
        exact = theory.exact_restitution(v, rho, m_eff, c.damping_normal)
        assert engine == pytest.approx(exact, rel=5e-3), f"{partner} at {v} m/s"


CONSTANT_SPEEDS = (0.01, 0.1, 1.0, 3.0)  # the speeds of the single-impact table (docs/MODEL.md §3b)


@pytest.mark.parametrize("partner", ["particle", "wall"])
@pytest.mark.parametrize("eps", [0.5, 0.8])
def test_constant_restitution_damping_is_speed_independent(partner, eps):
    """Eq. 3b: ε is the spec's at every speed, for pairs and walls alike (within 1 % at the
    run's Δt = t_col/30; the rest is the time step's, which falls to 0.1 % at t_col/120, where
    the engine meets the exact integral with ζ); the viscoelastic law on the same spec is not
    speed-independent (its ε falls with speed), so a fallback to Eq. 3 fails."""
    spec = spec_with("contact.damping=constant_restitution", f"material.restitution={eps}")
    c = derive(spec)
    rho, m_eff = partner_mass_stiffness(c, partner)
    measured = [collide(spec, partner, v)["restitution"] for v in CONSTANT_SPEEDS]
    for v, e in zip(CONSTANT_SPEEDS, measured):
        assert e == pytest.approx(eps, rel=0.01), f"{partner} at {v} m/s"
    assert max(measured) - min(measured) < 0.01 * eps
    fine = spec.model_copy(update={"numerics": spec.numerics.model_copy(update={"dt_fraction": 120.0})})
    for v in (0.01, 3.0):
        exact = theory.exact_restitution(v, rho, m_eff, 0.0, c.damping_restitution)
        assert collide(fine, partner, v)["restitution"] == pytest.approx(exact, rel=1e-3), f"{partner} at {v} m/s"
    visco = [collide(spec_with(f"material.restitution={eps}"), partner, v)["restitution"] for v in (0.01, 3.0)]
    assert visco[0] - visco[1] > 0.05


def test_constant_restitution_damping_of_liggghts():
    """ζ of LIGGGHTS's hertz model, 2 √(5/6) |β| √(3/2) with β = ln e/√(ln² e + π²)
    (S_n = (3/2) k_n), gives ε = 0.5503 for its nominal e = 0.5 (docs/MODEL.md §3b)."""
    beta = abs(np.log(0.5)) / np.sqrt(np.log(0.5) ** 2 + np.pi**2)
    zeta = 2.0 * np.sqrt(5.0 / 6.0) * beta * np.sqrt(1.5)
    assert theory.exact_restitution(1.0, 1.0, 1.0, 0.0, zeta) == pytest.approx(0.55028, abs=1e-4)
    spec = spec_with("contact.damping=constant_restitution", "material.restitution=0.55028")
    assert derive(spec).damping_restitution == pytest.approx(zeta, rel=1e-3)


@pytest.mark.parametrize("partner", ["particle", "wall"])
def test_elastic_limit_is_hertz(partner):
    spec = spec_with("material.restitution=1")
    c = derive(spec)
    assert c.damping_normal == 0.0
    rho, m_eff = partner_mass_stiffness(c, partner)
    for v in (0.01, 1.0, 3.0):
        out = collide(spec, partner, v)
        assert out["contact_time"] == pytest.approx(theory.hertz_contact_time(v, rho, m_eff), rel=0.01)
        assert out["max_overlap"] == pytest.approx(theory.hertz_max_overlap(v, rho, m_eff), rel=0.01)


def test_elastic_energy_returned():
    # Velocity Verlet at dt = t_col/30 returns the kinetic energy of a head-on
    # particle-particle impact at v_ref to < 1e-4 (measured 3.9e-5). The error is second
    # order in dt; at dt = t_col/60 every case here is below 1e-4 (measured <= 3.3e-5;
    # a wall impact at 3 m/s with dt = t_col/30 measured 4.6e-4).
    out = collide(spec_with("material.restitution=1"), "particle", 1.0)
    assert abs(out["restitution"] ** 2 - 1.0) < 1e-4
    fine = spec_with("material.restitution=1", "numerics.dt_fraction=60")
    for partner in ("particle", "wall"):
        for v in (0.01, 1.0, 3.0):
            assert abs(collide(fine, partner, v)["restitution"] ** 2 - 1.0) < 1e-4, (partner, v)


@pytest.mark.parametrize("vt, omega", [(5.0, 0.0), (8.0, -3000.0), (4.0, 2000.0)])
def test_oblique_wall_impact_gross_sliding(vt, omega):
    # rigid-body Coulomb theory has no rolling resistance: switch it off for this check
    spec = spec_with("friction.particle_wall.rolling=0")
    c = derive(spec)
    out = collide(spec, "wall", 1.0, vt, omega)
    expected = theory.sliding_impact(vt, omega, 1.0 * (1.0 + out["restitution"]), c.mu_s_pw, c.radius)
    assert expected["gross_sliding"]
    assert out["vt_out"] == pytest.approx(expected["vt_out"], rel=1e-3)
    assert out["omega_out"] == pytest.approx(expected["omega_out"], rel=1e-2)
    assert out["max_friction_ratio"] <= 1.0 + 1e-12


@pytest.mark.parametrize("partner", ["particle", "wall"])
def test_coulomb_bound_holds_in_sticking_impacts(paper_spec, partner):
    for vt, omega in ((0.3, 0.0), (1.0, 500.0), (0.1, -800.0)):
        out = collide(paper_spec, partner, 1.0, vt, omega)
        assert 0.0 < out["max_friction_ratio"] <= 1.0 + 1e-12


def test_rolling_resistance_slows_spin_in_impact(paper_spec):
    # with rolling friction on, the spin gained is smaller than Coulomb theory alone gives
    c = derive(paper_spec)
    out = collide(paper_spec, "wall", 1.0, 5.0)
    coulomb = theory.sliding_impact(5.0, 0.0, 1.0 + out["restitution"], c.mu_s_pw, c.radius)
    assert out["vt_out"] == pytest.approx(coulomb["vt_out"], rel=1e-3)
    assert 0.8 * coulomb["omega_out"] < out["omega_out"] < 0.97 * coulomb["omega_out"]
    assert np.isfinite(out["contact_time"])
