"""What a run will cost, before it starts (``taichi-dem run SPEC --dry-run``, ``taichi-dem
registry list``): particles, steps and time step, the memory of the particle state and
contact slots, the disk of each output file, and the wall time at the rate this machine
measured on its own earlier runs.

Every complete run appends its measured rates to ``rates.json`` in the filling cache (host,
backend, threads, precision, particles; vibrating particle-steps per second; pouring seconds
per particle when it poured), and so does ``--dry-run --measure`` (calibrate.py: the
spec's system as a dense bed, timed for a few hundred steps; no pour). The estimate takes
the record of the same host, backend, threads and precision whose particle count is
nearest (in ratio) to the spec's; with none, it says so instead of guessing."""

from __future__ import annotations

import json
import math
import platform
from dataclasses import dataclass
from pathlib import Path

from ..model.constants import derive
from ..recording.variables import OPTIONAL, of_file

RATES = "rates.json"
RUN, DENSE_BED = "run", "dense bed"  # what measured a rate: a complete run, or ``--dry-run --measure``
DAY = 86400.0
_DTYPE_BYTES = {"f8": 8, "i8": 8, "f4": 4, "i4": 4, "i2": 2}
_CHUNK_MIN, _HEADER = 8192, 16384  # NetCDF-4/HDF5: a variable's first chunk, the file's metadata


@dataclass(frozen=True)
class Plan:
    """The size of a run as its spec fixes it."""

    particles: int
    dt: float
    steps: int
    samples: int
    snapshots: int
    checkpoints: int

    @classmethod
    def of(cls, spec) -> Plan:
        """The run's own schedule (run.Schedule), counted."""
        from .run import Schedule

        sched = Schedule(spec, derive(spec).dt)
        return cls(spec.particles.count, sched.dt, sched.per_sample * sched.total, sched.total,
                   sched.total // sched.snapshot_every + 1, sched.total // sched.checkpoint_every)


def slots_per_particle(arch: str) -> int:
    """Contact slots per particle of the engine's neighbour list by default: a half list on
    the CPU, a full one on a GPU (Engine.DEFAULT_CAPACITY)."""
    from ..engine.core import Engine

    return Engine.DEFAULT_CAPACITY[arch == "cpu"]


def memory_bytes(spec, slots: int) -> int:
    """The particle state and contact slots as a checkpoint holds them (engine.get_state,
    counted from the spec's checkpoint layout, recording/layout.py): the per-particle record
    (float64), the rebuild reference position (3 float64), the wall history (its slots x the
    law's history width, float64), the memory order and the slot count (int32), and per slot
    the partner (int32) and its history. The engine's other arrays (the cell grid), the
    kernels and Python add tens of MB."""
    from ..experiment.system import checkpoint_layout

    layout = checkpoint_layout(spec)
    width = layout["contacts"]["width"]
    record = sum(8 * w for w, _ in layout["particles"].values())
    per_particle = record + 3 * 8 + layout["contacts"]["wall_slots"] * width * 8 + 4 + 4
    return spec.particles.count * (per_particle + slots * (4 + width * 8))


BASE_BYTES = 300_000_000  # a run's process before its fields: Python, Taichi, LLVM, NetCDF (tiny run: 255 MB RSS)


def contact_slots(spec, arch: str) -> int:
    """Contact slots per particle of the run's engines: numerics.contact_capacity, else the
    engine's default for ``arch`` (slots_per_particle)."""
    return spec.numerics.contact_capacity or slots_per_particle(arch)


def engine_bytes(spec, n: int, arch: str) -> int:
    """Bytes of the Taichi fields of one engine of ``n`` particles of ``spec``'s system on
    ``arch`` (what Engine.field_bytes counts once it is built, counted from the spec): the
    particle record (the dynamic fields in float32 when numerics.precision is mixed) and its
    memory order (2 int32), the neighbour list (4 int32 and the rebuild reference, 3
    float64, per particle; per slot the partner and the history, twice: the list and the
    one before the rebuild), the wall history, and the cell grid (2 int32 per cell)."""
    from ..engine.state import PARTICLE_FIELDS
    from ..experiment.system import checkpoint_layout, domain
    from ..model.geometry import Geometry

    real = 4 if spec.numerics.precision == "mixed" else 8
    layout = checkpoint_layout(spec)["contacts"]
    width, walls = layout["width"], max(1, layout["wall_slots"])
    record = sum(f.width * (real if f.dynamic else 8) for f in PARTICLE_FIELDS) + 2 * 4
    slots = contact_slots(spec, arch)
    per_particle = record + 4 * 4 + 3 * 8 + 2 * slots * (4 + width * real) + walls * width * real
    d = spec.particles.diameter
    box = domain(Geometry.of(spec), d)
    cell = (1.0 + spec.numerics.skin_fraction) * d  # the neighbour list's: 2 r + skin
    cells = math.prod(max(1, math.floor((hi - lo) / cell) if wraps else math.ceil((hi - lo) / cell))
                      for lo, hi, wraps in zip(box.lo, box.hi, box.periodic))
    return n * per_particle + 2 * 4 * cells


@dataclass(frozen=True)
class Peak:
    """The largest memory a run holds at once: ``host`` bytes (the process), ``device``
    bytes (the GPU's, None on the CPU), and what they are made of."""

    host: int
    device: int | None
    how: str


def peak_memory(spec, arch: str, poured: bool) -> Peak:
    """The run's peak memory. Taichi keeps every engine's fields until the process ends, so
    a start that pours (``poured``: no cached packing; filling.py) holds the run's engine
    for N particles, the pour's for N (1 + filling.extra_fraction) beside it and, when the
    bed is levelled, the levelled bed's for N; method state builds one for N beside the
    run's; a cached packing, a resume or an extension only the run's. On the host besides:
    the state read out of the engines (as a checkpoint holds it, memory_bytes), twice for N
    (the state read for the samples and the one being saved or restored) and, after a pour,
    once more for the poured grains, and BASE_BYTES. On a GPU the fields are the device's
    and the rest the host's. A file packing (method file) is counted as N grains poured."""
    n = spec.particles.count
    fill = spec.filling
    engines = [("the run's", n)]
    if poured and fill.method == "state":
        engines.append(("the state's bed", n))
    elif poured:
        n_pour = int(math.ceil(n * (1.0 + fill.extra_fraction))) if fill.level and fill.method != "file" else n
        engines.append(("the pour's", n_pour))
        if n_pour > n:
            engines.append(("the levelled bed's", n))
    fields = sum(engine_bytes(spec, k, arch) for _, k in engines)
    state = memory_bytes(spec, contact_slots(spec, arch)) / n
    copies = 2 * n + (engines[1][1] if len(engines) > 1 and fill.method != "state" else 0)
    host_arrays = int(state * copies)
    gpu = arch != "cpu"
    host = BASE_BYTES + host_arrays + (0 if gpu else fields)
    what = " + ".join(f"{name} {k:,}" for name, k in engines)
    how = (f"Taichi fields {size(fields)} ({what} particles{', on the device' if gpu else ''}), "
           f"{size(host_arrays)} of state copies on the host, {size(BASE_BYTES)} for the process")
    return Peak(host, fields if gpu else None, how)


def _file_bytes(spec, file: str, n: int) -> int:
    """Bytes of the uncompressed output ``file`` holding ``n`` records (each variable at
    least one HDF5 chunk, plus the file's metadata)."""
    out = spec.output
    sizes = {"tracer": out.tracers * len(out.tracer_periods), "particle": spec.particles.count, "r2": 16}
    total = 0
    for var in of_file(file):
        fixed = math.prod(sizes.get(dim, 1) for dim in var.dims[1:] if var.dims)
        rows = n if var.dims and var.dims[0] in ("time", "period", "snapshot") else 1
        width = fixed if rows > 1 else math.prod(sizes.get(dim, 1) for dim in var.dims)
        total += max(rows * width * _DTYPE_BYTES[var.dtype], _CHUNK_MIN)
    return total + _HEADER


def _records(spec, sched, k: int) -> dict[str, int]:
    """Records of each uncompressed output file once sample ``k`` is written (run.Schedule
    ``sched``): a time series and tracer row per sample from 0, a profile per whole period,
    a snapshot every ``snapshot_every`` samples from 0."""
    return {"timeseries": k + 1, "tracers": k + 1, "profiles": k // sched.samples_per_period,
            "snapshots": k // sched.snapshot_every + 1}


def output_bytes_after(spec, k: int, sched=None) -> int:
    """Bytes the uncompressed output files gain after sample ``k`` to the end of the run
    (disk_bytes' table, the records still to come; ``sched``: the run's Schedule, made from
    the spec if not given); the compressed files and the checkpoints (rewritten, not grown)
    are not in it."""
    from .run import Schedule

    sched = sched or Schedule(spec, derive(spec).dt)
    now, end = _records(spec, sched, k), _records(spec, sched, sched.total)
    return sum(max(0, _file_bytes(spec, f, end[f]) - _file_bytes(spec, f, now[f])) for f in end)


def output_bytes_at(spec, k: int, sched=None) -> int:
    """Bytes the uncompressed output files hold once sample ``k`` is written, by disk_bytes'
    table (``sched``: the run's Schedule, made from the spec if not given); the compressed
    files and the checkpoints are not in it."""
    from .run import Schedule

    sched = sched or Schedule(spec, derive(spec).dt)
    return sum(_file_bytes(spec, f, n) for f, n in _records(spec, sched, k).items())


def disk_bytes(spec, plan: Plan, slots: int) -> dict[str, int | None]:
    """Bytes of each output file at the end of the run, from the variable table (uncompressed
    records, each variable at least one HDF5 chunk, plus the file's metadata); None for a
    compressed file whose size depends on the flow. The checkpoint is
    kept twice (the current one and the previous)."""
    records = {"timeseries": plan.samples + 1, "tracers": plan.samples + 1,
               "profiles": int(spec.vibration.periods), "snapshots": plan.snapshots}
    result: dict[str, int | None] = {f"{file}.nc": _file_bytes(spec, file, n) for file, n in records.items()}
    for file, field in OPTIONAL.items():
        if getattr(spec.output, field):
            result[f"{file}.nc"] = None
    result["checkpoint.npz (x 2)"] = 2 * memory_bytes(spec, slots)
    return result


def machine_key(arch: str, threads: int | None, precision: str) -> dict:
    return {"host": platform.node(), "arch": arch, "threads": threads or 0, "precision": precision}


def read_rates(cache_dir: Path) -> list[dict]:
    """The rate records of ``cache_dir`` (an unreadable file counts as none: it is only advice)."""
    try:
        data = json.loads((Path(cache_dir) / RATES).read_text())
        return [r for r in data if isinstance(r, dict)] if isinstance(data, list) else []
    except (OSError, ValueError):
        return []


def record_rate(cache_dir: Path, key: dict, particles: int, steps: int, seconds: float,
                pour_seconds: float | None, startup_seconds: float | None = None,
                source: str = RUN) -> None:
    """Append one measurement's rates to ``rates.json`` (atomically; the last 200 kept): a
    complete run's (``source`` RUN) or a dense bed's (DENSE_BED, calibrate.py)
    particle-steps/s after the first sample, its pour's seconds per particle, and its
    start-up (building the engine, compiling the kernels, the first sample; the pour aside)."""
    if steps <= 0 or seconds <= 0:
        return
    from ..recording.atomic import write_text

    rec = {**key, "particles": particles, "particle_steps_per_s": particles * steps / seconds, "source": source}
    if pour_seconds:
        rec["pour_s_per_particle"] = pour_seconds / particles
    if startup_seconds is not None and startup_seconds > 0:
        rec["startup_s"] = startup_seconds
    records = (read_rates(cache_dir) + [rec])[-200:]
    Path(cache_dir).mkdir(parents=True, exist_ok=True)
    write_text(Path(cache_dir) / RATES, json.dumps(records, indent=1) + "\n")


def resolved(arch: str) -> str:
    """The backend a run asking for ``arch`` would use here (machine_key's arch, as a run
    records it: 'auto' or 'gpu' resolved), or ``arch`` itself where it has no device here."""
    from ..engine import backend

    try:
        return backend.choose(arch)[0]
    except backend.BackendError:
        return arch


def nearest(records: list[dict], key: dict, particles: int, field: str) -> dict | None:
    """The record of this machine (``key``) with ``field`` whose particle count is nearest;
    at equal counts a run's before a dense bed's (--measure), then the newest."""
    mine = [(i, r) for i, r in enumerate(records) if all(r.get(k) == v for k, v in key.items()) and field in r]
    best = min(mine, key=lambda ir: (abs(math.log(ir[1]["particles"] / particles)),
                                     ir[1].get("source") == DENSE_BED, -ir[0]), default=None)
    return None if best is None else best[1]


@dataclass(frozen=True)
class Estimate:
    seconds: float | None  # None: no rate measured on this machine
    how: str


def estimate(spec, plan: Plan, key: dict, cache_dir: Path, poured: bool) -> Estimate:
    """Wall time of the run: vibrating steps at the nearest record's particle-steps/s, plus
    that record's start-up (compiling) where it has one, plus the pour at its seconds per
    particle unless the packing is cached (``poured``). The record is this machine's with the
    same thread count, else (said so in ``how``) its nearest with another thread count."""
    records = read_rates(cache_dir)
    vib = nearest(records, key, plan.particles, "particle_steps_per_s")
    where = f"{key['arch']}, {key['threads'] or 'all'} threads, {key['precision']} on {key['host']}"
    other_threads = ""
    if vib is None:  # this machine with another thread count: a guide, and said to be one
        vib = nearest(records, {k: v for k, v in key.items() if k != "threads"}, plan.particles,
                      "particle_steps_per_s")
        if vib is None:
            return Estimate(None, f"no rate measured yet for {where}: every complete run records its rate in "
                                  f"{Path(cache_dir) / RATES}")
        other_threads = (f"; measured with {vib['threads'] or 'all'} threads, none yet with "
                         f"{key['threads'] or 'all'}: a guide only")
    seconds = plan.particles * plan.steps / vib["particle_steps_per_s"]
    bed = " (a dense bed, --measure)" if vib.get("source") == DENSE_BED else ""
    how = (f"{vib['particle_steps_per_s']:.3g} particle-steps/s measured on {vib['particles']:,} particles{bed} "
           f"({where})" + other_threads)
    if "startup_s" in vib:
        seconds += vib["startup_s"]
        how += f", {vib['startup_s']:.0f} s of start-up"
    if poured:
        how += "; no pour (the packing is cached, or filling.method = state)"
    else:
        pour = nearest(records, key, plan.particles, "pour_s_per_particle")
        if pour is None:
            how += "; the pour not included (no pour measured yet)"
        else:
            seconds += pour["pour_s_per_particle"] * plan.particles
            how += f"; pouring at {pour['pour_s_per_particle'] * 1e3:.3g} ms per particle"
    return Estimate(seconds, how)


def duration(seconds: float | None) -> str:
    if seconds is None:
        return "unknown"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 600:
        minutes, rest = divmod(round(seconds), 60)
        return f"{minutes} min {rest} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def size(n: int | None) -> str:
    if n is None:
        return "compressed (depends on the flow)"
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n} B"


def packing_cached(spec, cache_dir: Path) -> bool:
    """Whether there is no pour to pay: the filling cache holds this spec's packing, or the
    run starts from a given state (filling.method = state)."""
    from ..experiment.filling import cache_key

    return spec.filling.method == "state" or (Path(cache_dir) / f"fill-{cache_key(spec)}.npz").exists()


def report(spec, arch: str, threads: int | None, cache_dir: Path) -> tuple[str, Estimate]:
    """The dry run's text: the run's size, memory, disk per file and estimated wall time."""
    plan = Plan.of(spec)
    slots = slots_per_particle(arch)
    est = estimate(spec, plan, machine_key(arch, threads, spec.numerics.precision), cache_dir,
                   packing_cached(spec, cache_dir))
    lines = [f"{spec.name}: {plan.particles:,} particles, {spec.vibration.periods:g} periods, "
             f"{plan.steps:,} steps of {plan.dt:.3g} s ({plan.samples:,} samples, {plan.snapshots} snapshots, "
             f"{plan.checkpoints} checkpoints)",
             f"memory: {size(memory_bytes(spec, slots))} of particle state and {slots} contact slots per particle",
             "disk:"]
    disk = disk_bytes(spec, plan, slots)
    lines += [f"  {name:<22} {size(n)}" for name, n in disk.items()]
    known = sum(n for n in disk.values() if n is not None)
    lines += [f"  {'in all (known)':<22} {size(known)}",
              f"estimated wall time: {duration(est.seconds)} ({est.how})"]
    if est.seconds is not None and est.seconds > DAY:
        lines.append(f"note: more than a day ({est.seconds / DAY:.1f} days) on this machine")
    return "\n".join(lines), est


def long_run_warning(spec, arch: str, threads: int | None, cache_dir: Path) -> str | None:
    """A warning for a run this machine would take more than a day over, else None."""
    plan = Plan.of(spec)
    est = estimate(spec, plan, machine_key(arch, threads, spec.numerics.precision), cache_dir,
                   packing_cached(spec, cache_dir))
    if est.seconds is None or est.seconds <= DAY:
        return None
    return (f"this run is estimated at {duration(est.seconds)} ({est.seconds / DAY:.1f} days) on this machine "
            f"({est.how}); it checkpoints every {spec.output.checkpoint_every_periods:g} periods and continues "
            "with --resume")
