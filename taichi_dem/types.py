"""Taichi value types shared by every module (one place)."""

import taichi as ti

vec3 = ti.types.vector(3, ti.f64)


def vector(width: int):
    """The float64 vector type of ``width`` components (a contact history, a scratch row)."""
    return ti.types.vector(width, ti.f64)
