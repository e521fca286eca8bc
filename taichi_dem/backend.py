"""Taichi initialisation: one call per process, picks the backend named by the spec."""

from __future__ import annotations

import os

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "1")
os.environ.setdefault("TI_LOG_LEVEL", "warn")

import taichi as ti  # noqa: E402

_active: dict = {}


def init(arch: str = "cpu", cpu_threads: int | None = None) -> str:
    """Initialise Taichi once ('cpu', 'gpu' = CUDA, or 'auto' = CUDA if present else CPU).

    Returns the backend actually used ('cpu' or 'cuda'). Later calls return the same
    backend; asking for a different one after initialisation is an error.
    """
    if _active:
        if arch not in ("auto", _active["requested"]) and not (arch == "gpu" and _active["arch"] == "cuda"):
            raise RuntimeError(f"Taichi already initialised on {_active['arch']}; cannot switch to {arch}")
        return _active["arch"]
    # fast math off (TI_FAST_MATH=1 turns it on, for comparisons): the compiler keeps the
    # source's floating-point order, so the same arithmetic gives the same bits whatever the
    # code's structure (README, Reproducibility); its cost was within the noise of the
    # throughput measurement (benchmarks/RESULTS.md).
    kwargs = dict(default_fp=ti.f64, default_ip=ti.i32, random_seed=0, offline_cache=True,
                  fast_math=os.environ.get("TI_FAST_MATH", "0") == "1")
    if arch == "cpu":
        if cpu_threads:
            kwargs["cpu_max_num_threads"] = cpu_threads
        ti.init(arch=ti.cpu, **kwargs)
        used = "cpu"
    elif arch == "gpu":
        ti.init(arch=ti.cuda, **kwargs)
        used = "cuda"
    else:
        try:
            ti.init(arch=ti.cuda, **kwargs)
            used = "cuda"
        except Exception:  # no CUDA device: fall back to the CPU
            ti.init(arch=ti.cpu, **kwargs)
            used = "cpu"
    if used == "cuda" and ti.lang.impl.current_cfg().arch != ti.cuda:
        used = "cpu"  # Taichi fell back silently
    _active.update(requested=arch, arch=used)
    return used


def active_arch() -> str:
    """The backend in use ('cpu' or 'cuda'); initialises the CPU backend if none was chosen."""
    if not _active:
        init("cpu")
    return _active["arch"]
