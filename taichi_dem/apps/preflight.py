"""Preflight: before a run allocates or pours anything, what it will need (cost.py: its peak
memory, the disk of its outputs and checkpoints and of the packing cache) against what this
machine has (memory available, free disk where it writes, on CUDA the device's memory); a
run that does not fit is refused with one message naming both and what to change (exit 2,
nothing written), unless ``--no-preflight``.

``need`` and ``have`` gather the figures, ``shortfalls`` compares them (plain numbers, so
that it can be tested with any machine's)."""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from .cost import BASE_BYTES, Plan, contact_slots, disk_bytes, memory_bytes, packing_cached, peak_memory, size

RESERVE_MARGIN = 1 << 20  # bytes kept free beyond the checkpoints (as run.RESERVE_MARGIN)
OUT, CACHE = "outputs and checkpoints", "the packing cache"


@dataclass(frozen=True)
class Disk:
    """The file system under a directory: ``device`` (st_dev: two paths on one disk share
    it) and its ``free`` bytes."""

    where: str
    device: int
    free: int


@dataclass(frozen=True)
class Need:
    """What a run needs: ``memory`` bytes of the host at its peak, ``device`` bytes of GPU
    memory (None on the CPU), ``disk``: label -> (directory, bytes); ``how``: the peak's
    make-up; ``particles``: the spec's count (the advice scales it: the peak is nearly linear
    in it)."""

    memory: int
    device: int | None
    disk: dict[str, tuple[str, int]]
    how: str = ""
    particles: int = 0


@dataclass(frozen=True)
class Have:
    """What the machine has: ``memory`` bytes available (None: not known), ``device`` bytes
    of GPU memory (None: not known or not a GPU run), ``disk``: label -> Disk, each figure
    with where it was read."""

    memory: int | None
    memory_from: str
    device: int | None
    device_from: str
    disk: dict[str, Disk] = field(default_factory=dict)


def available_memory() -> tuple[int | None, str]:
    """Bytes of memory a new process can take: /proc/meminfo's MemAvailable, or less where a
    cgroup limits this process (its limit less its use); (None, why) where neither is
    readable."""
    found = []
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    found.append((int(line.split()[1]) * 1024, "MemAvailable in /proc/meminfo"))
                    break
    except (OSError, ValueError, IndexError):
        pass
    v1 = "/sys/fs/cgroup/memory/memory."
    for limit, usage in (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                         (v1 + "limit_in_bytes", v1 + "usage_in_bytes")):
        try:
            cap = Path(limit).read_text().strip()
            if cap != "max" and int(cap) < 1 << 60:
                found.append((int(cap) - int(Path(usage).read_text()), f"the cgroup's limit ({limit}) less its use"))
        except (OSError, ValueError):
            continue
    return min(found) if found else (None, "not known: /proc/meminfo unreadable")


def disk_of(path: Path) -> Disk:
    """The file system that ``path`` (or, where it does not exist yet, its nearest existing
    parent) is on."""
    where = Path(os.path.abspath(path))
    while not where.exists() and where != where.parent:
        where = where.parent
    return Disk(str(path), os.stat(where).st_dev, shutil.disk_usage(where).free)


def device_memory(arch: str) -> tuple[int | None, str]:
    """Bytes of the GPU's memory for a run on ``arch`` (resolved: cpu, cuda or vulkan): on
    CUDA the device's total (the driver's cuDeviceTotalMem: what other processes hold of it
    is not counted), else (None, why)."""
    if arch == "cpu":
        return None, "a CPU run"
    if arch == "cuda":
        from ..engine.devices import cuda_memory

        total = cuda_memory()
        if total:
            return total, "the CUDA device's total memory"
        return None, "not known: the CUDA driver did not say; not checked"
    return None, f"not known on {arch}; not checked"


def files_in(run_dir: Path) -> dict[str, int]:
    try:
        return {p.name: p.stat().st_size for p in Path(run_dir).iterdir() if p.is_file()}
    except OSError:
        return {}


def need(spec, arch: str, run_dir: Path, cache_dir: Path, continued: bool = False) -> Need:
    """What the run of ``spec`` on ``arch`` needs. A start: the peak memory (a pour's
    engines unless the packing is cached), every output at its estimated size, the two
    checkpoints kept and the one being written, 1 MiB, and (when it pours) the cache entry.
    A resume or an extension (``continued``): the run's engine only, and what the outputs
    and checkpoints in ``run_dir`` still lack of their estimated sizes (the compressed files
    are not counted: their size depends on the flow)."""
    poured = not continued and not packing_cached(spec, cache_dir)
    peak = peak_memory(spec, arch, poured)
    slots = contact_slots(spec, arch)
    ckpt = memory_bytes(spec, slots)
    est = disk_bytes(spec, Plan.of(spec), slots)
    if continued:
        have = files_in(run_dir)
        est.pop("checkpoint.npz (x 2)")
        grow = {name: max(0, n - have.get(name, 0)) for name, n in est.items() if n is not None}
        grow["checkpoints"] = max(0, 2 * ckpt - have.get("checkpoint.npz", 0) - have.get("checkpoint.prev.npz", 0))
    else:
        grow = {name: n for name, n in est.items() if n is not None}
    disk = {OUT: (str(run_dir), sum(grow.values()) + ckpt + RESERVE_MARGIN)}
    if poured and spec.filling.method != "state":
        disk[CACHE] = (str(cache_dir), ckpt)
    return Need(peak.host, peak.device, disk, peak.how, spec.particles.count)


def have(arch: str, need_: Need, force_frees: int = 0) -> Have:
    """This machine's figures for the places ``need_`` names; ``force_frees``: bytes that a
    ``--force`` start deletes first (the run it replaces), counted as free on the outputs'
    disk."""
    memory, memory_from = available_memory()
    device, device_from = device_memory(arch)
    disks = {}
    for label, (where, _) in need_.disk.items():
        d = disk_of(Path(where))
        disks[label] = Disk(d.where, d.device, d.free + (force_frees if label == OUT else 0))
    return Have(memory, memory_from, device, device_from, disks)


def _fit(particles: int, need_bytes: int, have_bytes: int, base: int = BASE_BYTES) -> int:
    """The particle count that ``have_bytes`` would hold, the peak being ``base`` plus a
    part proportional to the count."""
    if need_bytes <= base:
        return particles
    return max(0, int(particles * (have_bytes - base) / (need_bytes - base)))


def shortfalls(need_: Need, have_: Have) -> list[str]:
    """Each way the run does not fit (empty: it fits), naming need and have: the host's
    memory, the GPU's, and each file system (places on one file system summed)."""
    out = []
    if have_.memory is not None and need_.memory > have_.memory:
        out.append(f"memory: needs about {size(need_.memory)} at its peak ({need_.how}), {size(have_.memory)} "
                   f"available ({have_.memory_from}); about {_fit(need_.particles, need_.memory, have_.memory):,} "
                   f"particles would fit")
    if have_.device is not None and need_.device is not None and need_.device > have_.device:
        out.append(f"GPU memory: needs about {size(need_.device)} for its fields, {size(have_.device)} "
                   f"({have_.device_from}); about {_fit(need_.particles, need_.device, have_.device, 0):,} "
                   f"particles would fit")
    by_disk: dict[int, list[str]] = {}
    for label, disk in have_.disk.items():
        by_disk.setdefault(disk.device, []).append(label)
    for labels in by_disk.values():
        total = sum(need_.disk[label][1] for label in labels)
        free = have_.disk[labels[0]].free
        if total > free:
            parts = " and ".join(f"{size(need_.disk[label][1])} for {label} in {need_.disk[label][0]}"
                                 for label in labels)
            out.append(f"disk: needs about {size(total)} ({parts}), {size(free)} free there")
    return out


def advice(problems: list[str]) -> str:
    """What to change, for the kinds of shortfall in ``problems``."""
    tips = []
    if any(p.startswith(("memory", "GPU memory")) for p in problems):
        tips.append("lower particles.count, or run it on a machine with more memory")
    if any(p.startswith("disk") for p in problems):
        tips.append("free space, write elsewhere (--out, --cache), or write fewer snapshots "
                    "(output.snapshot_every_periods) or periods")
    return "; ".join(tips)


def refusal(problems: list[str]) -> str:
    """The one message of a refused run."""
    return (f"this run does not fit this machine: {'; '.join(problems)}. To run it: {advice(problems)} "
            f"(--dry-run prints the estimate; --no-preflight starts the run anyway)")


def summary(need_: Need, have_: Have) -> list[str]:
    """The dry run's lines: the peak memory and whether the run fits this machine."""
    problems = shortfalls(need_, have_)
    mem = "not known" if have_.memory is None else f"{size(have_.memory)} available"
    lines = [f"peak memory: {size(need_.memory)} ({need_.how}); {mem}"]
    if need_.device is not None:
        dev = have_.device_from if have_.device is None else f"{size(have_.device)} ({have_.device_from})"
        lines.append(f"GPU memory: {size(need_.device)} for the fields; the device: {dev}")
    if problems:
        lines.append("preflight: the run would be refused: " + "; ".join(problems) + f". To run it: {advice(problems)}")
    else:
        free = ", ".join(f"{size(have_.disk[k].free)} free for {k}" for k in have_.disk)
        lines.append(f"preflight: fits this machine ({free})")
    return lines
