"""Force and torque on every particle: contacts with particles and walls, plus gravity.

A pair is always evaluated in canonical orientation (lower memory slot first), so its force and
history do not depend on which partner evaluates it: F_ij = −F_ji exactly. Two schemes,
both deterministic on any thread count (no float atomics):

- full list (GPU): each particle gathers the forces of its own slots in slot order; every
  pair is evaluated twice, once by each partner.
- half list (CPU): each pair is evaluated once, by its owner, which adds the force to itself
  and to the partner. The owners of slab s only write particles of slabs s and s + 1
  (neighbors.py), so all even slabs run in parallel, then all odd slabs; each slab walks its
  particles in (cell, memory slot) order, so every particle's sum has a fixed order.
"""


import taichi as ti

from .domain import min_image
from .pairs import canonical
from .walls import wall_contact, wall_motion

CPU_BLOCK = 512  # iterations per task of a parallel loop on Taichi 1.7's CPU backend


def inverse(dt: float) -> float:
    """1/dt for the contact law's rolling cap; 0 where dt = 0 (no step, no cap)."""
    return 1.0 / dt if dt > 0.0 else 0.0


@ti.data_oriented
class ForceField:
    def __init__(self, state, nlist, walls, wall_kinds, law, pp_friction, wall_history):
        self.state, self.nlist, self.walls, self.law = state, nlist, walls, law  # law: ContactLaw
        self.real, self.vec = law.real, law.vec  # the law's type: contacts are computed in it
        self.wall_kinds = tuple(wall_kinds)  # compiled in: each wall's code is its kind's only
        self.n_walls = len(self.wall_kinds)
        self.period = nlist.period
        self.pp_friction = pp_friction  # struct field: mu_s, mu_r of particle-particle contacts
        self.wall_history = wall_history  # ξ per particle and wall
        self.gravity = ti.Vector.field(3, ti.f64, ())  # [m/s^2]
        self.wall_dz = ti.field(ti.f64, max(1, self.n_walls))  # this step's wall offsets along z
        self.wall_vel = ti.Vector.field(3, ti.f64, max(1, self.n_walls))  # and velocities
        cfg = ti.lang.impl.current_cfg()
        self.threads = max(1, cfg.cpu_max_num_threads) if cfg.arch in (ti.x64, ti.arm64) else 1

    def compute(self, dt: float, time: float, s: float, c: float) -> None:
        """Forces and torques of the current positions at ``time`` (dt: history increment;
        s, c: the drive's phase, Drive.phase), as a kernel of its own
        (benchmarks/profile_step.py); the engine's steps and refreshes run ``evaluate``
        inside ``VelocityVerlet.forces_then_kicks``."""
        self._compute(dt, inverse(dt), time, s, c)

    @ti.kernel
    def _compute(self, dt: ti.f64, inv_dt: ti.f64, time: ti.f64, s: ti.f64, c: ti.f64):
        self.evaluate(dt, inv_dt, time, s, c)

    @ti.func
    def evaluate(self, dt, inv_dt, time, s, c):
        """The force evaluation as parallel loops, for a kernel of this or another module
        (the integrator fuses it with the kicks: one kernel launch less per step)."""
        self._walls_motion(time, s, c)
        if ti.static(self.nlist.half):
            self._even_phase(dt, inv_dt)
            self._odd_phase(dt, inv_dt)
        else:
            self._gather(dt, inv_dt)

    # -- one particle, one contact ----------------------------------------------------------
    @ti.func
    def _real(self, value):
        """``value`` in the law's type (a float64 quantity rounded once)."""
        return ti.cast(value, self.real)

    @ti.func
    def wall_contact(self, i, k: ti.template(), dt, inv_dt):
        """Contact of particle i with wall k: (in contact, en toward the wall, F^n, F^t, M^r,
        updated history), in the law's type; the forces are zero where there is no contact.
        The geometry is float64, rounded once to the law's type."""
        x, v, w = ti.static(self.state.x, self.state.v, self.state.w)
        ri, mass, inertia = self.state.radius[i], self.state.mass[i], self.state.inertia[i]
        delta, en64, vw = wall_contact(self.walls[k], self.wall_kinds[k], x[i], ri, self.wall_dz[k], self.wall_vel[k])
        en = self._real(en64)
        fn, ft, mr = self.vec(0.0), self.vec(0.0), self.vec(0.0)
        xi = self.wall_history[i, k]
        if delta > 0.0:
            ri_r = self._real(ri)
            vc = self._real(vw - v[i]) - w[i].cross(ri_r * en)
            record = self.law.record(
                en=en, delta=self._real(delta), vc=vc, w_rel=w[i], r_i=ri_r, r_j=0.0, r_eff=ri_r,
                m_eff=self._real(mass), i_eff=self._real(inertia), mu_s=self._real(self.walls[k].mu_s),
                mu_r=self._real(self.walls[k].mu_r), dt=self._real(dt), inv_dt=self._real(inv_dt))
            fn, ft, mr, xi = self.law.force(record, self.wall_history[i, k])
        return delta > 0.0, en, fn, ft, mr, xi

    @ti.func
    def _body(self, i, dt, inv_dt):
        """Gravity and the walls' contacts on particle i: (force, torque), in the law's type."""
        ri = self._real(self.state.radius[i])
        force = self._real(self.state.mass[i] * self.gravity[None])
        torque = self.vec(0.0)
        for k in ti.static(range(self.n_walls)):
            touching, en, fn, ft, mr, xi = self.wall_contact(i, k, dt, inv_dt)
            if touching:
                self.wall_history[i, k] = xi
                force += fn + ft
                torque += (ri * en).cross(ft) + mr
            elif self.wall_history[i, k].norm_sqr() > 0.0:  # contact open: history deleted
                self.wall_history[i, k] = self.law.history_type(0.0)
        return force, torque

    @ti.func
    def pair_contact(self, i, s, dt, inv_dt):
        """Contact of particle i's slot s (docs/MODEL.md §2) in the pair's canonical
        orientation (pairs.py): (partner j, sign of i in the pair, in contact, en from the
        pair's first to its second, F^n, F^t and M^r on the first, updated history), in the
        law's type; the forces are zero where there is no contact. The geometry (separation,
        overlap, normal) is float64, rounded once to the law's type."""
        x, v, w = ti.static(self.state.x, self.state.v, self.state.w)
        radius, inertia = ti.static(self.state.radius, self.state.inertia)
        j = self.nlist.partner[i, s]
        a, b, sign = canonical(i, j)
        d = min_image(x[b] - x[a], self.period)
        ra, rb = radius[a], radius[b]
        d2 = d.norm_sqr()
        en, fn, ft, mr = self.vec(0.0), self.vec(0.0), self.vec(0.0), self.vec(0.0)
        xi = self.nlist.history[i, s]
        touching = d2 < (ra + rb) * (ra + rb)
        if touching:  # in contact: only then the square root
            dist = ti.sqrt(d2)
            delta = ra + rb - dist
            en = self._real(d * (1.0 / dist))  # from a to b
            ma, mb = self.state.mass[a], self.state.mass[b]
            ia, ib = inertia[a], inertia[b]
            # equal partners (the common case: equal R and I = (2/5) m R^2, so equal m): no divisions
            r_eff, m_eff, i_eff = 0.5 * ra, 0.5 * ma, 0.5 * ia
            if ra != rb or ia != ib:
                r_eff, m_eff, i_eff = ra * rb / (ra + rb), ma * mb / (ma + mb), ia * ib / (ia + ib)
            # surface velocity of b relative to a at the contact: v_b - v_a + ω_b×(-r_b en) - ω_a×(r_a en)
            vc = v[b] - v[a] - (self._real(ra) * w[a] + self._real(rb) * w[b]).cross(en)
            friction = self.pp_friction[None]
            record = self.law.record(
                en=en, delta=self._real(delta), vc=vc, w_rel=w[a] - w[b], r_i=self._real(ra), r_j=self._real(rb),
                r_eff=self._real(r_eff), m_eff=self._real(m_eff), i_eff=self._real(i_eff),
                mu_s=self._real(friction.mu_s), mu_r=self._real(friction.mu_r), dt=self._real(dt),
                inv_dt=self._real(inv_dt))
            fn, ft, mr, xi = self.law.force(record, self.nlist.history[i, s])
        return j, sign, touching, en, fn, ft, mr, xi

    @ti.func
    def pair_force(self, i, s, dt, inv_dt):
        """Contact of particle i's slot s: updates its history and returns (partner j, force
        on i, torque on i, torque on j) in the law's type; the force on j is minus that on i."""
        radius, history = ti.static(self.state.radius, self.nlist.history)
        j, sign, touching, en, fn, ft, mr, xi = self.pair_contact(i, s, dt, inv_dt)
        f_i, t_i, t_j = self.vec(0.0), self.vec(0.0), self.vec(0.0)
        if touching:
            history[i, s] = xi
            f_i = sign * (fn + ft)
            # lever arm of particle p toward the contact point: R_p (sign_p en) × (sign_p ft)
            arm = en.cross(ft)
            t_i = self._real(radius[i]) * arm + sign * mr
            t_j = self._real(radius[j]) * arm - sign * mr
        elif history[i, s].norm_sqr() > 0.0:  # contact open: history deleted (written only
            history[i, s] = self.law.history_type(0.0)  # when set, sparing the memory traffic)
        return j, f_i, t_i, t_j

    @ti.func
    def _walls_motion(self, time, s, c):
        for k in ti.static(range(self.n_walls)):  # once per step, before the particle loops
            self.wall_dz[k], self.wall_vel[k] = wall_motion(self.walls[k], time, s, c)

    # -- full list: gather ------------------------------------------------------------------
    @ti.func
    def _gather(self, dt, inv_dt):
        ti.loop_config(serialize=self.state.serial)
        for i in range(self.state.n):
            force, torque = self._body(i, dt, inv_dt)
            for s in range(self.nlist.count[i]):
                _j, f_i, t_i, _t_j = self.pair_force(i, s, dt, inv_dt)
                force += f_i
                torque += t_i
            self.state.f[i] = ti.cast(force, self.state.real)
            self.state.t[i] = ti.cast(torque, self.state.real)

    # -- half list: slabs -------------------------------------------------------------------
    # Taichi 1.7's CPU backend cuts a parallel loop into blocks of CPU_BLOCK iterations
    # (loop_config's block_dim is ignored there) and gives each thread one contiguous run of
    # blocks, without load balancing. So each slab gets a block of its own (only the block's
    # first iteration works), and the slabs are dealt to the threads' runs in turn: thread c
    # does slabs c, c + T, c + 2T, ... of the phase, and a bed that fills only the lower slabs
    # still keeps every thread busy. Which thread does a slab does not change the result.

    @ti.func
    def _phase_slab(self, q, count: ti.template()):
        """The slab index within a phase of ``count`` slabs for loop iteration q (or -1)."""
        per = ti.static(max(1, -(-count // self.threads)))  # slabs per thread
        k = -1
        if q % CPU_BLOCK == 0:
            task = q // CPU_BLOCK
            k = (task % per) * self.threads + task // per
            if k >= count:
                k = -1
        return k

    @ti.func
    def slab_range(self, slab):
        nl = self.nlist
        return nl.cell_start[slab * nl.slab_cells], nl.cell_start[(slab + 1) * nl.slab_cells]

    @ti.func
    def slab_pairs(self, slab, dt, inv_dt):
        """Every pair owned by the particles of ``slab``, added to both partners: the half list's
        pair loop, public so that a variant of the loop's shape replaces this method alone
        (benchmarks/slp_check.py), with ``slab_range`` and ``pair_force`` as its parts."""
        f, t = ti.static(self.state.f, self.state.t)
        first, last = self.slab_range(slab)
        for k in range(first, last):
            i = self.nlist.cell_particles[k]
            force, torque = self.vec(0.0), self.vec(0.0)
            for s in range(self.nlist.count[i]):
                j, f_i, t_i, t_j = self.pair_force(i, s, dt, inv_dt)
                force += f_i
                torque += t_i
                f[j] = ti.cast(f[j] - f_i, self.state.real)  # plain load and store: no other slab writes j now
                t[j] = ti.cast(t[j] + t_j, self.state.real)
            f[i] = ti.cast(f[i] + force, self.state.real)
            t[i] = ti.cast(t[i] + torque, self.state.real)

    @ti.func
    def _even_phase(self, dt, inv_dt):
        """Even slab s: gravity and walls of slabs s and s + 1 (only s writes them in this
        phase), then the pairs owned in s."""
        count = ti.static((self.nlist.n_slabs + 1) // 2)
        ti.loop_config(serialize=self.state.serial)
        for q in range(-(-count // self.threads) * self.threads * CPU_BLOCK):
            k = self._phase_slab(q, count)
            if k >= 0:
                slab = 2 * k
                first, _ = self.slab_range(slab)
                _, last = self.slab_range(ti.min(slab + 1, self.nlist.n_slabs - 1))
                for m in range(first, last):
                    i = self.nlist.cell_particles[m]
                    force, torque = self._body(i, dt, inv_dt)
                    self.state.f[i] = ti.cast(force, self.state.real)
                    self.state.t[i] = ti.cast(torque, self.state.real)
                self.slab_pairs(slab, dt, inv_dt)

    @ti.func
    def _odd_phase(self, dt, inv_dt):
        """Odd slab s: the pairs owned in s."""
        count = ti.static(self.nlist.n_slabs // 2)
        ti.loop_config(serialize=self.state.serial)
        for q in range(-(-count // self.threads) * self.threads * CPU_BLOCK):
            k = self._phase_slab(q, count)
            if k >= 0:
                self.slab_pairs(2 * k + 1, dt, inv_dt)

