"""Run one coupled simulation: statics, initial state, time integration, results as arrays.

Pure numerics (numpy + the compiled kernels): no file formats, tables or plotting here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from moorsweep.errors import SolverError
from moorsweep.core.integrate import (
    N_OUT, OK, OUT_COLUMNS, STATUS_REASON, _bad, _snapshot, accelerations, alpha_force_row,
    alpha_parameters, force_row, forces_at, galpha_step, make_work, put_alpha_forces, record, run_explicit,
    run_implicit,
)
from moorsweep.core.kernels import line_forces
from moorsweep.core.model import (
    BODY_DOF, INITIAL_STATES, INTEGRATORS, N_WAKE_ACC, SolverSettings, State, SystemParams, choose_dt,
    compile_params, initial_daf,
)
from moorsweep.core.statics import Statics, compute_statics
from moorsweep.core.stepper import Stepper, initial_state


CHECKPOINT_KEYS = State._fields  # the Stepper's whole state (model.State)


def _run_stepper(p, s, hydro, st, s0, nsteps, out_every, snap_every, out, tens, snap_r, snap_T, checkpoint=None):
    """The loop of :func:`run_implicit` in Python around :class:`Stepper` (same records).

    ``checkpoint`` (optional): an object with ``every`` (steps between saves, > 0), ``load()``
    (the dict last passed to ``save``, or None to start from the beginning) and ``save(dict)``.
    The dict holds the step index, the time, the records so far, the full State and the
    counters; restoring it continues the run bit for bit (the provider restores its own state
    in ``load``, before the Stepper asks it for a first force at the restored time)."""
    first = k_out = k_snap = 0
    saved = checkpoint.load() if checkpoint is not None else None
    if saved is not None:
        first, k_out, k_snap = int(saved["step"]), int(saved["k_out"]), int(saved["k_snap"])
        out[:k_out], tens[:k_out] = saved["out"], saved["tens"]
        snap_r[:k_snap], snap_T[:k_snap] = saved["snap_r"], saved["snap_T"]
        s0 = State(*(np.array(saved[k], float) for k in CHECKPOINT_KEYS))
        stepper = Stepper(p, s, hydro, start=s0, statics=st, t0=float(saved["t"]))
        for k in CHECKPOINT_KEYS:  # the algorithmic accelerations and the memory, not recomputed ones
            getattr(stepper.S, k)[...] = saved[k]
        stepper._t0, stepper._k, stepper._t = 0.0, first, float(saved["t"])  # t = k dt exactly, as before
        stepper.work.ext[...] = saved["ext"]  # the last trial's force: the record at the resume time
        stepper.coupling_iterations = int(saved["coupling_iterations"])
        stepper.n_substeps = int(saved["n_substeps"])
        if "pred_h" in saved and float(saved["pred_h"]) > 0.0:  # the coupling predictor's memory
            stepper.pred = (np.array(saved["pred_A"], float), float(saved["pred_h"]))
    else:
        stepper = Stepper(p, s, hydro, start=s0, statics=st)
    w, P, S = stepper.work, stepper.P, stepper.S
    cur, prev = np.zeros(6 + tens.shape[1]), np.zeros(6 + tens.shape[1])  # alpha-level force rows
    if saved is not None:
        cur[:], prev[:] = saved["cur"], saved["prev"]
    so, st_ = np.zeros((1, out.shape[1])), np.zeros((1, tens.shape[1]))
    af = stepper.alpha.af
    w_first = af / (1.0 - af)
    for step in range(first, nsteps + 1):
        t = stepper.t
        if step % out_every == 0:
            emax = record(P, S.r, S.v, S.R, S.V, S.wk, S.daf, t, k_out, w, out, tens)
            if step > 0:  # alpha-level forces carried to the step's end, as run_implicit does
                put_alpha_forces(k_out, out, tens, cur, prev, w_first if step == 1 else af)
            else:
                force_row(k_out, out, tens, cur)
            k_out += 1
            status = _bad(S.R, S.V, S.wk, emax, s.strain_limit)
            if status != OK:
                return status, t, stepper.n_substeps, stepper
        if step % snap_every == 0:
            line_forces(P, S.r, S.v, t, *w[:7], False)
            _snapshot(S.r, w.T, k_snap, snap_r, snap_T)
            k_snap += 1
        if step == nsteps:
            break
        stepper.step()  # a SolverError keeps its own reason (coupling, provider force, Newton)
        prev[:] = cur
        alpha_force_row(P, w, so, st_, cur)
        if checkpoint is not None and (step + 1) % checkpoint.every == 0 and step + 1 < nsteps:
            data = {k: np.array(getattr(S, k), copy=True) for k in CHECKPOINT_KEYS}
            data.update(step=step + 1, t=stepper.t, k_out=k_out, k_snap=k_snap, out=out[:k_out].copy(),
                        tens=tens[:k_out].copy(), snap_r=snap_r[:k_snap].copy(), snap_T=snap_T[:k_snap].copy(),
                        coupling_iterations=stepper.coupling_iterations, n_substeps=stepper.n_substeps,
                        ext=w.ext.copy(), cur=cur.copy(), prev=prev.copy(),
                        pred_A=(stepper.pred[0].copy() if stepper.pred else np.zeros(BODY_DOF)),
                        pred_h=(stepper.pred[1] if stepper.pred else 0.0))
            checkpoint.save(data)
    return OK, stepper.t, stepper.n_substeps, stepper

@dataclass
class SimResult:
    """Outputs of one run (SI units)."""

    series: dict  # name -> array over output times (see integrate.OUT_COLUMNS)
    fairlead_tension: np.ndarray  # (n_out, n_lines) [N]
    snapshot_t: np.ndarray  # (n_snap,) [s]
    snapshot_r: np.ndarray  # (n_snap, n_lines, N+1, 2) [m]
    snapshot_tension: np.ndarray  # (n_snap, n_lines, N+1) [N]
    statics: Statics
    dt: float
    wall_s: float
    n_substeps: int = 0
    info: dict = field(default_factory=dict)


def simulate(p: SystemParams, s: SolverSettings, hydro=None, checkpoint=None) -> SimResult:
    """Simulate ``p`` with settings ``s``; raises :class:`SolverError` on divergence.

    ``hydro``: an external :class:`moorsweep.core.hydro.HydroProvider` for the body's
    hydrodynamics (implicit integrator only).  The run then goes through
    :class:`moorsweep.core.stepper.Stepper` (strong coupling every step) instead of the compiled
    loop; the recorded ``fhyd_*`` are the provider's last trial force of each step carried to
    the end-of-step velocity with its Jacobian.

    ``checkpoint`` (with ``hydro`` only): save/resume hooks of the coupled run, see
    :func:`_run_stepper` (the application stores them with the flow state).
    """
    if s.integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {INTEGRATORS}")
    if s.initial not in INITIAL_STATES:
        raise ValueError(f"initial must be one of {INITIAL_STATES}")
    if hydro is not None and s.integrator != "implicit":
        raise ValueError("an external hydro provider needs the implicit integrator")
    if checkpoint is not None and hydro is None:
        raise ValueError("checkpoints are supported for runs with an external hydro provider only")
    t_wall = time.perf_counter()
    P = compile_params(p)
    nl, N = p.n_lines, p.segments
    st = compute_statics(p)
    s0 = initial_state(p, s, st)
    dt = choose_dt(p, s)
    nsteps = int(round(s.duration / dt))
    out_every = max(1, int(round(s.output_dt / dt)))
    snap_every = max(1, int(round(min(s.snapshot_dt, s.duration) / dt)))  # past the end: t = 0 and the end
    n_out = nsteps // out_every + 1
    n_snap = nsteps // snap_every + 1
    out = np.full((n_out, N_OUT), np.nan)
    tens = np.full((n_out, nl), np.nan)
    snap_r = np.full((n_snap, nl, N + 1, 2), np.nan)
    snap_T = np.full((n_snap, nl, N + 1), np.nan)
    w = make_work(nl, N)
    r, v, R, V, wk = s0.r, s0.v, s0.R, s0.V, s0.wk
    daf = initial_daf(p)
    info = {}
    if hydro is not None:
        status, t_end, n_sub, stepper = _run_stepper(p, s, hydro, st, s0, nsteps, out_every, snap_every,
                                                     out, tens, snap_r, snap_T, checkpoint)
        info["coupling_iterations"] = stepper.coupling_iterations
    elif s.integrator == "explicit":
        status, t_end = run_explicit(P, r, v, R, V, wk, daf, 0.0, dt, nsteps, out_every, snap_every,
                                     s.strain_limit, w, out, tens, snap_r, snap_T)
        n_sub = 0
    else:
        a = np.zeros_like(r)
        A = np.zeros(BODY_DOF)
        wa = np.zeros(N_WAKE_ACC)
        accelerations(P, r, v, R, V, wk, daf, 0.0, w, a, A, wa, False, p.hydro_model != "wake2dof")
        S = State(r, v, a, R, V, A, wk, wa, daf)
        status, t_end, n_sub = run_implicit(
            P, S, 0.0, dt, nsteps, out_every, snap_every, s.strain_limit, alpha_parameters(s.rho_inf),
            s.newton_tol, s.max_newton, w, out, tens, snap_r, snap_T, False)
    if status != 0:
        raise SolverError(STATUS_REASON[status], t_end)
    series = {name: out[:, j] for j, name in enumerate(OUT_COLUMNS)}
    series["fairlead_slack"] = series["fairlead_slack"] > 0.5
    return SimResult(
        series=series,
        fairlead_tension=tens,
        snapshot_t=np.arange(n_snap) * snap_every * dt,
        snapshot_r=snap_r,
        snapshot_tension=snap_T,
        statics=st,
        dt=dt,
        wall_s=time.perf_counter() - t_wall,
        n_substeps=int(n_sub),
        info=info,
    )


def simulate_forced(p: SystemParams, s: SolverSettings, motion) -> dict:
    """Cables driven by a prescribed AUV motion (the body is kinematic; no hydro on it); each
    line's fairlead follows the body centre at its attachment offset (``p.attachments``).

    ``motion(t) -> (x, y, vx, vy, ax, ay)`` [m, m/s, m/s^2].  The cables start in static
    equilibrium with the fairlead at ``motion(0)``.  Each step prescribes the body's (pseudo-)
    acceleration that puts it exactly at ``motion(t + dt)`` through the Newmark relations, so the
    position is exact and the velocity follows to O(dt).  Returns
    arrays over output times: ``t``, ``x``, ``y``, ``fline_x``, ``fline_y`` (total line force on
    the fairlead, slice fraction NOT applied) [N] and ``tension_fairlead`` (n_out, n_lines) [N].
    """
    from moorsweep.core.statics import initial_guess, solve_equilibrium

    P = compile_params(p)
    nl, N = p.n_lines, p.segments
    w = make_work(nl, N)
    x0, y0, vx0, vy0, ax0, ay0 = motion(0.0)
    st = solve_equilibrium(p, initial_guess(p, body=(x0, y0)), lock_body=True, P=P, work=w, t_eval=0.0)
    r, v, R, V, wk = st.r, st.v, st.R, st.V, np.zeros(2 * N_WAKE_ACC)
    V[:] = (vx0, vy0)
    for li in range(nl):
        v[li, N] = V
    a = np.zeros_like(r)
    A = np.array([ax0, ay0], float)
    wa = np.zeros(N_WAKE_ACC)
    ga = alpha_parameters(s.rho_inf)
    beta = ga.beta
    S = State(r, v, a, R, V, A, wk, wa, initial_daf(p))
    dt = choose_dt(p, s)
    nsteps = int(round(s.duration / dt))
    every = max(1, int(round(s.output_dt / dt)))
    rows, tens = [], []

    for k in range(nsteps + 1):
        t = k * dt
        if k % every == 0:
            forces_at(P, r, v, R, V, wk, S.daf, t, w)
            f = w.F[:, N, :].sum(axis=0)
            rows.append((t, R[0], R[1], f[0], f[1]))
            tens.append(w.T[:, N - 1].copy())
        if k == nsteps:
            break
        m = motion(t + dt)
        target = np.array([m[0], m[1]], float)
        apres = (target - R - dt * V - dt * dt * (0.5 - beta) * A) / (dt * dt * beta)
        if not galpha_step(P, S, t, dt, ga, True, True, s.newton_tol, s.max_newton, w, apres):
            raise SolverError(STATUS_REASON[3], t)
    arr = np.array(rows)
    return {"t": arr[:, 0], "x": arr[:, 1], "y": arr[:, 2], "fline_x": arr[:, 3], "fline_y": arr[:, 4],
            "tension_fairlead": np.array(tens)}
