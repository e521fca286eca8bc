"""Contact constants derived from a run spec (pure Python, no Taichi).

Implements docs/MODEL.md §2 (rho, G, k_t prefactor, A_t), §3 (A_n from eps by inverting the
Padé form of Müller & Pöschel 2011), §3b (zeta of the constant-restitution dashpot from eps
by the exact collision integral) and §4 (t_col, dt). Every number the engine uses is
computed here, once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from .spec import RunSpec
from .theory import constant_restitution_damping

# docs/MODEL.md §3: coefficients of the Padé form eps(x).
_PADE_NUM = (1.0, 0.501086)
_PADE_DEN = (1.0, 0.501086, 1.15345, 0.577977, 0.532178)
# docs/MODEL.md §4: elastic head-on Hertz collision time prefactor.
T_COL_PREFACTOR = 3.218


def sphere_mass(diameter: float, density: float) -> float:
    return density * math.pi * diameter**3 / 6.0


def hertz_factor(youngs_modulus: float, poisson_ratio: float) -> float:
    """2Y / (3(1 - nu^2)): rho = hertz_factor * sqrt(R_eff) (docs/MODEL.md §2)."""
    return 2.0 * youngs_modulus / (3.0 * (1.0 - poisson_ratio**2))


def pade_restitution(x: float) -> float:
    """eps(x) of docs/MODEL.md §3, x = sqrt(beta) v^(1/10)."""
    num = _PADE_NUM[0] + _PADE_NUM[1] * x
    den = sum(c * x**k for k, c in enumerate(_PADE_DEN))
    return num / den


def invert_pade(eps: float) -> float:
    """x with pade_restitution(x) = eps (eps in (0, 1]); eps(x) decreases monotonically."""
    if eps >= 1.0:
        return 0.0
    lo, hi = 0.0, 1.0
    while pade_restitution(hi) > eps:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if pade_restitution(mid) > eps:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def damping_from_restitution(eps: float, rho: float, m_eff: float, v_ref: float) -> float:
    """A_n [s] from eps at v_ref for a contact of stiffness rho and mass m_eff (docs/MODEL.md §3)."""
    x = invert_pade(eps)
    beta = x**2 / v_ref**0.2
    return 2.0 * beta / (3.0 * (rho / m_eff) ** 0.4)


@lru_cache(maxsize=64)
def restitution_damping(eps: float) -> float:
    """ζ [-] of the constant-restitution dashpot (Eq. 3b) giving ε at every speed (§3b)."""
    return constant_restitution_damping(eps)


def collision_time(m_eff: float, rho: float, v: float) -> float:
    """t_col = 3.218 (m_eff/rho)^(2/5) v^(-1/5) (docs/MODEL.md §4)."""
    return T_COL_PREFACTOR * (m_eff / rho) ** 0.4 * v ** -0.2


@dataclass(frozen=True)
class Constants:
    """Derived contact constants of one spec (SI units)."""

    radius: float            # R [m]
    mass: float              # m [kg]
    inertia: float           # I = 2/5 m R^2 [kg m^2]
    hertz_factor: float      # 2Y/(3(1-nu^2)) [Pa]; rho = hertz_factor * sqrt(R_eff)
    rho_pp: float            # rho of a particle-particle contact [N/m^1.5]
    rho_pw: float            # rho of a particle-wall contact [N/m^1.5]
    shear_modulus: float     # G = Y/(2(1+nu)) [Pa]
    kt_factor: float         # 4G/(2-nu) [Pa]; k_t = kt_factor * sqrt(R_eff delta)
    damping_normal: float    # A_n [s]
    damping_tangential: float  # A_t = A_n Y/(1-nu^2) [Pa s]
    damping_restitution: float  # zeta of the constant-restitution dashpot, Eq. 3b [-] (0 under another law)
    t_col: float             # particle-particle collision time at v_ref [s]
    dt: float                # time step [s]
    mu_s_pp: float
    mu_r_pp: float
    mu_s_pw: float
    mu_r_pw: float
    gravity: float
    rolling_stiffness: float = 2.25  # k_r / (k_n (mu_r R_eff)^2) of the spring-dashpot rolling model [-]
    rolling_damping: float = 0.0     # its damping ratio eta_r [-]


def derive(spec: RunSpec) -> Constants:
    """All contact constants of ``spec`` (docs/MODEL.md §2–4, particle-particle calibration)."""
    mat = spec.material
    radius = 0.5 * spec.particles.diameter
    mass = sphere_mass(spec.particles.diameter, spec.particles.density)
    hf = hertz_factor(mat.youngs_modulus, mat.poisson_ratio)
    r_eff_pp = radius / 2.0
    rho_pp = hf * math.sqrt(r_eff_pp)
    rho_pw = hf * math.sqrt(radius)
    m_eff_pp = mass / 2.0
    a_n = damping_from_restitution(mat.restitution, rho_pp, m_eff_pp, mat.reference_velocity)
    g_mod = mat.youngs_modulus / (2.0 * (1.0 + mat.poisson_ratio))
    t_col = collision_time(m_eff_pp, rho_pp, mat.reference_velocity)
    fr = spec.friction
    return Constants(
        radius=radius,
        mass=mass,
        inertia=0.4 * mass * radius**2,
        hertz_factor=hf,
        rho_pp=rho_pp,
        rho_pw=rho_pw,
        shear_modulus=g_mod,
        kt_factor=4.0 * g_mod / (2.0 - mat.poisson_ratio),
        damping_normal=a_n,
        damping_tangential=a_n * mat.youngs_modulus / (1.0 - mat.poisson_ratio**2),
        damping_restitution=restitution_damping(mat.restitution)
        if spec.contact.damping == "constant_restitution" else 0.0,  # only that law reads it
        t_col=t_col,
        dt=t_col / spec.numerics.dt_fraction,
        mu_s_pp=fr.particle_particle.sliding,
        mu_r_pp=fr.particle_particle.rolling,
        mu_s_pw=fr.particle_wall.sliding,
        mu_r_pw=fr.particle_wall.rolling,
        gravity=spec.gravity,
        rolling_stiffness=spec.contact.rolling_stiffness,
        rolling_damping=spec.contact.rolling_damping,
    )
