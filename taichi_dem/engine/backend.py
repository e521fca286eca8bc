"""Taichi initialisation: one call per process, picks the backend named by the spec."""

from __future__ import annotations

import os

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "1")
os.environ.setdefault("TI_LOG_LEVEL", "warn")

import taichi as ti  # noqa: E402

_active: dict = {}


ARCHS = ("cpu", "cuda", "vulkan", "gpu", "auto")


class BackendError(RuntimeError):
    """The backend asked for is not on this machine."""


def choose(arch: str) -> tuple[str, str]:
    """(backend, device name) for a requested ``arch`` (ARCHS), or BackendError naming what
    was asked and what exists. 'gpu': CUDA, else a Vulkan GPU; 'auto': a GPU if there is
    one, else the CPU. A software Vulkan driver (a device of kind 'cpu') is not a GPU:
    only an explicit 'vulkan' takes it."""
    from . import devices

    if arch not in ARCHS:
        raise BackendError(f"numerics.arch: unknown backend {arch!r} (one of {', '.join(ARCHS)})")
    if arch == "cpu":
        return "cpu", cpu_name()
    cuda = devices.cuda_devices() if arch in ("cuda", "gpu", "auto") else []
    if cuda:
        return "cuda", cuda[0]
    vulkan = devices.vulkan_devices() if arch in ("vulkan", "gpu", "auto") else []
    gpus = [name for name, kind in vulkan if kind in devices.GPU_KINDS]
    if arch == "vulkan" and vulkan:
        return "vulkan", (gpus or [vulkan[0][0]])[0]
    if arch in ("gpu", "auto") and gpus:
        return "vulkan", gpus[0]
    if arch == "auto":
        return "cpu", cpu_name()
    raise BackendError(f"numerics.arch = {arch}: no such device here (found: {devices.describe()})"
                       + ("; a software Vulkan driver runs only with arch = vulkan" if vulkan else ""))


def cpu_name() -> str:
    import platform

    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def init(arch: str = "cpu", cpu_threads: int | None = None) -> str:
    """Initialise Taichi once on the backend ``choose(arch)`` gives ('cpu', 'cuda' or
    'vulkan', returned); BackendError if it is not here, never a silent CPU run. Later
    calls return the same backend; asking for a different one is an error."""
    if _active:
        if arch not in ("auto", _active["requested"], _active["arch"]) and \
                not (arch == "gpu" and _active["arch"] in ("cuda", "vulkan")):
            raise RuntimeError(f"Taichi already initialised on {_active['arch']}; cannot switch to {arch}")
        return _active["arch"]
    used, name = choose(arch)
    # fast math off (TI_FAST_MATH=1 turns it on, for comparisons): the compiler keeps the
    # source's floating-point order, so the same arithmetic gives the same bits whatever the
    # code's structure (docs/reference/reliability.md, Reproducibility); its cost was within the noise of the
    # throughput measurement (benchmarks/RESULTS.md).
    kwargs = dict(default_fp=ti.f64, default_ip=ti.i32, random_seed=0, offline_cache=True,
                  fast_math=os.environ.get("TI_FAST_MATH", "0") == "1")
    if used == "cpu" and cpu_threads:
        kwargs["cpu_max_num_threads"] = cpu_threads
    ti.init(arch={"cpu": ti.cpu, "cuda": ti.cuda, "vulkan": ti.vulkan}[used], **kwargs)
    got = ti.lang.impl.current_cfg().arch
    if used != "cpu" and got in (ti.x64, ti.arm64):
        raise BackendError(f"numerics.arch = {arch}: Taichi could not start {used} on {name} and fell back "
                           "to the CPU")
    _active.update(requested=arch, arch=used, device=name)
    return used


def device_name() -> str:
    """The name of the device the backend runs on (after ``init``)."""
    return _active.get("device", "")


def active_arch() -> str:
    """The backend in use ('cpu', 'cuda' or 'vulkan'); initialises the CPU backend if none was chosen."""
    if not _active:
        init("cpu")
    return _active["arch"]
