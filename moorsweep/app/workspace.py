"""The job workspace: directory layout, atomic products, locks, job status and provenance.

Layout under the output root ``DIR`` (default ``results/``)::

    DIR/.jobs/<case_id>/        one directory per unique job, shared by every sweep
        case.json               the fully resolved case (its sha256 is the id)
        row.json                the job's summary row
        timeseries.parquet      one row per output time
        cables.parquet          decimated cable node snapshots
        flow.npz                hydro.model cfd only: flow snapshots (moorsweep.cfd.snapshots), in the manifest
        flow_checkpoint.npz     hydro.model cfd only, while it runs (or after it failed): the last flow checkpoint
        flow_checkpoint.prev.npz  the one before it (moorsweep.app.checkpoints: damaged ones are set aside)
        progress.json           hydro.model cfd only, while it runs: {"t", "duration", "wall_s"}
        log.txt                 traceback of a failed job
        status.json             written last: {"status": "ok" | "failed", "solver_hash", "moorsweep_version",
                                "products": {name: {"size", "sha256"}}, ...}
    DIR/<sweep name>/
        summary.parquet, timeseries.parquet, cables.parquet, sweep.yaml, metadata.json

A job is complete when its status says ``ok``, it was made by this code (the status's
``solver_hash``, the hash of every ``moorsweep/core/*.py`` (and of ``moorsweep/cfd/*.py`` for a
``hydro.model: cfd`` job, status ``solver_scope: core+cfd``), ``app_hash``, the hash of the app
modules that decide a job's numbers (:mod:`moorsweep.app.identity`), and ``moorsweep_version``
match) and
every product matches the size and sha256 of the status's manifest.  Reruns skip complete jobs
and rerun failed, missing, corrupt ones and those made by other code (``reuse_stale`` keeps the
latter; ``force`` reruns all).  :func:`job_state` says which.  Every file is written to a temporary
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
import hashlib
import json
import os
import platform
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no locks
    fcntl = None

import numpy as np

from moorsweep import __version__, source_hash
from moorsweep.errors import SweepLocked

JOBS_DIR = ".jobs"
LOCK_NAME = ".lock"
PRODUCTS = ("row.json", "timeseries.parquet", "cables.parquet")  # of an ok job, all in the manifest
TABLES = ("summary.parquet", "timeseries.parquet", "cables.parquet")  # a sweep's tables, in its metadata.json
FLOW_PRODUCT = "flow.npz"  # flow snapshots of a hydro.model cfd job (moorsweep.cfd.snapshots), in its manifest
CFD_SCOPE = "core+cfd"  # status "solver_scope" of a CFD job: its solver_hash covers moorsweep/cfd/*.py too
# job states (job_state); the reasons a job is run again that the summary line names
COMPLETE, STALE, CORRUPT, FAILED, MISSING = "complete", "stale", "corrupt", "failed", "missing"
REASONS = {STALE: "made by other code", CORRUPT: "corrupt"}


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
    from importlib.metadata import PackageNotFoundError, version

    def ver(name: str) -> str | None:  # from the installed metadata: no import of the package (issue 13)
        try:
            return version(name)
        except PackageNotFoundError:
            return None

    return {"moorsweep_version": __version__, "git_revision": git_revision(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": ver("scipy"), "numba": ver("numba"),
            "pandas": ver("pandas"), "pyarrow": ver("pyarrow")}


def _umask() -> int:
    """The process's umask (read by setting it and setting it back)."""
    m = os.umask(0o022)
    os.umask(m)
    return m


def _atomic(path: Path, write: Callable[[Path], None]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600: honour the umask as open() does (issue 20)
    except OSError:  # a filesystem without modes
        pass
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


def write_parquet(path: Path, data, meta: dict) -> None:
    """Write a parquet table atomically with ``meta`` in the schema metadata (key 'moorsweep').

    ``data``: a pandas DataFrame, or a mapping of column name -> 1-D array or scalar string (a
    string is repeated down the column, e.g. the job's ``case_id``).  A mapping is written without
    pandas, so a worker process that only writes job products never imports it (0.25 s of each
    loky worker's start, issue 20 item 5); its string columns are ``large_string``, as pandas'
    string columns are.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    from moorsweep.core.outputs import column_units

    units = column_units()
    if isinstance(data, Mapping):
        n = max((len(v) for v in data.values() if not isinstance(v, str)), default=0)
        cols = {k: pa.array([v] * n, type=pa.large_string()) if isinstance(v, str) else pa.array(np.asarray(v))
                for k, v in data.items()}
        table = pa.table(cols)
    else:
        table = pa.Table.from_pandas(data, preserve_index=False)
    # the SI unit of each recorded quantity in its field's metadata (moorsweep.core.outputs)
    table = table.cast(pa.schema([f.with_metadata({b"unit": units[f.name].encode()}) if units.get(f.name) else f
                                  for f in table.schema], metadata=table.schema.metadata))
    md = dict(table.schema.metadata or {})
    md[b"moorsweep"] = json.dumps(_jsonable(meta)).encode()
    table = table.replace_schema_metadata(md)
    _atomic(path, lambda p: pq.write_table(table, p, use_dictionary=dictionary_columns(table.schema)))


def dictionary_columns(schema) -> list[str]:
    """The columns worth parquet's dictionary encoding: all but the floating-point ones.

    pyarrow's default tries it on every column; on the measured time series of a sweep (a few
    thousand samples per case, nearly every float distinct) it falls back to plain encoding after
    the attempt, and the attempt is most of the write: 0.24 s against 0.05 s for the 100-case
    regime map's 280 100-row ``timeseries.parquet``, which also came out 10 % smaller (issue 20
    item 5).  Strings (``case_id``), integers and flags keep it."""
    import pyarrow as pa

    return [f.name for f in schema if not pa.types.is_floating(f.type)]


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


# ---- locks -----------------------------------------------------------------------------------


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
def _lock_file(path: Path, blocking: bool) -> Iterator[tuple[bool, int]]:
    """Hold ``path`` locked (flock); yields (taken, fd).  The holder removes the file on release,
    so no ``.lock`` stays behind: a process that opened it meanwhile finds its file unlinked
    (another inode than the path's) after taking the lock, and starts over."""
    path = Path(path)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        if not _acquire(fd, blocking):
            os.close(fd)
            yield False, -1
            return
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        yield True, fd
    finally:
        try:
            path.unlink()
        except OSError:
            pass
        os.close(fd)  # releases the lock


@contextmanager
def job_lock(job_dir: Path, blocking: bool = True) -> Iterator[bool]:
    """Hold ``job_dir/.lock``; yields False (lock not taken) only when non-blocking and busy."""
    with _lock_file(Path(job_dir) / LOCK_NAME, blocking) as (taken, _fd):
        yield taken


@contextmanager
def sweep_lock(out_root: Path, name: str) -> Iterator[None]:
    """Hold ``DIR/<name>/.lock`` for the whole run; :class:`SweepLocked` when another run has it."""
    sweep_dir = Path(out_root) / name
    sweep_dir.mkdir(parents=True, exist_ok=True)
    path = sweep_dir / LOCK_NAME
    with _lock_file(path, blocking=False) as (taken, fd):
        if not taken:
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


# ---- sweep tables: are they up to date? ----------------------------------------------------


def sweep_fingerprint(out_root: Path, resolved: dict, case_ids: list[str]) -> str:
    """What a sweep's tables are made from: the resolved sweep, every job's status file (rewritten
    whenever the job is computed again), the moorsweep version and the table writer's source."""
    h = hashlib.sha256()
    h.update(json.dumps(_jsonable(resolved), sort_keys=True, default=str).encode())
    for cid in case_ids:
        try:
            data = (Path(out_root) / JOBS_DIR / cid / "status.json").read_bytes()
        except OSError:
            data = b""
        h.update(cid.encode() + b"\0" + hashlib.sha256(data).digest())
    h.update(__version__.encode() + (Path(__file__).parent / "tables.py").read_bytes())
    return h.hexdigest()


def tables_fresh(sweep_dir: Path, fingerprint: str) -> bool:
    """True when ``metadata.json`` (written last) records ``fingerprint`` and every table it lists
    matches its size and sha256."""
    try:
        meta = json.loads((Path(sweep_dir) / "metadata.json").read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(meta, dict):  # valid JSON but not an object ([1, 2], null): not ours (issue 22 item 11)
        return False
    tables = meta.get("tables")
    if meta.get("inputs_fingerprint") != fingerprint or not isinstance(tables, dict) or "summary.parquet" not in tables:
        return False
    if not set(tables) <= set(TABLES):  # only the sweep's own files: never a path from the file (/dev/zero)
        return False
    try:
        return all(_digest(Path(sweep_dir) / name) == rec for name, rec in tables.items())
    except OSError:
        return False


# ---- job status ----------------------------------------------------------------------------


def code_identity(cfd: bool = False) -> dict:
    """What identifies the code that computes a job: the solver's source hash, the version and the
    hash of the app modules that decide its numbers (:mod:`moorsweep.app.identity`, issue 22 item 13).
    ``cfd``: a ``hydro.model: cfd`` job, whose hash covers the flow solver (moorsweep/cfd) too."""
    from moorsweep.app.identity import app_hash

    return {"solver_hash": source_hash(cfd=cfd), "moorsweep_version": __version__, "app_hash": app_hash()}


def _digest(path: Path) -> dict:
    h = hashlib.sha256()
    size = 0
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
            size += len(block)
    return {"size": size, "sha256": h.hexdigest()}


def _write_status(job_dir: Path, row: dict, meta: dict, scope: str = "core") -> None:
    """``scope``: the hydro model's ``solver_scope`` (moorsweep.app.registry): ``core+cfd`` for a
    job whose code identity covers the flow solver too."""
    write_json(job_dir / "row.json", row)
    products = {f: _digest(job_dir / f) for f in PRODUCTS + (FLOW_PRODUCT,) if (job_dir / f).is_file()}
    cfd = scope == CFD_SCOPE
    scope = {"solver_scope": CFD_SCOPE} if cfd else {}
    write_json(job_dir / "status.json", {"status": row["status"], "error": row["error"], "wall_s": row["wall_s"],
                                         "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
                                         "host": socket.gethostname(), "pid": os.getpid(), **meta,
                                         **code_identity(cfd), **scope, "products": products})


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


def job_state(job_dir: Path, verify: bool = True) -> str:
    """The state of a job directory: ``complete`` (ok, made by this code, every product matching
    its manifest), ``stale`` (ok and intact, but made by other code: another solver source hash
    or version, or a status from before the hash was recorded), ``corrupt`` (ok, but a product is
    missing or differs from the manifest), ``failed`` or ``missing`` (never finished).
    ``verify=False`` skips the checksums (sizes are still compared)."""
    job_dir = Path(job_dir)
    try:
        status = json.loads((job_dir / "status.json").read_text())
    except (OSError, ValueError):
        return MISSING
    if not isinstance(status, dict) or status.get("status") != "ok":
        return FAILED if isinstance(status, dict) and status.get("status") == "failed" else MISSING
    manifest = status.get("products")
    if isinstance(manifest, dict) and not set(manifest) <= set(PRODUCTS + (FLOW_PRODUCT,)):
        return CORRUPT  # a name that is not a product ('/dev/zero', '../x'): never read it (issue 22 item 12)
    if isinstance(manifest, dict) and set(PRODUCTS) <= set(manifest):
        for name, rec in manifest.items():
            f = job_dir / name
            try:
                if f.stat().st_size != rec.get("size") or (verify and _digest(f) != rec):
                    return CORRUPT
            except (OSError, AttributeError):
                return CORRUPT
    else:  # a status from before manifests: at least every product must exist and the row read
        if not all((job_dir / f).is_file() for f in PRODUCTS) or _read_row(job_dir, "")["status"] != "ok":
            return CORRUPT
        return STALE
    ident = code_identity(status.get("solver_scope") == CFD_SCOPE)
    if {k: status.get(k) for k in ident} != ident:
        return STALE
    return COMPLETE


def job_complete(job_dir: Path, reuse_stale: bool = False) -> bool:
    """True when the job can be reused: :func:`job_state` ``complete`` (or ``stale`` with
    ``reuse_stale``)."""
    return job_state(job_dir) in ((COMPLETE, STALE) if reuse_stale else (COMPLETE,))


def _read_row(job_dir: Path, case_id: str) -> dict:
    missing = {"case_id": case_id, "status": "missing", "error": "not run (interrupted?): rerun to compute it"}
    try:
        row = json.loads((job_dir / "row.json").read_text())
        status = json.loads((job_dir / "status.json").read_text())
    except (OSError, ValueError):
        return missing
    if not (isinstance(row, dict) and isinstance(status, dict)):
        return missing
    return row if row.get("status") == status.get("status") else missing
