"""Velocity-Verlet integration of translation and rotation (second order, PHYSICS.md §1).

A step is: half kick (v, ω with the old forces), drift (x), new forces, half kick. Forces
that depend on velocity see the half-step velocity, as in LAMMPS/LIGGGHTS nve/sphere.
Spheres need no orientation, so ω is integrated like v. To save kernel launches, the
closing half kick of one step and the opening half kick of the next run in one kernel
(as two separate additions, so the arithmetic is exactly that of the unfused scheme), and
the same kernel returns the largest displacement since the last neighbour rebuild.
"""

import taichi as ti

from .domain import min_image, wrap_position


@ti.data_oriented
class VelocityVerlet:
    def __init__(self, state, x_ref, domain):
        self.state = state
        self.lo, self.period = tuple(domain.lo), domain.period
        self.x_ref = x_ref  # positions at the last neighbour rebuild
        self.disp2 = ti.field(ti.f64, ())

    @ti.kernel
    def kicks_drift(self, dt: ti.f64, kicks: ti.i32) -> ti.f64:
        """``kicks`` half kicks (1 or 2), then the drift; returns the max displacement [m]
        since the last rebuild (a non-finite position counts as huge)."""
        x, v, w, f, t = ti.static(self.state.x, self.state.v, self.state.w, self.state.f, self.state.t)
        mass, inertia, x_ref = ti.static(self.state.mass, self.state.inertia, self.x_ref)
        self.disp2[None] = 0.0
        ti.loop_config(serialize=self.state.serial)
        for i in range(self.state.n):
            hv = (0.5 * dt / mass[i]) * f[i]
            hw = (0.5 * dt / inertia[i]) * t[i]
            for _ in range(kicks):
                v[i] += hv
                w[i] += hw
            x[i] = wrap_position(x[i] + dt * v[i], self.lo, self.period)
            r = min_image(x[i] - x_ref[i], self.period).norm_sqr()
            if not (r <= 1e300):
                r = 1e300
            ti.atomic_max(self.disp2[None], r)
        return ti.sqrt(self.disp2[None])

    @ti.kernel
    def kick(self, dt: ti.f64):
        """The closing half kick."""
        v, w, f, t = ti.static(self.state.v, self.state.w, self.state.f, self.state.t)
        mass, inertia = ti.static(self.state.mass, self.state.inertia)
        ti.loop_config(serialize=self.state.serial)
        for i in range(self.state.n):
            v[i] += (0.5 * dt / mass[i]) * f[i]
            w[i] += (0.5 * dt / inertia[i]) * t[i]
