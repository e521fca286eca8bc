"""Velocity-Verlet integration of translation and rotation (second order, PHYSICS.md §1).

A step is: half kick (v, ω with the old forces), drift (x), new forces, half kick. Forces
that depend on velocity see the half-step velocity, as in LAMMPS/LIGGGHTS nve/sphere.
Spheres need no orientation, so ω is integrated like v.
"""


import taichi as ti


@ti.data_oriented
class VelocityVerlet:
    def __init__(self, state):
        self.state = state

    @ti.kernel
    def kick_drift(self, dt: ti.f64):
        x, v, w, f, t = ti.static(self.state.x, self.state.v, self.state.w, self.state.f, self.state.t)
        mass, inertia = ti.static(self.state.mass, self.state.inertia)
        for i in range(self.state.n):
            v[i] += (0.5 * dt / mass[i]) * f[i]
            w[i] += (0.5 * dt / inertia[i]) * t[i]
            x[i] += dt * v[i]

    @ti.kernel
    def kick(self, dt: ti.f64):
        x, v, w, f, t = ti.static(self.state.x, self.state.v, self.state.w, self.state.f, self.state.t)
        mass, inertia = ti.static(self.state.mass, self.state.inertia)
        for i in range(self.state.n):
            v[i] += (0.5 * dt / mass[i]) * f[i]
            w[i] += (0.5 * dt / inertia[i]) * t[i]
