"""This machine's step rate on a spec's own system, measured before any run of it
(``taichi-dem run SPEC --dry-run --measure``; ``benchmarks/paper_cost.py``).

The spec's particles are set as a dense FCC bed (spheres touching) cut to the free space of
silo and tube, the tube vibrating, and a few hundred steps are timed after a warm-up. It
measures the cost of a step of a dense bed of that size, not the physics: the dense bed's
coordination (contacts per particle) is printed beside the rate, to set against the poured
bed's (6.2 in the paper's silo, run.log's "bed:" line), and a run's records add under 1 %
of its steps (benchmarks/RESULTS.md)."""

from __future__ import annotations

import time


def dense_system(spec, consts):
    """The spec's system filled with a dense FCC bed (spheres touching), tube vibrating."""
    import numpy as np

    from ..experiment.packing import fcc_block
    from ..experiment.system import Geometry, build_engine

    n = spec.particles.count
    geo = Geometry.of(spec)
    d = spec.particles.diameter
    half = geo.lateral_reach
    x = fcc_block(3 * n, d, (-half, -half), (half, half), geo.bottom, seed=spec.numerics.seed)
    r = np.hypot(x[:, 0], x[:, 1])
    free = ((r < geo.tube_r_in - d / 2) | (r > geo.tube_r_out + d / 2) | (x[:, 2] < geo.tube_z_lo - d / 2))
    if not geo.periodic:
        free &= r < geo.silo_radius - d / 2
    if free.sum() < n:
        raise ValueError(f"particles.count = {n:,}: the dense bed's lattice of {3 * n:,} sites holds only "
                         f"{int(free.sum()):,} in the free space of silo and tube")
    eng = build_engine(spec, consts=consts)
    eng.set_state(x[free][:n], consts=consts)
    return eng


def measure(spec, steps: int = 300, warmup: int = 100) -> dict:
    """Time ``steps`` steps of the spec's system as a dense bed on the initialised backend,
    after ``warmup`` steps (kernels compiled). Returns the particles, steps/s,
    particle-steps/s, the coordination at the end (contacts per particle, overlap > 0), and
    the start-up: building the engine and its first step (compiling), what a run spends
    before its first sample."""
    import taichi as ti

    from ..model.constants import derive

    t0 = time.perf_counter()
    consts = derive(spec)
    eng = dense_system(spec, consts)
    eng.step(1)  # compiles the step's kernels
    ti.sync()
    started = time.perf_counter() - t0
    eng.step(warmup)
    ti.sync()
    t1 = time.perf_counter()
    eng.step(steps)
    ti.sync()
    seconds = time.perf_counter() - t1
    n = spec.particles.count
    return {"particles": n, "steps": steps, "seconds": seconds, "steps_per_s": steps / seconds,
            "particle_steps_per_s": n * steps / seconds, "startup_s": started,
            "coordination": float(eng.contact_counts().mean())}
