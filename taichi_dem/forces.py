"""Force and torque on every particle: contacts with particles and walls, plus gravity.

Each particle gathers the forces of its own contact slots in slot order (no atomics), so
the sums are deterministic on any thread count. A pair is always evaluated in canonical
orientation (lower id first), so both partners compute bit-identical forces and histories:
F_ij = −F_ji exactly (Newton's third law to the last bit).
"""


import taichi as ti

from .contact_law import contact_force, vec3
from .domain import min_image
from .walls import wall_contact, wall_motion


@ti.data_oriented
class ForceField:
    def __init__(self, state, nlist, walls, n_walls, law, pp_friction, wall_history):
        self.state, self.nlist, self.walls, self.law = state, nlist, walls, law
        self.n_walls = n_walls
        self.period = nlist.period
        self.pp_friction = pp_friction  # struct field: mu_s, mu_r of particle-particle contacts
        self.wall_history = wall_history  # ξ per particle and wall
        self.wall_dz = ti.field(ti.f64, max(1, n_walls))  # this step's wall offsets along z
        self.wall_vel = ti.Vector.field(3, ti.f64, max(1, n_walls))  # and velocities

    @ti.kernel
    def compute(self, gravity: vec3, dt: ti.f64, time: ti.f64):
        x, v, w, f, t = ti.static(self.state.x, self.state.v, self.state.w, self.state.f, self.state.t)
        radius, mass, inertia = ti.static(self.state.radius, self.state.mass, self.state.inertia)
        count, partner, history = ti.static(self.nlist.count, self.nlist.partner, self.nlist.history)
        for k in ti.static(range(self.n_walls)):  # once per step, before the particle loop
            self.wall_dz[k], self.wall_vel[k] = wall_motion(self.walls[k], time)
        ti.loop_config(serialize=self.state.serial)
        for i in range(self.state.n):
            ri = radius[i]
            force = mass[i] * gravity
            torque = vec3(0.0)
            for s in range(count[i]):
                j = partner[i, s]
                a, b = ti.min(i, j), ti.max(i, j)
                sign = 1.0 if i == a else -1.0
                d = min_image(x[b] - x[a], self.period)
                ra, rb = radius[a], radius[b]
                d2 = d.norm_sqr()
                if d2 < (ra + rb) * (ra + rb):  # in contact: only then the square root
                    dist = ti.sqrt(d2)
                    delta = ra + rb - dist
                    en = d / dist  # from a to b
                    r_eff = ra * rb / (ra + rb)
                    i_eff = inertia[a] * inertia[b] / (inertia[a] + inertia[b])
                    vc = v[b] - v[a] + w[b].cross(-rb * en) - w[a].cross(ra * en)
                    fn, ft, mr, xi = contact_force(
                        en, delta, vc, w[a] - w[b], r_eff, i_eff, history[i, s],
                        self.pp_friction[None].mu_s, self.pp_friction[None].mu_r, self.law[None], dt)
                    history[i, s] = xi
                    force += sign * (fn + ft)
                    # lever arm R_i toward the contact point: R_i (sign en) × (sign ft)
                    torque += (ri * en).cross(ft) + sign * mr
                else:
                    history[i, s] = vec3(0.0)  # contact open: history deleted
            for k in ti.static(range(self.n_walls)):
                delta, en, vw = wall_contact(self.walls[k], x[i], ri, self.wall_dz[k], self.wall_vel[k])
                if delta > 0.0:
                    vc = vw - v[i] - w[i].cross(ri * en)
                    fn, ft, mr, xi = contact_force(
                        en, delta, vc, w[i], ri, inertia[i], self.wall_history[i, k],
                        self.walls[k].mu_s, self.walls[k].mu_r, self.law[None], dt)
                    self.wall_history[i, k] = xi
                    force += fn + ft
                    torque += (ri * en).cross(ft) + mr
                else:
                    self.wall_history[i, k] = vec3(0.0)
            f[i] = force
            t[i] = torque
