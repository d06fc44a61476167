"""Run planned jobs (in parallel with joblib), cache them by content, assemble tidy tables.

Layout under the output root ``DIR`` (default ``results/``)::

    DIR/.jobs/<case_id>/        one directory per unique job, shared by every sweep
        case.json               the fully resolved case (its sha256 is the id)
        row.json                the job's summary row
        timeseries.parquet      one row per output time
        cables.parquet          decimated cable node snapshots
        log.txt                 traceback of a failed job
        status.json             written last: {"status": "ok" | "failed", ...}
    DIR/<sweep name>/
        summary.parquet, timeseries.parquet, cables.parquet, sweep.yaml, metadata.json

A job is complete when its status says ``ok`` and its products exist; reruns skip complete jobs
and rerun failed or missing ones (``force`` reruns all).  Every file is written to a temporary
name and renamed into place, so an interrupted run leaves no half-written file; a rerun starts
by removing the job's ``status.json``, so a job is never "ok" with products of two runs.

Backends (docs/cluster.md): ``loky`` (joblib, local processes) or ``dask`` (dask.distributed
futures on a scheduler, or on a LocalCluster).  Either way the worker writes the job's products
into ``DIR/.jobs/<id>/``, so for a real cluster DIR must be on a filesystem every worker sees.

Locks (``fcntl.flock``, released by the kernel when the holder dies, so never stale):
``DIR/<sweep name>/.lock`` is held by the run that writes the sweep (a second run of the same
sweep into the same DIR stops with :class:`SweepLocked`), ``DIR/.jobs/<id>/.lock`` by the process
computing the job (two sweeps that share a job compute it once; the second waits and reuses it).
"""

from __future__ import annotations

import errno
import json
import os
import platform
import socket
import subprocess
import sys
import tempfile
import time
import traceback
import uuid
from collections.abc import Callable, Iterable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no locks
    fcntl = None

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import yaml

from moorsweep import __version__
from moorsweep.config import Case
from moorsweep.errors import MoorsweepError
from moorsweep.metrics import METRIC_KEYS, response_metrics
from moorsweep.sweep import Job, Plan

JOBS_DIR = ".jobs"
LOCK_NAME = ".lock"
BACKENDS = ("loky", "dask")
DASK_INSTALL = 'pip install "moorsweep[dask]"'
WORKER_LOST = "worker lost: the process running this job died ({}); rerun to retry"
# parameter columns every summary row carries (the public key paths), besides the swept ones
PARAM_COLUMNS = ("current.velocity", "cable.length", "cable.segments", "cable.axial_stiffness",
                 "hydro.model", "solver.duration")
TIMESERIES_COLUMNS = {
    "t": "t_s", "x": "x_m", "y": "y_m", "vx": "vx_m_s", "vy": "vy_m_s",
    "fcable_x": "fcable_x_n", "fcable_y": "fcable_y_n", "fhyd_x": "fhyd_x_n", "fhyd_y": "fhyd_y_n",
    "q": "q", "p": "p", "tension_max": "tension_max_n", "fairlead_slack": "fairlead_slack",
}


# ---- provenance and atomic files -----------------------------------------------------------


def git_revision() -> str | None:
    """The git revision of the moorsweep source tree, if it is a checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent, capture_output=True,
                             text=True, timeout=5)
        return out.stdout.strip() or None if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None


def provenance() -> dict:
    """moorsweep version, git revision and the versions of the numerical packages."""
    import numba
    import scipy

    return {"moorsweep_version": __version__, "git_revision": git_revision(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "numba": numba.__version__,
            "pandas": pd.__version__, "pyarrow": pa.__version__}


def _atomic(path: Path, write: Callable[[Path], None]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path: Path, text: str) -> None:
    """Write a text file atomically."""
    _atomic(path, lambda p: p.write_text(text))


def write_json(path: Path, obj) -> None:
    """Write JSON atomically (NaN as null), keys in insertion order."""
    write_text(path, json.dumps(_jsonable(obj), indent=1))


def write_parquet(path: Path, df: pd.DataFrame, meta: dict) -> None:
    """Write a parquet table atomically with ``meta`` in the schema metadata (key 'moorsweep')."""
    table = pa.Table.from_pandas(df, preserve_index=False)
    md = dict(table.schema.metadata or {})
    md[b"moorsweep"] = json.dumps(_jsonable(meta)).encode()
    table = table.replace_schema_metadata(md)
    _atomic(path, lambda p: pq.write_table(table, p))


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return None if not np.isfinite(obj) else float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    return obj


# ---- errors and locks -----------------------------------------------------------------------


class BackendError(MoorsweepError):
    """The parallel backend cannot be used (package missing, scheduler unreachable): exit 2."""


class SweepLocked(MoorsweepError):
    """Another ``moorsweep run`` holds the lock of this sweep's directory."""


def _remove_stale_tmp(directory: Path) -> None:
    """Remove temporary files left by a killed writer (call only while holding the dir's lock)."""
    for f in directory.glob(".*.tmp"):
        f.unlink(missing_ok=True)


def _acquire(fd: int, blocking: bool) -> bool:
    """``flock`` an open file exclusively.  False when another process holds it (non-blocking);
    where the filesystem has no locks (ENOLCK, EOPNOTSUPP) it goes on unlocked."""
    if fcntl is None:
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
    except BlockingIOError:
        return False
    except OSError as exc:
        if exc.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
            raise
    return True


@contextmanager
def job_lock(job_dir: Path, blocking: bool = True) -> Iterator[bool]:
    """Hold ``job_dir/.lock``; yields False (lock not taken) only when non-blocking and busy."""
    fd = os.open(Path(job_dir) / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        yield _acquire(fd, blocking)
    finally:
        os.close(fd)  # releases the lock


@contextmanager
def sweep_lock(out_root: Path, name: str) -> Iterator[None]:
    """Hold ``DIR/<name>/.lock`` for the whole run; :class:`SweepLocked` when another run has it."""
    sweep_dir = Path(out_root) / name
    sweep_dir.mkdir(parents=True, exist_ok=True)
    path = sweep_dir / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        if not _acquire(fd, blocking=False):
            try:
                h = json.loads(path.read_text() or "{}")
                who = f"pid {h.get('pid')} on {h.get('host')}, since {h.get('since')}"
            except (OSError, ValueError):
                who = "holder unknown"
            raise SweepLocked(f"{sweep_dir}: another `moorsweep run` is writing this sweep ({who}); wait for "
                              f"it to finish, or write to another --out directory")
        holder = {"pid": os.getpid(), "host": socket.gethostname(), "since": time.strftime("%Y-%m-%dT%H:%M:%S"),
                  "argv": sys.argv}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(holder).encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock


# ---- backends ---------------------------------------------------------------------------------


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


# ---- one job --------------------------------------------------------------------------------


def case_value(case_dump: dict, key: str):
    """Value of a dotted key path in a dumped case (None when absent)."""
    node = case_dump
    for part in key.split("."):
        if isinstance(node, list):
            node = node[int(part)]
        elif isinstance(node, dict) and part in node:
            node = node[part]
        else:
            return None
    return node


def run_job(case_data: dict, case_id: str, job_dir: str, meta: dict, skip_if_complete: bool = False) -> dict:
    """Simulate one case and write its products into ``job_dir``; returns its summary row.

    Never raises for a failing case (it becomes a ``failed`` row).  Runs under the job's lock:
    when another process is computing the same job it waits, and with ``skip_if_complete``
    returns that process's row instead of computing the job again.
    """
    job_dir = Path(job_dir)
    job_dir.mkdir(parents=True, exist_ok=True)
    with job_lock(job_dir):
        if skip_if_complete and job_complete(job_dir):
            row = _read_row(job_dir, case_id)
            if row.get("status") == "ok":
                return row
        _remove_stale_tmp(job_dir)
        (job_dir / "status.json").unlink(missing_ok=True)  # incomplete until the new status is written
        (job_dir / "log.txt").unlink(missing_ok=True)  # the log of an earlier failure
        return _compute_job(case_data, case_id, job_dir, meta)


def _compute_job(case_data: dict, case_id: str, job_dir: Path, meta: dict) -> dict:
    from moorsweep.simulate import simulate

    t0 = time.perf_counter()
    row: dict = {"case_id": case_id, "status": "failed", "error": ""}
    try:
        case = Case.model_validate(case_data)
        p, s = case.to_params(), case.to_settings()
        res = simulate(p, s)
        ser = res.series
        st = res.statics
        m = response_metrics(ser["t"], ser["x"], ser["y"], ser["fcable_x"], ser["fcable_y"],
                             ser["tension_max"], ser["fairlead_slack"], window=case.analysis.window,
                             y_release=p.release[1])
        fny = 1.0 / st.period_ny if np.isfinite(st.period_ny) else np.nan
        row.update(m)
        row.update({
            "x_eq_m": st.x_eq, "y_eq_m": st.y_eq,
            "period_nx_s": st.period_nx, "period_ny_s": st.period_ny,
            "stiffness_xx_n_m": st.stiffness[0, 0], "stiffness_yy_n_m": st.stiffness[1, 1],
            "fairlead_tension_eq_n": float(np.max(st.fairlead_tension_eq)) if p.n_lines else np.nan,
            "mass_ratio": p.mass_ratio,
            "reduced_velocity": p.current / (fny * p.body_diameter) if fny > 0 else np.nan,
            "strouhal_period_s": 2 * np.pi / p.shedding_omega() if p.shedding_omega() > 0 else np.nan,
            "dt_s": res.dt, "n_substeps": res.n_substeps,
        })
        ts = pd.DataFrame({TIMESERIES_COLUMNS[k]: v for k, v in ser.items()})
        for li in range(p.n_lines):
            ts[f"tension_fairlead_{li + 1}_n"] = res.fairlead_tension[:, li]
        ts.insert(0, "case_id", case_id)
        nsn, nl, nn = res.snapshot_tension.shape
        cab = pd.DataFrame({
            "case_id": case_id,
            "t_s": np.repeat(res.snapshot_t, nl * nn),
            "line": np.tile(np.repeat(np.arange(1, nl + 1), nn), nsn),
            "node": np.tile(np.arange(nn), nsn * nl),
            "x_m": res.snapshot_r[..., 0].ravel(),
            "y_m": res.snapshot_r[..., 1].ravel(),
            "tension_n": res.snapshot_tension.ravel(),
        })
        jm = dict(meta, case_id=case_id)
        write_parquet(job_dir / "timeseries.parquet", ts, jm)
        write_parquet(job_dir / "cables.parquet", cab, jm)
        row["status"] = "ok"
    except Exception as exc:  # a failed case is a recorded failure, not a crash
        row["error"] = f"{type(exc).__name__}: {exc}"
        write_text(job_dir / "log.txt", traceback.format_exc())
        for f in ("timeseries.parquet", "cables.parquet"):  # no stale products beside a failure
            (job_dir / f).unlink(missing_ok=True)
    row["wall_s"] = time.perf_counter() - t0
    _write_status(job_dir, row, meta)
    return row


def _write_status(job_dir: Path, row: dict, meta: dict) -> None:
    write_json(job_dir / "row.json", row)
    write_json(job_dir / "status.json", {"status": row["status"], "error": row["error"], "wall_s": row["wall_s"],
                                         "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
                                         "host": socket.gethostname(), "pid": os.getpid(), **meta})


def record_failure(job_dir: Path, case_id: str, error: str, meta: dict, detail: str = "") -> dict:
    """Record a job that could not run to its end (its worker died) as a failed row.

    Written only if no other process holds the job's lock (else that process is computing it and
    will write its own status); returns the row either way.
    """
    row = {"case_id": case_id, "status": "failed", "error": error, "wall_s": np.nan}
    job_dir = Path(job_dir)
    job_dir.mkdir(parents=True, exist_ok=True)
    with job_lock(job_dir, blocking=False) as locked:
        if locked and not job_complete(job_dir):
            write_text(job_dir / "log.txt", f"{error}\n{detail}\n")
            _write_status(job_dir, row, meta)
    return row


def job_complete(job_dir: Path) -> bool:
    """True when the job finished ``ok`` and all its products exist."""
    try:
        status = json.loads((job_dir / "status.json").read_text())
    except (OSError, ValueError):
        return False
    return status.get("status") == "ok" and all(
        (job_dir / f).is_file() for f in ("row.json", "timeseries.parquet", "cables.parquet"))


# ---- a plan -----------------------------------------------------------------------------------


def run_plan(plan: Plan, out_root: Path, n_jobs: int = -1, force: bool = False,
             on_result: Callable[[Job, dict], None] | None = None, backend: str = "loky",
             scheduler: str | None = None, client=None,
             on_start: Callable[[int, int], None] | None = None) -> pd.DataFrame:
    """Run every job not yet complete, then write the sweep's tables; returns the summary.

    ``backend``: ``loky`` (joblib processes, ``n_jobs`` of them) or ``dask`` (futures on
    ``client``, else on a scheduler at ``scheduler``, else on a LocalCluster of ``n_jobs``
    workers).  The run holds the sweep's lock (:class:`SweepLocked` if another run has it).
    ``on_start(n_todo, n_unique)`` is called under the lock with the number of plan jobs to run
    and of distinct jobs among them; ``on_result(job, row)`` after each distinct job.
    """
    check_backend(backend, scheduler)
    out_root = Path(out_root).absolute()  # workers may run elsewhere: hand them absolute paths
    n_jobs = n_jobs if n_jobs > 0 else (os.cpu_count() or 1)
    meta = provenance()
    with ExitStack() as stack:
        if backend == "dask" and client is None:
            client = stack.enter_context(dask_client(scheduler, n_jobs))
        stack.enter_context(sweep_lock(out_root, plan.name))
        todo = [j for j in plan.jobs if force or not job_complete(out_root / JOBS_DIR / j.case_id)]
        seen: set[str] = set()
        unique = [j for j in todo if not (j.case_id in seen or seen.add(j.case_id))]
        if on_start is not None:
            on_start(len(todo), len(unique))

        def emit(job: Job, row: dict) -> None:
            if on_result is not None:
                on_result(job, row)

        try:
            if unique and backend == "dask":
                _run_dask(client, unique, out_root, meta, force, emit)
            elif unique:
                _run_loky(unique, out_root, meta, n_jobs, force, emit)
        finally:
            summary = assemble(plan, out_root, meta)
    return summary


def warm_up() -> None:
    """Compile (or load) the implicit path's numba kernels here with a tiny run (~0.1 s when cached).

    Without it every loky worker of a first run compiles the same kernels at the same time.
    """
    from dataclasses import replace

    from moorsweep.simulate import simulate

    case = Case()
    simulate(case.to_params(), replace(case.to_settings(), duration=0.5, output_dt=0.05, snapshot_dt=0.5))


def _job_args(j: Job, out_root: Path, meta: dict, force: bool) -> tuple:
    return (j.case.model_dump(mode="json"), j.case_id, str(out_root / JOBS_DIR / j.case_id), meta, not force)


def _run_loky(jobs: list[Job], out_root: Path, meta: dict, n_jobs: int, force: bool,
              emit: Callable[[Job, dict], None]) -> None:
    """joblib (loky).  A worker process that dies (OOM, segfault) breaks the pool: the jobs not
    finished get one more round in a fresh pool, then are recorded as failed."""
    from joblib import Parallel, delayed, parallel_config
    from joblib.externals.loky.process_executor import BrokenProcessPool

    by_id = {j.case_id: j for j in jobs}
    if len(jobs) > 1 and n_jobs > 1:
        warm_up()  # compile once here; the workers then load the on-disk cache instead of compiling
    remaining, last = list(jobs), None
    for _round in range(2):
        done: set[str] = set()
        try:
            tasks = (delayed(run_job)(*_job_args(j, out_root, meta, force)) for j in remaining)
            with parallel_config(backend="loky", inner_max_num_threads=1):
                n = 1 if len(remaining) == 1 else n_jobs
                for row in Parallel(n_jobs=n, return_as="generator_unordered")(tasks):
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
        f = client.submit(run_job, *_job_args(j, out_root, meta, force), pure=False,
                          key=f"moorsweep-run_job-{j.case_id}-{uuid.uuid4().hex[:8]}")
        futures[f] = j
    try:
        for f in as_completed(list(futures)):
            j = futures.pop(f)
            try:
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
    finally:
        if futures:  # interrupted: do not leave the cluster busy with this sweep
            client.cancel(list(futures))


def _read_row(job_dir: Path, case_id: str) -> dict:
    missing = {"case_id": case_id, "status": "missing", "error": "not run (interrupted?)"}
    try:
        row = json.loads((job_dir / "row.json").read_text())
        status = json.loads((job_dir / "status.json").read_text())
    except (OSError, ValueError):
        return missing
    return row if row.get("status") == status.get("status") else missing


def assemble(plan: Plan, out_root: Path, meta: dict | None = None) -> pd.DataFrame:
    """Write DIR/<name>/{summary,timeseries,cables}.parquet, sweep.yaml, metadata.json.

    The per-job tables are streamed into the sweep's tables (one job in memory at a time), so a
    sweep of 10^4 cases does not need its whole time series in memory.
    """
    meta = provenance() if meta is None else meta
    sweep_dir = Path(out_root) / plan.name
    sweep_dir.mkdir(parents=True, exist_ok=True)
    _remove_stale_tmp(sweep_dir)
    rows, ts, cab = [], [], []
    for j in plan.jobs:
        jd = Path(out_root) / JOBS_DIR / j.case_id
        row = _read_row(jd, j.case_id)
        dump = j.case.model_dump(mode="json")
        params = {k: case_value(dump, k) for k in list(plan.swept) + [c for c in PARAM_COLUMNS if c not in plan.swept]}
        rows.append({"case_id": j.case_id, **params, "status": row.get("status"), "error": row.get("error", ""),
                     "wall_s": row.get("wall_s", np.nan),
                     **{k: v for k, v in row.items() if k not in ("case_id", "status", "error", "wall_s")}})
        if row.get("status") == "ok":
            for name, acc in (("timeseries.parquet", ts), ("cables.parquet", cab)):
                f = jd / name
                if f.is_file():
                    acc.append(f)
    summary = pd.DataFrame(rows)
    for k in METRIC_KEYS:
        if k not in summary:
            summary[k] = np.nan
    # JSON has no NaN: undefined metrics come back as None; numeric columns stay float
    text = {"case_id", "status", "error", "trajectory", "hydro.model"}
    for col in summary.columns:
        if col not in text and summary[col].dtype == object:
            conv = pd.to_numeric(summary[col], errors="coerce")
            if conv.notna().sum() == summary[col].notna().sum():
                summary[col] = conv.astype(float)
    smeta = dict(meta, name=plan.name, swept=plan.swept)
    write_parquet(sweep_dir / "summary.parquet", summary, smeta)
    for name, files in (("timeseries.parquet", ts), ("cables.parquet", cab)):
        if files:
            concat_parquet(files, sweep_dir / name, smeta)
        else:
            (sweep_dir / name).unlink(missing_ok=True)  # no stale table of an earlier run
    write_text(sweep_dir / "sweep.yaml", yaml.safe_dump(_jsonable(plan.resolved), sort_keys=False))
    window = plan.jobs[0].case.analysis.window if plan.jobs else None
    write_json(sweep_dir / "metadata.json", {**smeta, "source": plan.source, "n_cases": len(plan.jobs),
                                              "analysis_window": list(window) if window else None})
    return summary


def concat_parquet(files: list[Path], path: Path, meta: dict, batch_rows: int = 1_000_000) -> None:
    """Concatenate parquet tables into ``path`` atomically, streaming, on the union of their
    columns (in order of first appearance; a column a table lacks is null there)."""
    schemas = [pq.read_schema(f) for f in files]
    fields: dict[str, pa.Field] = {}
    for s in schemas:
        for fld in s:
            fields.setdefault(fld.name, fld)
    md = {b"moorsweep": json.dumps(_jsonable(meta)).encode()}
    schema = pa.schema(list(fields.values()), metadata=md)

    def write(tmp: Path) -> None:
        with pq.ParquetWriter(tmp, schema) as w:
            batch, n = [], 0
            for f in files:
                t = pq.read_table(f)
                cols = [t.column(name).cast(fld.type) if name in t.column_names else pa.nulls(len(t), fld.type)
                        for name, fld in fields.items()]
                batch.append(pa.Table.from_arrays(cols, schema=schema))
                n += len(t)
                if n >= batch_rows:
                    w.write_table(pa.concat_tables(batch))
                    batch, n = [], 0
            if batch:
                w.write_table(pa.concat_tables(batch))

    _atomic(path, write)


def iter_failures(summary: pd.DataFrame) -> Iterable[tuple[str, list[str]]]:
    """Failed cases grouped by error message: (message, [case ids])."""
    failed = summary[summary["status"] != "ok"]
    for msg, grp in failed.groupby("error", sort=True):
        yield str(msg), list(grp["case_id"])
