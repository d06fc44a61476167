"""The warm-up of a parallel run (issue 20 item 5): done once per install's sources, then skipped.

``launch.warm_up`` compiles (or loads) the default path's kernels in the parent before the loky
workers start, so that a first run does not compile the same kernels in every worker.  Once it has
run to the end it leaves a marker in the numba cache folder, keyed by what numba itself checks
before it loads cached code (the source files' paths, modification times and sizes, numba's and
Python's versions) and the host; a later parallel run skips the step.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from moorsweep.app import launch, workers


def _fake_pkg(root: Path) -> Path:
    for name in workers._COMPILED_SOURCES:
        f = root / name
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text("x = 1\n")
    return root


def test_the_marker_follows_numbas_own_stamps_and_the_host(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    pkg = _fake_pkg(tmp_path / "pkg")
    first = workers._warm_marker(pkg)
    assert first.parent == tmp_path / "cache" and first.name.startswith("warm-")
    assert workers._warm_marker(pkg) == first  # deterministic
    f = pkg / workers._COMPILED_SOURCES[1]
    st = f.stat()
    os.utime(f, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))  # a source touched: numba recompiles it
    touched = workers._warm_marker(pkg)
    assert touched != first
    f.write_text("x = 12\n")  # another size
    assert workers._warm_marker(pkg) not in (first, touched)
    other = _fake_pkg(tmp_path / "other")  # another install of the same sources
    assert workers._warm_marker(other) != workers._warm_marker(pkg)
    monkeypatch.setattr("socket.gethostname", lambda: "another-node")
    assert workers._warm_marker(pkg) != touched


def test_no_cache_folder_is_never_warm(monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    assert workers._warm_marker() is None
    assert not launch.cache_is_warm()


def test_warm_up_leaves_the_marker_and_a_parallel_run_then_skips_it(tmp_path, monkeypatch):
    marker = workers._warm_marker()
    assert marker is not None  # moorsweep sets NUMBA_CACHE_DIR on import
    marker.unlink(missing_ok=True)
    assert not launch.cache_is_warm()
    launch.warm_up()  # the real one: loads this session's cache
    assert launch.cache_is_warm() and marker.is_file()

    def no_warm_up():
        raise AssertionError("warm_up ran although the cache is warm")

    monkeypatch.setattr(launch, "warm_up", no_warm_up)
    from moorsweep.app.sweep import load_plan

    plan = load_plan("smoke")
    summary = launch.run_plan(plan, tmp_path / "out", n_jobs=2)
    assert (summary["status"] == "ok").all() and len(summary) == len(plan.jobs) > 1


def test_a_cold_cache_is_warmed_before_the_workers_start(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(launch, "cache_is_warm", lambda: False)
    monkeypatch.setattr(launch, "warm_up", lambda: calls.append(1))
    from moorsweep.app.sweep import load_plan

    plan = load_plan("smoke")
    launch.run_plan(plan, tmp_path / "out", n_jobs=2)
    assert calls == [1]
    calls.clear()
    launch.run_plan(plan, tmp_path / "out1", n_jobs=1)  # one worker: this process, no warm-up step
    assert calls == []


def test_release_workers_ends_the_idle_workers_of_a_parallel_run(tmp_path):
    """The command line ends its idle loky workers before it exits (issue 20 item 5: their orderly
    shutdown was 0.4 s of every parallel run's end); their jobs have all returned by then."""
    from joblib.externals.loky import get_reusable_executor

    from moorsweep.app.sweep import load_plan

    plan = load_plan("smoke")
    summary = launch.run_plan(plan, tmp_path / "out", n_jobs=2)
    assert (summary["status"] == "ok").all()
    pids = list(get_reusable_executor(reuse=True)._processes)  # the workers joblib keeps for reuse
    assert pids
    launch.release_workers()
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    again = launch.run_plan(plan, tmp_path / "out2", n_jobs=2)  # a later run starts new ones
    assert (again["status"] == "ok").all()
