"""SIGINT and SIGTERM of a run, taken at safe points only (issue 22 item 25).

Python's own SIGINT handler (KeyboardInterrupt) and the former SIGTERM handler raised at
whatever bytecode the main thread was running: inside a lazy import, a pydantic serialisation
(pydantic-core turns an exception raised in a serializer into a PydanticSerializationError, so
the interrupt became a failed case or a traceback, exit 1), numba's dispatcher and cache
loading, a checkpoint or table write, or the stepper's Python code between compiled calls.  One
of those crashed the process: numba boxes a NamedTuple result (``copy_state``'s ``State`` in the
coupled step) by unpickling its class with a Python function (``numba.core.serialize.
_numba_unpickle``) and calls that class without checking it; an exception raised by the handler
inside that function made it a NULL call, a segmentation fault (exit -11 at
``core/stepper.py`` ``trial = copy_state(self.S)``; tests/test_interrupts.py reproduces it).

Here the handler only records the signal; :func:`check` raises :class:`Interrupted` where that
is safe:

* between jobs, in the launcher (:mod:`moorsweep.app.launch`), and at the start of each job run
  in this process;
* between the steps of a CFD job run in this process (``_CfdRun.accept`` of
  :mod:`moorsweep.app.jobs`: a step has been committed and no file is being written; the last
  checkpoint on disk is whole);
* once more when the run is over, so an interrupt always ends as one (exit 130 / 143).

Two exceptions make a signal raise at once, in the handler:

* :func:`immediate`: a region where this process only waits on other processes (the loky or dask
  workers), which joblib and dask are written to be interrupted in; the workers are ended by
  joblib (loky) or the futures cancelled (dask), as before;
* a second signal while the first is pending or being handled: Ctrl-C twice stops a run whose
  next safe point is far (a long compiled fast-model job, a first compilation).

The core (:mod:`moorsweep.core`) knows nothing of this: the checks sit in the application's
callbacks.
"""

from __future__ import annotations

import contextlib
import signal
import threading

SIGNALS = {signal.SIGINT: ("SIGINT", 130), signal.SIGTERM: ("SIGTERM", 143)}  # exit code 128 + signum


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM during a run (a KeyboardInterrupt, so cleanup runs as for Ctrl-C)."""

    def __init__(self, signame: str = "SIGINT", code: int = 130):
        super().__init__(signame)
        self.signame, self.code = signame, code


class _State:
    def __init__(self) -> None:
        self.pending: tuple[str, int] | None = None  # the first signal received, (name, exit code)
        self.immediate = 0  # depth of immediate() regions
        self.installed = 0  # depth of deferred() contexts


_STATE = _State()


def _on_signal(signum, frame) -> None:
    first = _STATE.pending is None
    if first:
        _STATE.pending = SIGNALS[signum]
    # raise now only where it is safe (waiting on workers) or when asked twice; otherwise the next
    # check() raises.  Nothing else here: a handler runs between two bytecodes of arbitrary code
    if not first or _STATE.immediate:
        raise Interrupted(*_STATE.pending)


def pending() -> tuple[str, int] | None:
    """(signal name, exit code) of the signal received, or None; None outside :func:`deferred`
    (no handler is installed there: a signal recorded by a run that has ended, e.g. a command line
    run inside a Python session, must not stop a later run of the Python API)."""
    return _STATE.pending if _STATE.installed else None


def check() -> None:
    """Raise :class:`Interrupted` if a signal was received (a safe point).  Costs an attribute
    read: called every CFD step.  A no-op where :func:`deferred` is not active (a worker process)."""
    if _STATE.installed and _STATE.pending is not None:
        raise Interrupted(*_STATE.pending)


@contextlib.contextmanager
def immediate():
    """A region where a signal raises at once (this process waits on other processes there)."""
    _STATE.immediate += 1
    try:
        check()  # one received just before: raise here, not after the wait
        yield
    finally:
        _STATE.immediate -= 1


@contextlib.contextmanager
def deferred():
    """Record SIGINT and SIGTERM instead of raising where they land (see the module's doc).

    In the main thread only (elsewhere signals cannot be handled: a no-op).  A SIGINT ignored
    when the process started (``nohup``, ``cmd &`` in a script) stays ignored, as Python leaves
    it.  The handlers before are put back on exit; a plain KeyboardInterrupt (Ctrl-C of a test
    harness, code that raises it) still ends the run as an interrupt (the caller's ``except``)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    prev = {}
    if _STATE.installed == 0:
        _STATE.pending, _STATE.immediate = None, 0  # a new run (CliRunner runs many in one process)
    _STATE.installed += 1
    try:
        for sig in SIGNALS:
            if sig == signal.SIGINT and signal.getsignal(sig) is signal.SIG_IGN:
                continue
            prev[sig] = signal.signal(sig, _on_signal)
        yield
    finally:
        for sig, h in prev.items():
            signal.signal(sig, h)
        _STATE.installed -= 1


def as_interrupt(exc: KeyboardInterrupt) -> Interrupted:
    """``exc`` as an :class:`Interrupted` (a plain KeyboardInterrupt: SIGINT, 130)."""
    if isinstance(exc, Interrupted):
        return exc
    return Interrupted(*(_STATE.pending or SIGNALS[signal.SIGINT]))
