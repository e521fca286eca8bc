"""Derived constants (docs/MODEL.md §2–4) and the exact theory against docs/MODEL.md §6."""

import pytest

from taichi_dem.model import theory
from taichi_dem.model.constants import derive, invert_pade, pade_restitution


def rel(a, b):
    return abs(a / b - 1.0)


def test_reference_values(paper_spec):
    c = derive(paper_spec)
    assert rel(c.mass, 2.8274e-7) < 1e-4
    assert rel(c.rho_pp, 8.7093e4) < 1e-4
    assert rel(c.damping_normal, 9.047e-6) < 1e-4
    assert rel(c.kt_factor, 9.143e6) < 1e-4
    assert rel(c.damping_tangential, 96.50) < 1e-4
    # docs/MODEL.md §4's formula gives 6.1907e-5 s (the exact elastic Hertz integral agrees to
    # 1e-5); §6 lists 6.175e-5 s, 0.25% lower. Both within 0.5%.
    assert rel(c.t_col, 6.175e-5) < 5e-3
    assert rel(c.t_col, theory.hertz_contact_time(1.0, c.rho_pp, c.mass / 2)) < 1e-4
    assert c.dt == pytest.approx(c.t_col / 30)
    assert rel(0.1 / c.dt, 48600) < 5e-3


def test_pade_inversion_round_trip():
    for eps in (0.05, 0.3, 0.5, 0.9, 0.999):
        assert pade_restitution(invert_pade(eps)) == pytest.approx(eps, abs=1e-12)
    assert invert_pade(1.0) == 0.0


def test_exact_collision_integral_reproduces_reference(paper_spec):
    c = derive(paper_spec)
    m_pp = c.mass / 2
    for v, ref in ((0.1, 0.6266), (0.5, 0.5373), (1.0, 0.4969)):
        assert theory.exact_restitution(v, c.rho_pp, m_pp, c.damping_normal) == pytest.approx(ref, abs=6e-5)
    assert theory.exact_restitution(1.0, c.rho_pw, c.mass, c.damping_normal) == pytest.approx(0.5373, abs=6e-5)
    assert theory.exact_damping(0.5, 1.0, c.rho_pp, m_pp) == pytest.approx(8.952e-6, rel=1e-4)


def test_exact_integral_elastic_limit_is_hertz(paper_spec):
    c = derive(paper_spec)
    out = theory.exact_collision(1.0, c.rho_pp, c.mass / 2, 0.0)
    assert out["restitution"] == pytest.approx(1.0, abs=1e-9)
    assert out["contact_time"] == pytest.approx(theory.hertz_contact_time(1.0, c.rho_pp, c.mass / 2), rel=1e-7)
    assert out["max_overlap"] == pytest.approx(theory.hertz_max_overlap(1.0, c.rho_pp, c.mass / 2), rel=1e-6)
