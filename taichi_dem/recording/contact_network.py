"""The contact network of a state (force chains; docs/MODEL.md §10.5): every particle pair
and particle-wall contact with an overlap, and its normal and tangential force magnitudes.

The forces are the contact law's (forces.py ``pair_contact`` and ``wall_contact``, the same
functions the steps call) evaluated on the device at the state's positions and velocities
without a history increment (dt = 0), so that taking the network changes nothing of the
run. The per-slot magnitudes move to the host, which keeps the slots in contact, each pair
once (first particle id below the second)."""

import numpy as np
import taichi as ti


@ti.data_oriented
class ContactNetwork:
    def __init__(self, engine):
        self.engine = engine
        n, capacity = engine.n, engine.nlist.partner.shape[1]
        self.n_walls = engine.n_walls
        self.pair_force = ti.Vector.field(3, ti.f64, (n, capacity))  # in contact (1/0), |F_n|, |F_t|
        self.wall_force = ti.Vector.field(9, ti.f64, (n, max(1, self.n_walls)))  # in contact, |F_n|, |F_t|, point, F

    @ti.kernel
    def _forces(self):
        ff, st = self.engine.forces, self.engine.state
        for i in range(st.n):
            for s in range(self.engine.nlist.count[i]):
                _j, _sign, touching, _en, fn, ft, _mr, _xi = ff.pair_contact(i, s, 0.0, 0.0)
                self.pair_force[i, s] = ti.Vector([touching, fn.norm(), ft.norm()], dt=ti.f64)
            for k in ti.static(range(self.n_walls)):
                touching, en, fn, ft, _mr, _xi = ff.wall_contact(i, k, 0.0, 0.0)
                point, force = st.x[i] + st.radius[i] * en, fn + ft
                self.wall_force[i, k] = ti.Vector([touching, fn.norm(), ft.norm(), point[0], point[1], point[2],
                                                   force[0], force[1], force[2]], dt=ti.f64)

    def take(self, state: dict) -> dict:
        """The network of the engine's current state; ``state``: its ``get_state()`` (for the
        slots' partners, in particle-id order). Pairs: ``pair_i``, ``pair_j`` (ids),
        ``pair_normal_force``, ``pair_tangential_force`` [N]; wall contacts: ``wall_particle``,
        ``wall_index`` (the wall's place in walls.json), ``wall_normal_force``,
        ``wall_tangential_force`` [N], ``wall_point`` (k, 3) [m], ``wall_force`` (k, 3): the
        contact's force on the particle [N]."""
        self._forces()
        to_ids = self.engine.state.to_ids
        pf, wf = to_ids(self.pair_force.to_numpy()), to_ids(self.wall_force.to_numpy())
        count, partner = state["contact_count"], state["contact_partner"]
        listed = np.arange(partner.shape[1]) < count[:, None]
        i, s = np.nonzero(listed & (pf[..., 0] > 0.5))
        j = partner[i, s]
        keep = i < j if not self.engine.nlist.half else np.ones(len(i), dtype=bool)
        i, j, s = i[keep], j[keep], s[keep]
        lo, hi = np.minimum(i, j), np.maximum(i, j)
        order = np.lexsort((hi, lo))
        p, k = np.nonzero(wf[:, :self.n_walls, 0] > 0.5)
        return {"pair_i": lo[order], "pair_j": hi[order], "pair_normal_force": pf[i, s, 1][order],
                "pair_tangential_force": pf[i, s, 2][order], "wall_particle": p, "wall_index": k,
                "wall_normal_force": wf[p, k, 1], "wall_tangential_force": wf[p, k, 2], "wall_point": wf[p, k, 3:6],
                "wall_force": wf[p, k, 6:]}


__all__ = ["ContactNetwork"]
