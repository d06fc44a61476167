"""The worker server of a parallel command-line run (issue 20 item 5).

A loky worker starts as a fresh interpreter: it imports what a job needs (pydantic, numba,
scipy.signal, pandas through pyarrow) and loads the compiled kernels from the numba cache before
its first job can begin, 2.5 s on the 2-core machine.  With two workers that is done twice, on both
cores at once, after the parent's own start (0.6 s, during which the second core waits).

A command-line run whose numba cache is warm (:func:`cache_is_warm`) therefore starts a
multiprocessing *forkserver* at once, before it reads the plan: a single process that imports all
of that and loads the kernels (:mod:`moorsweep.app.worker_preload`) while the parent starts, and
then forks each loky worker with everything in memory.  loky supports the start method
(``joblib.externals.loky.backend.context``); :func:`server_start_method` makes the run's executor
use it and gives the previous method back after.  A run that turns out to need no workers (all
cached, one job, ``-j 1`` chosen by the cost estimate) stops the server (:func:`stop_server`).

Only the command line does this (the process is its own): the Python API keeps loky's default
start method.  Not on Windows (no fork), and never with a cold cache: compiling belongs to
:func:`moorsweep.app.launch.warm_up` in the parent, never to a process that may be stopped.

joblib gives loky workers the environment that caps their thread pools (``inner_max_num_threads=1``)
and loky gives them this process's import path only when loky itself starts them; a forked worker
inherits the server's environment, which :func:`start_server` sets the same way.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import signal
import socket
import sys
from pathlib import Path

PRELOAD = "moorsweep.app.worker_preload"  # what the server imports before it forks a worker
# the thread pools joblib caps in a loky worker (joblib's ParallelBackendBase.MAX_NUM_THREADS_VARS)
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS",
               "VECLIB_MAXIMUM_THREADS", "NUMBA_NUM_THREADS", "NUMEXPR_NUM_THREADS")

# the files whose compiled functions numba caches, stamped (path, mtime, size) in its index files
_COMPILED_SOURCES = ("core/model.py", "core/kernels.py", "core/integrate.py")


def _warm_marker(pkg: Path | None = None) -> Path | None:
    """The file in this install's numba cache folder that says :func:`~moorsweep.app.launch.warm_up`
    has filled it for these sources, on this host, with this Python and numba; None without a
    cache folder.

    Its name hashes what numba itself checks before it loads a cached function: the source files'
    paths, modification times and sizes (numba's index stamp), the numba release (the stamp of its
    installed ``__init__.py``) and the Python version, and the host (a cache folder shared by
    cluster nodes of other CPUs is compiled per node).  ``pkg``: the package folder (default: this
    one's)."""
    from importlib.util import find_spec

    cache = os.environ.get("NUMBA_CACHE_DIR")
    if not cache:
        return None
    pkg = Path(__file__).resolve().parent.parent if pkg is None else Path(pkg)
    h = hashlib.sha256()
    # numba's release, by the stamp of its installed __init__.py: read without importing numba or
    # importlib.metadata (0.05 s of every parallel command's start); a new install rewrites it
    spec = find_spec("numba")
    origin = Path(spec.origin) if spec is not None and spec.origin else None
    numba_stamp = f"{origin}\0{origin.stat().st_mtime_ns}\0{origin.stat().st_size}" if origin else "?"
    h.update(f"{numba_stamp}\0{sys.version}\0{socket.gethostname()}\0".encode())
    for name in _COMPILED_SOURCES:
        f = pkg / name
        st = f.stat()
        h.update(f"{f}\0{st.st_mtime_ns}\0{st.st_size}\0".encode())
    return Path(cache) / f"warm-{h.hexdigest()[:16]}"


def cache_is_warm() -> bool:
    """Whether :func:`~moorsweep.app.launch.warm_up` already ran to the end for this install's
    sources (its marker is in the numba cache folder): the kernels then load from the cache, and a
    parallel run skips it."""
    marker = _warm_marker()
    return marker is not None and marker.is_file()


class _Server:
    started = False  # this process started the forkserver (and has not stopped it)


def _forkserver():
    import multiprocessing.forkserver as fs

    return fs._forkserver  # multiprocessing's one forkserver per process (what ensure_running starts)


def start_server() -> bool:
    """Start the forkserver now, preloading :data:`PRELOAD`; returns whether it was started.

    Returns at once (the server preloads in its own process).  Nothing happens on a platform
    without the forkserver start method, with a cold numba cache, or when this process already has
    a forkserver (not ours to preload or stop)."""
    import multiprocessing as mp

    if _Server.started:
        return True
    if "forkserver" not in mp.get_all_start_methods() or not cache_is_warm():
        return False
    srv = _forkserver()
    if getattr(srv, "_forkserver_pid", None) is not None:  # someone else's server: not ours to preload or stop
        return False
    srv.set_forkserver_preload([PRELOAD])
    capped = {v: "1" for v in THREAD_VARS}
    if "ENABLE_IPC" not in os.environ:  # as joblib: TBB schedulers coordinate between processes
        capped["ENABLE_IPC"] = "1"
    # this process's import path, as loky gives its workers: the server (`python -c`) would put its
    # working directory first, and import another moorsweep where one lies there
    capped["PYTHONSAFEPATH"] = "1"
    capped["PYTHONPATH"] = os.pathsep.join(os.path.abspath(e) if e else os.getcwd() for e in sys.path)
    saved = {k: os.environ.get(k) for k in capped}
    os.environ.update(capped)  # the server's environment, inherited by every worker it forks
    try:
        srv.ensure_running()
    except OSError:  # no server: loky starts its workers as usual
        return False
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    _Server.started = True
    return True


def stop_server() -> None:
    """End the forkserver this process started, at once (it may still be preloading): workers it
    forked are loky's, ended by :func:`moorsweep.app.launch.release_workers`.  A no-op otherwise."""
    if not _Server.started:
        return
    _Server.started = False
    srv = _forkserver()
    srv.set_forkserver_preload([])  # a forkserver started later in this process preloads nothing of ours
    pid = getattr(srv, "_forkserver_pid", None)
    if pid is None:
        return
    with contextlib.suppress(OSError):
        os.kill(pid, signal.SIGKILL)
    with contextlib.suppress(Exception):  # closes its "alive" pipe, reaps it, removes its socket
        srv._stop()


def server_pid() -> int | None:
    """The pid of the worker server this process started; None when there is none."""
    return getattr(_forkserver(), "_forkserver_pid", None) if _Server.started else None


@contextlib.contextmanager
def server_start_method():
    """While inside: loky starts its workers through the server, when this process started one."""
    if not _Server.started:
        yield
        return
    from joblib.externals.loky.backend import context

    previous = context.get_start_method()
    context.set_start_method("forkserver", force=True)
    try:
        yield
    finally:
        context.set_start_method(previous, force=True)
