"""The granular-capillarity system of a spec: silo, tube, domain and engine (docs/MODEL.md §5).

Walls, in order: the silo bottom (plane), the silo side (cylinder; absent with
``controls.periodic_lateral``, where x and y wrap on a square of the silo's area), the tube
(solid annulus, vibrated by taichi_dem/model/drive.py). ``controls.frictionless_silo`` sets sliding
and rolling friction of the side wall, the floor or both to zero when the vibration starts
(or, with ``controls.frictionless_fill``, while the bed is poured too); the tube keeps the
particle-wall coefficients, except in the null control (``all``: every wall frictionless).
"""

from ..engine.contact_law import ContactLaw
from ..engine.core import Engine
from ..engine.walls import AnnulusWall, CylinderWall, PlaneWall
from ..model.constants import Constants, derive
from ..model.drive import Drive
from ..model.geometry import Geometry
from ..model.spec import RunSpec


def walls(spec: RunSpec, consts: Constants, geo: Geometry, vibrating: bool) -> list:
    """The walls of the system; the tube moves only when ``vibrating``."""
    frictional = (consts.mu_s_pw, consts.mu_r_pw)
    off = spec.controls.frictionless_silo
    freed = vibrating or spec.controls.frictionless_fill
    floor_mu = (0.0, 0.0) if freed and off in ("floor", "both", "all") else frictional
    side_mu = (0.0, 0.0) if freed and off in ("side", "both", "all") else frictional
    tube_mu = (0.0, 0.0) if freed and off == "all" else frictional
    out = [PlaneWall((0.0, 0.0, geo.bottom), (0.0, 0.0, 1.0), *floor_mu)]
    if not geo.periodic:
        out.append(CylinderWall((0.0, 0.0), geo.silo_radius, *side_mu))
    drive = Drive.of(spec.vibration) if vibrating else Drive()
    out.append(AnnulusWall((0.0, 0.0), geo.tube_r_in, geo.tube_r_out, geo.tube_z_lo, geo.tube_z_hi,
                           *tube_mu, drive=drive))
    return out


def build_engine(spec: RunSpec, n: int | None = None, vibrating: bool = True,
                 consts: Constants | None = None) -> Engine:
    """An engine for ``n`` particles (default: the spec's count) in the spec's system."""
    consts = consts or derive(spec)
    geo = Geometry.of(spec)
    d = spec.particles.diameter
    return Engine(consts, n or spec.particles.count, geo.domain(d), walls(spec, consts, geo, vibrating),
                  skin=spec.numerics.skin_fraction * d, capacity=spec.numerics.contact_capacity,
                  law=ContactLaw.of(spec), precision=spec.numerics.precision)


def set_vibration(engine: Engine, spec: RunSpec, consts: Constants, on: bool) -> None:
    """Switch the tube's motion (and the silo's friction control) for the run proper."""
    for k, wall in enumerate(walls(spec, consts, Geometry.of(spec), on)):
        engine.set_wall(k, wall)


def wall_outlines(spec: RunSpec) -> list[dict]:
    """The walls of the vibrated system as their classes draw themselves in the plane y = 0
    (walls.py ``outline``; z None: open to the figure's edge): for figures and exports, written
    to the run directory as walls.json. ``moves`` marks the walls the drive moves (the tube)."""
    consts, geo = derive(spec), Geometry.of(spec)
    return [{"kind": type(w).__name__, "moves": isinstance(getattr(w, "drive", None), Drive)
             and w.drive.peak_speed > 0.0, "outline": w.outline(geo.lateral_reach)}
            for w in walls(spec, consts, geo, vibrating=True)]
