"""The walls on the device: the ``Wall`` struct, each kind's contact function and the drive's
motion (the kinds' parameters and outlines, no Taichi: taichi_dem/model/wall_shapes.py).

``wall_contact`` gives, for one particle and one wall, the overlap, the unit normal from the
particle towards the wall's closest point and the wall's velocity there. Each kind's contact
is one ``ti.func`` in ``CONTACTS`` under its kind code (model/wall_shapes.py ``WALL_KINDS``);
an engine refuses a wall of any other kind, so no kind can fall through to another's code.
The ANNULUS contact takes the closest point of the rectangle [r_in, r_out] x [z_lo, z_hi] in
the particle's (r, z) half-plane: the inner face, the outer face, the lower and upper rims
and their edges with one formula.

Every wall may move along z by the drive law of taichi_dem/model/drive.py (the tube's vibration:
amp = a_sin, amp_cos = a_cos, omega, t_ramp); its velocity enters the contact law.
"""

import taichi as ti

from ..model.wall_shapes import (  # noqa: F401  (the kinds, re-exported for the engine's users)
    ANNULUS,
    CYLINDER,
    PLANE,
    WALL_KINDS,
    AnnulusWall,
    CylinderWall,
    PlaneWall,
)
from .types import vec3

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


@ti.func
def _plane_contact(wall: ti.template(), x: vec3, radius: ti.f64, dz: ti.f64):
    dist = (x - wall.point).dot(wall.normal) - dz * wall.normal[2]
    return radius - dist, -wall.normal


@ti.func
def _cylinder_contact(wall: ti.template(), x: vec3, radius: ti.f64, dz: ti.f64):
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


@ti.func
def _annulus_wall_contact(wall: ti.template(), x: vec3, radius: ti.f64, dz: ti.f64):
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


# Each kind's contact function (overlap, en) by its kind code: the device side of WALL_KINDS.
CONTACTS = {PLANE: _plane_contact, CYLINDER: _cylinder_contact, ANNULUS: _annulus_wall_contact}


def check_kind(wall) -> int:
    """The kind code of ``wall``, raising ValueError if no wall class is registered for it."""
    kind = getattr(wall, "kind", None)
    if kind not in WALL_KINDS or not isinstance(wall, WALL_KINDS[kind]) or kind not in CONTACTS:
        known = ", ".join(c.__name__ for c in WALL_KINDS.values())
        raise ValueError(f"{type(wall).__name__}: not a registered wall kind (taichi_dem.model.wall_shapes.WALL_KINDS: "
                         f"{known})")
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
    delta, en = CONTACTS[kind](wall, x, radius, dz)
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
