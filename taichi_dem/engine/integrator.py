"""Velocity-Verlet integration of translation and rotation (second order, docs/MODEL.md §1).

A step is: half kick (v, ω with the old forces), drift (x), new forces, half kick. Forces
that depend on velocity see the half-step velocity, as in LAMMPS/LIGGGHTS nve/sphere.
Spheres need no orientation, so ω is integrated like v. To save kernel launches, the
closing half kick of one step and the opening half kick of the next run in one kernel
(as two separate additions, so the arithmetic is exactly that of the unfused scheme), and
the same kernel returns the largest displacement since the last neighbour rebuild; within a
step that kernel also evaluates the forces first (``forces_then_kicks``), so a step is one
kernel launch.
"""

import taichi as ti

from .domain import min_image, wrap_position


@ti.data_oriented
class VelocityVerlet:
    def __init__(self, state, x_ref, domain, forces):
        self.state = state
        self.lo, self.period = tuple(domain.lo), domain.period
        self.x_ref = x_ref  # positions at the last neighbour rebuild
        self.forces = forces  # the ForceField whose evaluation the step kernel runs first
        self.disp2 = ti.field(ti.f64, ())

    @ti.kernel
    def kicks_drift(self, dt: ti.f64, kicks: ti.i32) -> ti.f64:
        """``kicks`` half kicks (1 or 2), then the drift; returns the max displacement [m]
        since the last rebuild (a non-finite position counts as huge)."""
        return self._kicks(dt, kicks, True)

    @ti.kernel
    def forces_then_kicks(self, dt: ti.f64, inv_dt: ti.f64, time: ti.f64, s: ti.f64, c: ti.f64, kicks: ti.i32,
                          drift: ti.i32) -> ti.f64:
        """Forces at ``time`` (s, c: the drive's phase then), then ``kicks`` half kicks (0,
        1 or 2) and, if ``drift``, the drift: one kernel launch per step. Returns the max
        displacement since the last rebuild (0 without drift)."""
        self.forces.evaluate(dt, inv_dt, time, s, c)
        return self._kicks(dt, kicks, drift)

    @ti.func
    def _kicks(self, dt, kicks, drift):
        x, v, w, f, t = ti.static(self.state.x, self.state.v, self.state.w, self.state.f, self.state.t)
        mass, inertia, x_ref = ti.static(self.state.mass, self.state.inertia, self.x_ref)
        self.disp2[None] = 0.0
        ti.loop_config(serialize=self.state.serial)
        for i in range(self.state.n):
            hv = (0.5 * dt / mass[i]) * f[i]
            hw = (0.5 * dt / inertia[i]) * t[i]
            for _ in range(kicks):  # in float64, stored in the state's type
                v[i] = ti.cast(v[i] + hv, self.state.real)
                w[i] = ti.cast(w[i] + hw, self.state.real)
            if drift:
                x[i] = wrap_position(x[i] + dt * v[i], self.lo, self.period)
                r = min_image(x[i] - x_ref[i], self.period).norm_sqr()
                if not (r <= 1e300):
                    r = 1e300
                if r > self.disp2[None]:  # atomics only on a new maximum
                    ti.atomic_max(self.disp2[None], r)
        return ti.sqrt(self.disp2[None])
