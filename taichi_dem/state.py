"""Particle state in Taichi fields (positions float64; PHYSICS.md §1 quantities)."""


import numpy as np
import taichi as ti

from .contact_law import vec3


@ti.data_oriented
class ParticleState:
    """Positions, velocities, angular velocities, forces, torques, radii, masses, inertias."""

    VECTORS = ("x", "v", "w", "f", "t")
    SCALARS = ("radius", "mass", "inertia")

    # below this many particles, loops run on one thread: a parallel launch costs more
    SERIAL_BELOW = 256

    def __init__(self, n: int):
        self.n = n
        self.serial = n < self.SERIAL_BELOW
        self.x = ti.Vector.field(3, ti.f64, n)  # position [m]
        self.v = ti.Vector.field(3, ti.f64, n)  # velocity [m/s]
        self.w = ti.Vector.field(3, ti.f64, n)  # angular velocity [rad/s]
        self.f = ti.Vector.field(3, ti.f64, n)  # force [N]
        self.t = ti.Vector.field(3, ti.f64, n)  # torque [N m]
        self.radius = ti.field(ti.f64, n)  # [m]
        self.mass = ti.field(ti.f64, n)  # [kg]
        self.inertia = ti.field(ti.f64, n)  # 2/5 m R^2 [kg m^2]

    def set(self, **arrays: np.ndarray) -> None:
        for name, arr in arrays.items():
            if name not in self.VECTORS + self.SCALARS:
                raise KeyError(name)
            getattr(self, name).from_numpy(np.ascontiguousarray(arr, dtype=np.float64))

    def get(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name).to_numpy() for name in self.VECTORS + self.SCALARS}


__all__ = ["ParticleState", "vec3"]
