"""Measures of an initial bed (NumPy and SciPy only): is it a random poured packing or a
crystal? Computed in the bulk, away from every wall:

- region: r <= silo radius - 2 d (periodic: the whole cell), from 4 d above the floor to
  2 d below the tube's lower end (so clear of the floor, the side wall and the tube), and
  at least 3 d below the bed top;
- ``packing_fraction``: N_centres v_p / V_region (centre counting; unbiased for a region
  much larger than a particle);
- ``layering``: the largest normalised autocorrelation of the z-density of the centres
  (bins of d/20) at lags between 0.4 d and 1.1 d; a stack of layers 0.6 d apart gives a
  peak near 0.6 d, a random bed has none;
- ``q6``: the global bond-orientational order Q6 (Steinhardt et al. 1983) of the bonds
  shorter than 1.2 d between bulk particles: 0.575 for FCC, 0.51 for BCC, near 0 (~1/sqrt(bonds)) for a random packing;
- ``coordination``: mean number of neighbours within 1.05 d of a bulk particle.
"""

import math

import numpy as np
from scipy.spatial import cKDTree

LAG_RANGE = (0.4, 1.1)  # diameters
BOND_LENGTH = 1.2  # diameters, Q6 bonds
TOUCH_LENGTH = 1.05  # diameters, coordination


def bulk_mask(x: np.ndarray, geo, d: float, bed_top: float) -> tuple[np.ndarray, float]:
    """(mask of the bulk centres, volume of the bulk region [m^3])."""
    z_lo = geo.bottom + 4 * d
    z_hi = min(geo.tube_z_lo - 2 * d, bed_top - 3 * d)
    if z_hi - z_lo < 3 * d:
        raise ValueError("the bed is too shallow below the tube for bulk measures (needs 9 d below its end)")
    zin = (x[:, 2] >= z_lo) & (x[:, 2] < z_hi)
    if geo.periodic:
        return zin, (2 * geo.half_width) ** 2 * (z_hi - z_lo)
    r_max = geo.silo_radius - 2 * d
    return zin & (np.hypot(x[:, 0], x[:, 1]) <= r_max), math.pi * r_max**2 * (z_hi - z_lo)


def layering(z: np.ndarray, d: float) -> tuple[float, float]:
    """(largest z-density autocorrelation at lags in LAG_RANGE, its lag in diameters)."""
    dz = d / 20.0
    edges = np.arange(z.min(), z.max() + dz, dz)
    h, _ = np.histogram(z, edges)
    h = h - h.mean()
    denom = float((h * h).sum())
    lags = np.arange(int(LAG_RANGE[0] * d / dz), int(LAG_RANGE[1] * d / dz) + 1)
    ac = np.array([(h[:-k] * h[k:]).sum() / denom for k in lags])
    k = int(np.argmax(ac))
    return float(ac[k]), float(lags[k] * dz / d)


def q6(x: np.ndarray, bulk: np.ndarray, d: float, boxsize=None, tree=None) -> float:
    """Global Q6 of the bonds (< BOND_LENGTH d) from bulk particles (``tree``: a k-d tree
    of ``x`` already built)."""
    try:
        from scipy.special import sph_harm_y  # scipy >= 1.15

        def y6(m, theta, phi):
            return sph_harm_y(6, m, theta, phi)
    except ImportError:
        from scipy.special import sph_harm

        def y6(m, theta, phi):
            return sph_harm(m, 6, phi, theta)

    tree = tree if tree is not None else cKDTree(x, boxsize=boxsize)
    pairs = tree.query_pairs(BOND_LENGTH * d, output_type="ndarray")
    pairs = pairs[bulk[pairs[:, 0]] | bulk[pairs[:, 1]]]
    if len(pairs) == 0:
        return float("nan")
    b = x[pairs[:, 1]] - x[pairs[:, 0]]
    if boxsize is not None:
        b -= np.asarray(boxsize) * np.round(b / np.asarray(boxsize))
    rr = np.linalg.norm(b, axis=1)
    theta = np.arccos(np.clip(b[:, 2] / rr, -1.0, 1.0))
    phi = np.arctan2(b[:, 1], b[:, 0])
    total = sum(abs(y6(m, theta, phi).mean()) ** 2 for m in range(-6, 7))
    return float(math.sqrt(4 * math.pi / 13 * total))


def measure(x: np.ndarray, geo, d: float, bed_top: float) -> dict:
    """The bulk measures of a bed (module docstring), as plain floats."""
    mask, volume = bulk_mask(x, geo, d, bed_top)
    boxsize = None
    xs = x
    if geo.periodic:  # bonds across the periodic sides: shift into [0, L) for the tree
        side = 2 * geo.half_width
        xs = x.copy()
        xs[:, :2] = np.mod(xs[:, :2] + geo.half_width, side)
        xs[:, 2] -= xs[:, 2].min()
        boxsize = (side, side, 1e6)
    ac, lag = layering(x[mask, 2], d)
    tree = cKDTree(xs, boxsize=boxsize)
    neighbours = tree.query_ball_point(xs[mask], TOUCH_LENGTH * d, return_length=True) - 1
    return {"packing_fraction": float(mask.sum() * math.pi * d**3 / 6.0 / volume),
            "layering": ac, "layering_lag_d": lag, "q6": q6(xs, mask, d, boxsize, tree),
            "coordination": float(neighbours.mean()), "bulk_particles": int(mask.sum())}
