"""The contact law (docs/MODEL.md §2): the tangential sub-models (Eqs. 4 and 4b) on one sliding
contact, and sub-models of every kind reading the one record and keeping a history."""

import numpy as np
import pytest
import taichi as ti

from taichi_dem.engine.contact_law import ContactLaw, history_layout
from taichi_dem.engine.contact_models import MODELS, SubModel
from taichi_dem.model.constants import derive

from conftest import spec_with


@ti.data_oriented
class SlidingProbe:
    """One sphere–wall contact at a fixed overlap, its surface sliding at ``speed`` along x:
    the law's F^t and stored history after one step from an empty history."""

    def __init__(self, law):
        self.law = law
        self.ft = ti.Vector.field(3, ti.f64, ())
        self.hist = ti.Vector.field(law.history_width, ti.f64, ())

    @ti.kernel
    def run(self, delta: ti.f64, speed: ti.f64, r: ti.f64, mass: ti.f64, inertia: ti.f64, mu_s: ti.f64,
            dt: ti.f64):
        record = self.law.record(en=ti.Vector([0.0, 0.0, -1.0]), delta=delta, vc=ti.Vector([speed, 0.0, 0.0]),
                                 w_rel=ti.Vector([0.0, 0.0, 0.0]), r_i=r, r_j=0.0, r_eff=r, m_eff=mass,
                                 i_eff=inertia, mu_s=mu_s, mu_r=0.0, dt=dt, inv_dt=1.0 / dt)
        _fn, ft, _mr, h = self.law.force(record, self.hist[None])
        self.ft[None] = ft
        self.hist[None] = h


def one_slip_step(tangential):
    spec = spec_with(f"contact.tangential={tangential}")
    c = derive(spec)
    law = ContactLaw.of(spec)
    law.set_constants(c)
    probe = SlidingProbe(law)
    r, delta, speed = c.radius, 1e-3 * c.radius, 0.5  # a fast slide: the Coulomb cap binds
    probe.run(delta, speed, r, c.mass, c.inertia, c.mu_s_pw, c.dt)
    root = np.sqrt(r * delta)
    fn_elastic = c.hertz_factor * root * delta
    kt, damp = c.kt_factor * root, c.damping_tangential * root * speed
    expected = dict(kt=kt, damp=damp, cap=c.mu_s_pw * fn_elastic,  # δ̇ = 0: F^n is elastic only
                    uncapped=kt * speed * c.dt + damp)
    return probe.ft.to_numpy(), probe.hist.to_numpy(), expected


def test_on_slip_the_spring_holds_the_capped_force():
    ft, xi, e = one_slip_step("history")
    assert ft[0] == pytest.approx(e["cap"], rel=1e-12)  # capped, along the slide
    assert e["uncapped"] > 1.5 * e["cap"]  # the slide is fast enough to slip
    assert xi[0] == pytest.approx(e["cap"] / e["kt"], rel=1e-12)  # Eq. 4: k_t ξ = F_cap


def test_lammps_slip_rule_keeps_the_capped_force_minus_the_dashpot():
    ft, xi, e = one_slip_step("history_lammps_slip")
    assert ft[0] == pytest.approx(e["cap"], rel=1e-12)  # the same force on the first step
    assert e["damp"] > 0.01 * e["cap"]  # the dashpot is a visible part of the force
    assert xi[0] == pytest.approx((e["cap"] - e["damp"]) / e["kt"], rel=1e-12)  # Eq. 4b
    ours = one_slip_step("history")[1]
    assert abs(xi[0] - ours[0]) == pytest.approx(e["damp"] / e["kt"], rel=1e-9)


@ti.data_oriented
class CountingDamping(SubModel):
    """A damping sub-model with a history of its own (a count of its calls) that also reads
    a record field no built-in damping reads (r_i): the law must keep its history in place."""

    kind, name = "damping", "counting"
    coefficients = {}
    history = (1.0,)

    @ti.func
    def apply(self, p: ti.template(), c: ti.template(), h):
        c.fn_damping = 0.0 * c.r_i
        return h + 1.0


def test_a_damping_sub_model_keeps_its_history_beside_the_tangential_one(monkeypatch):
    monkeypatch.setitem(MODELS["damping"], "counting", CountingDamping)
    layout = history_layout(damping="counting")
    assert layout == {"parts": {"damping": ["counting", 1], "tangential": ["history", 3]}, "width": 4}
    spec = spec_with()
    c = derive(spec)
    law = ContactLaw(damping="counting")
    law.set_constants(c)
    assert law.history_width == 4 and law.history_signs == (1.0, -1.0, -1.0, -1.0)
    reference = ContactLaw()
    reference.set_constants(c)
    probes = SlidingProbe(law), SlidingProbe(reference)
    for _ in range(3):
        for probe in probes:
            probe.run(1e-3 * c.radius, 1e-4, c.radius, c.mass, c.inertia, c.mu_s_pw, c.dt)
    counted, plain = (probe.hist.to_numpy() for probe in probes)
    assert counted[0] == 3.0  # the damping's own count, three calls
    np.testing.assert_array_equal(counted[1:], plain)  # ξ where it belongs, unchanged
