"""Contact sub-models (docs/MODEL.md §2), in the manner of LAMMPS GRANULAR's gran_sub_mod_*.

A contact's law is four sub-models, chosen at compile time from the spec's ``contact``
section: ``normal`` (elastic force), ``damping`` (normal dissipation), ``tangential``
(friction) and ``rolling`` (resistance torque). Each sub-model class declares

- ``kind`` and ``name``: its kind and its value in the spec;
- ``coefficients``: {member of the law's parameter struct: attribute of ``Constants``} it reads;
- ``history``: the signs under a swap of the partners of its per-contact history components
  (one per component; empty if it keeps none). That is all the neighbour list, the memory
  reordering and the checkpoints know of a history (pairs.py);
- ``apply(self, p, c, h)``, a ``ti.func``: ``p`` the law's parameter struct, ``c`` the contact
  record (contact_law.py ``record_type``: the contact's geometry, velocities, radii, masses,
  friction coefficients and time step, and the results of the kinds before it), ``h`` its own
  history (a zero vector of length 1 if it keeps none). It writes its result into ``c`` and
  returns its updated history. Every sub-model has this one signature, so a sub-model that
  needs another input reads it from the record and changes nothing else.

The law runs the kinds in the order of ``KINDS``; what each writes into the record:

- normal: ``fn_elastic`` (F^el), ``k_n`` (the secant stiffness F^el/δ) and ``contact_radius``
  (a = √(R_eff δ) for Hertz, on which the tangential and rolling stiffnesses scale);
- damping: ``fn_damping`` (F^d); the law then sets ``fn`` = max(0, F^el + F^d), never attractive;
- tangential: ``ft`` (F^t on i);
- rolling: ``mr`` (M^r on i).

Sign conventions (one place): ``en`` points from particle i to its partner; ``vc`` is the
velocity of the partner's surface relative to i's surface at the contact point, so the
tangential force on i is +(k_t ξ + γ_t v_t) with ξ = ∫ v_t dt (the model document writes
the same force as −(k_t ξ + γ_t v_t) with ξ and v_t of i relative to its partner). ``w_rel``
is ω_i − ω_j (ω_j = 0 for a wall).

Every sub-model computes in the law's type ``real`` (float64, or float32 under
``numerics.precision = "mixed"``): the record comes in that type, and its constants are
typed with ``self.real`` (a bare Python float would be float64 and promote the arithmetic).

Adding a variant: a class here (a ``SubModel``) with the four declarations, its name in
``MODELS`` and in the spec's ``Contact`` literal, and its coefficients in ``Constants``.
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
    """Eq. (3), elastic part: F^el = ρ δ^{3/2}, ρ = (2Y/(3(1−ν²))) √R_eff; k_n = ρ √δ."""

    kind, name = "normal", "hertz"
    coefficients = {"hertz": "hertz_factor"}
    history = ()

    @ti.func
    def apply(self, p: ti.template(), c: ti.template(), h):
        root = ti.sqrt(c.r_eff * c.delta)  # the only square root of a sticking contact
        c.contact_radius = root
        c.k_n = p.hertz * root
        c.fn_elastic = c.k_n * c.delta
        return h


@ti.data_oriented
class ViscoelasticDamping(SubModel):
    """Eq. (3), dissipative part: F^d = (3/2) A_n ρ δ^{1/2} dδ/dt."""

    kind, name = "damping", "viscoelastic"
    coefficients = {"a_n": "damping_normal"}
    history = ()

    @ti.func
    def apply(self, p: ti.template(), c: ti.template(), h):
        c.fn_damping = ti.cast(1.5, self.real) * p.a_n * c.k_n * c.delta_dot
        return h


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
    def apply(self, p: ti.template(), c: ti.template(), h):
        c.fn_damping = p.zeta * ti.sqrt(c.k_n * c.m_eff) * c.delta_dot
        return h


@ti.data_oriented
class HistoryTangential(SubModel):
    """Eq. (4): Cundall–Strack spring k_t = (4G/(2−ν)) √(R_eff δ) with history ξ, dashpot
    γ_t = A_t √(R_eff δ), Coulomb cap μ_s F_n; on slip the spring holds the capped force."""

    kind, name = "tangential", "history"
    coefficients = {"kt": "kt_factor", "a_t": "damping_tangential"}
    history = (-1.0, -1.0, -1.0)  # ξ [m]
    slip_spring_minus_damping = False  # on slip, k_t ξ = F_cap (Eq. 4); True: F_cap − γ_t v_t

    @ti.func
    def apply(self, p: ti.template(), c: ti.template(), xi):
        vt = c.vc - c.vc.dot(c.en) * c.en
        xi_new = reproject(xi, c.en) + vt * c.dt
        kt = p.kt * c.contact_radius
        damp = (p.a_t * c.contact_radius) * vt
        ft = kt * xi_new + damp
        ft2 = ft.norm_sqr()
        cap = c.mu_s * c.fn  # >= 0
        if ft2 > cap * cap:
            ft = ft * (cap / ti.sqrt(ft2))
            if ti.static(self.slip_spring_minus_damping):
                xi_new = (ft - damp) / kt
            else:
                xi_new = ft / kt  # slip: the stored spring matches the capped force
        c.ft = ft
        return xi_new


@ti.data_oriented
class HistoryLammpsSlipTangential(HistoryTangential):
    """Eq. (4b): Eq. (4) with the slip rule of LAMMPS's ``tangential mindlin`` and Luding's
    model: on slip the spring holds the capped force minus the dashpot's,
    k_t ξ = F_cap − γ_t v_t (pair_granular.cpp; fix_wall_gran.cpp "history = −1/k (Fscrit
    fs/|fs| + damp vtr)"). The cross-check's variant (docs/CROSSCHECK.md)."""

    name = "history_lammps_slip"
    slip_spring_minus_damping = True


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
    def apply(self, p: ti.template(), c: ti.template(), h):
        mr = ti.zero(c.w_rel)
        w2 = c.w_rel.norm_sqr()
        if w2 > 0:
            m_roll = c.mu_r * c.fn_elastic * c.r_eff
            lim = c.i_eff * c.inv_dt
            if c.inv_dt > 0 and m_roll * m_roll >= lim * lim * w2:
                mr = -lim * c.w_rel
            else:
                mr = -(m_roll / ti.sqrt(w2)) * c.w_rel
        c.mr = mr
        return h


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
    def apply(self, p: ti.template(), c: ti.template(), h):
        w_roll = c.w_rel - c.w_rel.dot(c.en) * c.en
        arm = c.mu_r * c.r_eff
        k_r = p.k_roll * c.k_n * arm * arm
        spring = reproject(h, c.en) - k_r * c.dt * w_roll
        limit = arm * c.fn_elastic
        m2 = spring.norm_sqr()
        mr = spring
        if m2 > limit * limit:
            spring = spring * (limit / ti.sqrt(m2))
            mr = spring
        else:
            mr = spring - (ti.cast(2.0, self.real) * p.eta_roll * ti.sqrt(c.i_eff * k_r)) * w_roll
        c.mr = mr
        return spring


MODELS = {
    "normal": {"hertz": HertzNormal},
    "damping": {"viscoelastic": ViscoelasticDamping, "constant_restitution": ConstantRestitutionDamping},
    "tangential": {"history": HistoryTangential, "history_lammps_slip": HistoryLammpsSlipTangential},
    "rolling": {"constant_torque": ConstantTorqueRolling, "spring_dashpot": SpringDashpotRolling},
}
KINDS = tuple(MODELS)  # the order of the law: normal, damping, tangential, rolling
