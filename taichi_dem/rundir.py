"""The run directory: resolved spec, versions, device, status (no Taichi kernels here)."""

import json
import os
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

from . import __version__

STATUS = "status.json"


def read_status(run_dir: Path) -> dict | None:
    try:
        return json.loads((run_dir / STATUS).read_text())
    except (OSError, json.JSONDecodeError):
        return None


def write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=str))
    os.replace(tmp, path)


def write_status(run_dir: Path, state: str, **extra) -> None:
    write_json(run_dir / STATUS, {"state": state, "updated": time.strftime("%Y-%m-%dT%H:%M:%S%z"), **extra})


HISTORY = "history.jsonl"
CHECKPOINT_FORMAT = 3  # raise when the checkpoint's arrays change meaning; older ones are refused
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
    package = Path(__file__).resolve().parent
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


def save_arrays(path: Path, arrays: dict) -> None:
    """Atomic write of an .npz of arrays (no pickle): a crash leaves the old file or the new."""
    tmp = path.with_name(path.stem + ".tmp.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)


def save_checkpoint(run_dir: Path, state: dict) -> None:
    """The state, with the checkpoint format and the code version that wrote it."""
    save_arrays(run_dir / "checkpoint.npz", {**state, "checkpoint_format": np.int64(CHECKPOINT_FORMAT),
                                             "code_version": np.str_(__version__)})


def load_checkpoint(run_dir: Path) -> dict | None:
    """The checkpoint's arrays, or None if there is none; CheckpointError if its format is
    not this code's."""
    path = run_dir / "checkpoint.npz"
    if not path.exists():
        return None
    with np.load(path, allow_pickle=False) as data:
        state = dict(data)
    fmt = int(state.get("checkpoint_format", 1))
    if fmt != CHECKPOINT_FORMAT:
        made = str(state.get("code_version", "before 0.2"))
        raise CheckpointError(f"{path}: written in checkpoint format {fmt} by taichi_dem {made}; this is "
                              f"taichi_dem {__version__} (format {CHECKPOINT_FORMAT}): it cannot continue "
                              f"that run; start it again with --force")
    return state
