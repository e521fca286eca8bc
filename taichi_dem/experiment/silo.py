"""The walls of the silo-tube system of a spec (docs/MODEL.md §5), as data: no Taichi, so that
the analysis draws them for any run (analysis/load.py) without an engine.

Walls, in order: the silo bottom (plane), the silo side (cylinder; absent with
``controls.periodic_lateral``, where x and y wrap on a square of the silo's area), the tube
(solid annulus, vibrated by taichi_dem/model/drive.py). ``controls.frictionless_silo`` sets sliding
and rolling friction of the side wall, the floor or both to zero when the vibration starts
(or, with ``controls.frictionless_fill``, while the bed is poured too); the tube keeps the
particle-wall coefficients, except in the null control (``all``: every wall frictionless).
"""

from ..model.constants import Constants, derive
from ..model.drive import Drive
from ..model.geometry import Geometry
from ..model.spec import RunSpec
from ..model.wall_shapes import AnnulusWall, CylinderWall, PlaneWall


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


def wall_outlines(spec: RunSpec) -> list[dict]:
    """The walls of the vibrated system as their classes draw themselves in the plane y = 0
    (model/wall_shapes.py ``outline``; z None: open to the figure's edge): for figures and exports, written
    to the run directory as walls.json. ``moves`` marks the walls the drive moves (the tube)."""
    consts, geo = derive(spec), Geometry.of(spec)
    return [{"kind": type(w).__name__, "moves": isinstance(getattr(w, "drive", None), Drive)
             and w.drive.peak_speed > 0.0, "outline": w.outline(geo.lateral_reach)}
            for w in walls(spec, consts, geo, vibrating=True)]
