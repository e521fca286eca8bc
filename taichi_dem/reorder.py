"""Particles kept in memory in cell order (spatial sorting), as LAMMPS and LIGGGHTS do.

A mixing bed scatters neighbours across memory, and the contact loops then wait on memory
instead of computing. At every neighbour rebuild the particles are moved to the order of
the cell list (slab, cell, index), each with its whole state: position, velocities,
forces, radius, mass, inertia, wall history and contact slots (partner indices renamed,
slots re-sorted, the history of a pair negated where its canonical orientation, lower memory
slot first, flips). ``state.ids`` names the particle in each memory slot; ``state.get``
and ``state.set`` speak particle ids, so the order is invisible outside the kernels.
The cell list moves along (same cells, and memory slot k is the k-th entry), so it needs
no second binning. The scratch space is the neighbour list's previous-slot buffers, which
the rebuild then fills: sorting costs no memory.
"""

import taichi as ti


@ti.data_oriented
class MemoryOrder:
    def __init__(self, state, nlist, wall_history, n_walls):
        self.state, self.nlist, self.wall_history, self.n_walls = state, nlist, wall_history, n_walls

    @ti.func
    def _move_vec(self, field: ti.template()):
        new, scratch = ti.static(self.state.where, self.nlist.old_history)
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
        for field in ti.static((st.x, st.v, st.w, st.f, st.t)):
            self._move_vec(field)
        for i in range(st.n):  # scalars travel together in one scratch vector
            nl.old_history[new[i], 0] = ti.Vector([st.radius[i], st.mass[i], st.inertia[i]])
            nl.old_partner[new[i], 0] = st.ids[i]
        for i in range(st.n):
            p = nl.old_history[i, 0]
            st.radius[i], st.mass[i], st.inertia[i] = p[0], p[1], p[2]
            st.ids[i] = nl.old_partner[i, 0]
        for i in range(st.n):  # the cell list follows: same cells, and slot k is now k-th in it
            nl.old_partner[new[i], 0] = nl.cell_of[i]
        for i in range(st.n):
            nl.cell_of[i] = nl.old_partner[i, 0]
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
                if (i < j) != (row < key):  # the pair's orientation (lower slot first) flipped
                    xi = -xi
                b = s - 1
                while b >= 0 and nl.old_partner[row, b] > key:
                    nl.old_partner[row, b + 1] = nl.old_partner[row, b]
                    nl.old_history[row, b + 1] = nl.old_history[row, b]
                    b -= 1
                nl.old_partner[row, b + 1] = key
                nl.old_history[row, b + 1] = xi
        for i in range(st.n):
            new[st.ids[i]] = i  # from now on: the memory slot of each particle id
