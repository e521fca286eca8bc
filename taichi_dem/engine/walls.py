"""Wall primitives: analytic surfaces that are contact partners of infinite mass and radius.

A wall is a row of the ``Wall`` struct field; ``wall_contact`` gives, for one particle and
one wall, the overlap, the unit normal from the particle towards the wall's closest point
and the wall's velocity there. Each kind is one class that brings everything of it: its
parameters (the dataclass, ``as_struct`` for the device), its contact function
(``contact``, a ``ti.func``) and its outline for figures and exports (``outline``). The
classes are registered in ``WALL_KINDS``; an engine refuses a wall of any other kind, so no
kind can fall through to another's code. Kinds:

- PLANE: the boundary of the half-space through ``point`` with inward ``normal``;
- CYLINDER: the inside of a cylinder of ``radius`` whose axis is parallel to z through
  ``point`` (the silo's side wall);
- ANNULUS: a solid tube, axis parallel to z through ``point``, radii r_in..r_out, from
  z_lo to z_hi (docs/MODEL.md §5): the closest point of the rectangle [r_in, r_out] x
  [z_lo, z_hi] in the particle's (r, z) half-plane gives the inner face, the outer face,
  the lower and upper rims and their edges with one formula.

Every wall may move along z by the drive law of taichi_dem/model/drive.py (the tube's vibration:
amp = a_sin, amp_cos = a_cos, omega, t_ramp); its velocity enters the contact law.
"""

import math
from dataclasses import dataclass
from typing import ClassVar

import taichi as ti

from ..model.drive import Drive
from .types import vec3

PLANE, CYLINDER, ANNULUS = 0, 1, 2

Wall = ti.types.struct(
    kind=ti.i32,
    point=vec3,
    normal=vec3,
    velocity=vec3,
    radius=ti.f64,
    r_in=ti.f64,
    r_out=ti.f64,
    z_lo=ti.f64,
    z_hi=ti.f64,
    amp=ti.f64,
    amp_cos=ti.f64,
    omega=ti.f64,
    t_ramp=ti.f64,
    mu_s=ti.f64,
    mu_r=ti.f64,
)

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

    @staticmethod
    @ti.func
    def contact(wall: ti.template(), x: vec3, radius: ti.f64, dz: ti.f64):
        dist = (x - wall.point).dot(wall.normal) - dz * wall.normal[2]
        return radius - dist, -wall.normal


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

    @staticmethod
    @ti.func
    def contact(wall: ti.template(), x: vec3, radius: ti.f64, dz: ti.f64):
        rel = vec3(x[0] - wall.point[0], x[1] - wall.point[1], 0.0)
        r2 = rel.norm_sqr()
        delta = -1.0
        en = vec3(0.0, 0.0, 1.0)
        reach = wall.radius - radius  # contact where r > reach
        if reach < 0.0 or r2 > reach * reach:
            r, er = _radial(rel, r2)
            delta = radius - (wall.radius - r)
            en = er
        return delta, en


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

    @staticmethod
    @ti.func
    def contact(wall: ti.template(), x: vec3, radius: ti.f64, dz: ti.f64):
        """Contact only within ``radius`` of the (r, z) rectangle, told apart on squared
        distances without square roots."""
        rel = vec3(x[0] - wall.point[0], x[1] - wall.point[1], 0.0)
        r2 = rel.norm_sqr()
        z = x[2] - dz  # the annulus's frame
        delta = -1.0
        en = vec3(0.0, 0.0, 1.0)
        inner = wall.r_in - radius
        outer = wall.r_out + radius
        if z > wall.z_lo - radius and z < wall.z_hi + radius and r2 < outer * outer \
                and (inner < 0.0 or r2 > inner * inner):
            r, er = _radial(rel, r2)
            delta, en = _annulus_contact(wall, r, er, z, radius)
        return delta, en


# The registry of wall kinds: kind code -> class (its parameters, its contact function and
# its outline). A wall of a kind not listed here is refused when an engine is built.
WALL_KINDS = {cls.kind: cls for cls in (PlaneWall, CylinderWall, AnnulusWall)}


def check_kind(wall) -> int:
    """The kind code of ``wall``, raising ValueError if no wall class is registered for it."""
    kind = getattr(wall, "kind", None)
    if kind not in WALL_KINDS or not isinstance(wall, WALL_KINDS[kind]):
        raise ValueError(f"{type(wall).__name__}: not a registered wall kind "
                         f"(taichi_dem.engine.walls.WALL_KINDS: {', '.join(c.__name__ for c in WALL_KINDS.values())})")
    return kind


@ti.func
def wall_motion(wall: ti.template(), t: ti.f64, s: ti.f64, c: ti.f64):
    """(z offset, velocity) of a wall at time t by the law of taichi_dem/model/drive.py, given the
    drive's phase s = sin(wt), c = cos(wt) from the host (Drive.phase: one sine for the host's
    records and the device's contacts; a Vulkan device has no float64 sine). The same for
    every particle, so the force kernel evaluates it once per step."""
    e, de = 1.0, 0.0
    if wall.t_ramp > 0.0 and t < wall.t_ramp:
        e, de = t / wall.t_ramp, 1.0 / wall.t_ramp
    shape = wall.amp * s + wall.amp_cos * (1.0 - c)
    dz = e * shape
    vel = wall.velocity + vec3(0.0, 0.0, de * shape + e * wall.omega * (wall.amp * c + wall.amp_cos * s))
    return dz, vel


@ti.func
def wall_contact(wall: ti.template(), kind: ti.template(), x: vec3, radius: ti.f64, dz: ti.f64, vel: vec3):
    """(overlap, en from the particle to the wall, wall velocity) for one wall of ``kind``
    (compile-time, a key of WALL_KINDS) displaced by ``dz`` along z and moving with ``vel``
    (from ``wall_motion``). en is meaningful only where the overlap is positive."""
    delta, en = WALL_KINDS[kind].contact(wall, x, radius, dz)
    return delta, en, vel


@ti.func
def _radial(rel: vec3, r2: ti.f64):
    """(distance from the axis, unit radial vector) of a horizontal offset ``rel`` with
    squared length r2 (on the axis: x)."""
    r = ti.sqrt(r2)
    er = vec3(1.0, 0.0, 0.0)
    if r > 0.0:
        er = rel / r
    return r, er


@ti.func
def _annulus_contact(wall: ti.template(), r: ti.f64, er: vec3, z: ti.f64, radius: ti.f64):
    """(overlap, en) of a particle at (r, z) (unit radial er) with a solid tube."""
    delta = -1.0
    en = vec3(0.0, 0.0, 1.0)
    qr = ti.min(ti.max(r, wall.r_in), wall.r_out)
    qz = ti.min(ti.max(z, wall.z_lo), wall.z_hi)
    gap_r, gap_z = qr - r, qz - z
    dist = ti.sqrt(gap_r * gap_r + gap_z * gap_z)
    if dist > 0.0:
        delta = radius - dist
        en = (gap_r * er + gap_z * vec3(0.0, 0.0, 1.0)) / dist
    else:
        # centre inside the solid: push out through the nearest face
        faces = ti.Vector([r - wall.r_in, wall.r_out - r, z - wall.z_lo, wall.z_hi - z])
        k = 0
        for m in ti.static(range(1, 4)):
            if faces[m] < faces[k]:
                k = m
        delta = radius + faces[k]
        if k == 0:
            en = er
        elif k == 1:
            en = -er
        elif k == 2:
            en = vec3(0.0, 0.0, 1.0)
        else:
            en = vec3(0.0, 0.0, -1.0)
    return delta, en
