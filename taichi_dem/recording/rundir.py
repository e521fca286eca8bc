"""The run directory: resolved spec, versions, device, status, checkpoints (no Taichi kernels
here). Every file but the append-only logs is written by ``atomic`` (temporary file, fsync,
rename)."""

import json
import platform
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from .atomic import DamagedFile, read_arrays, save_arrays, verify, write_text
from .layout import fingerprint, reconstructed, to_text
from .lock import RUN_LOCK, holder_alive, read_holder

STATUS = "status.json"
CHECKPOINT, PREVIOUS = "checkpoint.npz", "checkpoint.prev.npz"  # the newest and the one before


def read_status(run_dir: Path) -> dict | None:
    """status.json, None if there is none; DamagedFile if it cannot be read."""
    path = run_dir / STATUS
    try:
        status = json.loads(path.read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as err:
        raise DamagedFile(path, f"{type(err).__name__}: {err}") from None
    if not isinstance(status, dict) or "state" not in status:
        raise DamagedFile(path, "no state in it")
    return status


def run_state(run_dir: Path) -> str:
    """The state as a reader should see it: a ``running`` run whose process is gone (its
    lock record names a dead process, or none) is ``stopped``."""
    try:
        status = read_status(run_dir)
    except DamagedFile as err:
        return f"unknown ({err})"
    if status is None:
        return "none"
    lock = run_dir / RUN_LOCK
    if status["state"] == "running" and lock.exists() and holder_alive(read_holder(lock)) is False:
        return "stopped (its process is gone: killed, crashed or out of disk space; continue with --resume)"
    return status["state"]


def clear(run_dir: Path) -> None:
    """Remove everything in the run directory but its lock."""
    for p in run_dir.iterdir():
        if p.name == RUN_LOCK:
            continue
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        else:
            p.unlink()


def write_json(path: Path, data: dict) -> None:
    write_text(path, json.dumps(data, indent=2, default=str))


def write_status(run_dir: Path, state: str, **extra) -> None:
    write_json(run_dir / STATUS, {"state": state, "updated": time.strftime("%Y-%m-%dT%H:%M:%S%z"), **extra})


HISTORY = "history.jsonl"
# The checkpoint's container: 4 is 3 with its layout recorded (layout.py), which tells this
# code whether it can continue a run; a change of the arrays' layout needs no new format. A
# format-3 checkpoint has its layout reconstructed; older ones are refused.
CHECKPOINT_FORMAT = 4
LAYOUT_SINCE = 4  # the first format that records its layout
OLDEST_FORMAT = 3  # the oldest format a run continues from
REFERENCES = ("Fan, Liu, Parteli & Poeschel (2017), EPJ Web of Conferences 140, 03003; Fan, Parteli & "
              "Poeschel (2017), Origin of granular capillarity revealed by particle-based simulations, "
              "Phys. Rev. Lett. 118, 218001, doi:10.1103/PhysRevLett.118.218001")


class CheckpointError(ValueError):
    """A checkpoint this code cannot continue from."""


def _git(*args) -> str | None:
    try:
        out = subprocess.run(["git", *args], capture_output=True, text=True, cwd=Path(__file__).parent, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def git_state() -> dict:
    """The commit of the source tree this package runs from and whether it has uncommitted
    changes; both None when the package is not a checkout's own (an installed copy)."""
    top = _git("rev-parse", "--show-toplevel")
    package = Path(__file__).resolve().parents[1]  # taichi_dem/
    if not top or Path(top).resolve() / package.name != package:
        return {"git_commit": None, "git_dirty": None}
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {"git_commit": _git("rev-parse", "HEAD"), "git_dirty": None if status is None else bool(status)}


def versions() -> dict:
    import taichi

    return {"taichi_dem": __version__, "taichi": ".".join(map(str, taichi.__version__)),
            "numpy": np.__version__, "python": platform.python_version(), **git_state()}


def source_text(v: dict) -> str:
    """The NetCDF ``source`` attribute: the code that wrote the file."""
    commit = v.get("git_commit")
    tree = "" if not commit else f", git {commit[:12]}{' with uncommitted changes' if v.get('git_dirty') else ''}"
    return f"taichi_dem {v['taichi_dem']}{tree}, Taichi {v['taichi']}"


def append_history(run_dir: Path, event: str, code: dict, **extra) -> dict:
    """One line of the run's append-only history (start, resume, extend): when, the command
    line, the code (``versions()``), the host and the backend. Returns the entry."""
    import sys

    entry = {"event": event, "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "command": sys.argv,
             **code, "host": platform.node(), **extra}
    with open(run_dir / HISTORY, "a") as f:
        f.write(json.dumps(entry, default=str) + "\n")
    return entry


def read_history(run_dir: Path) -> list[dict]:
    path = run_dir / HISTORY
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


@dataclass
class Checkpoint:
    """A checkpoint to continue from: its arrays, its file, and the newer file passed over
    (atomic.DamagedFile) if any."""

    state: dict
    path: Path
    skipped: list


def has_checkpoint(run_dir: Path) -> bool:
    return (run_dir / CHECKPOINT).exists() or (run_dir / PREVIOUS).exists()


def save_checkpoint(run_dir: Path, state: dict, layout: dict) -> None:
    """The state, with the checkpoint format, the code version that wrote it and its
    ``layout`` (layout.py: the readable description as JSON, ``layout``, and its fingerprint,
    ``layout_fingerprint``), written atomically with its checksum; the checkpoint it replaces
    becomes the previous one."""
    save_arrays(run_dir / CHECKPOINT, {**state, "checkpoint_format": np.int64(CHECKPOINT_FORMAT),
                                       "code_version": np.str_(__version__), "layout": np.str_(to_text(layout)),
                                       "layout_fingerprint": np.str_(fingerprint(layout))},
                previous=run_dir / PREVIOUS)


def stored_layout(ckpt: Checkpoint, run_dir: Path) -> dict:
    """The layout of a checkpoint: the one it records, or (format 3) the one reconstructed
    from its arrays and the run's files (layout.reconstructed); CheckpointError if its
    record cannot be read or does not match its fingerprint."""
    if "layout" not in ckpt.state:
        return reconstructed(ckpt.state, run_dir)
    try:
        layout = json.loads(str(ckpt.state["layout"]))
    except ValueError as err:
        raise CheckpointError(f"{ckpt.path}: its layout cannot be read ({err})") from None
    if fingerprint(layout) != str(ckpt.state.get("layout_fingerprint")):
        raise CheckpointError(f"{ckpt.path}: its layout does not match its fingerprint "
                              f"{ckpt.state.get('layout_fingerprint')}")
    return layout


def load_checkpoint(run_dir: Path) -> Checkpoint | None:
    """The newest usable checkpoint (the previous one if the newest is damaged or missing),
    None if there is none; CheckpointError if none is usable or one is of another format."""
    skipped = []
    for path in (run_dir / CHECKPOINT, run_dir / PREVIOUS):
        if not path.exists():
            if path.name == CHECKPOINT and (run_dir / PREVIOUS).exists():
                skipped.append(DamagedFile(path, "the file is missing"))
            continue
        try:
            state, stored = read_arrays(path)
            _check_format(path, state)
            verify(path, state, stored)
        except DamagedFile as err:
            skipped.append(err)
            continue
        return Checkpoint(state, path, skipped)
    if skipped:
        raise CheckpointError(f"no usable checkpoint: {'; '.join(map(str, skipped))}; start the run again with "
                              f"--force")
    return None


def _check_format(path: Path, state: dict) -> None:
    fmt = int(state.get("checkpoint_format", 1))
    if not OLDEST_FORMAT <= fmt <= CHECKPOINT_FORMAT:
        made = str(state.get("code_version", "before 0.2"))
        raise CheckpointError(f"{path}: written in checkpoint format {fmt} by taichi_dem {made}; this is "
                              f"taichi_dem {__version__} (formats {OLDEST_FORMAT} to {CHECKPOINT_FORMAT}): it "
                              f"cannot continue that run; start it again with --force")
    if fmt >= LAYOUT_SINCE and ("layout" not in state or "layout_fingerprint" not in state):
        raise DamagedFile(path, f"format {fmt} without its layout")


def check_outputs(run_dir: Path, names) -> dict:
    """The record counts of the run's NetCDF files ``names``; DamagedFile for one that is
    missing or cannot be read."""
    from .variables import FILES
    from .writers import netCDF4  # the writers' import sets HDF5's file locking off first

    counts = {}
    for name in names:
        path = run_dir / f"{name}.nc"
        if not path.exists():
            raise DamagedFile(path, "the file is missing")
        try:
            with netCDF4.Dataset(path) as ds:
                counts[name] = len(ds.dimensions[FILES[name][0]])
        except (OSError, RuntimeError, KeyError) as err:
            raise DamagedFile(path, f"not a readable NetCDF file: {err}") from None
    return counts
