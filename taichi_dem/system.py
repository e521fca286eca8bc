"""The granular-capillarity system of a spec: silo, tube, domain and engine (PHYSICS.md §5).

Walls, in order: the silo bottom (plane), the silo side (cylinder; absent with
``controls.periodic_lateral``, where x and y wrap on a square of the silo's area), the tube
(solid annulus, vibrated). ``controls.frictionless_silo`` sets sliding and rolling friction
of the bottom and the side to zero; the tube keeps the particle-wall coefficients.
"""

import math

from .constants import Constants, derive
from .engine import Engine
from .geometry import Geometry
from .spec import RunSpec
from .walls import AnnulusWall, CylinderWall, PlaneWall


def walls(spec: RunSpec, consts: Constants, geo: Geometry, vibrating: bool) -> list:
    """The walls of the system; the tube moves only when ``vibrating``."""
    silo_mu = (0.0, 0.0) if spec.controls.frictionless_silo else (consts.mu_s_pw, consts.mu_r_pw)
    out = [PlaneWall((0.0, 0.0, geo.bottom), (0.0, 0.0, 1.0), *silo_mu)]
    if not geo.periodic:
        out.append(CylinderWall((0.0, 0.0), geo.silo_radius, *silo_mu))
    vib = spec.vibration
    out.append(AnnulusWall((0.0, 0.0), geo.tube_r_in, geo.tube_r_out, geo.tube_z_lo, geo.tube_z_hi,
                           consts.mu_s_pw, consts.mu_r_pw,
                           amp=vib.amplitude if vibrating else 0.0,
                           omega=2.0 * math.pi * vib.frequency if vibrating else 0.0))
    return out


def build_engine(spec: RunSpec, n: int | None = None, vibrating: bool = True,
                 consts: Constants | None = None) -> Engine:
    """An engine for ``n`` particles (default: the spec's count) in the spec's system."""
    consts = consts or derive(spec)
    geo = Geometry.of(spec)
    d = spec.particles.diameter
    return Engine(consts, n or spec.particles.count, geo.domain(d), walls(spec, consts, geo, vibrating),
                  skin=spec.numerics.skin_fraction * d, capacity=spec.numerics.contact_capacity)


def set_vibration(engine: Engine, spec: RunSpec, consts: Constants, on: bool) -> None:
    """Switch the tube's motion (and the silo's friction control) for the run proper."""
    for k, wall in enumerate(walls(spec, consts, Geometry.of(spec), on)):
        engine.set_wall(k, wall)
