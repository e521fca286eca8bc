"""The pair-orientation rule, in one place.

A pair (i, j) of memory slots is evaluated and its history stored in *canonical*
orientation: the lower memory slot first (``canonical``), so the force and history of a pair
do not depend on which partner evaluates it. Checkpoints store the same history with the
lower particle *id* first. When the orientation of a pair flips (the particles are reordered
in memory, or ids are turned into slots), each history component is multiplied by its
declared sign under a swap of the partners (``ContactLaw.history_signs``): every component
of the present sub-models is a vector that turns over (−1), but the rule does not assume it.
"""

import numpy as np
import taichi as ti


@ti.func
def canonical(i, j):
    """(a, b, sign): the pair's slots lower first, and +1 if i is its first partner, else −1."""
    a, b = ti.min(i, j), ti.max(i, j)
    sign = 1 if i == a else -1
    return a, b, sign


@ti.func
def flipped(i, j, i_new, j_new) -> bool:
    """Whether pair (i, j) has the other orientation as (i_new, j_new)."""
    return (i < j) != (i_new < j_new)


@ti.func
def turn(h, signs: ti.template()):
    """History ``h`` of a pair whose orientation flipped: component c times signs[c]."""
    out = h
    for c in ti.static(range(len(signs))):
        if ti.static(signs[c] < 0.0):
            out[c] = -h[c]
    return out


def turn_flipped(history: np.ndarray, i, j, i_new, j_new, signs) -> np.ndarray:
    """Host form of ``flipped`` and ``turn``: slot histories (..., width) of pairs (i, j)
    (broadcasting arrays) given the orientation of (i_new, j_new)."""
    flip = (np.asarray(i) < np.asarray(j)) != (np.asarray(i_new) < np.asarray(j_new))
    return history * np.where(flip[..., None], np.asarray(signs, dtype=np.float64), 1.0)
