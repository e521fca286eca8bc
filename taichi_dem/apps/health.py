"""A run's health as it goes: at each checkpoint the run measures its process's memory (the
resident set now, from /proc, and its peak, ``resource.getrusage``), the bytes its
directory holds against the dry run's disk estimate (cost.py) by then and at the end, its
steps per second and its neighbour-list rebuilds (the engine counts them and their wall
time, NeighborList.rebuild) per period and as a share of the wall time, over the interval
since the last checkpoint (or the start of the sample loop), and when it should end at
that rate. The record goes into run.log (a line) and status.json (``health``); ``taichi-dem
status`` (status.py) prints it. Measuring costs a few system calls per checkpoint and two
clock reads per rebuild: nothing the step rate shows."""

from __future__ import annotations

import os
import resource
import sys
import time
from pathlib import Path

from .cost import duration, size


def rss_now() -> int | None:
    """The process's resident set now (bytes, /proc/self/statm), None where there is no /proc."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE")


def rss_peak(now: int | None = None) -> int:
    """The process's peak resident set (bytes): ru_maxrss (kB on Linux, bytes on macOS), or
    the resident set ``now`` where the kernel has not yet raised its high-water mark to it."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return max(int(peak if sys.platform == "darwin" else peak * 1024), now or 0)


def stamp(t: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(t))


class Monitor:
    """The health of one VibratedRun (run.py): ``begin(k)`` where its sample loop starts,
    ``at(k)`` after each checkpoint (the record, also kept as ``last``)."""

    def __init__(self, run):
        from ..recording.variables import COMPRESSED
        from .cost import Plan, contact_slots, disk_bytes, memory_bytes, peak_memory

        spec = run.spec
        self.run, self.spec, self.sched = run, spec, run.sched
        slots = contact_slots(spec, run.device)
        self.checkpoint_bytes = memory_bytes(spec, slots)
        disk = disk_bytes(spec, Plan.of(spec), slots)
        self.estimated_end = sum(n for n in disk.values() if n is not None)
        self.compressed = {f"{name}.nc" for name in COMPRESSED}
        try:
            self.estimated_peak = peak_memory(spec, run.device, run.pour_seconds is not None).host
        except (KeyError, ValueError):
            self.estimated_peak = None
        self.mark = None
        self.last = None
        self.first = None  # (RSS, period) of this process's first record: the growth is counted from it

    def _counters(self, k: int) -> tuple:
        nlist = self.run.engine.nlist
        return time.perf_counter(), self.run.engine.steps, nlist.rebuilds, nlist.rebuild_seconds, k

    def begin(self, k: int) -> None:
        self.mark = self._counters(k)

    def disk(self, k: int) -> dict:
        """Bytes in the run directory (those the estimate covers, the compressed files apart)
        and the estimate's by sample ``k`` and at the end."""
        from ..recording.rundir import CHECKPOINT, PREVIOUS
        from .cost import output_bytes_at

        run_dir = self.run.run_dir
        files = {}
        for p in run_dir.iterdir():
            try:
                if p.is_file():
                    files[p.name] = p.stat().st_size
            except OSError:
                continue
        compressed = sum(n for name, n in files.items() if name in self.compressed)
        checkpoints = sum(name in files for name in (CHECKPOINT, PREVIOUS))
        now = output_bytes_at(self.spec, k, self.sched) + checkpoints * self.checkpoint_bytes
        return {"written_bytes": sum(files.values()), "compressed_bytes": compressed,
                "estimated_bytes_now": now, "estimated_bytes_end": self.estimated_end}

    def at(self, k: int) -> dict:
        """The record after the checkpoint at sample ``k``; the interval since the last one."""
        sched = self.sched
        t, steps, rebuilds, rebuild_s, _ = now = self._counters(k)
        t0, steps0, rebuilds0, rebuild_s0, k0 = self.mark or now
        wall = max(t - t0, 1e-9)
        periods = (k - k0) / sched.samples_per_period
        rate = (steps - steps0) / wall if k > k0 else None
        remaining = (sched.total - k) * wall / (k - k0) if k > k0 else None
        clock, rss = time.time(), rss_now()
        if self.first is None:
            self.first = (rss, k / sched.samples_per_period)
        record = {"at": stamp(clock), "sample": k, "samples": sched.total, "period": k / sched.samples_per_period,
                  "periods": sched.total / sched.samples_per_period,
                  "rss_bytes": rss, "peak_rss_bytes": rss_peak(rss), "estimated_peak_bytes": self.estimated_peak,
                  "rss_first_bytes": self.first[0], "rss_first_period": self.first[1],
                  **self.disk(k),
                  "interval_periods": periods, "steps_per_s": rate,
                  "rebuilds": rebuilds, "rebuilds_per_period": (rebuilds - rebuilds0) / periods if periods else None,
                  "rebuild_share": (rebuild_s - rebuild_s0) / wall if k > k0 else None,
                  "remaining_s": remaining,
                  "expected_end": None if remaining is None else stamp(clock + remaining)}
        self.mark, self.last = now, record
        return record


def _num(x, fmt: str, none: str = "n/a") -> str:
    return none if x is None else format(x, fmt)


def _growth(h: dict) -> str:
    """How far the RSS moved since this process's first record: " (+1.2 MB since period 1)"."""
    first, rss = h.get("rss_first_bytes"), h.get("rss_bytes")
    if first is None or rss is None or h.get("rss_first_period") in (None, h["period"]):
        return ""
    delta = rss - first
    return f" ({'+' if delta >= 0 else '-'}{size(abs(delta))} since period {h['rss_first_period']:g})"


def lines(h: dict) -> list[str]:
    """A health record (Monitor.at) as the status command prints it, a line per measure."""
    est_peak = h.get("estimated_peak_bytes")
    rss = h.get("rss_bytes")
    memory = (f"RSS {size(rss)} now{_growth(h)}, " if rss is not None else "") + (
        f"{size(h['peak_rss_bytes'])} at its peak") + (f" (the dry run's estimated peak: {size(est_peak)})"
                                                        if est_peak else "")
    covered = h["written_bytes"] - h["compressed_bytes"]
    disk = (f"{size(h['written_bytes'])} written: {size(covered)} in the files the estimate covers, against "
            f"{size(h['estimated_bytes_now'])} estimated by now and {size(h['estimated_bytes_end'])} at the end")
    if h["compressed_bytes"]:
        disk += f"; {size(h['compressed_bytes'])} in compressed files (not estimated)"
    rate = f"{_num(h['steps_per_s'], '.0f')} steps/s over the last {h['interval_periods']:.3g} periods"
    share = h.get("rebuild_share")
    rebuilds = (f"{_num(h['rebuilds_per_period'], '.1f')} neighbour-list rebuilds per period, "
                f"{_num(None if share is None else 100 * share, '.1f')} % of the wall time ({h['rebuilds']} in this "
                f"process)")
    if h["sample"] >= h["samples"]:
        end = "reached"
    elif h.get("expected_end"):
        end = f"expected {h['expected_end']} (in {duration(h['remaining_s'])}, at this rate)"
    else:
        end = "not known yet"
    return [f"memory    {memory}", f"disk      {disk}", f"rate      {rate}", f"rebuilds  {rebuilds}",
            f"end       {end}"]


def line(h: dict) -> str:
    """A health record as one run.log line."""
    rss = h.get("rss_bytes")
    parts = [f"health at sample {h['sample']} (period {h['period']:g} of {h['periods']:g}):",
             (f"RSS {size(rss)}{_growth(h)}, " if rss is not None else "") + f"peak {size(h['peak_rss_bytes'])};",
             f"disk {size(h['written_bytes'] - h['compressed_bytes'])} written of {size(h['estimated_bytes_now'])} "
             f"estimated by now ({size(h['estimated_bytes_end'])} at the end)"
             + (f", {size(h['compressed_bytes'])} compressed;" if h["compressed_bytes"] else ";"),
             f"{_num(h['steps_per_s'], '.0f')} steps/s;",
             f"{_num(h['rebuilds_per_period'], '.1f')} rebuilds per period "
             f"({_num(None if h['rebuild_share'] is None else 100 * h['rebuild_share'], '.1f')} % of the wall time);",
             "end " + ("reached" if h["sample"] >= h["samples"] else
                       f"expected {h['expected_end']} (in {duration(h['remaining_s'])})" if h.get("expected_end")
                       else "not known yet")]
    return " ".join(parts)
