"""Launch a plan's jobs on a backend: joblib (loky) processes or dask.distributed futures.

Backends (docs/cluster.md): ``loky`` (joblib, local processes) or ``dask`` (dask.distributed
futures on a scheduler, or on a LocalCluster).  Either way the worker writes the job's products
into ``DIR/.jobs/<id>/`` (:mod:`moorsweep.app.workspace`), so for a real cluster DIR must be on a
filesystem every worker sees.
"""

from __future__ import annotations

import errno
import os
import uuid
from collections.abc import Callable
from contextlib import ExitStack, closing, contextmanager, nullcontext
from pathlib import Path

from typing import TYPE_CHECKING

from moorsweep.app import interrupts, workers
from moorsweep.app.config import Case
from moorsweep.app.sweep import Job, Plan
from moorsweep.app.workspace import (
    COMPLETE, JOBS_DIR, REASONS, STALE, _read_row, job_state, provenance, record_failure, sweep_fingerprint, sweep_lock,
    tables_fresh,
)
from moorsweep.app.workers import _warm_marker, cache_is_warm  # the warm-up's marker (moorsweep.app.workers)
from moorsweep.errors import BackendError

if TYPE_CHECKING:  # pandas, the job runner and the table writer are imported where they are used
    import pandas as pd

BACKENDS = ("loky", "dask")
DASK_INSTALL = 'pip install "moorsweep[dask]"'
WORKER_LOST = "worker lost: the process running this job died ({}); rerun to retry"


def check_backend(backend: str, scheduler: str | None = None) -> None:
    """Raise :class:`BackendError` when ``backend`` is unknown or its packages are missing."""
    if backend not in BACKENDS:
        raise BackendError(f"--backend: must be one of {', '.join(BACKENDS)} (got {backend!r})")
    if scheduler and backend != "dask":
        raise BackendError(f"--scheduler: needs --backend dask (got --backend {backend})")
    if backend == "dask":
        try:
            import dask.distributed  # noqa: F401
        except ImportError as exc:
            raise BackendError(f"--backend dask: dask.distributed is not installed ({exc}); install it with: "
                               f"{DASK_INSTALL}") from None


@contextmanager
def dask_client(scheduler: str | None, n_workers: int):
    """A ``dask.distributed.Client`` on ``scheduler``, or on a LocalCluster of ``n_workers``
    single-threaded worker processes (closed on exit)."""
    check_backend("dask")
    from dask.distributed import Client, LocalCluster

    with ExitStack() as stack:
        if scheduler:
            try:
                client = Client(scheduler)  # timeout: dask config distributed.comm.timeouts.connect
            except (OSError, TimeoutError, ValueError, TypeError) as exc:
                msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                raise BackendError(f"--scheduler: cannot connect to {scheduler}: {msg}") from None
        else:
            cluster = stack.enter_context(LocalCluster(n_workers=max(1, n_workers), threads_per_worker=1,
                                                       processes=True, dashboard_address=None))
            client = Client(cluster)
        stack.enter_context(client)
        yield client


def _check_shared(client, jobs_dir: Path) -> None:
    """Every worker must see ``jobs_dir`` (a shared filesystem): probe with a file written here."""
    jobs_dir.mkdir(parents=True, exist_ok=True)
    probe = jobs_dir / f".probe-{uuid.uuid4().hex}"
    probe.write_text("moorsweep")
    try:
        seen = client.run(os.path.isfile, str(probe))
    finally:
        probe.unlink(missing_ok=True)
    blind = sorted(w for w, ok in seen.items() if not ok)
    if blind:
        raise BackendError(f"--scheduler: the dask worker(s) {', '.join(blind)} cannot see {jobs_dir}; the "
                           f"results directory must be on a filesystem shared by this machine and every worker "
                           f"(see docs/cluster.md)")


# ---- a plan -----------------------------------------------------------------------------------


def run_plan(plan: Plan, out_root: Path, n_jobs: int = -1, force: bool = False,
             on_result: Callable[[Job, dict], None] | None = None, backend: str = "loky",
             scheduler: str | None = None, client=None,
             on_start: Callable[[int, int, dict], None] | None = None,
             reuse_stale: bool = False) -> pd.DataFrame:
    """Run every job not yet complete, then write the sweep's tables; returns the summary.

    ``backend``: ``loky`` (joblib processes, ``n_jobs`` of them) or ``dask`` (futures on
    ``client``, else on a scheduler at ``scheduler``, else on a LocalCluster of ``n_jobs``
    workers).  The run holds the sweep's lock (:class:`SweepLocked` if another run has it).
    ``on_start(n_todo, n_unique, why)`` is called under the lock with the number of plan jobs to
    run, of distinct jobs among them, and ``why``: case id -> :func:`job_state` of every job that
    is not simply new or failed (``stale``, ``corrupt``; with ``reuse_stale`` also the ``stale``
    jobs kept as they are); ``on_result(job, row)`` after each distinct job (``row["reused"]``
    when another process computed it meanwhile).  ``reuse_stale`` keeps complete jobs made by
    other code (another solver source hash or version) instead of computing them again.
    """
    check_backend(backend, scheduler)
    out_root = Path(out_root).absolute()  # workers may run elsewhere: hand them absolute paths
    n_jobs = n_jobs if n_jobs > 0 else (os.cpu_count() or 1)
    meta = provenance()
    with ExitStack() as stack:
        if backend == "dask" and client is None:
            client = stack.enter_context(dask_client(scheduler, n_jobs))
        stack.enter_context(sweep_lock(out_root, plan.name))
        states = {cid: job_state(out_root / JOBS_DIR / cid) for cid in {j.case_id for j in plan.jobs}}
        keep = (COMPLETE, STALE) if reuse_stale else (COMPLETE,)
        todo = [j for j in plan.jobs if force or states[j.case_id] not in keep]
        seen: set[str] = set()
        unique = [j for j in todo if not (j.case_id in seen or seen.add(j.case_id))]
        why = {cid: st for cid, st in states.items() if st in REASONS}
        for j in unique:  # a job folder must be a folder of OUT: never write through a link (issue 22 item 18)
            jd = out_root / JOBS_DIR / j.case_id
            if jd.is_symlink():
                raise OSError(errno.ELOOP, "a job folder is a symbolic link (moorsweep writes only inside --out; "
                              "remove the link)", str(jd))
        if on_start is not None:
            on_start(len(todo), len(unique), why)

        def emit(job: Job, row: dict) -> None:
            if on_result is not None:
                on_result(job, row)

        try:
            if unique and backend == "dask":
                _run_dask(client, unique, out_root, meta, force, emit)
            elif unique:
                _run_loky(unique, out_root, meta, n_jobs, force, emit)
        except BaseException:  # interrupted, or the results folder cannot be written: tables of what finished,
            try:               # but what the user must see is the interrupt or the first error (issue 22 item 10)
                from moorsweep.app.tables import assemble

                assemble(plan, out_root, meta)
            except Exception:  # noqa: BLE001 - a second failure (the same full disk) must not mask the first
                pass
            raise
        from moorsweep.app.tables import assemble

        summary = assemble(plan, out_root, meta)
    return summary


def cached_rows(plan: Plan, out_root: Path, reuse_stale: bool = False) -> tuple[list[dict], dict] | None:
    """(rows, why) when nothing is left to do: every job complete and the sweep's tables up to date
    (:func:`~moorsweep.app.workspace.tables_fresh`); None otherwise.  Reads only, under the
    sweep's lock, and imports neither pandas nor the solver: a cached rerun in a fraction of a
    second.  ``why`` as for ``run_plan``'s ``on_start`` (stale jobs kept with ``reuse_stale``)."""
    out_root = Path(out_root).absolute()
    sweep_dir = out_root / plan.name
    if not (sweep_dir / "metadata.json").is_file():
        return None
    keep = (COMPLETE, STALE) if reuse_stale else (COMPLETE,)
    with sweep_lock(out_root, plan.name):
        ids = list(dict.fromkeys(j.case_id for j in plan.jobs))
        states = {cid: job_state(out_root / JOBS_DIR / cid) for cid in ids}
        if any(st not in keep for st in states.values()):
            return None
        if not tables_fresh(sweep_dir, sweep_fingerprint(out_root, plan.resolved, [j.case_id for j in plan.jobs])):
            return None
        rows = [_read_row(out_root / JOBS_DIR / j.case_id, j.case_id) for j in plan.jobs]
    return rows, {cid: st for cid, st in states.items() if st in REASONS}


def warm_up() -> None:
    """Compile (or load) the implicit path's numba kernels here with a tiny run (~1 s when cached,
    imports included), then leave the marker of :func:`cache_is_warm`.

    Without it every loky worker of a first run compiles the same kernels at the same time.  Once
    the marker is there a parallel run skips this step (issue 20 item 5: it was 1 s of the 100-case
    regime map's start, while both cores waited).  A cache emptied by hand goes with its marker; a
    function the workers then find missing is compiled by each of them, as before this step existed.
    """
    from dataclasses import replace

    from moorsweep.core.simulate import simulate

    case = Case()
    simulate(case.to_params(), replace(case.to_settings(), duration=0.5, output_dt=0.05, snapshot_dt=0.5))
    marker = _warm_marker()
    if marker is not None:
        try:
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.touch()
        except OSError:  # a read-only cache: warm up again next time
            pass


def _run_job(*args, main_pid: int | None = None, server_pid: int | None = None, **kw):
    from moorsweep.app.jobs import run_job

    if main_pid is not None:
        _watch_parent(main_pid, server_pid)
    interrupts.check()  # in this process (-j 1): no new job after a signal (a no-op in a worker)
    return run_job(*args, **kw)


_WATCHED: set[int] = set()
PARENT_POLL_S = 0.5  # how often a loky worker checks that the `moorsweep run` process still lives


def _watch_parent(main_pid: int, server_pid: int | None = None) -> None:
    """In a loky worker: end this process when ``main_pid`` (the ``moorsweep run`` that started it)
    is gone (SIGKILL leaves the workers running and writing for minutes: issue 22 item 20).  A
    daemon thread polls; once per process.  The worker's parent is ``main_pid``, or ``server_pid``,
    the worker server of :mod:`moorsweep.app.workers` (a child of ``main_pid``).  The server lives
    as long as any process it forked (each holds its "alive" pipe), so a worker of the server
    watches ``main_pid`` itself (:func:`_main_alive`).  Does nothing in the main process or when
    neither is this worker's parent."""
    parent = os.getppid()
    if main_pid == os.getpid() or main_pid in _WATCHED or parent not in (main_pid, server_pid):
        return
    _WATCHED.add(main_pid)
    import threading
    import time

    def alive() -> bool:
        return os.getppid() == parent and (parent == main_pid or _main_alive(main_pid, parent))

    def watch() -> None:
        while alive():
            time.sleep(PARENT_POLL_S)
        os._exit(1)  # orphaned: the job's lock goes with the process, its atomic files stay whole

    threading.Thread(target=watch, name="moorsweep-parent-watch", daemon=True).start()


def _main_alive(main_pid: int, server_pid: int) -> bool:
    """Whether the run ``main_pid`` still lives, seen from a worker of its server ``server_pid``.
    Linux: the server is still its child (/proc; a dead run's server is reparented at once, even
    while the run is an unreaped zombie).  Elsewhere: a signal 0 to ``main_pid`` still finds it."""
    try:
        return int(Path(f"/proc/{server_pid}/stat").read_text().rsplit(")", 1)[1].split()[1]) == main_pid
    except (OSError, ValueError, IndexError):
        pass
    try:
        os.kill(main_pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - a pid of another user: not ours, but alive
        return True
    return True


def _job_args(j: Job, out_root: Path, meta: dict, force: bool) -> tuple:
    return (j.case.model_dump(mode="json"), j.case_id, str(out_root / JOBS_DIR / j.case_id), meta, not force)


_POOL_STARTED = False  # this process has run jobs on loky workers (which joblib keeps for reuse)


def release_workers() -> None:
    """End the idle loky workers of this process now, without their interpreter's shutdown.

    joblib keeps its workers for the next parallel call (the Python API reuses them); a process
    about to exit (the command line, after its report) otherwise waits for each to shut down its
    interpreter: 0.4 s of the 100-case regime map's 17 s on the 2-core machine (issue 20 item 5).
    Every job has returned by then (its files renamed into place), so killing the workers loses
    nothing.  ``get_reusable_executor(reuse=True)`` returns the executor joblib made, whatever its
    arguments; a no-op when this process never started one.
    """
    if not _POOL_STARTED:
        return
    from joblib.externals.loky import get_reusable_executor

    get_reusable_executor(reuse=True).shutdown(wait=True, kill_workers=True)


def _run_loky(jobs: list[Job], out_root: Path, meta: dict, n_jobs: int, force: bool,
              emit: Callable[[Job, dict], None]) -> None:
    """joblib (loky).  A worker process that dies (OOM, segfault) breaks the pool: the jobs not
    finished get one more round in a fresh pool, then are recorded as failed."""
    global _POOL_STARTED
    from joblib import Parallel, delayed, parallel_config
    from joblib.externals.loky.process_executor import BrokenProcessPool

    by_id = {j.case_id: j for j in jobs}
    if len(jobs) > 1 and n_jobs > 1:
        # the table writer's imports (pandas, pyarrow: 0.4 s) while the workers start, not after them
        import threading
        from importlib import import_module

        threading.Thread(target=import_module, args=("moorsweep.app.tables",), daemon=True).start()
        if not cache_is_warm():
            warm_up()  # compile once here; the workers then load the on-disk cache instead of compiling
    remaining, last = list(jobs), None
    end = object()
    for _round in range(2):
        interrupts.check()
        done: set[str] = set()
        try:
            # the arguments (a pydantic dump per job) here, not lazily inside joblib's dispatch
            tasks = [delayed(_run_job)(*_job_args(j, out_root, meta, force), main_pid=os.getpid(),
                                       server_pid=workers.server_pid()) for j in remaining]
            # through the worker server when the command line started one (moorsweep.app.workers)
            with parallel_config(backend="loky", inner_max_num_threads=1), workers.server_start_method():
                n = 1 if len(remaining) == 1 else n_jobs
                if n > 1:
                    _POOL_STARTED = True
                else:
                    workers.stop_server()  # one job, run here: no worker to fork
                # n > 1: this process only waits on the workers while in next(); a signal raises there at
                # once and joblib ends the workers (its abort).  n == 1: the jobs run here, in next(), and
                # the signal is taken at their safe points (interrupts.check)
                waiting = interrupts.immediate if n > 1 else nullcontext
                rows = Parallel(n_jobs=n, return_as="generator_unordered")(tasks)
                with closing(rows):  # whatever else ends this loop: the generator's close aborts the workers
                    while True:
                        if interrupts.pending() is not None:  # received meanwhile: thrown into joblib's
                            # generator, whose interrupt path aborts the workers (its close would warn of
                            # "tasks cancelled" first)
                            rows.throw(interrupts.as_interrupt(KeyboardInterrupt()))
                        with waiting():
                            row = next(rows, end)
                        if row is end:
                            break
                        done.add(row["case_id"])
                        emit(by_id[row["case_id"]], row)
            return
        except BrokenProcessPool as exc:
            remaining = [j for j in remaining if j.case_id not in done]
            last = exc
            force = False  # a job that completed before the pool broke is not computed again
    for j in remaining:
        emit(j, record_failure(out_root / JOBS_DIR / j.case_id, j.case_id,
                               WORKER_LOST.format(f"{type(last).__name__}, in this job or one running beside it"),
                               meta, str(last)))


def _run_dask(client, jobs: list[Job], out_root: Path, meta: dict, force: bool,
              emit: Callable[[Job, dict], None]) -> None:
    """dask.distributed futures.  When a worker dies, the scheduler reschedules its jobs on other
    workers (up to ``distributed.scheduler.allowed-failures`` times, default 3); a job that
    still cannot finish is recorded as failed and the others go on."""
    import asyncio

    from dask.distributed import as_completed

    _check_shared(client, out_root / JOBS_DIR)
    futures = {}
    for j in jobs:
        f = client.submit(_run_job, *_job_args(j, out_root, meta, force), pure=False,
                          key=f"moorsweep-run_job-{j.case_id}-{uuid.uuid4().hex[:8]}")
        futures[f] = j
    end = object()
    try:
        pending = as_completed(list(futures))
        while True:
            with interrupts.immediate():  # waiting on the workers: a signal raises here at once
                f = next(pending, end)
            if f is end:
                break
            j = futures.pop(f)
            try:
                with interrupts.immediate():
                    row = f.result()
            except (Exception, asyncio.CancelledError) as exc:
                name = type(exc).__name__
                if name == "KilledWorker":
                    why = WORKER_LOST.format(f"KilledWorker: every dask worker that ran it died, allowed-failures = "
                                             f"{getattr(exc, 'allowed_failures', '?')}")
                elif isinstance(exc, asyncio.CancelledError) or "Cancelled" in name:
                    why = WORKER_LOST.format(f"{name}: the scheduler cancelled it")
                else:  # run_job itself raised (not the case: e.g. the results directory is not writable)
                    why = f"job crashed on its worker: {name}: {exc}"
                row = record_failure(out_root / JOBS_DIR / j.case_id, j.case_id, why, meta, repr(exc))
            emit(j, row)
            interrupts.check()
    finally:
        if futures:  # interrupted: do not leave the cluster busy with this sweep
            client.cancel(list(futures))
