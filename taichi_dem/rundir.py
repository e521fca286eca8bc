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


def versions() -> dict:
    import taichi

    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                                cwd=Path(__file__).parent, timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {"taichi_dem": __version__, "taichi": ".".join(map(str, taichi.__version__)),
            "numpy": np.__version__, "python": platform.python_version(), "git_commit": commit}


def save_arrays(path: Path, arrays: dict) -> None:
    """Atomic write of an .npz of arrays (no pickle): a crash leaves the old file or the new."""
    tmp = path.with_name(path.stem + ".tmp.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)


def save_checkpoint(run_dir: Path, state: dict) -> None:
    save_arrays(run_dir / "checkpoint.npz", state)


def load_checkpoint(run_dir: Path) -> dict | None:
    path = run_dir / "checkpoint.npz"
    if not path.exists():
        return None
    with np.load(path, allow_pickle=False) as data:
        return dict(data)
