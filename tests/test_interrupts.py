"""SIGINT / SIGTERM taken at safe points only (issue 22 item 25; moorsweep.app.interrupts).

The signals here are delivered at a chosen moment by a hook, with ``signal.raise_signal``: the
signal is sent to this (the main) thread and Python runs its handler before raise_signal
returns, so the handler runs exactly inside the operation the hook interrupts.  The moments are
the ones seen to break runs: between the two renames of a checkpoint commit (a loop of
tests/test_cfd_app.py::test_cfd_sigint_then_rerun_resumes_from_the_checkpoint_bit_for_bit on the
code before: exit 130 with no flow_checkpoint.npz left, 1 of 8 runs) and inside the pydantic
serialisation of the next job's case, which joblib asks for right after a job ends (pydantic-core
turns an exception raised in a wrap serializer into a PydanticSerializationError: exit 1), and
inside numba's boxing of a NamedTuple result (the segfault, see the last test).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from moorsweep.app import checkpoints, interrupts, launch
from moorsweep.app.cli import app
from moorsweep.app.workspace import JOBS_DIR

CONFIGS = Path(__file__).parent.parent / "configs"
ROOT = Path(__file__).parent.parent
runner = CliRunner()
CFD = ("hydro.model=cfd", "cfd.cells_per_d=6", "cfd.length_d=14", "cfd.width_d=8", "cfd.body_x_d=4",
       "solver.output_dt=0.1", "analysis.window=null", "cfd.snapshot_dt=1", "cfd.checkpoint_dt=1")


def _sets(*kv: str) -> list[str]:
    return [a for x in kv for a in ("--set", x)]


def test_signal_during_a_checkpoint_commit_leaves_the_checkpoint_whole(tmp_path, monkeypatch):
    """SIGTERM between the two renames of the second checkpoint's commit: the run stops at the
    next step (143) with flow_checkpoint.npz whole.  Before, the interrupt was raised between
    the renames: only .next and .prev were left (the test above could not load its checkpoint)."""
    from moorsweep.cfd import FlowSolver

    real, n = checkpoints.commit, []

    def commit(job_dir):
        n.append(1)
        job_dir = Path(job_dir)
        if len(n) == 2:  # the last checkpoint is now the previous one, the new one not yet in place
            os.replace(job_dir / checkpoints.CHECKPOINT, job_dir / checkpoints.PREVIOUS)
            signal.raise_signal(signal.SIGTERM)
        real(job_dir)

    monkeypatch.setattr(checkpoints, "commit", commit)
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(CONFIGS / "paper.yaml"), *_sets(*CFD, "solver.duration=6"), "-o", str(out)])
    assert res.exit_code == 143, res.output
    assert "interrupted (SIGTERM)" in res.output and "Traceback" not in res.output
    assert len(n) == 2  # no checkpoint after the signal: the run stopped at the next step
    jd = next((out / JOBS_DIR).glob("*"))
    assert not (jd / "status.json").exists()
    assert checkpoints.intact(jd / checkpoints.CHECKPOINT)
    assert abs(FlowSolver.load(jd / checkpoints.CHECKPOINT).t - 2.0) < 1e-9  # the second one (checkpoint_dt 1)


def test_signal_during_a_case_serialisation_is_an_interrupt_not_a_failure(tmp_path, monkeypatch):
    """SIGTERM while the second job's case is serialised (inside the current section's wrap
    serializer, called by pydantic-core): exit 143, no failed row, no traceback.  Before, it was
    a PydanticSerializationError out of joblib: a traceback and exit 1."""
    real, calls = launch._job_args, []

    def profile(frame, event, arg):
        if event == "call" and frame.f_code.co_name == "_drop_unset":  # moorsweep.app.config, current
            sys.setprofile(None)
            signal.raise_signal(signal.SIGTERM)

    def job_args(*a, **k):
        calls.append(1)
        if len(calls) == 2:
            sys.setprofile(profile)
        try:
            return real(*a, **k)
        finally:
            sys.setprofile(None)

    monkeypatch.setattr(launch, "_job_args", job_args)
    sw = tmp_path / "sw.yaml"
    sw.write_text(f"name: sw\ncase: {CONFIGS / 'paper.yaml'}\nset: {{solver.duration: 60, analysis.window: [30, 60]}}\n"
                  "sweep: {params: {current.velocity: [0.05, 0.06, 0.07]}}\n")
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(sw), "-o", str(out), "-j", "1"])
    assert res.exit_code == 143, res.output
    assert "interrupted (SIGTERM)" in res.output and "Traceback" not in res.output, res.output
    assert len(calls) >= 2
    s = pd.read_parquet(out / "sw" / "summary.parquet")
    assert not (s["status"] == "failed").any() and (s["status"] == "missing").any(), s[["status", "error"]]


def test_the_handler_records_and_a_second_signal_raises_at_once():
    with interrupts.deferred():
        signal.raise_signal(signal.SIGINT)  # recorded: nothing raised here
        assert interrupts.pending() == ("SIGINT", 130)
        with pytest.raises(interrupts.Interrupted) as e:
            signal.raise_signal(signal.SIGTERM)  # asked twice: raised now, as the first signal
        assert (e.value.signame, e.value.code) == ("SIGINT", 130)
        with pytest.raises(interrupts.Interrupted):
            interrupts.check()
    with interrupts.deferred():  # a new run starts clean; in immediate() the first signal raises at once
        interrupts.check()
        with pytest.raises(interrupts.Interrupted) as e:
            with interrupts.immediate():
                signal.raise_signal(signal.SIGTERM)
        assert (e.value.signame, e.value.code) == ("SIGTERM", 143)
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # put back


def _children(pid: int) -> list[int]:
    kids = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                if int((p / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    kids.append(int(p.name))
            except (OSError, IndexError, ValueError):
                pass
    return kids


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads the workers from /proc")
def test_sigint_of_a_loky_run_stops_it_promptly_with_whole_checkpoints(tmp_path):
    """-j 2: the parent waits on the workers, so the signal is raised there at once; joblib ends
    the workers; every checkpoint left is whole."""
    sw = tmp_path / "two.yaml"
    sw.write_text(f"name: two\ncase: {CONFIGS / 'paper.yaml'}\nset: {{{', '.join(x.replace('=', ': ') for x in CFD)}, "
                  "solver.duration: 60}\nsweep: {params: {current.velocity: [0.07, 0.0809]}}\n")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "moorsweep", "run", str(sw), "-o", str(out), "-j", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
    try:
        t0 = time.monotonic()
        while len(list((out / JOBS_DIR).glob(f"*/{checkpoints.CHECKPOINT}"))) < 2:  # both workers checkpointed
            assert proc.poll() is None, proc.communicate()[0]
            assert time.monotonic() - t0 < 180
            time.sleep(0.1)
        workers = _children(proc.pid)
        t1 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        text = proc.communicate(timeout=60)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
    # 30 s: well above joblib's abort and the tables, well below waiting for a job (60 s of flow each)
    assert proc.returncode == 130 and time.monotonic() - t1 < 30, text
    assert "interrupted (SIGINT)" in text and "Traceback" not in text, text
    t0 = time.monotonic()
    while any(Path(f"/proc/{w}").exists() for w in workers):
        assert time.monotonic() - t0 < 15, "loky workers still running after the interrupt"
        time.sleep(0.1)
    for jd in (out / JOBS_DIR).glob("*"):
        assert not (jd / "status.json").exists()
        assert any(checkpoints.intact(p) for p in checkpoints.candidates(jd)), list(jd.iterdir())


SEGFAULT_DRIVER = """
import signal, sys
from moorsweep.app import jobs
from moorsweep.app.cli import app

real = jobs._CfdRun.save

def prof(frame, event, arg):
    # numba's boxing of copy_state's result (a State NamedTuple) unpickles the class in Python
    if event == "call" and frame.f_code.co_name == "_numba_unpickle":
        sys.setprofile(None)
        signal.raise_signal(signal.SIGINT)

def save(self, core):
    real(self, core)
    sys.setprofile(prof)  # after the first checkpoint: the next coupled step's copy_state

jobs._CfdRun.save = save
app(sys.argv[1:])
"""


def test_sigint_inside_numbas_boxing_of_a_step_does_not_crash(tmp_path):
    """The segfault of item 25 (exit -11 at stepper.py `trial = copy_state(self.S)`): a signal whose
    handler raised while numba boxed copy_state's NamedTuple result made numba's box_namedtuple call
    a NULL class (numba.core.serialize._numba_unpickle returned NULL; no check in boxing.py).  The
    handler now only records: the run stops at the next step, exit 130, checkpoint whole."""
    out = tmp_path / "out"
    res = subprocess.run([sys.executable, "-X", "faulthandler", "-c", SEGFAULT_DRIVER, "run",
                          str(CONFIGS / "paper.yaml"), *_sets(*CFD, "solver.duration=6"), "-o", str(out)],
                         capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert res.returncode == 130, res.stdout + res.stderr
    assert "Segmentation fault" not in res.stderr and "interrupted (SIGINT)" in res.stderr, res.stderr
    jd = next((out / JOBS_DIR).glob("*"))
    assert not (jd / "status.json").exists() and checkpoints.intact(jd / checkpoints.CHECKPOINT)


def test_a_signal_of_an_ended_run_does_not_stop_a_later_api_run(tmp_path):
    """A signal recorded inside a command's deferred() is that run's; once it has ended, a run of the
    Python API in the same process (no handler installed) is not stopped by it."""
    from moorsweep.app.launch import run_plan
    from moorsweep.app.sweep import load_plan

    with interrupts.deferred():
        signal.raise_signal(signal.SIGTERM)  # recorded
        assert interrupts.pending() == ("SIGTERM", 143)
    assert interrupts.pending() is None
    interrupts.check()  # a no-op outside deferred()
    summary = run_plan(load_plan("smoke"), tmp_path / "out", n_jobs=1)
    assert (summary["status"] == "ok").all()
