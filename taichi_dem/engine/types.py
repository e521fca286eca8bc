"""Taichi value types shared by every module (one place)."""

import taichi as ti

vec3 = ti.types.vector(3, ti.f64)


def vector(width: int, dtype=ti.f64):
    """The vector type of ``width`` components (a contact history, a scratch row)."""
    return ti.types.vector(width, dtype)


PRECISIONS = {"float64": ti.f64, "mixed": ti.f32}  # numerics.precision -> type of the dynamic quantities


def load(field, array) -> None:
    """``field.from_numpy`` with the array first converted to the field's type (a float32
    field takes float64 values rounded once, here, not in a kernel that warns of it)."""
    import numpy as np

    types = {ti.f32: np.float32, ti.f64: np.float64, ti.i32: np.int32, ti.i64: np.int64}
    field.from_numpy(np.ascontiguousarray(array, dtype=types[field.dtype]))


def clear(field) -> None:
    """Set a float field to zero, whatever its type."""
    import numpy as np

    width = (field.n,) if hasattr(field, "n") else ()
    load(field, np.zeros(field.shape + width))


def real(precision: str):
    """The type of velocities, forces, torques, contact history and the contact law's
    arithmetic for ``precision`` (positions, radii, masses, inertias and each contact's
    geometry are float64 in both)."""
    if precision not in PRECISIONS:
        raise ValueError(f"numerics.precision: unknown precision {precision!r} (one of {', '.join(PRECISIONS)})")
    return PRECISIONS[precision]
