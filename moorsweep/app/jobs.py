"""Compute one job: simulate the case, reduce it to a summary row, write its products."""

from __future__ import annotations

import errno
import time
import traceback
from pathlib import Path

import numpy as np

from moorsweep.app import checkpoints as ckpt
from moorsweep.app import interrupts
from moorsweep.app.config import Case
from moorsweep.core.outputs import CABLES, FAIRLEAD_TENSION, SERIES
from moorsweep.app.workspace import (
    FLOW_PRODUCT, _atomic, _read_row, _remove_stale_tmp, _write_status, job_complete, job_lock, write_json,
    write_parquet, write_text,
)

CHECKPOINT = ckpt.CHECKPOINT  # the last checkpoint of a running CFD job (removed when it ends ok)
PROGRESS = "progress.json"  # {"t", "duration", "wall_s"} of a running CFD job (the CLI's bar reads it)
PROGRESS_EVERY_S = 0.5  # wall seconds between progress writes
# a write into the job folder failed for want of room or permission: not the case's failure (issue 22 item 16)
DISK_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM)


class _CfdRun:
    """The seam provider of a CFD job: a :class:`~moorsweep.cfd.CFDProvider` with progress and
    checkpoints of the whole coupled run.

    * Forwards the seam protocol (``added_mass``, ``force``, ``accept``); keeps each new flow
      snapshot in float16 (what ``flow.npz`` stores: a quarter of the memory of a long run).
    * Progress: at most every :data:`PROGRESS_EVERY_S` of wall time, ``progress.json`` in the job
      directory (a loky or dask worker cannot call back into the CLI process; the job directory
      is shared with it by construction).
    * Checkpoints (the ``checkpoint`` protocol of :func:`moorsweep.core.simulate._run_stepper`):
      every ``cfd.checkpoint_dt`` one file ``flow_checkpoint.npz``: the committed flow
      (``CFDProvider.save``, float64), the structure's full state and the records so far (from
      the core), the flow frames so far and the provider's counters, with the CFD source hash;
      ``load`` resumes from it when it was written by this code, so an interrupted case goes on
      from its last checkpoint (bit for bit: tests/test_cfd_app.py).
    """

    FRAME_KEYS = ("vorticity", "u", "v")

    def __init__(self, provider, job_dir: Path, duration: float, every_steps: int, water=None):
        self.inner, self.job_dir, self.duration = provider, job_dir, float(duration)
        self.water = water
        self.added_mass = provider.added_mass
        self.every = max(1, int(every_steps))
        self.resumed_at = None
        self._t0 = time.perf_counter()
        self._last = -1e9
        self._n_frames = 0
        self._shrink()

    def _shrink(self) -> None:
        for f in self.inner.snapshots[self._n_frames:]:
            for k in self.FRAME_KEYS:
                f[k] = np.asarray(f[k]).astype(np.float16)
        self._n_frames = len(self.inner.snapshots)

    def force(self, t0, dt, t_eval, pos, vel, acc):
        return self.inner.force(t0, dt, t_eval, pos, vel, acc)

    def accept(self, t_end, pos, vel, acc):
        self.inner.accept(t_end, pos, vel, acc)
        self._shrink()
        now = time.perf_counter()
        if now - self._last >= PROGRESS_EVERY_S:
            self._last = now
            write_progress(self.job_dir, float(t_end), self.duration, now - self._t0)
        # a safe point for SIGINT/SIGTERM in this process: the step is committed, no file is open, the
        # checkpoint on disk is whole (the handler only records the signal: moorsweep.app.interrupts)
        interrupts.check()

    # ---- checkpoint protocol of the core's coupled loop ------------------------------------------
    def save(self, core: dict) -> None:
        from moorsweep import source_hash

        pr, frames = self.inner, self.inner.snapshots
        extra = {"core_" + k: np.asarray(v) for k, v in core.items()}
        extra.update({f"frame_{k}": np.stack([f[k] for f in frames]) for k in self.FRAME_KEYS})
        extra.update({f"frame_{k}": np.array([f[k] for f in frames], float) for k in ("t", "body_pos", "body_vel")})
        extra.update(frame_x=np.asarray(frames[0]["x"]), frame_y=np.asarray(frames[0]["y"]),
                     next_snap=np.float64(pr._next_snap), n_trials=np.int64(pr.n_trials),
                     n_readvance=np.int64(pr.n_readvance), code=np.array(_checkpoint_code()),
                     job_id=np.array(self.job_dir.name))  # tied to its job (issue 22 item 17)
        pr.save(self.job_dir / ckpt.NEXT, **extra)
        ckpt.commit(self.job_dir)  # the last checkpoint stays as the previous one (issue 22 item 1)

    def load(self) -> dict | None:
        """The newest intact checkpoint of this job, code and settings (damaged ones set aside:
        :mod:`moorsweep.app.checkpoints`), or None to start from the beginning."""
        for path in ckpt.candidates(self.job_dir):
            if not ckpt.intact(path):
                ckpt.set_aside(path)
                continue
            try:
                core = self._load(path)
            except ckpt.DAMAGE:
                ckpt.set_aside(path)
                continue
            if core is not None:
                return core
        return None

    def _load(self, path: Path) -> dict | None:
        from dataclasses import replace

        from moorsweep.cfd import CFDProvider

        pr = CFDProvider.resume(path, snapshots=False)
        x = pr.solver.extra
        same = replace(pr.solver.settings, checkpoint_dt=self.inner.settings.checkpoint_dt)  # item 23
        if (str(x["code"]) != _checkpoint_code() or str(x.get("job_id", "")) != self.job_dir.name
                or same != self.inner.settings):
            return None  # written by other code, for another job or other settings: not this run's
        n = len(x["frame_t"])
        pr.set_water(self.water)
        pr.keep_snapshots = True
        pr.snapshots = [{"t": float(x["frame_t"][i]), "x": x["frame_x"], "y": x["frame_y"],
                         "body_pos": x["frame_body_pos"][i], "body_vel": x["frame_body_vel"][i],
                         **{k: x[f"frame_{k}"][i] for k in self.FRAME_KEYS}} for i in range(n)]
        pr._next_snap = float(x["next_snap"])
        pr.n_trials, pr.n_readvance = int(x["n_trials"]), int(x["n_readvance"])
        core = {k[5:]: v for k, v in x.items() if k.startswith("core_")}
        self.inner, self._n_frames, self.resumed_at = pr, n, float(core["t"])
        return core


def _checkpoint_code() -> str:
    """The code a checkpoint was written by: the flow and core solver and the app modules."""
    from moorsweep import source_hash
    from moorsweep.app.identity import app_hash

    return f"{source_hash(cfd=True)}:{app_hash()}"


def write_progress(job_dir: Path, t: float, duration: float, wall_s: float) -> None:
    """Write ``progress.json`` (simulated time reached [s], duration [s], wall time so far [s])."""
    import json

    _atomic(Path(job_dir) / PROGRESS,
            lambda tmp: tmp.write_text(json.dumps({"t": t, "duration": duration, "wall_s": wall_s})))


def read_progress(job_dir: Path) -> dict | None:
    """The last ``progress.json`` of a running CFD job, or None."""
    import json

    try:
        d = json.loads((Path(job_dir) / PROGRESS).read_text())
        return d if isinstance(d, dict) and {"t", "duration"} <= set(d) else None
    except (OSError, ValueError):
        return None


def cfd_water(p):
    """The water of ``p`` as the flow solver's inflow callable ``(x, y, t) -> u`` [m/s]
    (:func:`moorsweep.core.model.water_velocity`), or None for a uniform, steady current (the
    flow solver's constant inflow, bit for bit as before currents had shapes and tides)."""
    from moorsweep.core.model import compile_params, water_velocity

    if p.current_tide[0] == 0.0 and p.current_shape.shape[0] == 1 and p.current_shape[0, 1] == 1.0:
        return None
    P = compile_params(p)
    return lambda x, y, t: water_velocity(P, x, y, t)


def _cfd_run(case, p, s, job_dir: Path):
    """Simulate a ``hydro.model: cfd`` case: a CFDProvider (snapshots on) passed into the core
    through the seam, with a checkpoint of the coupled run every ``cfd.checkpoint_dt`` in the
    job directory, resumed from when one is there (:class:`_CfdRun`).

    Returns (SimResult, provider).  The cable snapshots are taken at ``cfd.snapshot_dt`` (the
    flow snapshots' times) so every flow frame has its cable shapes."""
    from dataclasses import replace

    from moorsweep.cfd import CFDProvider
    from moorsweep.core.simulate import simulate

    c = case.cfd
    water = cfd_water(p)
    prov = CFDProvider(case.cfd_settings(), p.body_diameter, p.body_span, p.water_speed(p.release[1], 0.0),
                       snapshots=True, water=water)
    s = replace(s, snapshot_dt=c.snapshot_dt, coupling_tol=c.coupling_tol, max_coupling=c.max_coupling,
                coupling_relaxation=c.coupling_relaxation)
    run = _CfdRun(prov, job_dir, s.duration, round(c.checkpoint_dt / s.dt), water=water)
    res = simulate(p, s, hydro=run, checkpoint=run)
    res.info["resumed_at_s"] = run.resumed_at
    return res, run.inner


def cfd_job(case, p, s, job_dir: Path):
    """The runner of ``hydro.model: cfd`` (moorsweep.app.registry): the coupled run, its summary
    columns and the writer of its flow snapshots."""
    res, prov = _cfd_run(case, p, s, job_dir)
    n_steps = max(1, int(round(s.duration / res.dt)))
    extra = {"cfd_readvance_fraction": prov.n_readvance / n_steps,
             "cfd_cells_per_d": case.cfd.cells_per_d,
             # simulated time [s] this run resumed from (an interrupted run's checkpoint), NaN if none
             "cfd_resumed_at_s": np.nan if res.info["resumed_at_s"] is None else res.info["resumed_at_s"]}
    return res, extra, lambda job_dir, res, case, case_id: _write_flow(job_dir, prov, res, case, case_id)


def _write_flow(job_dir: Path, prov, res, case, case_id: str) -> None:
    """``flow.npz``: the provider's flow snapshots with the cable node next to the body of every
    line at each frame (``cable_ends``, (n, n_lines, 2) [m]), written atomically."""
    from moorsweep.cfd.snapshots import write_snapshots

    snaps = prov.snapshots
    ts = np.array([f["t"] for f in snaps])
    k = np.abs(res.snapshot_t[None, :] - ts[:, None]).argmin(axis=1)  # the same times (both multiples of dt)
    nn = res.snapshot_r.shape[2]
    ends = res.snapshot_r[k, :, max(nn - 2, 0), :] if res.snapshot_r.shape[1] else None
    meta = {"case_id": case_id, "diameter_m": case.auv.diameter, "current_m_s": case.current.velocity,
            "cells_per_d": case.cfd.cells_per_d, "n_readvance": int(prov.n_readvance)}

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:  # a file object: np.savez would append .npz to the temporary name
            write_snapshots(f, snaps, cable_ends=ends, meta=meta)

    _atomic(job_dir / FLOW_PRODUCT, write)

TIMESERIES_COLUMNS = {q.name: q.column for q in SERIES}  # series key -> parquet column (core.outputs)


def run_job(case_data: dict, case_id: str, job_dir: str, meta: dict, skip_if_complete: bool = False) -> dict:
    """Simulate one case and write its products into ``job_dir``; returns its summary row.

    Never raises for a failing case (it becomes a ``failed`` row).  Runs under the job's lock:
    when another process is computing the same job it waits, and with ``skip_if_complete``
    returns that process's row instead of computing the job again, marked ``reused: True``
    (a key of the returned dict only, not of the stored row).
    """
    job_dir = Path(job_dir)
    job_dir.mkdir(parents=True, exist_ok=True)
    with job_lock(job_dir):
        if skip_if_complete and job_complete(job_dir):
            row = _read_row(job_dir, case_id)
            if row.get("status") == "ok":
                return {**row, "reused": True}
        _remove_stale_tmp(job_dir)
        (job_dir / "status.json").unlink(missing_ok=True)  # incomplete until the new status is written
        (job_dir / "log.txt").unlink(missing_ok=True)  # the log of an earlier failure
        write_json(job_dir / "case.json", case_data)  # the resolved case (documented; never written before)
        return _compute_job(case_data, case_id, job_dir, meta)


def _compute_job(case_data: dict, case_id: str, job_dir: Path, meta: dict) -> dict:
    from moorsweep.core.metrics import internal_resonance, response_metrics
    from moorsweep.core.simulate import simulate

    t0 = time.perf_counter()
    # a failed row carries the resonance columns too: NaN ratio, False flags
    row: dict = {"case_id": case_id, "status": "failed", "error": "", **internal_resonance(np.nan, np.nan)}
    scope = "core"
    try:
        case = Case.model_validate(case_data)
        p, s = case.to_params(), case.run_settings()
        model = case.hydro_model()  # moorsweep.app.registry: how this hydro.model runs
        scope = model.solver_scope
        extra, write_products = {}, None
        if model.runner is not None:
            res, extra, write_products = model.runner(case, p, s, job_dir)
        elif model.provider is not None:
            res = simulate(p, s, hydro=model.provider(case, p, s))
        else:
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
            "stiffness_xy_n_m": st.stiffness[0, 1],
            # the mass the natural periods use: slice + added mass + the fairlead nodes' share
            "mass_xx_kg": st.mass[0, 0], "mass_yy_kg": st.mass[1, 1],
            **internal_resonance(st.period_nx, st.period_ny),
            "fairlead_tension_eq_n": float(np.max(st.fairlead_tension_eq)) if p.n_lines else np.nan,
            "mass_ratio": p.mass_ratio,
            "reduced_velocity": p.body_current / (fny * p.body_diameter) if fny > 0 else np.nan,
            "strouhal_period_s": 2 * np.pi / p.shedding_omega() if p.shedding_omega() > 0 else np.nan,
            "dt_s": res.dt, "n_substeps": res.n_substeps,
        })
        if not model.compiled:
            n_steps = max(1, int(round(s.duration / res.dt)))
            row["coupling_iterations_per_step"] = res.info["coupling_iterations"] / n_steps
        row.update(extra)
        # the products as column mappings, written without pandas (a worker never imports it)
        ts = {"case_id": case_id, **{TIMESERIES_COLUMNS[k]: v for k, v in ser.items()},
              **{FAIRLEAD_TENSION.column.format(line=li + 1): res.fairlead_tension[:, li] for li in range(p.n_lines)}}
        nsn, nl, nn = res.snapshot_tension.shape
        cab = {"case_id": case_id, **dict(zip((q.column for q in CABLES), (
            np.repeat(res.snapshot_t, nl * nn),
            np.tile(np.repeat(np.arange(1, nl + 1), nn), nsn),
            np.tile(np.arange(nn), nsn * nl),
            res.snapshot_r[..., 0].ravel(),
            res.snapshot_r[..., 1].ravel(),
            res.snapshot_tension.ravel(),
        )))}
        jm = dict(meta, case_id=case_id)
        write_parquet(job_dir / "timeseries.parquet", ts, jm)
        write_parquet(job_dir / "cables.parquet", cab, jm)
        if write_products is not None:
            write_products(job_dir, res, case, case_id)
        row["status"] = "ok"
    except Exception as exc:  # a failed case is a recorded failure, not a crash
        if isinstance(exc, OSError) and exc.errno in DISK_ERRNOS:
            raise  # the results folder cannot be written: the run stops (--out, exit 2), this job is not failed
        row["error"] = f"{type(exc).__name__}: {exc}"
        write_text(job_dir / "log.txt", traceback.format_exc())
        for f in ("timeseries.parquet", "cables.parquet", FLOW_PRODUCT):  # no stale products beside a failure
            (job_dir / f).unlink(missing_ok=True)
    row["wall_s"] = time.perf_counter() - t0
    (job_dir / PROGRESS).unlink(missing_ok=True)  # the run ended (ok or failed): no progress
    if row["status"] == "ok":  # a failed job keeps its resume point: a rerun goes on from it (issue 22 item 16)
        ckpt.remove_all(job_dir)
    _write_status(job_dir, row, meta, scope=scope)
    return row
