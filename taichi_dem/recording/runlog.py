"""A run's log: every event in ``run.log`` in the run directory (appended across resumes),
and on stderr what the verbosity asks for.

Verbosity: ``quiet`` (-q) shows warnings and errors only; ``normal`` the events and one progress line per
phase that rewrites itself on a terminal; ``verbose`` (-v) also every progress update as a
line of its own. The file gets every event and the last progress update of each phase. A
line the file cannot take (a full disk) is left out of it without an error.
"""

import contextlib
import sys
import time
from pathlib import Path

QUIET, NORMAL, VERBOSE = 0, 1, 2
LOG = "run.log"


class RunLog:
    def __init__(self, run_dir: Path, verbosity: int = NORMAL, stream=None):
        self.path = Path(run_dir) / LOG
        self.verbosity = verbosity
        self.stream = stream or sys.stderr
        self._tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._pending = None  # the last progress line not yet written to the file
        self._open_line = False  # a progress line is showing on the terminal

    def _write(self, text: str) -> None:
        with contextlib.suppress(OSError), open(self.path, "a") as f:
            f.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')} {text}\n")

    def _show(self, text: str) -> None:
        if self._open_line:
            self.stream.write("\n")
            self._open_line = False
        print(text, file=self.stream, flush=True)

    def event(self, text: str) -> None:
        """Something that happened: in the file, and on stderr unless quiet."""
        self._flush_progress()
        self._write(text)
        if self.verbosity >= NORMAL:
            self._show(text)

    def note(self, text: str) -> None:
        """A routine event (a checkpoint): in the file; on stderr only when verbose."""
        self._write(text)
        if self.verbosity >= VERBOSE:
            self._show(text)

    def alert(self, text: str) -> None:
        """In the file, and on stderr whatever the verbosity."""
        self._flush_progress()
        self._write(text)
        self._show(text)

    def warn(self, text: str) -> None:
        self.alert(f"warning: {text}")

    def error(self, text: str) -> None:
        self.alert(f"error: {text}")

    def progress(self, text: str) -> None:
        """A progress update: one line rewritten in place (normal, on a terminal), a line
        each (verbose); the file keeps the phase's last one."""
        self._pending = text
        if self.verbosity >= VERBOSE:
            self._show(text)
        elif self.verbosity >= NORMAL and self._tty:
            self.stream.write("\r" + text[:150].ljust(80))
            self.stream.flush()
            self._open_line = True

    def _flush_progress(self) -> None:
        if self._pending is not None:
            self._write(self._pending)
            self._pending = None
        if self._open_line:
            self.stream.write("\n")
            self.stream.flush()
            self._open_line = False

    def close(self) -> None:
        self._flush_progress()

    def __call__(self, text: str, transient: bool = False) -> None:
        """The filling's progress callback: ``transient`` updates are progress, the rest events."""
        (self.progress if transient else self.event)(text)
