"""The half neighbour list (CPU default) against the full one (GPU default): same forces,
same trajectories to round-off, history handed over when a pair changes owner, and
checkpoints that move between the two schemes."""

import numpy as np
import taichi as ti
from test_engine_invariants import N, box_walls, dense_cluster

from taichi_dem.engine.core import Engine
from taichi_dem.engine.neighbors import NeighborList
from taichi_dem.model.constants import derive

from conftest import spec_with


def engines(c, dom, **kw):
    return {half: Engine(c, N, dom, box_walls(c, *dom), skin=0.2 * c.radius, capacity=24, half_list=half, **kw)
            for half in (True, False)}


def pair_history(state):
    """ξ of every listed pair, keyed by particle ids (lower, higher), from a get_state dict
    (which orients each pair's ξ lower id first)."""
    out = {}
    for i, m in enumerate(state["contact_count"]):
        for s in range(m):
            j = int(state["contact_partner"][i, s])
            out[(min(i, j), max(i, j))] = state["contact_history"][i, s]
    return out


def test_half_and_full_lists_give_the_same_forces_and_motion():
    c = derive(spec_with())
    x, v, w, dom = dense_cluster(c, seed=5, speed=0.1, box=4.5)
    eng = engines(c, dom)
    for e in eng.values():
        e.set_state(x, v, w, consts=c)
    f = {h: e.state.get() for h, e in eng.items()}
    scale = np.abs(f[False]["f"]).max()
    assert scale > 0
    for key in ("f", "t"):  # same pairs, summed in another order
        np.testing.assert_allclose(f[True][key], f[False][key], rtol=0, atol=1e-12 * np.abs(f[False][key]).max())
    assert eng[True].nlist.count.to_numpy().sum() * 2 == eng[False].nlist.count.to_numpy().sum()
    for e in eng.values():
        e.step(1500)
    a, b = (eng[h].get_state() for h in (True, False))
    assert eng[True].nlist.rebuilds > 2 and np.abs(a["contact_history"]).max() > 0
    for key in ("x", "v", "w"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-7, atol=1e-7 * np.abs(b[key]).max())


def test_history_moves_with_the_pair_when_its_owner_changes():
    """Two touching spheres in one slab: the lower id owns the pair. Move that sphere into
    the next slab: its partner now owns the pair, and must hold the same ξ."""
    r = 0.5e-3
    from taichi_dem.engine.domain import Domain
    dom = Domain((0.0, 0.0, 0.0), (40 * r, 4 * r, 4 * r))
    nl = NeighborList(2, 4, dom, cell_size=2.2 * r, skin=0.2 * r, half=True)
    assert nl.axes[2] == 0  # slabs along x, the longest axis
    x = ti.Vector.field(3, ti.f64, 2)
    radius = ti.field(ti.f64, 2)
    radius.fill(r)
    boundary = 5 * nl.h[0]
    x.from_numpy(np.array([[boundary - 0.05 * r, 2 * r, 2 * r], [boundary - 0.5 * r, 2 * r + 1.9 * r, 2 * r]]))
    nl.rebuild(x, radius)
    assert list(nl.count.to_numpy()) == [1, 0] and nl.partner[0, 0] == 1
    xi = np.array([1.5e-7, 0.0, -2.5e-8])
    nl.history[0, 0] = xi
    x.from_numpy(np.array([[boundary + 0.05 * r, 2 * r, 2 * r], [boundary - 0.5 * r, 2 * r + 1.9 * r, 2 * r]]))
    nl.rebuild(x, radius)
    assert list(nl.count.to_numpy()) == [0, 1] and nl.partner[1, 0] == 0
    np.testing.assert_array_equal(nl.history.to_numpy()[1, 0], xi)  # canonical orientation: unchanged


def test_checkpoint_moves_between_schemes():
    c = derive(spec_with())
    x, v, w, dom = dense_cluster(c, seed=6, speed=0.1, box=4.5)
    eng = engines(c, dom)
    eng[True].set_state(x, v, w, consts=c)
    eng[True].step(1500)
    saved = eng[True].get_state()
    eng[False].restore(saved)  # a half-list checkpoint continued on the full list
    half, full = pair_history(saved), pair_history(eng[False].get_state())
    loaded = [p for p in half if np.any(half[p])]
    assert len(loaded) >= 10 and all(np.array_equal(full[p], half[p]) for p in loaded)
    for e in eng.values():
        e.step(200)
    a, b = (eng[h].get_state() for h in (True, False))
    for key in ("x", "v"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-7, atol=1e-7 * np.abs(a[key]).max())
