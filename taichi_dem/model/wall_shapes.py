"""The wall kinds as data (no Taichi): each kind's parameters, its row of the device's
``Wall`` struct (``as_struct``) and its outline for figures and exports (``outline``).

A wall is an analytic surface, a contact partner of infinite mass and radius. Kinds:

- PLANE: the boundary of the half-space through ``point`` with inward ``normal``;
- CYLINDER: the inside of a cylinder of ``radius`` whose axis is parallel to z through
  ``point`` (the silo's side wall);
- ANNULUS: a solid tube, axis parallel to z through ``point``, radii r_in..r_out, from
  z_lo to z_hi (docs/MODEL.md §5).

Every wall may move along z by the drive law of taichi_dem/model/drive.py (the tube's
vibration: amp = a_sin, amp_cos = a_cos, omega, t_ramp). Each kind's contact function, a
``ti.func``, is in taichi_dem/engine/walls.py under the same kind code; ``WALL_KINDS`` here
lists the classes, and an engine refuses a wall of any other kind.
"""

import math
from dataclasses import dataclass
from typing import ClassVar

from .drive import Drive

PLANE, CYLINDER, ANNULUS = 0, 1, 2

_ZERO = dict(point=(0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), velocity=(0.0, 0.0, 0.0), radius=0.0,
             r_in=0.0, r_out=0.0, z_lo=0.0, z_hi=0.0, amp=0.0, amp_cos=0.0, omega=0.0,
             t_ramp=0.0)


@dataclass
class PlaneWall:
    """A plane through ``point`` whose ``normal`` points into the region of the particles."""

    point: tuple
    normal: tuple
    mu_s: float
    mu_r: float
    velocity: tuple = (0.0, 0.0, 0.0)

    kind: ClassVar[int] = PLANE

    def as_struct(self) -> dict:
        nx, ny, nz = self.normal
        norm = math.sqrt(nx * nx + ny * ny + nz * nz)
        return {**_ZERO, "kind": PLANE, "point": self.point, "normal": (nx / norm, ny / norm, nz / norm),
                "velocity": self.velocity, "mu_s": self.mu_s, "mu_r": self.mu_r}

    def outline(self, reach: float) -> list:
        """Polylines [(x, z), ...] of the wall in the plane y = 0, ``reach`` either side of
        the axis (figures and exports); a plane not crossing that window gives none."""
        (px, _, pz), (nx, _, nz) = self.point, self.as_struct()["normal"]
        if abs(nz) > 1e-12:  # z = pz - nx (x - px) / nz
            return [[(x, pz - nx * (x - px) / nz) for x in (-reach, reach)]]
        return [[(px, None), (px, None)]] if abs(nx) > 1e-12 else []



@dataclass
class CylinderWall:
    """The inside of a vertical cylinder of ``radius`` with its axis through (cx, cy)."""

    center: tuple
    radius: float
    mu_s: float
    mu_r: float

    kind: ClassVar[int] = CYLINDER

    def as_struct(self) -> dict:
        return {**_ZERO, "kind": CYLINDER, "point": (self.center[0], self.center[1], 0.0),
                "radius": self.radius, "mu_s": self.mu_s, "mu_r": self.mu_r}

    def outline(self, reach: float) -> list:
        """Its two generatrices in the plane y = 0 (z open: None, drawn to the figure's edge)."""
        return [[(self.center[0] + s * self.radius, None), (self.center[0] + s * self.radius, None)]
                for s in (-1, 1)]



@dataclass
class AnnulusWall:
    """A solid vertical tube (radii r_in..r_out, z from z_lo to z_hi at rest), moved by
    ``drive`` (taichi_dem/model/drive.py; the default stands still)."""

    center: tuple
    r_in: float
    r_out: float
    z_lo: float
    z_hi: float
    mu_s: float
    mu_r: float
    drive: Drive = Drive()

    kind: ClassVar[int] = ANNULUS

    def as_struct(self) -> dict:
        dr = self.drive
        return {**_ZERO, "kind": ANNULUS, "point": (self.center[0], self.center[1], 0.0),
                "r_in": self.r_in, "r_out": self.r_out, "z_lo": self.z_lo, "z_hi": self.z_hi,
                "amp": dr.a_sin, "amp_cos": dr.a_cos, "omega": dr.omega, "t_ramp": dr.t_ramp,
                "mu_s": self.mu_s, "mu_r": self.mu_r}

    def outline(self, reach: float) -> list:
        """The tube's two walls in the plane y = 0 as closed rectangles, at rest."""
        c = self.center[0]
        return [[(c + s * a, z) for a, z in ((self.r_in, self.z_lo), (self.r_out, self.z_lo),
                                             (self.r_out, self.z_hi), (self.r_in, self.z_hi),
                                             (self.r_in, self.z_lo))] for s in (-1, 1)]


# The registry of wall kinds: kind code -> class (its parameters and its outline; its contact
# function: taichi_dem/engine/walls.py CONTACTS). A wall of a kind not listed here is refused
# when an engine is built.
WALL_KINDS = {cls.kind: cls for cls in (PlaneWall, CylinderWall, AnnulusWall)}
