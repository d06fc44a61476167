"""The worker server of a parallel command-line run (issue 20 item 5, moorsweep.app.workers).

A multiprocessing forkserver, started before the plan is read, imports what a job needs and loads
the compiled kernels once; loky then forks its workers from it.  These tests check its life cycle
(started only with a warm cache, a child of the run, stopped at once), that the workers it forks
run this installation's code whatever lies in the working directory, and that a run through it
gives the numbers of a run in one process.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from moorsweep.app import workers

ROOT = Path(__file__).resolve().parent.parent
needs_forkserver = pytest.mark.skipif(sys.platform == "win32", reason="no forkserver start method")


def _server_pid():
    import multiprocessing.forkserver as fs

    return fs._forkserver._forkserver_pid


@needs_forkserver
def test_the_server_is_a_child_of_the_run_and_stops_at_once():
    if _server_pid() is not None:
        pytest.skip("this process already has a forkserver")
    if not workers.cache_is_warm():
        from moorsweep.app.launch import warm_up

        warm_up()
    assert workers.start_server()
    try:
        pid = _server_pid()
        assert pid is not None
        ppid = int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1]) \
            if Path("/proc").is_dir() else os.getpid()
        assert ppid == os.getpid()
        assert "PYTHONSAFEPATH" not in os.environ or sys.flags.safe_path  # the server's own environment only
    finally:
        workers.stop_server()  # at once, even while it is still preloading
    assert _server_pid() is None
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    workers.stop_server()  # twice: a no-op


@needs_forkserver
def test_no_server_with_a_cold_cache(monkeypatch):
    """Compiling belongs to the parent's warm-up, never to a process that may be stopped."""
    monkeypatch.setattr(workers, "cache_is_warm", lambda: False)
    assert not workers.start_server()
    with workers.server_start_method():  # without a server: loky's own start method
        from joblib.externals.loky.backend.context import get_start_method

        assert get_start_method() != "forkserver"


@needs_forkserver
def test_a_run_through_the_server_runs_this_code_and_gives_the_numbers_of_one_process(tmp_path):
    """From a folder holding another package named moorsweep (a checkout of another version, say),
    the forked workers still run this installation's code, and the sweep's summary equals the
    one computed in a single process (-j 1), value for value."""
    script = Path(sys.executable).with_name("moorsweep")  # the console script: its own folder on sys.path
    if not script.is_file():
        pytest.skip("no moorsweep console script beside this Python")
    env = dict(os.environ)
    warm = subprocess.run([sys.executable, "-c", "from moorsweep.app.launch import warm_up; warm_up()"],
                          env=env, cwd=ROOT, capture_output=True, text=True)
    assert warm.returncode == 0, warm.stderr
    shadow = tmp_path / "elsewhere"
    (shadow / "moorsweep").mkdir(parents=True)
    (shadow / "moorsweep" / "__init__.py").write_text("raise SystemExit('another moorsweep was imported')\n")
    runs = {}
    for j in ("2", "1"):
        out = tmp_path / f"out{j}"
        cmd = [str(script), "-q", "run", "smoke", "-j", j, "-o", str(out), "--set", "solver.duration=60",
               "--set", "analysis.window=null"]
        p = subprocess.run(cmd, env=env, cwd=shadow, capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr
        runs[j] = pd.read_parquet(out / "smoke" / "summary.parquet")
        meta = json.loads((out / "smoke" / "metadata.json").read_text())
        assert meta["n_cases"] == len(runs[j]) > 1
    num = [c for c in runs["1"].columns if c not in ("wall_s",) and pd.api.types.is_numeric_dtype(runs["1"][c])]
    pd.testing.assert_frame_equal(runs["2"][num], runs["1"][num])  # the same code: bit for bit


def _end_loky_workers():
    from joblib.externals.loky import get_reusable_executor

    get_reusable_executor(reuse=True).shutdown(wait=True, kill_workers=True)


@needs_forkserver
def test_a_forked_worker_does_not_collect_the_preloaded_heap():
    """The server freezes the garbage collector's view of what it preloaded (gc.freeze): a loky
    worker it forks starts with those objects in the permanent generation, so loky's once-a-second
    gc.collect() (without psutil) skips them.  The threshold: the preload holds ~190 000 objects
    (gc.get_objects() after importing moorsweep.app.worker_preload on the 2-core machine); a plain
    interpreter holds about 8 000 (the same count in a bare `python -c`), and a worker of loky's own start method freezes none."""
    import gc

    from joblib import Parallel, delayed, parallel_config

    if _server_pid() is not None:
        pytest.skip("this process already has a forkserver")
    if not workers.cache_is_warm():
        from moorsweep.app.launch import warm_up

        warm_up()
    _end_loky_workers()  # a pool of an earlier test was not started by the server
    assert workers.start_server()
    try:
        with parallel_config(backend="loky", inner_max_num_threads=1), workers.server_start_method():
            frozen = Parallel(n_jobs=2)(delayed(gc.get_freeze_count)() for _ in range(4))
    finally:
        _end_loky_workers()
        workers.stop_server()
    assert min(frozen) > 100_000, frozen


def test_loky_measures_its_workers_memory_with_psutil():
    """psutil is one of moorsweep's own dependencies, not only dask's: without it loky's memory
    check is a full gc.collect() in every worker once a second (joblib.externals.loky.process_executor),
    measured at 1.7-2.8 s of each worker's 20 s on the 100-case regime map through the Python API
    (issue 20 item 5), where no server froze the heap first."""
    from importlib.metadata import requires

    from packaging.requirements import Requirement

    assert "psutil" in {Requirement(r).name for r in requires("moorsweep") or [] if "extra ==" not in r}
    from joblib.externals.loky import process_executor

    assert process_executor._USE_PSUTIL  # loky found it (its flag for the memory check it runs)


def test_a_worker_of_the_server_sees_whether_the_run_lives():
    """A forked worker's parent is the server, which outlives a killed run while any worker holds
    its alive pipe: the worker asks whether the run itself lives (launch._main_alive).  Linux: the
    server's parent in /proc; elsewhere (or with no such entry): a signal 0 to the run's pid."""
    from moorsweep.app.launch import _main_alive

    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()  # a pid with no process (reaped)
    try:
        if Path(f"/proc/{child.pid}/stat").exists():
            assert _main_alive(os.getpid(), child.pid)  # the "server" is a child of this "run"
            assert not _main_alive(dead.pid, child.pid)  # ... and not of another process
        assert _main_alive(os.getpid(), dead.pid)  # no entry for the server: this run answers signal 0
        assert not _main_alive(dead.pid, dead.pid)  # a run that is gone
    finally:
        child.kill()
        child.wait()
