"""Particle state in Taichi fields (positions float64; docs/MODEL.md §1 quantities).

``PARTICLE_FIELDS`` is the one declared record of per-particle quantities: the fields are
made from it, and ``get``/``set`` (hence checkpoints), the memory reordering (reorder.py)
and the memory accounting (``Engine.field_bytes``) all iterate over it, so adding a
per-particle quantity is one line here.

The fields hold the particles in memory order, which the engine changes at every neighbour
rebuild (reorder.py); ``ids[k]`` is the particle in memory slot k and ``where[p]`` the slot
of particle p. ``get`` and ``set`` take and give arrays in particle-id order.
"""

from dataclasses import dataclass

import numpy as np
import taichi as ti

from .types import load


@dataclass(frozen=True)
class ParticleField:
    """One per-particle quantity: ``width`` components (1: a scalar) in ``units``; float64,
    or the run's dynamic type (``numerics.precision``: float32 when mixed) if ``dynamic``."""

    name: str
    width: int
    units: str
    long_name: str
    dynamic: bool = False


PARTICLE_FIELDS = (
    ParticleField("x", 3, "m", "position"),
    ParticleField("v", 3, "m s-1", "velocity", dynamic=True),
    ParticleField("w", 3, "rad s-1", "angular velocity", dynamic=True),
    ParticleField("f", 3, "N", "force", dynamic=True),
    ParticleField("t", 3, "N m", "torque", dynamic=True),
    ParticleField("radius", 1, "m", "radius"),
    ParticleField("mass", 1, "kg", "mass"),
    ParticleField("inertia", 1, "kg m2", "moment of inertia, 2/5 m R^2"),
)


def record_layout() -> dict:
    """The per-particle record as ``ParticleState.get`` gives it, hence as a checkpoint holds
    it: name -> [width, dtype], in the record's order; float64 always (a float32 field's
    values are widened exactly). A checkpoint records it (recording/layout.py)."""
    return {f.name: [f.width, "f8"] for f in PARTICLE_FIELDS}


@ti.data_oriented
class ParticleState:
    """The fields of ``PARTICLE_FIELDS``, plus the memory order (``ids``, ``where``)."""

    FIELDS = PARTICLE_FIELDS
    NAMES = tuple(f.name for f in PARTICLE_FIELDS)

    # below this many particles, loops run on one thread: a parallel launch costs more
    SERIAL_BELOW = 256

    def __init__(self, n: int, real=ti.f64):
        self.n = n
        self.real = real  # the type of the dynamic fields
        self.serial = n < self.SERIAL_BELOW
        for f in self.FIELDS:
            dtype = real if f.dynamic else ti.f64
            setattr(self, f.name, ti.field(dtype, n) if f.width == 1 else ti.Vector.field(f.width, dtype, n))
        self.ids = ti.field(ti.i32, n)  # particle id in each memory slot
        self.where = ti.field(ti.i32, n)  # memory slot of each particle id
        self.reset_order()

    def fields(self):
        """(declaration, Taichi field) of every per-particle quantity."""
        return [(f, getattr(self, f.name)) for f in self.FIELDS]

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
            if name not in self.NAMES:
                raise KeyError(name)
            load(getattr(self, name), np.asarray(arr, dtype=np.float64)[self.order])

    def get(self) -> dict[str, np.ndarray]:
        """Every array in particle-id order (float64; a float32 field's values widened exactly)."""
        return {name: self.to_ids(getattr(self, name).to_numpy().astype(np.float64, copy=False))
                for name in self.NAMES}

    def to_ids(self, per_slot: np.ndarray) -> np.ndarray:
        """A per-particle array read in memory order, put into particle-id order."""
        out = np.empty_like(per_slot)
        out[self.order] = per_slot
        return out

    def sync_order(self) -> None:
        """Refresh the host copy of the memory order (after the device reordered)."""
        self.order = self.ids.to_numpy()
