"""Spatial sorting: particles move in memory with their whole state, invisibly outside."""

import numpy as np
from test_engine_invariants import N, box_walls, dense_cluster
from test_half_list import pair_history

from taichi_dem.engine.core import Engine
from taichi_dem.model.constants import derive

from conftest import spec_with


def test_sorting_moves_every_particle_with_its_state():
    c = derive(spec_with())
    x, v, w, dom = dense_cluster(c, seed=7, speed=0.1, box=4.5)
    eng = Engine(c, N, dom, box_walls(c, *dom), skin=0.2 * c.radius)
    eng.set_state(x, v, w, consts=c)
    eng.step(1500)
    saved = eng.get_state()
    assert not np.array_equal(saved["memory_order"], np.arange(N))  # the cells reordered memory
    scrambled = dict(saved, memory_order=np.random.default_rng(0).permutation(N).astype(np.int32))
    eng.restore(scrambled)
    back = eng.get_state()
    for key in ("x", "v", "w", "f", "t", "radius", "wall_history", "x_ref", "contact_count", "contact_history"):
        assert np.array_equal(back[key], saved[key]), key
    eng.rebuild()  # sorts the scrambled memory again
    sorted_again = eng.get_state()
    cells = eng.nlist.cell_of.to_numpy()
    assert np.all(np.diff(cells) >= 0)  # memory in cell order
    for key in ("x", "v", "w", "f", "t", "radius", "mass", "inertia", "wall_history"):
        assert np.array_equal(sorted_again[key], saved[key]), key
    before, after = pair_history(saved), pair_history(sorted_again)
    loaded = [p for p in before if np.any(before[p])]
    assert len(loaded) >= 10 and all(np.array_equal(after[p], before[p]) for p in loaded)


def test_sorted_and_unsorted_runs_agree():
    c = derive(spec_with())
    x, v, w, dom = dense_cluster(c, seed=8, speed=0.1, box=4.5)
    states = []
    for sort in (True, False):
        eng = Engine(c, N, dom, box_walls(c, *dom), skin=0.2 * c.radius)
        if not sort:
            eng.memory_order = None
        eng.set_state(x, v, w, consts=c)
        eng.step(1500)
        states.append(eng.get_state())
    a, b = states
    assert not np.array_equal(a["memory_order"], b["memory_order"])
    for key in ("x", "v", "w"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-7, atol=1e-7 * np.abs(b[key]).max())
