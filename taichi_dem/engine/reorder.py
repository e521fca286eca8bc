"""Particles kept in memory in cell order (spatial sorting), as LAMMPS and LIGGGHTS do.

A mixing bed scatters neighbours across memory, and the contact loops then wait on memory
instead of computing. At every neighbour rebuild the particles are moved to the order of
the cell list (slab, cell, index), each with its whole state: every field of the declared
record (state.PARTICLE_FIELDS), the ids, the wall history and the contact slots (partner
indices renamed, slots re-sorted, the history of a pair turned by the rule of pairs.py where
its orientation flips). ``state.ids`` names the particle in each memory slot; ``state.get``
and ``state.set`` speak particle ids, so the order is invisible outside the kernels.
The cell list moves along (same cells, and memory slot k is the k-th entry), so it needs
no second binning. The scratch space is the neighbour list's previous-slot buffers (of the
dynamic type: the history's, velocities', forces') and its rebuild reference positions
(float64: positions, radii, masses, inertias), which the rebuild then fills: sorting costs
no memory, and no value passes through a narrower type.
"""

import taichi as ti

from .pairs import flipped, turn


@ti.data_oriented
class MemoryOrder:
    def __init__(self, state, nlist, wall_history, n_walls, history_signs):
        self.state, self.nlist, self.wall_history, self.n_walls = state, nlist, wall_history, n_walls
        self.signs = tuple(history_signs)
        self.rows = nlist.old_history.n  # components per slot of the dynamic scratch
        for decl, _ in state.fields():
            room = self.rows * nlist.capacity if decl.dynamic else (1 if decl.width == 1 else 3)
            if decl.width > room or (not decl.dynamic and decl.width not in (1, 3)):
                raise ValueError(f"particle field {decl.name}: {decl.width} components do not fit the "
                                 f"reordering's scratch of {room}")

    @ti.func
    def _move(self, field: ti.template(), width: ti.template(), dynamic: ti.template()):
        """Permute one per-particle field (``width`` components) through the scratch of its type."""
        if ti.static(dynamic):
            self._move_slots(field, width, self.nlist.old_history)
        else:
            self._move_ref(field, width)

    @ti.func
    def _move_ref(self, field: ti.template(), width: ti.template()):
        """A float64 field of at most three components through x_ref (3 float64 per particle)."""
        new, scratch = ti.static(self.state.where, self.nlist.x_ref)
        if ti.static(width == 3):
            for i in range(self.state.n):
                scratch[new[i]] = field[i]
            for i in range(self.state.n):
                field[i] = scratch[i]
        else:
            for i in range(self.state.n):
                scratch[new[i]][0] = field[i]
            for i in range(self.state.n):
                field[i] = scratch[i][0]

    @ti.func
    def _move_slots(self, field: ti.template(), width: ti.template(), scratch: ti.template()):
        new = ti.static(self.state.where)
        rows = ti.static(self.rows)
        if ti.static(width == rows):
            for i in range(self.state.n):
                scratch[new[i], 0] = field[i]
            for i in range(self.state.n):
                field[i] = scratch[i, 0]
        elif ti.static(width == 1):
            for i in range(self.state.n):
                scratch[new[i], 0][0] = field[i]
            for i in range(self.state.n):
                field[i] = scratch[i, 0][0]
        else:
            for i in range(self.state.n):
                for c in ti.static(range(width)):
                    scratch[new[i], c // rows][c % rows] = field[i][c]
            for i in range(self.state.n):
                for c in ti.static(range(width)):
                    field[i][c] = scratch[i, c // rows][c % rows]

    @ti.func
    def _move_index(self, field: ti.template()):
        """Permute one per-particle int32 field through the integer scratch."""
        new, scratch = ti.static(self.state.where, self.nlist.old_partner)
        for i in range(self.state.n):
            scratch[new[i], 0] = field[i]
        for i in range(self.state.n):
            field[i] = scratch[i, 0]

    @ti.kernel
    def apply(self):
        """Move every particle to its place in the cell list (after ``nlist.bin``)."""
        st, nl = self.state, self.nlist
        new = ti.static(st.where)  # used as 'new slot of the particle in slot i' until the end
        for k in range(st.n):
            new[nl.cell_particles[k]] = k
        for decl, field in ti.static(st.fields()):
            self._move(field, decl.width, decl.dynamic)
        self._move_index(st.ids)
        self._move_index(nl.cell_of)  # the cell list follows: same cells, and slot k is now k-th in it
        for i in range(st.n):
            nl.cell_particles[i] = i
        for k in ti.static(range(self.n_walls)):
            for i in range(st.n):
                nl.old_history[new[i], 0] = self.wall_history[i, k]
            for i in range(st.n):
                self.wall_history[i, k] = nl.old_history[i, 0]
        # contact slots into the previous-slot buffers, partners renamed and re-sorted
        for i in range(st.n):
            m = nl.count[i]
            row = new[i]
            nl.old_count[row] = m
            for s in range(m):
                j = nl.partner[i, s]
                key = new[j]
                xi = nl.history[i, s]
                if flipped(i, j, row, key):
                    xi = turn(xi, self.signs)
                b = s - 1
                while b >= 0 and nl.old_partner[row, b] > key:
                    nl.old_partner[row, b + 1] = nl.old_partner[row, b]
                    nl.old_history[row, b + 1] = nl.old_history[row, b]
                    b -= 1
                nl.old_partner[row, b + 1] = key
                nl.old_history[row, b + 1] = xi
        for i in range(st.n):
            new[st.ids[i]] = i  # from now on: the memory slot of each particle id
