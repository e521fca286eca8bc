"""Wall primitives: analytic surfaces that are contact partners of infinite mass and radius.

A wall is a row of the ``Wall`` struct field; ``wall_contact`` gives, for one particle and
one wall, the overlap, the unit normal from the particle towards the wall and the wall's
velocity at the contact point. Kinds so far: PLANE (a half-space boundary through
``point`` with inward ``normal``).
"""


from dataclasses import dataclass

import taichi as ti

from .contact_law import vec3

PLANE = 0

Wall = ti.types.struct(
    kind=ti.i32,
    point=vec3,
    normal=vec3,
    velocity=vec3,
    mu_s=ti.f64,
    mu_r=ti.f64,
)


@dataclass
class PlaneWall:
    """A plane through ``point`` whose ``normal`` points into the region of the particles."""

    point: tuple
    normal: tuple
    mu_s: float
    mu_r: float
    velocity: tuple = (0.0, 0.0, 0.0)

    def as_struct(self) -> dict:
        nx, ny, nz = self.normal
        norm = (nx * nx + ny * ny + nz * nz) ** 0.5
        return dict(kind=PLANE, point=self.point, normal=(nx / norm, ny / norm, nz / norm),
                    velocity=self.velocity, mu_s=self.mu_s, mu_r=self.mu_r)


@ti.func
def wall_contact(wall: ti.template(), x: vec3, radius: ti.f64):
    """(overlap, en from the particle to the wall, wall velocity) for one wall."""
    delta = -1.0
    en = vec3(0.0)
    if wall.kind == PLANE:
        dist = (x - wall.point).dot(wall.normal)
        delta = radius - dist
        en = -wall.normal
    return delta, en, wall.velocity
