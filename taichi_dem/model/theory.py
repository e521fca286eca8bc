"""Exact single-collision theory used to check the engine (scipy, no Taichi).

- ``exact_restitution``: integrates the 1-D collision ODE of docs/MODEL.md §2 (Hertz with
  the viscoelastic dashpot A_n, Eq. 3, or the constant-restitution dashpot ζ, Eq. 3b; force
  cut at zero) — the ground truth of docs/MODEL.md §3.
- ``constant_restitution_damping``: ζ of Eq. 3b for a target ε (docs/MODEL.md §3b).
- ``hertz_contact_time`` / ``hertz_max_overlap``: the elastic (A_n = 0) Hertz collision.
- ``sliding_impact``: rigid-body oblique impact of a sphere on a wall with Coulomb friction
  in the gross-sliding regime.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq


def _dashpot(delta: float, rho: float, m_eff: float, a_n: float, zeta: float) -> float:
    """The dashpot's coefficient of δ̇: (3/2) A_n ρ √δ (Eq. 3) + ζ √(ρ √δ m_eff) (Eq. 3b)."""
    return 1.5 * a_n * rho * math.sqrt(delta) + zeta * math.sqrt(rho * math.sqrt(delta) * m_eff)


def exact_collision(v: float, rho: float, m_eff: float, a_n: float, zeta: float = 0.0) -> dict:
    """Integrate m_eff d²δ/dt² = -F_n(δ, δ̇) from δ = 0, δ̇ = v until the partners part, with
    the viscoelastic dashpot A_n (Eq. 3) and/or the constant-restitution dashpot ζ (Eq. 3b).

    Returns restitution (-δ̇_out / v), contact time and maximum overlap. The partners part
    when F_n falls to zero on the way out (after that δ̇ is constant).
    """
    t_scale = (m_eff / rho) ** 0.4 * v ** -0.2

    def force(delta, delta_dot):
        if delta <= 0.0:
            return 0.0
        return max(0.0, rho * delta**1.5 + _dashpot(delta, rho, m_eff, a_n, zeta) * delta_dot)

    def rhs(_t, y):
        return [y[1], -force(y[0], y[1]) / m_eff]

    def released(_t, y):
        if y[1] >= 0.0:
            return 1.0
        return rho * y[0] ** 1.5 + _dashpot(y[0], rho, m_eff, a_n, zeta) * y[1] if y[0] > 0 else y[0]

    released.terminal = True
    released.direction = -1
    sol = solve_ivp(rhs, (0.0, 20.0 * t_scale), [0.0, v], method="DOP853",
                    rtol=1e-11, atol=1e-14 * max(v, 1e-30) * t_scale, events=released,
                    dense_output=True)
    if not sol.t_events[0].size:
        raise RuntimeError("collision did not end within 20 collision times")
    t_rel = sol.t_events[0][0]
    delta_rel, rate_out = sol.y_events[0][0]
    # after release the overlap closes at constant rate: add that flight time
    t_end = t_rel + (delta_rel / -rate_out if delta_rel > 0 else 0.0)
    tt = np.linspace(0.0, t_rel, 4001)
    return {
        "restitution": -rate_out / v,
        "contact_time": t_end,
        "max_overlap": float(np.max(sol.sol(tt)[0])),
    }


def exact_restitution(v: float, rho: float, m_eff: float, a_n: float, zeta: float = 0.0) -> float:
    """ε(v) from the exact collision integral (docs/MODEL.md §3, ground truth)."""
    return exact_collision(v, rho, m_eff, a_n, zeta)["restitution"]


def exact_damping(eps: float, v: float, rho: float, m_eff: float) -> float:
    """A_n for which the exact integral gives ε at speed v (inverse of exact_restitution)."""
    scale = (m_eff / rho) ** 0.4 * v ** -0.2
    return brentq(lambda a: exact_restitution(v, rho, m_eff, a) - eps, 1e-6 * scale, 5.0 * scale,
                  xtol=1e-16 * scale, rtol=1e-12)


def constant_restitution_damping(eps: float) -> float:
    """ζ of Eq. 3b for which the exact integral gives ε (docs/MODEL.md §3b). With that dashpot
    ε depends on ζ alone (not on v, ρ or m_eff), so it is found once in units ρ = m_eff = v = 1."""
    if eps >= 1.0:
        return 0.0
    return brentq(lambda z: exact_restitution(1.0, 1.0, 1.0, 0.0, z) - eps, 1e-9, 50.0, xtol=1e-14, rtol=1e-12)


def hertz_max_overlap(v: float, rho: float, m_eff: float) -> float:
    """δ_max = (5 m_eff v² / (4 ρ))^(2/5), elastic Hertz."""
    return (5.0 * m_eff * v**2 / (4.0 * rho)) ** 0.4


def hertz_contact_time(v: float, rho: float, m_eff: float) -> float:
    """Elastic Hertz contact time 2 ∫ dδ / δ̇ from energy conservation (quadrature)."""
    dmax = hertz_max_overlap(v, rho, m_eff)
    # substitute δ = dmax (1 - s²) to remove the endpoint singularity
    def integrand(s):
        d = dmax * (1.0 - s * s)
        rate2 = v * v * (1.0 - (d / dmax) ** 2.5)
        return 2.0 * dmax * s / math.sqrt(rate2) if rate2 > 0 else 0.0
    val, _ = quad(integrand, 0.0, 1.0, epsabs=0.0, epsrel=1e-12, limit=200)
    return 2.0 * val


def sliding_impact(vt_in: float, omega_in: float, delta_vn: float, mu: float, radius: float) -> dict:
    """Rigid-body oblique impact on a fixed plane, sliding throughout (Coulomb).

    The friction impulse is mu times the normal impulse m·Δv_n and opposes the slip, so
    vt_out = vt_in - mu Δv_n and ω_out = ω_in + (5/2) mu Δv_n / R (I = 2/5 m R², spin axis
    such that ω R = vt is rolling). Valid while the contact point keeps slipping:
    vt - ωR > (7/2) mu Δv_n.
    """
    return {
        "vt_out": vt_in - mu * delta_vn,
        "omega_out": omega_in + 2.5 * mu * delta_vn / radius,
        "gross_sliding": (vt_in - omega_in * radius) > 3.5 * mu * delta_vn,
    }
