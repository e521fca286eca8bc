"""Particle state in Taichi fields (positions float64; PHYSICS.md §1 quantities).

The fields hold the particles in memory order, which the engine changes at every neighbour
rebuild (reorder.py); ``ids[k]`` is the particle in memory slot k and ``where[p]`` the slot
of particle p. ``get`` and ``set`` take and give arrays in particle-id order.
"""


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
        self.ids = ti.field(ti.i32, n)  # particle id in each memory slot
        self.where = ti.field(ti.i32, n)  # memory slot of each particle id
        self.reset_order()

    def reset_order(self, ids: np.ndarray | None = None) -> None:
        """Particle ``ids[k]`` in memory slot k (default: slot k holds particle k)."""
        ids = np.arange(self.n, dtype=np.int32) if ids is None else np.asarray(ids, dtype=np.int32)
        where = np.empty_like(ids)
        where[ids] = np.arange(self.n, dtype=np.int32)
        self.ids.from_numpy(ids)
        self.where.from_numpy(where)
        self.order = ids  # host copy

    def set(self, **arrays: np.ndarray) -> None:
        """Load arrays given in particle-id order."""
        for name, arr in arrays.items():
            if name not in self.VECTORS + self.SCALARS:
                raise KeyError(name)
            getattr(self, name).from_numpy(np.ascontiguousarray(np.asarray(arr, dtype=np.float64)[self.order]))

    def get(self) -> dict[str, np.ndarray]:
        """Every array in particle-id order."""
        return {name: self.to_ids(getattr(self, name).to_numpy()) for name in self.VECTORS + self.SCALARS}

    def to_ids(self, per_slot: np.ndarray) -> np.ndarray:
        """A per-particle array read in memory order, put into particle-id order."""
        out = np.empty_like(per_slot)
        out[self.order] = per_slot
        return out

    def sync_order(self) -> None:
        """Refresh the host copy of the memory order (after the device reordered)."""
        self.order = self.ids.to_numpy()


__all__ = ["ParticleState", "vec3"]
