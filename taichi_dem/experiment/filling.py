"""Initial bed: pour into silo and tube (tube at rest), settle, level, measure, cache
(docs/MODEL.md §5).

1. Starting positions, by ``filling.method``:
   - ``random`` (default): random sequential insertion (``insertion``): seeded uniform
     positions in the free space of silo and tube above the floor, each accepted only if it
     overlaps no earlier sphere and no wall, at the dilute solid fraction
     ``filling.insertion_fraction``; poured under gravity with the run's own contact law;
   - ``lattice``: a jittered staggered lattice (``lattice``), poured; it collapses in place
     into a crystal (layers 0.6 d apart), kept for comparison only;
   - ``file``: the packing in ``filling.file`` (taichi_dem/experiment/packing_files.py), validated
     (inside the walls, overlaps below ``filling.max_overlap`` d, the spec's diameter),
     then settled;
   - ``state``: the state (x, v, w) in the .npz ``filling.file`` (``read_state``), used as it
     is: no pour, no settling, no levelling, every contact history empty (what another code
     settled, or another run's bed under this run's law); steps 2–3 are skipped and the
     cache is not used.
   ``count * (1 + filling.extra_fraction)`` spheres are poured when the bed is levelled.
2. Level (``filling.level``): keep the ``count`` lowest particles. The cut is one plane, so
   the free surfaces inside and outside the tube are at the same height, as in the paper.
3. Settle again. "Settled" means the rms particle speed is below
   ``filling.settle_velocity``; not settled within ``filling.max_settle_time`` is an error.
4. Measure the bed (taichi_dem/experiment/bed_metrics.py: bulk packing fraction, layering, Q6,
   coordination) and the levelled surfaces; kept as ``bed_*`` entries with the state.

The settled state (contact history included) is cached as an .npz keyed by a hash of the
spec fields that determine it (and of the packing file's bytes), written atomically with a
checksum (taichi_dem/recording/atomic.py: a temporary file, fsynced, renamed over the entry, so
a reader finds the whole entry or none). An entry that cannot be read or fails its checksum is moved
aside (``*.damaged``) and the bed is poured again; a cache that cannot be written costs the
cache, not the run. Runs that share a cache (a sweep's baseline and control) pour one key
once: the pourer holds ``fill-KEY.lock`` beside the entry (an OS ``flock``, which the system
releases when the process ends, however it ends; the file records its PID, host and start,
recording/lock.py) and every other process asking for the key waits for the entry, saying
so, then reads it: the same bytes, so the runs start from bitwise the same bed. If the
pourer dies, its lock dies with it: the waiter takes it over, says whose it was, and pours
the bed itself (or fails as the pourer did, with the same message). A cache where no lock
can be taken (a read-only or lock-less file system) is used without one, with a warning.
``controls.frictionless_silo``
is not among them: the control changes the walls only when the vibration starts, so the
baseline and control (a) start from the same packing; with ``controls.frictionless_fill`` the
control pours its own bed against frictionless walls, and the key holds it.
"""

import contextlib
import hashlib
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from .. import __version__
from ..engine.state import record_layout
from ..model.constants import derive
from ..recording.atomic import DamagedFile, load_arrays, save_arrays, set_aside
from .system import Geometry, build_engine


class FillError(RuntimeError):
    pass


FILL_FORMAT = 2  # raise when the filling procedure changes, so older cached packings are not reused


def cache_key(spec) -> str:
    data = spec.model_dump(mode="json")
    keep = {k: data[k] for k in ("particles", "material", "friction", "contact", "silo", "tube", "filling",
                                     "gravity")}
    keep["numerics"] = {k: data["numerics"][k] for k in ("dt_fraction", "skin_fraction", "contact_capacity", "seed",
                                                             "precision")}
    keep["periodic_lateral"] = data["controls"]["periodic_lateral"]
    if data["controls"]["periodic_cell_side"] != 1.0:  # absent otherwise: the keys of earlier packings stay
        keep["periodic_cell_side"] = data["controls"]["periodic_cell_side"]
    if data["controls"]["frictionless_fill"]:  # absent otherwise: the keys of earlier packings stay
        keep["frictionless_fill"] = data["controls"]["frictionless_silo"]
    keep["fill_format"] = FILL_FORMAT
    keep["code_version"] = __version__  # a packing made by another version of the code is not reused
    keep["particle_record"] = record_layout()  # nor one made by code with another per-particle record
    if spec.filling.method in ("file", "state"):
        keep["file_sha256"] = hashlib.sha256(Path(spec.filling.file).read_bytes()).hexdigest()
    return hashlib.sha256(json.dumps(keep, sort_keys=True).encode()).hexdigest()[:16]


def default_cache_dir() -> Path:
    return Path(os.environ.get("TAICHI_DEM_CACHE", Path.home() / ".cache" / "taichi_dem"))


def lattice(spec, geo: Geometry, n: int) -> np.ndarray:
    """Pouring positions of method lattice: square layers of spacing s = filling.lattice_spacing d, every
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


def clear_of_walls(p: np.ndarray, geo: Geometry, r: float) -> np.ndarray:
    """Mask of centres ``p`` (k, 3) whose sphere touches neither the silo nor the tube."""
    rr = np.hypot(p[:, 0], p[:, 1])
    ok = p[:, 2] >= geo.bottom + r
    if not geo.periodic:
        ok &= rr <= geo.silo_radius - r
    return ok & (geo.tube_wall_distance(p) >= r)


def insertion(spec, geo: Geometry, n: int) -> np.ndarray:
    """Random sequential insertion of ``n`` spheres (seeded by numerics.seed) into the free
    space from the floor up to the height where they make solid fraction
    filling.insertion_fraction of the volume open to their centres: candidates are drawn
    uniformly and each is kept only if it overlaps no wall and no sphere kept before it.
    Candidates come in batches: a k-d tree of the kept spheres screens a batch, then the
    batch's own pairs are resolved in draw order, which keeps exactly the spheres one-by-one
    insertion would keep."""
    from scipy.spatial import cKDTree

    d = spec.particles.diameter
    r = 0.5 * d
    volume = n * math.pi * d**3 / 6.0 / spec.filling.insertion_fraction
    z_top = geo.fill_height(volume, clearance=r) + r
    if z_top > geo.top - d:
        raise FillError(f"silo.height: inserting {n} particles at solid fraction "
                        f"{spec.filling.insertion_fraction} needs z up to {z_top:.4g} m, above the domain "
                        f"top {geo.top:.4g} m; raise silo.height or filling.insertion_fraction")
    reach = geo.lateral_reach
    side = 2 * geo.half_width
    box = (side, side, 4 * (geo.top - geo.bottom)) if geo.periodic else None

    def tree_of(p):  # periodic x, y: the tree wants coordinates in [0, side)
        if box is None:
            return cKDTree(p), p
        q = p - np.array([-reach, -reach, geo.bottom])
        q[:, :2] = np.mod(q[:, :2], side)
        return cKDTree(q, boxsize=box), q

    rng = np.random.default_rng(spec.numerics.seed)
    kept = np.empty((0, 3))
    tries, batch = 0, max(2000, n // 20)
    while len(kept) < n:
        if tries > 200 * n:
            raise FillError(f"filling.insertion_fraction: could not insert {n} particles at solid fraction "
                            f"{spec.filling.insertion_fraction} (placed {len(kept)}); lower it")
        cand = rng.uniform((-reach, -reach, geo.bottom + r), (reach, reach, z_top), (batch, 3))
        tries += batch
        cand = cand[clear_of_walls(cand, geo, r)]
        if len(kept):
            tree, _ = tree_of(kept)
            _, q = tree_of(cand)
            dist, _ = tree.query(q, k=1, distance_upper_bound=d)
            cand = cand[dist >= d]
        own, _ = tree_of(cand)
        ok = np.ones(len(cand), bool)
        for i, j in sorted(own.query_pairs(d)):  # i < j: the earlier draw wins
            if ok[i]:
                ok[j] = False
        kept = np.concatenate([kept, cand[ok][: n - len(kept)]])
    return kept


def settle(engine, spec, label: str, progress=None) -> None:
    """Step until the rms speed is below filling.settle_velocity; ``progress(text, transient)``
    hears every 2 ms of simulated time (transient) and the end."""
    fill = spec.filling
    chunk = max(1, int(round(0.002 / engine.dt)))  # 2 ms of simulated time
    t_end = engine.time + fill.max_settle_time
    while True:
        engine.step(chunk)
        v = engine.state.v.to_numpy()
        rms = float(np.sqrt((v**2).sum(axis=1).mean()))
        if progress:
            progress(f"{label}: t = {engine.time:.3f} s, rms speed {rms:.2e} m/s", True)
        if rms < fill.settle_velocity and engine.time > 0.01:
            if progress:
                progress(f"{label}: settled at t = {engine.time:.3f} s (rms speed {rms:.2e} m/s)")
            return
        if engine.time > t_end:
            raise FillError(f"filling.max_settle_time: {label} not settled after {fill.max_settle_time} s "
                            f"(rms speed {rms:.3g} m/s > filling.settle_velocity {fill.settle_velocity} m/s)")


def starting_positions(spec, geo: Geometry, n: int, progress=None) -> np.ndarray:
    """Positions to pour or settle from, by filling.method (module docstring)."""
    method = spec.filling.method
    if method == "lattice":
        return lattice(spec, geo, n)
    if method == "random":
        if progress:
            progress(f"inserting {n} particles at random (solid fraction {spec.filling.insertion_fraction})")
        return insertion(spec, geo, n)
    from .packing_files import PackingError, read_packing, validate_packing

    fill_spec = spec.filling
    try:
        x, radius = read_packing(fill_spec.file, fill_spec.file_format)
        if fill_spec.level and len(x) < spec.particles.count:
            raise PackingError(f"{fill_spec.file}: holds {len(x)} particles, fewer than particles.count "
                               f"= {spec.particles.count}")
        validate_packing(x, radius, geo, spec.particles.diameter, len(x) if fill_spec.level else spec.particles.count,
                         fill_spec.max_overlap, source=fill_spec.file)
    except PackingError as err:
        raise FillError(f"filling.file: {err}") from None
    return x  # Engine.set_state wraps periodic axes into the cell


def read_state(spec) -> dict:
    """x, v, w of method state from the .npz ``filling.file`` (v and w zero where it has
    none); FillError naming filling.file if it cannot be read, lacks x, holds another number
    of particles than particles.count, or radii other than the spec's."""
    path = spec.filling.file
    try:
        with np.load(path) as d:
            arrays = {k: np.asarray(d[k], dtype=np.float64) for k in ("x", "v", "w", "radius") if k in d.files}
    except (OSError, ValueError, EOFError) as err:
        raise FillError(f"filling.file: cannot read {path} as an .npz state ({err})") from None
    n = spec.particles.count
    if "x" not in arrays or arrays["x"].shape != (n, 3):
        shape = arrays["x"].shape if "x" in arrays else "no x"
        raise FillError(f"filling.file: {path} must hold x of shape ({n}, 3) for particles.count = {n}, not {shape}")
    for name in ("v", "w"):
        if arrays.get(name, np.zeros((n, 3))).shape != (n, 3):
            raise FillError(f"filling.file: {path}: {name} is not of shape ({n}, 3)")
    radius = 0.5 * spec.particles.diameter
    if "radius" in arrays and not np.allclose(arrays["radius"], radius, rtol=1e-9, atol=0.0):
        raise FillError(f"filling.file: {path}: radii other than particles.diameter / 2 = {radius:g} m")
    return {"x": arrays["x"], "v": arrays.get("v", np.zeros((n, 3))), "w": arrays.get("w", np.zeros((n, 3)))}


def check_inputs(spec) -> None:
    """Read and check the spec's packing file now (method file or state), so that a bad one
    is a FillError naming filling.file before anything is written, not when the bed is made."""
    if spec.filling.method == "state":
        read_state(spec)
    elif spec.filling.method == "file":
        try:
            cache_key(spec)
        except OSError as err:
            raise FillError(f"filling.file: cannot read {spec.filling.file} ({err.strerror})") from None
        starting_positions(spec, Geometry.of(spec), spec.particles.count)


def _stderr(text: str) -> None:
    print(f"warning: {text}", file=sys.stderr, flush=True)


def read_cache(path: Path, warn) -> dict | None:
    """The cached packing at ``path``; None if there is none or it is damaged (then it is
    moved aside to ``*.damaged`` and ``warn`` says so)."""
    if not path.exists():
        return None
    try:
        return load_arrays(path)
    except DamagedFile as err:
        warn(f"the cached packing {err}: {set_aside(path)}; pouring the bed again")
        return None


def write_cache(path: Path, state: dict, warn) -> bool:
    """Cache ``state`` at ``path``; False (``warn`` says why) if it cannot be written."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        save_arrays(path, state)
    except OSError as err:
        warn(f"could not cache the packing as {path} ({err.strerror or err}); the run goes on without it")
        return False
    return True


WAIT_POLL_S = 0.5  # how often a waiting process tries the pourer's lock
WAIT_REPORT_S = 30.0  # how often it says it is still waiting


def lock_path(entry: Path) -> Path:
    """The lock a pourer of the cache entry ``entry`` (fill-KEY.npz) holds: fill-KEY.lock."""
    return entry.with_suffix(".lock")


@contextlib.contextmanager
def pour_lock(entry: Path, progress=None, warn=_stderr, waiting=None):
    """Hold the lock of the cache entry ``entry`` while the body pours it; while another
    live process holds it, wait (``progress`` hears that it waits, for whom, and every
    WAIT_REPORT_S that it still does; ``waiting(holder text)`` is called once when the wait
    begins). Yields the record of a holder that died holding it (killed or crashed: its lock
    died with it), else None. A lock that cannot be taken for an OS error yields None after
    a warning: the pour goes on without it."""
    from ..recording.lock import DirLock, Locked, describe

    lock = DirLock(entry.parent, lock_path(entry).name)
    t0 = last = None
    held = False
    try:
        while not held:
            try:
                stale, held = lock.acquire(), True
            except Locked as err:
                now = time.monotonic()
                if t0 is None:
                    t0 = last = now
                    text = describe(err.holder)
                    if waiting:
                        waiting(text)
                    if progress:
                        progress(f"filling: waiting for {text}, which is pouring this bed into {entry} "
                                 f"(its lock {lock.path}); this run starts from that packing when it is written")
                elif now - last >= WAIT_REPORT_S:
                    last = now
                    if progress:
                        progress(f"filling: still waiting for {describe(err.holder)} to write {entry} "
                                 f"({(now - t0) / 60:.1f} min)", True)
                time.sleep(WAIT_POLL_S)
    except OSError as err:
        warn(f"cannot take the filling cache's lock {lock.path} ({err.strerror or err}); pouring without it "
             f"(a run beside this one on the same cache may pour the same bed)")
    if not held:
        yield None
        return
    try:
        if t0 is not None and progress:
            progress(f"filling: waited {time.monotonic() - t0:.0f} s for {entry}")
        yield stale
    finally:
        lock.release()


def fill(spec, cache_dir: Path | None = None, progress=None, warn=_stderr, waiting=None, made=None) -> dict:
    """The settled, levelled initial state of ``spec`` (an Engine.get_state dict, plus the
    bed's measures as 0-d ``bed_*`` arrays). ``warn(text)`` hears of a damaged or unwritable
    cache, or of the lock of a pourer that died; ``waiting(holder)`` that this process waits
    for another that pours the same key (pour_lock). ``made``, a dict if given, gets
    ``poured`` (whether this process poured) and ``waited_s`` (seconds it waited for
    another's pour)."""
    cache_dir = Path(cache_dir or default_cache_dir())
    made = {} if made is None else made
    made.update(poured=False, waited_s=0.0)
    try:
        key = cache_key(spec)
    except OSError as err:
        raise FillError(f"filling.file: cannot read {spec.filling.file} ({err.strerror})") from None
    if spec.filling.method == "state":
        return start_state(spec, progress)
    path = cache_dir / f"fill-{key}.npz"
    cached = read_cache(path, warn)
    if cached is not None:
        if progress:
            progress(f"filling: the cached packing {path}")
        return cached
    try:
        cache_dir.mkdir(parents=True, exist_ok=True)
    except OSError:
        pass  # pour_lock warns and the pour goes on without the lock
    t0 = time.perf_counter()
    with pour_lock(path, progress, warn, waiting) as stale:
        made["waited_s"] = time.perf_counter() - t0
        cached = read_cache(path, warn)  # written while this process waited
        if cached is not None:
            if progress:
                progress(f"filling: the cached packing {path}, written while this run waited")
            return cached
        if stale:
            from ..recording.lock import describe

            warn(f"the process that was pouring this bed, {describe(stale)}, is gone (killed or crashed) and "
                 f"left no packing; pouring it here")
        made["poured"] = True
        return pour(spec, path, progress, warn)


def pour(spec, path: Path, progress=None, warn=_stderr) -> dict:
    """Pour, level and settle the bed of ``spec`` (module docstring) and cache it at ``path``."""
    consts = derive(spec)
    geo = Geometry.of(spec)
    n = spec.particles.count
    level = spec.filling.level
    if spec.filling.method == "file":
        x0 = starting_positions(spec, geo, n, progress)
        n_pour = len(x0)
    else:
        n_pour = int(math.ceil(n * (1.0 + spec.filling.extra_fraction))) if level else n
        x0 = starting_positions(spec, geo, n_pour, progress)
    pour = build_engine(spec, n_pour, vibrating=False, consts=consts)
    pour.set_state(x0, consts=consts)
    settle(pour, spec, "pouring" if spec.filling.method != "file" else "settling the file's packing", progress)
    bed = pour
    if level and n_pour > n:
        st = pour.get_state()
        keep = np.sort(np.argsort(st["x"][:, 2], kind="stable")[:n])
        bed = build_engine(spec, n, vibrating=False, consts=consts)
        bed.set_state(st["x"][keep], st["v"][keep], st["w"][keep], consts=consts)
        settle(bed, spec, "levelling", progress)
    state = {**bed.get_state(), **measure_bed(bed, spec, geo, consts)}
    if progress:
        progress("bed: " + ", ".join(f"{k[4:]} {float(v):.4g}" for k, v in state.items() if k.startswith("bed_")))
    if write_cache(path, state, warn) and progress:
        progress(f"filling: packing cached as {path}")
    return state


def start_state(spec, progress=None) -> dict:
    """Method state: the state in filling.file as it is (contact history empty), measured."""
    st = read_state(spec)
    consts, geo = derive(spec), Geometry.of(spec)
    bed = build_engine(spec, spec.particles.count, vibrating=False, consts=consts)
    bed.set_state(st["x"], st["v"], st["w"], consts=consts)  # clears all contact history
    state = {**bed.get_state(), **measure_bed(bed, spec, geo, consts)}
    if progress:
        progress(f"bed (the state in {spec.filling.file}): " + ", ".join(
            f"{k[4:]} {float(v):.4g}" for k, v in state.items() if k.startswith("bed_")))
    return state


def measure_bed(engine, spec, geo: Geometry, consts) -> dict:
    """The settled bed's surfaces (as the run's observables define them) and bulk measures
    (taichi_dem/experiment/bed_metrics.py), as 0-d arrays named bed_*."""
    from ..recording.observables import Observer
    from .bed_metrics import measure

    obs = Observer(engine, geo, consts.radius, spec.profile_bin_count()).sample(geo.tube_z_lo)
    out = {"surface_inside_m": obs["column_height"], "surface_outside_m": obs["bed_height"]}
    x = engine.get_state()["x"]
    try:
        out.update(measure(x, geo, spec.particles.diameter, obs["bed_height"]))
    except ValueError:  # too shallow below the tube for bulk measures: surfaces only
        pass
    return {f"bed_{k}": np.asarray(v) for k, v in out.items()}
