"""Initial bed: pour into silo and tube (tube at rest), settle, level, cache (PHYSICS.md §5).

1. Place ``count * (1 + filling.extra_fraction)`` spheres on a loose staggered lattice
   (``filling.lattice_spacing`` diameters, seeded jitter; see ``lattice``) filling the
   free space of silo and tube from the bottom up, and let them fall and settle under
   gravity.
2. Level: keep the ``count`` lowest particles. The cut is one plane, so the free
   surfaces inside and outside the tube are at the same height, as in the paper.
3. Settle again. "Settled" means the rms particle speed is below
   ``filling.settle_velocity``; not settled within ``filling.max_settle_time`` is an error.

The settled state (contact history included) is cached as an .npz keyed by a hash of the
spec fields that determine it. ``controls.frictionless_silo`` is not among them: the
control changes the walls only when the vibration starts, so the baseline and control (a)
start from the same packing.
"""

import hashlib
import json
import math
import os
from pathlib import Path

import numpy as np

from .constants import derive
from .rundir import save_arrays
from .system import Geometry, build_engine


class FillError(RuntimeError):
    pass


def cache_key(spec) -> str:
    data = spec.model_dump(mode="json")
    keep = {k: data[k] for k in ("particles", "material", "friction", "silo", "tube", "filling", "gravity")}
    keep["numerics"] = {k: data["numerics"][k] for k in ("dt_fraction", "skin_fraction", "contact_capacity", "seed")}
    keep["periodic_lateral"] = data["controls"]["periodic_lateral"]
    return hashlib.sha256(json.dumps(keep, sort_keys=True).encode()).hexdigest()[:16]


def default_cache_dir() -> Path:
    return Path(os.environ.get("TAICHI_DEM_CACHE", Path.home() / ".cache" / "taichi_dem"))


def lattice(spec, geo: Geometry, n: int) -> np.ndarray:
    """Pouring positions: square layers of spacing s = filling.lattice_spacing d, every
    other layer shifted by (s/2, s/2) so that each sphere falls into a hollow of the layer
    below (a simple cubic stack would stand as a frictional column), jittered by up to
    (s - d)/2 per axis (no initial overlaps)."""
    d = spec.particles.diameter
    r = 0.5 * d
    s = spec.filling.lattice_spacing * d
    gap = 0.5 * (s - d) + 1e-3 * d
    reach = geo.lateral_reach
    layers, count, z, k = [], 0, geo.bottom + r + gap, 0
    while count < n:
        shift = 0.5 * s * (k % 2)
        ticks = np.arange(-reach + r + gap + shift, reach - r - gap + 1e-12, s)
        gx, gy = (a.ravel() for a in np.meshgrid(ticks, ticks, indexing="ij"))
        rr = np.hypot(gx, gy)
        in_silo = np.ones_like(rr, bool) if geo.periodic else rr <= geo.silo_radius - r - gap
        clear_tube = (rr < geo.tube_r_in - r - gap) | (rr > geo.tube_r_out + r + gap)
        ok = in_silo & (clear_tube | (z < geo.tube_z_lo - r - gap))
        if not ok.any():
            raise FillError("no room for particles in the silo")
        layers.append(np.stack([gx[ok], gy[ok], np.full(ok.sum(), z)], axis=1))
        count += int(ok.sum())
        z += s
        k += 1
    x = np.concatenate(layers)[:n]
    if x[:, 2].max() > geo.top - d:
        raise FillError(f"silo.height: pouring {n} particles needs z up to {x[:, 2].max():.4g} m, "
                        f"above the domain top {geo.top:.4g} m")
    rng = np.random.default_rng(spec.numerics.seed)
    return x + rng.uniform(-1.0, 1.0, x.shape) * (0.5 * (s - d) * 0.95)


def settle(engine, spec, label: str, progress=None) -> None:
    fill = spec.filling
    chunk = max(1, int(round(0.002 / engine.dt)))  # 2 ms of simulated time
    t_end = engine.time + fill.max_settle_time
    while True:
        engine.step(chunk)
        v = engine.state.v.to_numpy()
        rms = float(np.sqrt((v**2).sum(axis=1).mean()))
        if progress:
            progress(f"{label}: t = {engine.time:.3f} s, rms speed {rms:.2e} m/s")
        if rms < fill.settle_velocity and engine.time > 0.01:
            return
        if engine.time > t_end:
            raise FillError(f"filling.max_settle_time: {label} not settled after {fill.max_settle_time} s "
                            f"(rms speed {rms:.3g} m/s > filling.settle_velocity {fill.settle_velocity} m/s)")


def fill(spec, cache_dir: Path | None = None, progress=None) -> dict:
    """The settled, levelled initial state of ``spec`` (an Engine.get_state dict)."""
    cache_dir = Path(cache_dir or default_cache_dir())
    path = cache_dir / f"fill-{cache_key(spec)}.npz"
    if path.exists():
        with np.load(path) as data:
            return dict(data)
    consts = derive(spec)
    geo = Geometry.of(spec)
    n = spec.particles.count
    n_pour = int(math.ceil(n * (1.0 + spec.filling.extra_fraction)))
    pour = build_engine(spec, n_pour, vibrating=False, consts=consts)
    pour.set_state(lattice(spec, geo, n_pour), consts=consts)
    settle(pour, spec, "pouring", progress)
    st = pour.get_state()
    keep = np.sort(np.argsort(st["x"][:, 2], kind="stable")[:n])
    bed = build_engine(spec, n, vibrating=False, consts=consts)
    bed.set_state(st["x"][keep], st["v"][keep], st["w"][keep], consts=consts)
    settle(bed, spec, "levelling", progress)
    state = bed.get_state()
    cache_dir.mkdir(parents=True, exist_ok=True)
    save_arrays(path, state)
    return state
