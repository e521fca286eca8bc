"""SIGTERM and SIGINT for a run: inside ``deferred()`` (the sample loop) the first one is a
request the loop honours after its current sample (it writes a checkpoint and stops);
outside it, or a second one, stops the run at once."""

import contextlib
import signal
import threading

SIGNALS = (signal.SIGTERM, signal.SIGINT)


class Interrupted(BaseException):
    """The run was stopped by a signal (not an Exception: no fault handler takes it for one)."""

    def __init__(self, name: str, where: str = ""):
        self.name, self.where = name, where  # where: " after sample k ..." when the loop stopped it
        super().__init__(name + where)


class Signals:
    """Context manager: SIGTERM and SIGINT handled as the module says while inside it (in
    the main thread; elsewhere Python delivers no signals and nothing is installed)."""

    def __init__(self):
        self.requested = None  # the name of the signal asked for in deferred() and not yet honoured
        self._deferring = False
        self._saved = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self._saved = {s: signal.signal(s, self._handle) for s in SIGNALS}
        return self

    def __exit__(self, *exc):
        for s, handler in self._saved.items():
            signal.signal(s, handler)
        self._saved = {}

    def _handle(self, signum, frame):
        name = signal.Signals(signum).name
        if self._deferring and self.requested is None:
            self.requested = name
            return
        raise Interrupted(name)

    @contextlib.contextmanager
    def deferred(self):
        self._deferring = True
        try:
            yield
        finally:
            self._deferring = False
