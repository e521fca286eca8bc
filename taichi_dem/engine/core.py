"""The engine: particle state, neighbour list, walls, contact law and integrator, stepped
together. The same object runs full systems and the single-collision tool."""


import numpy as np
import taichi as ti

from ..model.constants import Constants
from ..model.drive import Drive
from . import backend
from .contact_law import ContactLaw
from .domain import Domain
from .forces import ForceField, inverse
from .integrator import VelocityVerlet
from .neighbors import NeighborList
from .pairs import turn_flipped
from .reorder import MemoryOrder
from .state import ParticleState
from .types import clear, load, real
from .walls import Wall, check_kind

PairFriction = ti.types.struct(mu_s=ti.f64, mu_r=ti.f64)  # the particle-particle coefficients on the device


class Engine:
    """A DEM system of ``n`` spheres in ``domain`` (a Domain, or a (lo, hi) box) with ``walls``.

    ``skin`` is the Verlet skin [m]; the list is rebuilt when a particle has moved more than
    skin/2 since the last rebuild, or every ``rebuild_every`` steps when that is given.
    ``half_list`` picks the force scheme (forces.py): each pair evaluated once and scattered
    by slabs (the default on the CPU), or gathered by both partners (the default on a GPU,
    and wherever no axis is open for slabs). ``law`` is the contact law (contact_law.py;
    default: the paper's sub-models). ``precision`` (numerics.precision, default the law's):
    'float64', or 'mixed' (velocities, forces, torques and contact history in float32;
    positions, radii, masses and inertias in float64; arithmetic in float64).
    """

    # contact slots per particle when none are asked for: a half list holds each pair once
    DEFAULT_CAPACITY = {True: 12, False: 16}

    def __init__(self, consts: Constants, n: int, domain, walls=(), *, skin: float,
                 capacity: int | None = None, rebuild_every: int | None = None, half_list: bool | None = None,
                 law: ContactLaw | None = None, precision: str | None = None):
        self.n = n
        self.skin = skin
        self.rebuild_every = rebuild_every
        self.dt = consts.dt
        self.time = 0.0
        self.steps = 0
        self.revision = 0  # bumped by every change of the state (steps, loads, rebuilds, force refreshes)
        self.law = law or ContactLaw(real=real(precision or "float64"))
        if precision is not None and self.law.real != real(precision):
            raise ValueError(f"precision {precision}: the contact law keeps its history in {self.law.real}")
        self.state = ParticleState(n, self.law.real)
        cell = 2.0 * consts.radius + skin
        self.domain = domain if isinstance(domain, Domain) else Domain(tuple(domain[0]), tuple(domain[1]))
        on_cpu = backend.active_arch() == "cpu"
        if half_list is None:
            half_list = on_cpu and not all(self.domain.periodic)
        if half_list and not on_cpu:  # its slabs are dealt to CPU threads (forces.py)
            raise ValueError(f"half_list: the slab scheme is the CPU's; on {backend.active_arch()} the engine "
                             "gathers each particle's contacts (the full list)")
        capacity = capacity or self.DEFAULT_CAPACITY[half_list]
        self.nlist = NeighborList(n, capacity, self.domain, cell, skin, self.state.serial, half=half_list,
                                  history_width=self.law.history_width, history_dtype=self.law.real)
        self.wall_kinds = tuple(check_kind(w) for w in walls)  # compiled in: an unknown kind fails here
        self.n_walls = len(walls)
        self.walls = Wall.field(shape=max(1, self.n_walls))
        self.wall_history = ti.Vector.field(self.law.history_width, self.law.real, (n, max(1, self.n_walls)))
        self.pp_friction = PairFriction.field(shape=())
        self._omegas, self.clock = {}, Drive()  # each wall's drive frequency; the one drive clock
        self.forces = ForceField(self.state, self.nlist, self.walls, self.wall_kinds, self.law,
                                 self.pp_friction, self.wall_history)
        self.integrator = VelocityVerlet(self.state, self.nlist.x_ref, self.domain, self.forces)
        # spatial sorting at each rebuild; a system small enough to run serially needs none
        self.memory_order = None if self.state.serial else MemoryOrder(
            self.state, self.nlist, self.wall_history, self.n_walls, self.law.history_signs)
        self.set_constants(consts)
        for k, w in enumerate(walls):
            self.set_wall(k, w)

    # -- configuration ------------------------------------------------------------
    def set_constants(self, c: Constants) -> None:
        """Material constants, friction of particle-particle contacts, dt and gravity."""
        self.law.set_constants(c)
        self.pp_friction[None] = dict(mu_s=c.mu_s_pp, mu_r=c.mu_r_pp)
        self.dt = c.dt
        self.forces.gravity[None] = (0.0, 0.0, -c.gravity)

    def set_wall(self, k: int, wall) -> None:
        """Replace wall k by one of the same kind (the kinds are compiled into the kernels)."""
        if check_kind(wall) != self.wall_kinds[k]:
            raise ValueError(f"wall {k}: a {type(wall).__name__} cannot replace a wall of another kind")
        row = wall.as_struct()
        self._omegas[k] = row["omega"]
        moving = {w for w in self._omegas.values() if w != 0.0}
        if len(moving) > 1:
            raise ValueError(f"walls driven at different frequencies {sorted(moving)}: the engine has one drive clock")
        self.clock = Drive(omega=moving.pop() if moving else 0.0)
        self.walls[k] = row

    def set_state(self, x, v=None, w=None, radius=None, mass=None, inertia=None,
                  consts: Constants | None = None) -> None:
        """Load a state (monodisperse defaults from ``consts``), clear all contact history,
        build the neighbour list and evaluate the forces at t = 0."""
        n = self.n
        zeros = np.zeros((n, 3))
        if consts is not None:
            radius = np.full(n, consts.radius) if radius is None else radius
            mass = np.full(n, consts.mass) if mass is None else mass
            inertia = np.full(n, consts.inertia) if inertia is None else inertia
        self.revision += 1
        self.state.reset_order()
        self.state.set(x=self.domain.wrap(x), v=zeros if v is None else v, w=zeros if w is None else w,
                       f=zeros, t=zeros, radius=radius, mass=mass, inertia=inertia)
        self.nlist.clear_history()
        clear(self.wall_history)
        self.time = 0.0
        self.steps = 0
        self.rebuild()
        self._last_rebuild = 0
        self.refresh_forces()

    def rebuild(self) -> None:
        """Rebuild the neighbour list, moving the particles into cell order in memory."""
        self.revision += 1
        self.nlist.rebuild(self.state.x, self.state.radius, reorder=self._reorder if self.memory_order else None)

    def _reorder(self) -> None:
        self.memory_order.apply()
        self.state.sync_order()

    def refresh_forces(self) -> None:
        """Evaluate the forces of the current state (after changing walls or constants)."""
        self.revision += 1
        self.integrator.forces_then_kicks(0.0, 0.0, self.time, *self.phase(self.time), 0, False)

    def phase(self, t: float) -> tuple[float, float]:
        """(sin wt, cos wt) of the walls' drive at time t, computed on the host."""
        return self.clock.phase(t)

    # -- stepping -----------------------------------------------------------------
    def step(self, nsteps: int = 1) -> None:
        """Advance ``nsteps`` velocity-Verlet steps, rebuilding the neighbour list when a
        particle has moved more than half the skin (or every ``rebuild_every`` steps).

        Within the call a step is one kernel: the forces, then the closing half kick of this
        step, the opening half kick of the next and its drift; the state is synchronised
        (x, v and forces at the same time) when the call returns."""
        if nsteps <= 0:
            return
        self.revision += 1
        dt, inv_dt = self.dt, inverse(self.dt)
        moved = self.integrator.kicks_drift(dt, 1)
        for k in range(nsteps):
            self.steps += 1
            if self.rebuild_every is not None:
                due = self.steps - self._last_rebuild >= self.rebuild_every
            else:
                due = moved > 0.5 * self.skin
            if due:
                self.rebuild()
                self._last_rebuild = self.steps
            self.time = self.steps * dt
            last = k == nsteps - 1  # the closing half kick only, or the next step's kick and drift
            moved = self.integrator.forces_then_kicks(dt, inv_dt, self.time, *self.phase(self.time),
                                                      1 if last else 2, not last)

    def field_bytes(self) -> dict[str, int]:
        """Bytes held in Taichi fields, by owner (particle state, neighbour list, walls)."""
        def size(f):
            n = 1
            for k in f.shape:
                n *= k
            per = {ti.f64: 8, ti.f32: 4, ti.i32: 4, ti.i64: 8}
            if hasattr(f, "n"):  # vector field
                return n * f.n * (f.m if hasattr(f, "m") and f.m else 1) * per[f.dtype]
            return n * per[f.dtype]
        st = self.state
        groups = {"state": [f for _, f in st.fields()] + [st.ids, st.where], **self.nlist.field_groups(),
                  "wall_history": [self.wall_history]}
        return {name: sum(size(f) for f in fields) for name, fields in groups.items()}

    # -- read-out and restart ---------------------------------------------------------
    def get_state(self) -> dict[str, np.ndarray]:
        """Everything needed to continue bit for bit: particle state, forces, contact slots
        (partners as particle ids, each pair's history oriented lower id first), wall history, rebuild reference
        positions, step count; every per-particle array in particle-id order, and the
        memory order of the particles."""
        st, to_ids = self.state, self.state.to_ids
        out = st.get()
        slots = self.nlist.export()
        out["contact_count"] = to_ids(slots["count"])
        out["contact_partner"] = to_ids(st.order[slots["partner"]])
        out["contact_history"] = to_ids(self._orient(slots["history"], slots["partner"]))
        out["contact_half_list"] = np.bool_(self.nlist.half)
        out["x_ref"] = to_ids(self.nlist.x_ref.to_numpy())
        out["wall_history"] = to_ids(self.wall_history.to_numpy())
        out["memory_order"] = st.order.copy()
        out["steps"] = np.int64(self.steps)
        out["last_rebuild"] = np.int64(self._last_rebuild)
        out["dt"] = np.float64(self.dt)
        return out

    def contact_counts(self, state: dict | None = None) -> np.ndarray:
        """Particle-particle contacts (overlap > 0) of every particle, in particle-id order,
        from a ``get_state`` dict (default: the current state)."""
        st = state or self.get_state()
        x, radius, count, partner = st["x"], st["radius"], st["contact_count"], st["contact_partner"]
        listed = np.arange(partner.shape[1]) < count[:, None]  # the slots in use
        i, j = np.nonzero(listed)[0], partner[listed]
        d = x[j] - x[i]
        period = np.asarray(self.domain.period)
        d -= np.where(period > 0, period * np.round(d / np.where(period > 0, period, 1.0)), 0.0)
        touching = np.einsum("ij,ij->i", d, d) < (radius[i] + radius[j]) ** 2
        out = np.zeros(self.n, dtype=np.int64)
        np.add.at(out, i[touching], 1)
        if self.nlist.half:  # each pair listed once: count it for the partner too
            np.add.at(out, j[touching], 1)
        return out

    def _orient(self, history: np.ndarray, partner: np.ndarray) -> np.ndarray:
        """Slot histories (memory order) turned (pairs.py) between the kernels' orientation of
        a pair, lower memory slot first, and the saved one, lower particle id first (its own
        inverse)."""
        ids = self.state.order
        return turn_flipped(history, np.arange(self.n)[:, None], partner, ids[:, None], ids[partner],
                            self.law.history_signs)

    def _fit_slots(self, count, partner, history):
        """Saved contact slots fitted to this engine's capacity (a state saved by the other
        force scheme, e.g. a CPU packing on a GPU, has another): padded, or cut where no
        particle uses the slots cut."""
        cap, saved = self.nlist.capacity, partner.shape[1]
        if saved < cap:
            pad = ((0, 0), (0, cap - saved))
            return np.pad(partner, pad), np.pad(history, pad + ((0, 0),))
        if saved > cap:
            if count.max(initial=0) > cap:
                raise ValueError(f"state has a particle with {count.max()} contact slots in use, this engine "
                                 f"has {cap}: raise numerics.contact_capacity")
            return partner[:, :cap], history[:, :cap]
        return partner, history

    def restore(self, st: dict) -> None:
        """Load a ``get_state`` dict exactly (no rebuild, no force evaluation)."""
        if st["x"].shape[0] != self.n:
            raise ValueError(f"state holds {st['x'].shape[0]} particles, engine has {self.n}")
        self.revision += 1  # first: a load that fails half-way leaves no stale read behind
        width = st["contact_history"].shape[-1]
        if width != self.law.history_width:
            raise ValueError(f"state has {width} history components per contact, this contact law "
                             f"({', '.join(self.law.names.values())}) keeps {self.law.history_width}")
        order = st.get("memory_order")
        self.state.reset_order(order)
        order = self.state.order
        where = self.state.where.to_numpy()
        self.state.set(**{k: st[k] for k in self.state.NAMES})
        count = st["contact_count"][order]
        partner, history = self._fit_slots(count, where[st["contact_partner"][order]], st["contact_history"][order])
        self.nlist.load(count, partner, self._orient(history, partner), st["x_ref"][order])
        load(self.wall_history, st["wall_history"][order])
        self.steps = int(st["steps"])
        self._last_rebuild = int(st["last_rebuild"])
        self.time = self.steps * self.dt
        self.nlist.bin(self.nlist.x_ref)  # the cells (and slabs) of the last rebuild
        if bool(st.get("contact_half_list", False)) != self.nlist.half:
            # saved with the other force scheme: re-list the pairs, carrying their history
            self.rebuild()
            self._last_rebuild = self.steps
