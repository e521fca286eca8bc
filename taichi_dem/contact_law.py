"""The contact law of PHYSICS.md §2, written once and used for every contact.

Sign conventions (one place): ``en`` points from particle i to its partner; ``vc`` is the
velocity of the partner's surface relative to i's surface at the contact point, so the
tangential force on i is +(k_t ξ + γ_t v_t) with ξ = ∫ v_t dt (PHYSICS.md writes the same
force as −(k_t ξ + γ_t v_t) with ξ and v_t of i relative to its partner). ``w_rel`` is
ω_i − ω_j (ω_j = 0 for a wall).
"""

import taichi as ti

vec3 = ti.types.vector(3, ti.f64)

# Material constants of the law, one instance per engine (PHYSICS.md §2–3).
LawParams = ti.types.struct(
    hertz=ti.f64,  # 2Y/(3(1-nu^2)): rho = hertz * sqrt(R_eff)
    kt=ti.f64,  # 4G/(2-nu): k_t = kt * sqrt(R_eff delta)
    a_n=ti.f64,  # normal damping constant A_n [s]
    a_t=ti.f64,  # tangential damping constant A_t [Pa s]
)


@ti.func
def tangent_history(xi: vec3, en: vec3) -> vec3:
    """ξ re-projected onto the current tangent plane, its magnitude kept (frame rotation,
    as LAMMPS/LIGGGHTS 'tangential history' do)."""
    out = vec3(0.0)
    mag2 = xi.norm_sqr()
    if mag2 > 0.0:
        proj = xi - xi.dot(en) * en
        pmag2 = proj.norm_sqr()
        if pmag2 > 0.0:
            out = proj * ti.sqrt(mag2 / pmag2)
    return out


@ti.func
def contact_force(en: vec3, delta: ti.f64, vc: vec3, w_rel: vec3, r_eff: ti.f64, i_eff: ti.f64,
                  xi: vec3, mu_s: ti.f64, mu_r: ti.f64, law: ti.template(), dt: ti.f64, inv_dt: ti.f64):
    """Forces of one contact with overlap delta > 0 (PHYSICS.md §2, Eqs. 3–6).

    ``i_eff`` is the effective moment of inertia of the pair (I_i I_j/(I_i + I_j); a wall: I_i).
    ``inv_dt`` is 1/dt, or 0 where dt = 0 (a force evaluation without a step: no rolling cap).
    Returns (F^n on i, F^t on i, M^r on i, updated ξ). The torque of F^t about i's centre is
    the caller's (lever arm R_i en, PHYSICS.md §2).
    """
    root = ti.sqrt(r_eff * delta)  # sqrt(R_eff delta): the only square root of a sticking contact
    stiff = law.hertz * root  # rho sqrt(delta), rho = hertz sqrt(R_eff)
    delta_dot = -vc.dot(en)
    # Eq. (3) viscoelastic Hertz, never attractive: rho delta^3/2 + 3/2 A_n rho delta^1/2 ddelta/dt
    fn_elastic = stiff * delta
    fn = ti.max(0.0, fn_elastic + 1.5 * law.a_n * stiff * delta_dot)
    # Eq. (4) Cundall–Strack with history and Coulomb cap
    vt = vc - vc.dot(en) * en
    xi_new = tangent_history(xi, en) + vt * dt
    kt = law.kt * root
    ft = kt * xi_new + (law.a_t * root) * vt
    ft2 = ft.norm_sqr()
    cap = mu_s * fn  # >= 0
    if ft2 > cap * cap:
        ft = ft * (cap / ti.sqrt(ft2))
        xi_new = ft / kt  # slip: the stored spring matches the capped force
    # Eq. (6) rolling resistance, directional constant torque (model A), capped so that it
    # cannot reverse w_rel within one step (|M_r| <= I_eff |w_rel| / dt): this removes the
    # model's sign-flip chatter at rest, which otherwise creeps (see tests/test_rolling.py).
    # Where the cap binds, M_r = -(I_eff/dt) w_rel needs no square root.
    mr = vec3(0.0)
    w2 = w_rel.norm_sqr()
    if w2 > 0.0:
        m_roll = mu_r * fn_elastic * r_eff
        lim = i_eff * inv_dt
        if inv_dt > 0.0 and m_roll * m_roll >= lim * lim * w2:
            mr = -lim * w_rel
        else:
            mr = -(m_roll / ti.sqrt(w2)) * w_rel
    return -fn * en, ft, mr, xi_new
