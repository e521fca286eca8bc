"""One writer per directory: an OS file lock (``flock``) on a lock file in it, which the
system releases when its process ends, however it ends. The file records the holder (PID,
host, start time) while it holds the lock and is emptied on a clean release, so a record
left behind names a process that died holding it (a stale lock, taken over). Readers
never need the lock."""

import contextlib
import fcntl
import json
import os
import platform
import time
from pathlib import Path

RUN_LOCK = "run.lock"


class Locked(RuntimeError):
    """The directory is held by another live process."""

    def __init__(self, path: Path, holder: dict | None):
        self.path, self.holder = path, holder
        super().__init__(f"{path.parent}: in use by {describe(holder)}; wait for it to end, or stop it")


def describe(holder: dict | None) -> str:
    if not holder:
        return "another process"
    return f"PID {holder.get('pid')} on host {holder.get('host')} (since {holder.get('started')})"


def read_holder(path: Path) -> dict | None:
    """The record in a lock file: the holder's (or the dead holder's) PID, host, start; None
    if the file is absent or empty."""
    try:
        text = Path(path).read_text()
    except OSError:
        return None
    try:
        return json.loads(text) if text.strip() else None
    except json.JSONDecodeError:
        return {"pid": "?", "host": "?", "started": f"unreadable record {text[:40]!r}"}


def holder_alive(holder: dict | None) -> bool | None:
    """Whether the recorded holder runs: False if it names no process or a PID gone on this
    host, None if it is on another host (cannot tell)."""
    if not holder:
        return False
    if holder.get("host") != platform.node():
        return None
    try:
        os.kill(int(holder["pid"]), 0)
    except ProcessLookupError:
        return False
    except (PermissionError, ValueError, TypeError, KeyError):
        return True
    return True


class DirLock:
    """The lock of ``directory`` (created if missing) in its file ``name``."""

    def __init__(self, directory: Path, name: str = RUN_LOCK):
        self.path = Path(directory) / name
        self.fd = None
        self.claimed = False

    def acquire(self, claim: bool = True) -> dict | None:
        """Take the lock, or raise Locked naming the holder; with ``claim``, record this
        process in it (else ``claim()`` does it later: a look that changes nothing). Returns
        the record of a holder that died holding it (the stale lock taken over), else None."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise Locked(self.path, read_holder(self.path)) from None
        self.fd = fd
        stale = read_holder(self.path)
        if claim:
            self.claim()
        return stale

    def claim(self) -> None:
        """Write this process's record (PID, host, start) into the held lock (a record the
        disk cannot take is left out: the lock holds without it)."""
        record = {"pid": os.getpid(), "host": platform.node(), "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        self.claimed = True
        with contextlib.suppress(OSError):
            os.ftruncate(self.fd, 0)
            os.pwrite(self.fd, json.dumps(record).encode(), 0)
            os.fsync(self.fd)

    def release(self) -> None:
        """Empty a record this process wrote and let go (safe to call twice, and on a full
        disk)."""
        if self.fd is None:
            return
        if self.claimed:
            with contextlib.suppress(OSError):
                os.ftruncate(self.fd, 0)
        os.close(self.fd)  # closing releases the flock
        self.fd, self.claimed = None, False
