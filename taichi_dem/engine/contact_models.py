"""Contact sub-models (docs/MODEL.md §2), in the manner of LAMMPS GRANULAR's gran_sub_mod_*.

A contact's law is four sub-models, chosen at compile time from the spec's ``contact``
section: ``normal`` (elastic force), ``damping`` (normal dissipation), ``tangential``
(friction) and ``rolling`` (resistance torque). Each sub-model class declares

- ``name``: its value in the spec;
- ``coefficients``: {member of the law's parameter struct: attribute of ``Constants``} it reads;
- ``history``: the signs under a swap of the partners of its per-contact history components
  (one per component; empty if it keeps none). That is all the neighbour list, the memory
  reordering and the checkpoints know of a history (pairs.py).

Sign conventions (one place): ``en`` points from particle i to its partner; ``vc`` is the
velocity of the partner's surface relative to i's surface at the contact point, so the
tangential force on i is +(k_t ξ + γ_t v_t) with ξ = ∫ v_t dt (the model document writes
the same force as −(k_t ξ + γ_t v_t) with ξ and v_t of i relative to its partner). ``w_rel``
is ω_i − ω_j (ω_j = 0 for a wall). ``p`` is the law's parameter struct.

Every sub-model computes in the law's type ``real`` (float64, or float32 under
``numerics.precision = "mixed"``): its arguments come in that type, and its constants are
typed with ``self.real`` (a bare Python float would be float64 and promote the arithmetic).

Adding a variant: a class here (a ``SubModel``) with the four declarations and its
``ti.func``, its name in ``MODELS`` and in the spec's ``Contact`` literal, and its
coefficients in ``Constants``.
"""

import taichi as ti


class SubModel:
    """A sub-model computing in ``real``, the contact law's type."""

    def __init__(self, real=ti.f64):
        self.real = real


@ti.func
def reproject(h, en):
    """A tangential vector re-projected onto the current tangent plane, its magnitude kept
    (the frame rotation of LAMMPS/LIGGGHTS 'tangential history'); in the type of ``h``."""
    out = ti.zero(h)
    mag2 = h.norm_sqr()
    if mag2 > 0:
        proj = h - h.dot(en) * en
        pmag2 = proj.norm_sqr()
        if pmag2 > 0:
            out = proj * ti.sqrt(mag2 / pmag2)
    return out


@ti.data_oriented
class HertzNormal(SubModel):
    """Eq. (3), elastic part: F^el = ρ δ^{3/2}, ρ = (2Y/(3(1−ν²))) √R_eff."""

    kind, name = "normal", "hertz"
    coefficients = {"hertz": "hertz_factor"}
    history = ()

    @ti.func
    def force(self, p: ti.template(), delta, r_eff):
        """(F^el, k_n = ρ √δ (secant stiffness F^el/δ), √(R_eff δ))."""
        root = ti.sqrt(r_eff * delta)  # the only square root of a sticking contact
        k_n = p.hertz * root
        return k_n * delta, k_n, root


@ti.data_oriented
class ViscoelasticDamping(SubModel):
    """Eq. (3), dissipative part: F^d = (3/2) A_n ρ δ^{1/2} dδ/dt."""

    kind, name = "damping", "viscoelastic"
    coefficients = {"a_n": "damping_normal"}
    history = ()

    @ti.func
    def force(self, p: ti.template(), k_n, delta_dot, m_eff):
        return ti.cast(1.5, self.real) * p.a_n * k_n * delta_dot


@ti.data_oriented
class ConstantRestitutionDamping(SubModel):
    """Eq. (3b), the dashpot of Tsuji et al. (1992) as in LIGGGHTS's ``model hertz``:
    F^d = ζ √(k_n m_eff) dδ/dt, k_n = ρ √δ, so the damping grows as δ^{1/4} and ε is the
    same at every impact speed; ζ is calibrated on the exact collision integral so that ε is
    ``material.restitution`` (docs/MODEL.md §3b), for pairs and walls alike."""

    kind, name = "damping", "constant_restitution"
    coefficients = {"zeta": "damping_restitution"}
    history = ()

    @ti.func
    def force(self, p: ti.template(), k_n, delta_dot, m_eff):
        return p.zeta * ti.sqrt(k_n * m_eff) * delta_dot


@ti.data_oriented
class HistoryTangential(SubModel):
    """Eq. (4): Cundall–Strack spring k_t = (4G/(2−ν)) √(R_eff δ) with history ξ, dashpot
    γ_t = A_t √(R_eff δ), Coulomb cap μ_s F_n; on slip the spring holds the capped force."""

    kind, name = "tangential", "history"
    coefficients = {"kt": "kt_factor", "a_t": "damping_tangential"}
    history = (-1.0, -1.0, -1.0)  # ξ [m]

    @ti.func
    def force(self, p: ti.template(), en, vc, root, fn, mu_s, xi, dt):
        """(F^t on i, updated ξ)."""
        vt = vc - vc.dot(en) * en
        xi_new = reproject(xi, en) + vt * dt
        kt = p.kt * root
        ft = kt * xi_new + (p.a_t * root) * vt
        ft2 = ft.norm_sqr()
        cap = mu_s * fn  # >= 0
        if ft2 > cap * cap:
            ft = ft * (cap / ti.sqrt(ft2))
            xi_new = ft / kt  # slip: the stored spring matches the capped force
        return ft, xi_new


@ti.data_oriented
class ConstantTorqueRolling(SubModel):
    """Eq. (6), model A of Ai et al. (2011): M^r = −μ_r F^el R_eff ω_rel/|ω_rel|, capped so
    that it cannot reverse ω_rel within one step (|M^r| ≤ I_eff |ω_rel|/Δt): this removes the
    model's sign-flip chatter at rest, which otherwise creeps (tests/test_rolling.py). Where
    the cap binds, M^r = −(I_eff/Δt) ω_rel needs no square root. No history."""

    kind, name = "rolling", "constant_torque"
    coefficients = {}
    history = ()

    @ti.func
    def torque(self, p: ti.template(), en, w_rel, fn_elastic, k_n, r_eff, i_eff, mu_r, h, dt, inv_dt):
        mr = ti.zero(w_rel)
        w2 = w_rel.norm_sqr()
        if w2 > 0:
            m_roll = mu_r * fn_elastic * r_eff
            lim = i_eff * inv_dt
            if inv_dt > 0 and m_roll * m_roll >= lim * lim * w2:
                mr = -lim * w_rel
            else:
                mr = -(m_roll / ti.sqrt(w2)) * w_rel
        return mr, h


@ti.data_oriented
class SpringDashpotRolling(SubModel):
    """Eq. (6b), model C of Ai et al. (2011), the elastic-plastic spring-dashpot (LIGGGHTS
    'epsd'; 'epsd2' without the dashpot): a spring torque M^k, carried as history, grows by
    −k_r ω_roll Δt and is capped at μ_r F^el R_eff (full mobilisation); a dashpot
    −C_r ω_roll acts below the cap. ω_roll is ω_rel without its twisting part along en;
    k_r = rolling_stiffness · k_n (μ_r R_eff)² (Iwashita & Oda's 2.25), C_r =
    2 η_r √(I_eff k_r)."""

    kind, name = "rolling", "spring_dashpot"
    coefficients = {"k_roll": "rolling_stiffness", "eta_roll": "rolling_damping"}
    history = (-1.0, -1.0, -1.0)  # M^k [N m]

    @ti.func
    def torque(self, p: ti.template(), en, w_rel, fn_elastic, k_n, r_eff, i_eff, mu_r, h, dt, inv_dt):
        w_roll = w_rel - w_rel.dot(en) * en
        arm = mu_r * r_eff
        k_r = p.k_roll * k_n * arm * arm
        spring = reproject(h, en) - k_r * dt * w_roll
        limit = arm * fn_elastic
        m2 = spring.norm_sqr()
        mr = spring
        if m2 > limit * limit:
            spring = spring * (limit / ti.sqrt(m2))
            mr = spring
        else:
            mr = spring - (ti.cast(2.0, self.real) * p.eta_roll * ti.sqrt(i_eff * k_r)) * w_roll
        return mr, spring


MODELS = {
    "normal": {"hertz": HertzNormal},
    "damping": {"viscoelastic": ViscoelasticDamping, "constant_restitution": ConstantRestitutionDamping},
    "tangential": {"history": HistoryTangential},
    "rolling": {"constant_torque": ConstantTorqueRolling, "spring_dashpot": SpringDashpotRolling},
}
KINDS = tuple(MODELS)  # the order of the law: normal, damping, tangential, rolling
