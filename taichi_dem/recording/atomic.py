"""Crash-safe files: written to a temporary file, flushed, fsynced and renamed over the old
one (a crash leaves the old file or the new, never half of one); arrays (.npz, no pickle)
carry a SHA-256 checksum of their content that loading verifies."""

import contextlib
import hashlib
import os
from pathlib import Path

import numpy as np

CHECKSUM = "checksum"  # the .npz entry holding the checksum of the others


class DamagedFile(ValueError):
    """A file that cannot be read, or whose content does not match its checksum."""

    def __init__(self, path, reason: str):
        self.path, self.reason = Path(path), reason
        super().__init__(f"{path}: damaged ({reason})")


def _sync_dir(directory: Path) -> None:
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def replace_with(path: Path, write, previous: Path | None = None) -> None:
    """Write ``path`` by ``write(binary file)`` into a temporary file, fsync, rename; an
    existing ``path`` is first renamed to ``previous`` when given. On any failure the
    temporary file is removed and ``path`` is as it was."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        if previous is not None and path.exists():
            os.replace(path, previous)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _sync_dir(path.parent)


def write_text(path: Path, text: str) -> None:
    replace_with(path, lambda f: f.write(text.encode()))


def set_aside(path: Path) -> str:
    """Rename a damaged file to ``*.damaged`` (kept for a look, out of the way of the next
    write); says where it went."""
    aside = path.with_name(path.name + ".damaged")
    try:
        os.replace(path, aside)
    except OSError as err:
        return f"could not be moved aside ({err.strerror or err})"
    return f"moved aside to {aside}"


def checksum(arrays: dict) -> str:
    """SHA-256 of the arrays' names, dtypes, shapes and bytes, in name order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def save_arrays(path: Path, arrays: dict, previous: Path | None = None) -> None:
    """An .npz of ``arrays`` with their checksum, written by ``replace_with``."""
    stored = {**arrays, CHECKSUM: np.str_(checksum(arrays))}
    replace_with(path, lambda f: np.savez(f, **stored), previous)


def read_arrays(path: Path) -> tuple[dict, str | None]:
    """The arrays of an .npz and their stored checksum (None in one written by taichi_dem
    0.3.1 or earlier, which rests on the zip's CRCs); DamagedFile if it cannot be read."""
    try:
        with open(path, "rb") as f:
            zipped = f.read(4) == b"PK\x03\x04"
        if zipped:
            with np.load(path, allow_pickle=False) as data:
                arrays = dict(data)
    except Exception as err:  # noqa: BLE001 - whatever the reader trips on, the file is damaged
        raise DamagedFile(path, f"{type(err).__name__}: {err}") from None
    if not zipped:
        raise DamagedFile(path, "not a zip archive, as an .npz is")
    stored = arrays.pop(CHECKSUM, None)
    return arrays, None if stored is None else str(stored)


def verify(path: Path, arrays: dict, stored: str | None) -> None:
    """DamagedFile if ``arrays`` do not match the checksum ``stored`` with them."""
    if stored is not None and stored != checksum(arrays):
        raise DamagedFile(path, "its content does not match its checksum")


def load_arrays(path: Path) -> dict:
    """The arrays of an .npz, checksum verified; DamagedFile if they cannot be trusted."""
    arrays, stored = read_arrays(path)
    verify(path, arrays, stored)
    return arrays
