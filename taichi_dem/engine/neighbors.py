"""Cell-list neighbour search with a Verlet skin and per-particle contact slots.

Each particle owns ``capacity`` slots: the memory slots of its partners within
R_i + R_j + skin, sorted, and the history of each pair, an opaque vector of
``history_width`` components (contact_law.py) always in the pair's canonical orientation
(pairs.py), which no change of owner alters. Two layouts:

- ``half=False`` (full list): every pair sits in both partners' slots; each particle gathers
  its own forces (no scatter), which suits the GPU.
- ``half=True`` (half list): each pair sits once, with its *owner*, the partner in the lower
  slab, or the lower memory slot within a slab. Slabs are the layers of cells along the slab axis
  (the longest non-periodic axis, the slowest-varying cell index), so the partner of a pair
  owned in slab s lies in slab s or s + 1: the forces of alternate slabs can be scattered
  in parallel without atomics (see forces.py), each pair evaluated once.

On every rebuild the history is carried to the new list by matching partners (in the
owner's old slots, and in the partner's when ownership moved), so it survives any number of
rebuilds. A particle with more candidates than slots raises ``ContactOverflowError`` —
nothing is dropped silently. Binning is a counting sort (no per-cell capacity, so cells
cannot overflow), each cell's particles sorted by slot so that the order is reproducible.
"""


import math
import time

import numpy as np
import taichi as ti

from .domain import min_image
from .types import clear, load, vec3


class ContactOverflowError(RuntimeError):
    """More neighbours than contact slots."""


class DomainError(RuntimeError):
    """A particle outside the neighbour grid (it left the domain) or a non-finite position."""


@ti.data_oriented
class NeighborList:
    MAX_CELLS = 50_000_000

    def __init__(self, n: int, capacity: int, domain, cell_size: float, skin: float, serial: bool = False,
                 half: bool = False, history_width: int = 3, history_dtype=ti.f64):
        self.n, self.capacity, self.skin, self.serial = n, capacity, skin, serial
        self.history_type = ti.types.vector(history_width, history_dtype)
        self.domain = domain
        self.lo = np.asarray(domain.lo, dtype=np.float64)
        extent = np.asarray(domain.hi, dtype=np.float64) - self.lo
        dims = []
        for k in range(3):
            if domain.periodic[k]:
                m = int(math.floor(extent[k] / cell_size))
                if m < 3:
                    raise ValueError(f"periodic axis {'xyz'[k]} is shorter than three neighbour cells")
                dims.append(m)
            else:
                dims.append(max(1, int(math.ceil(extent[k] / cell_size))))
        self.dims = tuple(dims)
        # periodic axes: cells tile the period exactly (each at least cell_size wide)
        self.h = tuple(extent[k] / dims[k] if domain.periodic[k] else cell_size for k in range(3))
        self.period = domain.period
        open_axes = [k for k in range(3) if not domain.periodic[k]]
        if half and not open_axes:
            raise ValueError("a half neighbour list needs one non-periodic axis for its slabs")
        # slab axis: the longest non-periodic axis; cell index = (c[a2] n1 + c[a1]) n0 + c[a0]
        slab = max(open_axes, key=lambda k: dims[k]) if open_axes else 2
        self.axes = tuple(k for k in range(3) if k != slab) + (slab,)
        self.half = half
        self.n_slabs = dims[slab]
        self.slab_cells = dims[self.axes[0]] * dims[self.axes[1]]
        ncell = self.dims[0] * self.dims[1] * self.dims[2]
        if ncell > self.MAX_CELLS:
            raise ValueError(f"neighbour grid of {self.dims} cells is too large: shrink the domain")
        self.cell_count = ti.field(ti.i32, ncell)
        self.cell_start = ti.field(ti.i32, ncell + 1)
        # the prefix sum over cells runs in blocks of about sqrt(ncell) cells: block totals in
        # parallel, their offsets serially, then each block's cells in parallel again
        self.scan_block = max(64, int(math.isqrt(ncell)))
        self.block_start = ti.field(ti.i32, -(-ncell // self.scan_block) + 1)
        self.cell_of = ti.field(ti.i32, n)
        self.cell_particles = ti.field(ti.i32, n)
        self.count = ti.field(ti.i32, n)  # active slots per particle
        self.partner = ti.field(ti.i32, (n, capacity))
        self.history = ti.Vector.field(history_width, history_dtype, (n, capacity))  # per slot, canonical orientation
        self.old_count = ti.field(ti.i32, n)
        self.old_partner = ti.field(ti.i32, (n, capacity))
        self.old_history = ti.Vector.field(history_width, history_dtype, (n, capacity))
        self.x_ref = ti.Vector.field(3, ti.f64, n)  # positions at the last rebuild
        self.max_candidates = ti.field(ti.i32, ())
        self.outside = ti.field(ti.i32, ())
        self.nonfinite = ti.field(ti.i32, ())
        self.rebuilds = 0
        self.rebuild_seconds = 0.0  # wall time in rebuild(), the sorting included (read back: synchronised)

    # -- binning -----------------------------------------------------------------
    @ti.func
    def linear(self, c):
        a0, a1, a2 = ti.static(self.axes)
        return (c[a2] * self.dims[a1] + c[a1]) * self.dims[a0] + c[a0]

    @ti.func
    def coords(self, lin):
        a0, a1, a2 = ti.static(self.axes)
        c = ti.Vector([0, 0, 0])
        c[a0] = lin % self.dims[a0]
        c[a1] = (lin // self.dims[a0]) % self.dims[a1]
        c[a2] = lin // (self.dims[a0] * self.dims[a1])
        return c

    @ti.kernel
    def _bin(self, x: ti.template()):
        lo = vec3(self.lo[0], self.lo[1], self.lo[2])
        h = vec3(self.h[0], self.h[1], self.h[2])
        nx, ny, nz = ti.static(self.dims)
        for c in self.cell_count:
            self.cell_count[c] = 0
        self.outside[None] = 0
        self.nonfinite[None] = 0
        ti.loop_config(serialize=self.serial)
        for i in range(self.n):
            if not (x[i].norm_sqr() < 1e300):
                self.nonfinite[None] = i + 1
            c = ti.cast(ti.floor((x[i] - lo) / h), ti.i32)
            if not (0 <= c[0] < nx and 0 <= c[1] < ny and 0 <= c[2] < nz):
                self.outside[None] = i + 1
                c = ti.max(ti.min(c, ti.Vector([nx - 1, ny - 1, nz - 1])), 0)
            lin = self.linear(c)
            self.cell_of[i] = lin
            ti.atomic_add(self.cell_count[lin], 1)

    @ti.kernel
    def _scan(self):
        """cell_start = exclusive prefix sum of cell_count (then cleared), in three passes
        that are parallel but the middle one, over the blocks' totals: a serial loop over
        every cell is one GPU thread walking a million cells."""
        ncell, size = ti.static(self.cell_count.shape[0], self.scan_block)
        nblock = ti.static(self.block_start.shape[0] - 1)
        for b in range(nblock):
            total = 0
            for c in range(b * size, ti.min((b + 1) * size, ncell)):
                total += self.cell_count[c]
            self.block_start[b + 1] = total
        ti.loop_config(serialize=True)
        for b in range(nblock):
            self.block_start[b + 1] += self.block_start[b]
        for b in range(nblock):
            run = self.block_start[b]
            for c in range(b * size, ti.min((b + 1) * size, ncell)):
                self.cell_start[c] = run
                run += self.cell_count[c]
                self.cell_count[c] = 0
        self.cell_start[ncell] = self.block_start[nblock]

    @ti.kernel
    def _fill(self):
        ti.loop_config(serialize=self.serial)
        for i in range(self.n):
            lin = self.cell_of[i]
            k = ti.atomic_add(self.cell_count[lin], 1)
            self.cell_particles[self.cell_start[lin] + k] = i
        for c in range(self.cell_count.shape[0]):  # each cell's particles by slot (insertion sort)
            for a in range(self.cell_start[c] + 1, self.cell_start[c + 1]):
                key = self.cell_particles[a]
                b = a - 1
                while b >= self.cell_start[c] and self.cell_particles[b] > key:
                    self.cell_particles[b + 1] = self.cell_particles[b]
                    b -= 1
                self.cell_particles[b + 1] = key

    def bin(self, x) -> None:
        """Sort the particles into cells (counting sort), raising if one is outside or NaN."""
        self._bin(x)
        bad = int(self.nonfinite[None])
        if bad:
            raise DomainError(f"particle {bad - 1} has a non-finite position (NaN or inf): the run diverged")
        out = int(self.outside[None])
        if out:
            p = x[out - 1]
            raise DomainError(
                f"particle {out - 1} at ({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g}) m left the domain "
                f"[{list(self.domain.lo)}, {list(self.domain.hi)}]"
            )
        self._scan()
        self._fill()

    # -- list building and history carry ----------------------------------------------
    @ti.kernel
    def _save_old(self):
        for i, s in self.partner:
            self.old_partner[i, s] = self.partner[i, s]
            self.old_history[i, s] = self.history[i, s]
        for i in range(self.n):
            self.old_count[i] = self.count[i]

    @ti.func
    def owns(self, i, j) -> bool:
        """Whether pair (i, j) sits in i's slots: always for a full list; for a half list, when
        i's slab is below j's, or the slab is the same and i < j."""
        keep = i != j
        if ti.static(self.half):
            si = self.cell_of[i] // self.slab_cells
            sj = self.cell_of[j] // self.slab_cells
            keep = si < sj or (si == sj and i < j)
        return keep

    @ti.kernel
    def _build(self, x: ti.template(), radius: ti.template(), skin: ti.f64):
        nx, ny, nz = ti.static(self.dims)
        cap = ti.static(self.capacity)
        self.max_candidates[None] = 0
        ti.loop_config(serialize=self.serial)
        for i in range(self.n):
            c = self.coords(self.cell_of[i])
            found = 0
            px, py, pz = ti.static(self.domain.periodic)
            for dz, dy, dx in ti.static(ti.ndrange((-1, 2), (-1, 2), (-1, 2))):
                ox, oy, oz = c[0] + dx, c[1] + dy, c[2] + dz
                if ti.static(px):
                    ox = (ox + nx) % nx
                if ti.static(py):
                    oy = (oy + ny) % ny
                if ti.static(pz):
                    oz = (oz + nz) % nz
                if 0 <= ox < nx and 0 <= oy < ny and 0 <= oz < nz:
                    nc = self.linear(ti.Vector([ox, oy, oz]))
                    for k in range(self.cell_start[nc], self.cell_start[nc + 1]):
                        j = self.cell_particles[k]
                        if self.owns(i, j):
                            if min_image(x[j] - x[i], self.period).norm() < radius[i] + radius[j] + skin:
                                if found < cap:
                                    self.partner[i, found] = j
                                found += 1
            ti.atomic_max(self.max_candidates[None], found)
            m = ti.min(found, cap)
            # insertion sort by partner id: slot order independent of thread timing
            for a in range(1, m):
                key = self.partner[i, a]
                b = a - 1
                while b >= 0 and self.partner[i, b] > key:
                    self.partner[i, b + 1] = self.partner[i, b]
                    b -= 1
                self.partner[i, b + 1] = key
            # carry the history from the old sorted list by partner id (merge); its orientation
            # is the pair's, whoever owned it (pairs.py)
            p = 0
            n_old = self.old_count[i]
            for s in range(m):
                j = self.partner[i, s]
                while p < n_old and self.old_partner[i, p] < j:
                    p += 1
                xi = self.history_type(0.0)
                if p < n_old and self.old_partner[i, p] == j:
                    xi = self.old_history[i, p]
                else:  # ownership moved (or the list was a half list): the pair was in j's slots
                    for q in range(self.old_count[j]):
                        if self.old_partner[j, q] == i:
                            xi = self.old_history[j, q]
                self.history[i, s] = xi
            self.count[i] = m
            self.x_ref[i] = x[i]

    def rebuild(self, x, radius, reorder=None) -> None:
        """Rebuild the lists from positions ``x``; raise on overflow or a particle outside.
        ``reorder``, if given, moves the particles into cell order, with the cell list, and
        fills the previous-slot buffers itself (reorder.py). Counts itself (``rebuilds``) and
        its wall time (``rebuild_seconds``: the step before it ended with a value read back
        and it ends with one, so the time is the rebuild's on a GPU too)."""
        t0 = time.perf_counter()
        self.bin(x)
        if reorder is None:
            self._save_old()
        else:
            reorder()
        self._build(x, radius, self.skin)
        self.rebuilds += 1
        found = int(self.max_candidates[None])
        self.rebuild_seconds += time.perf_counter() - t0
        if found > self.capacity:
            raise ContactOverflowError(
                f"a particle has {found} neighbours within the skin but only "
                f"{self.capacity} contact slots; raise numerics.contact_capacity"
            )

    def clear_history(self) -> None:
        self.count.fill(0)
        clear(self.history)
        self.partner.fill(0)

    def load(self, count, partner, history, x_ref) -> None:
        """Set the contact slots (memory order, canonical orientation) and the rebuild
        reference positions, as ``export`` gives them; then call ``bin(x_ref)``."""
        for field, arr in ((self.count, count), (self.partner, partner), (self.history, history),
                           (self.x_ref, x_ref)):
            load(field, arr)

    def field_groups(self) -> dict[str, list]:
        """Its Taichi fields by purpose, for memory accounting."""
        return {"neighbours": [self.count, self.partner, self.history, self.old_count, self.old_partner,
                               self.old_history, self.x_ref, self.cell_of, self.cell_particles],
                "cells": [self.cell_count, self.cell_start, self.block_start]}

    def export(self) -> dict[str, np.ndarray]:
        return {"count": self.count.to_numpy(), "partner": self.partner.to_numpy(),
                "history": self.history.to_numpy()}
