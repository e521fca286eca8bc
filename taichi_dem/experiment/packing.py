"""Initial particle arrangements (NumPy only)."""

import numpy as np


def fcc_block(n: int, diameter: float, lo_xy, hi_xy, z0: float, spacing: float = 1.0,
              jitter: float = 0.0, seed: int = 0) -> np.ndarray:
    """``n`` sphere centres on a face-centred cubic lattice filling the box
    [lo_xy, hi_xy] layer by layer upward from ``z0`` (the lowest centres sit at z0 + d/2).

    ``spacing`` is the nearest-neighbour distance in diameters (< 1 overlaps the spheres);
    ``jitter`` displaces every centre uniformly by up to jitter·d per axis (seeded).
    """
    s = spacing * diameter
    a = np.sqrt(2.0) * s  # cubic cell of the FCC lattice
    r = 0.5 * diameter
    lo = np.asarray(lo_xy, dtype=float) + r
    hi = np.asarray(hi_xy, dtype=float) - r
    nx, ny = (int(np.floor((hi - lo)[k] / (0.5 * a))) + 1 for k in range(2))
    if nx < 1 or ny < 1:
        raise ValueError("box narrower than one particle")
    layers = []
    k = 0
    count = 0
    while count < n:
        # FCC as stacked square layers of spacing a/2 in z, alternately shifted
        z = z0 + r + k * 0.5 * a
        ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        keep = (ii + jj + k) % 2 == 0
        pts = np.stack([lo[0] + ii[keep] * 0.5 * a, lo[1] + jj[keep] * 0.5 * a,
                        np.full(keep.sum(), z)], axis=1)
        if len(pts) == 0:
            raise ValueError("box too small for the lattice")
        layers.append(pts)
        count += len(pts)
        k += 1
    x = np.concatenate(layers)[:n]
    if jitter:
        x = x + np.random.default_rng(seed).uniform(-jitter, jitter, x.shape) * diameter
    return x
