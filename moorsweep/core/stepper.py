"""Single-step API of the implicit integrator, and strong coupling to an external flow model.

:class:`Stepper` advances the coupled cable + AUV (+ wake) system one generalised-alpha step at
a time (``.step(dt)``), exposing the full state (``.state``, ``.t``) in between.  It is what a
partitioned fluid-structure coupling needs: give it a :class:`moorsweep.core.hydro.HydroProvider`
and every step becomes a strong-coupling loop

1. the provider's trial force (and velocity Jacobian) at the current alpha-level iterate of the
   body, ``t_eval = t0 + (1 - alpha_f) dt``;
2. the compiled step (:func:`moorsweep.core.integrate.galpha_step`) with that force,
   linearised as ``F_k + J_k (V - V_k)``, from the saved start state;
3. repeat from 1 at the new iterate (optionally Aitken-relaxed, Kuettler & Wall 2008) until the
   body's alpha-level state changes by less than ``coupling_tol`` (as a displacement,
   ``max(|d pos|, dt |d vel|, dt^2 |d acc|)`` [m]);
4. ``provider.accept`` with the accepted end state.

A coupled step that fails (Newton or coupling not converged) is split into two halves,
recursively up to 64 sub-steps; halves already accepted by the provider are never rolled
back.  Without a provider each step is exactly the compiled one of
:func:`moorsweep.core.integrate.run_implicit` (same function, :func:`implicit_step`), so the
trajectory is identical bit for bit (tests/test_seam.py).
"""

from __future__ import annotations


import numpy as np

from moorsweep.core.hydro import check_provider
from moorsweep.core.integrate import (
    NEWTON, STATUS_REASON, accelerations, alpha_parameters, copy_state, galpha_step, implicit_step, make_work,
)
from moorsweep.core.kernels import update_daf
from moorsweep.core.model import (
    BODY_DOF, EXT_F, EXT_J, EXT_MA, EXT_V, N_WAKE_ACC, SolverSettings, SystemParams, choose_dt, compile_params,
    initial_daf,
)
from moorsweep.core.model import State
from moorsweep.core.statics import Statics, compute_statics
from moorsweep.errors import SolverError

MAX_HALVINGS = 6  # a failed coupled step is bisected down to dt / 2^6 = dt / 64


def initial_state(p: SystemParams, s: SolverSettings, st: Statics) -> State:
    """Start state of a run: the held or the equilibrium statics at rest, wake at (q0, p0)."""
    s0 = copy_state(st.held if s.initial == "held" else st.equilibrium)
    s0.v[:] = 0.0
    s0.V[:] = 0.0
    if p.hydro_model == "wake2dof":
        s0.wk[:] = [p.q0, 0.0, p.p0 if p.inline_wake else 0.0, 0.0]
    else:
        s0.wk[:] = 0.0
    return s0


class Stepper:
    """Step the implicit integrator one step at a time, optionally strongly coupled to ``hydro``.

    Parameters
    ----------
    p, s : SystemParams, SolverSettings
        The system and the numerics (``s.integrator`` must be ``implicit``; ``s.rho_inf``,
        ``s.newton_tol``, ``s.max_newton``; the coupling settings ``s.coupling_tol``,
        ``s.max_coupling``, ``s.coupling_relaxation``, ``s.coupling_omega``).
    hydro : HydroProvider or None
        External hydrodynamics of the slice.  It replaces ``p.hydro_model`` in the dynamics
        (no wake oscillators; its ``added_mass`` replaces ``body_ca``).  The statics (held
        state, equilibrium, natural periods) still use ``p.hydro_model``'s mean drag: a flow
        solver has no cheap steady state to offer.
    start : State or None
        Start state (velocities kept); default :func:`initial_state` of ``statics``.
    statics : Statics or None
        Precomputed :func:`compute_statics` result (computed when needed and not given).
    t0 : float
        Start time [s].
    """

    def __init__(self, p: SystemParams, s: SolverSettings, hydro=None, *, start: State | None = None,
                 statics: Statics | None = None, t0: float = 0.0):
        if s.integrator != "implicit":
            raise ValueError("Stepper runs the implicit (generalised-alpha) integrator only")
        if hydro is not None:
            check_provider(hydro)
            if s.coupling_relaxation not in ("none", "aitken"):
                raise ValueError("coupling_relaxation must be 'none' or 'aitken'")
        self.p, self.s, self.hydro = p, s, hydro
        self.P = compile_params(p, external=hydro is not None)
        self.work = make_work(p.n_lines, p.segments)
        self.dt = choose_dt(p, s)
        self.alpha = alpha_parameters(s.rho_inf)
        if start is None:
            self.statics = compute_statics(p) if statics is None else statics
            start = initial_state(p, s, self.statics)
        else:
            self.statics = statics
            start = copy_state(start)
        # positions, velocities and wake of the start; the accelerations are computed below and the
        # slow memory starts afresh (a checkpoint restores both: simulate._run_stepper)
        self.S = State(start.r, start.v, np.zeros_like(start.r), start.R, start.V, np.zeros(BODY_DOF), start.wk,
                       np.zeros(N_WAKE_ACC), initial_daf(p))
        self._t0 = float(t0)
        self._k = 0  # whole steps of the default dt taken (t = t0 + k dt while only those are taken)
        self._t = float(t0)
        self.lock_wake = hydro is not None or p.hydro_model != "wake2dof"
        self.n_substeps = 0  # steps that had to be sub-stepped
        self.coupling_iterations = 0  # provider.force calls during steps
        self._Apres = np.zeros(BODY_DOF)
        # coupling predictor memory: (body acceleration at the start of the last accepted coupled
        # step, its length); None: no step yet, or the last one was split
        self.pred = None
        if hydro is not None:
            self.work.ext[EXT_MA:EXT_MA + BODY_DOF * BODY_DOF] = np.asarray(hydro.added_mass, float).ravel()
            f, jac = hydro.force(self._t, self.dt, self._t, self.S.R.copy(), self.S.V.copy(), np.zeros(BODY_DOF))
            self._set_ext(f, jac, self.S.V)
        S = self.S
        accelerations(self.P, S.r, S.v, S.R, S.V, S.wk, S.daf, self._t, self.work, S.a, S.A, S.wa, False,
                      self.lock_wake)

    # ---- state ------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Current time [s]."""
        return self._t

    @property
    def state(self) -> State:
        """A copy of the full state at :attr:`t`."""
        return copy_state(self.S)

    # ---- stepping ---------------------------------------------------------------------------
    def step(self, dt: float | None = None) -> State:
        """Advance by ``dt`` [s] (default: the run's step :func:`choose_dt`); returns the new state.

        Raises :class:`SolverError` when the step fails even when sub-stepped.
        """
        h = self.dt if dt is None else float(dt)
        t = self._t
        if self.hydro is None:
            s = self.s
            sub = implicit_step(self.P, self.S, t, h, self.alpha, False, self.lock_wake, s.newton_tol, s.max_newton,
                                self.work, self._Apres)
            if sub < 0:
                raise SolverError(STATUS_REASON[NEWTON], t)
            self.n_substeps += sub
        else:
            if not self._coupled_try(t, h):
                self.n_substeps += 1
                self._bisect(t, h, 1)
                self.pred = None
            update_daf(self.P, self.S.daf, self.S.R[1], h)
        # keep t exactly t0 + k dt for whole default steps (as run_implicit does)
        if dt is None and self._t == self._t0 + self._k * self.dt:
            self._k += 1
            self._t = self._t0 + self._k * self.dt
        else:
            self._t = t + h
            self._t0, self._k = self._t, 0
        return self.state

    def _bisect(self, t: float, h: float, depth: int) -> None:
        if depth > MAX_HALVINGS:
            raise SolverError("coupled step did not converge even when split into 64 sub-steps "
                              "(Newton or coupling iteration)", t)
        for j in range(2):
            tj = t + j * 0.5 * h
            if not self._coupled_try(tj, 0.5 * h):
                self._bisect(tj, 0.5 * h, depth + 1)

    def _set_ext(self, f, jac, vel) -> None:
        ext = self.work.ext
        f = np.asarray(f, float).reshape(BODY_DOF)
        jac = np.asarray(jac, float).reshape(BODY_DOF, BODY_DOF)
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(jac))):
            raise SolverError("hydro provider returned a non-finite force or Jacobian", self._t)
        ext[EXT_F:EXT_F + BODY_DOF] = f
        ext[EXT_J:EXT_J + BODY_DOF * BODY_DOF] = jac.ravel()
        ext[EXT_V:EXT_V + BODY_DOF] = vel

    def _coupled_try(self, t: float, h: float) -> bool:
        """One strongly coupled step t -> t + h; commits and returns True when converged."""
        am, af, beta, gamma = self.alpha
        s = self.s
        R0, V0, A0 = self.S.R.copy(), self.S.V.copy(), self.S.A.copy()
        pred = self.pred
        if pred is not None and pred[1] == h:
            # predictor a_{n+1} = 2 a_n - a_{n-1} (linear extrapolation over the last step of the
            # same length) in the Newmark updates: a better first iterate only; the step is
            # accepted by the same test as below, so the result is the same to coupling_tol, in
            # ~1 flow advance per step instead of ~2 (docs/cfd.md section 4)
            A1 = 2.0 * A0 - pred[0]
            R1 = R0 + h * V0 + h * h * ((0.5 - beta) * A0 + beta * A1)
            V1 = V0 + h * ((1.0 - gamma) * A0 + gamma * A1)
            x = np.concatenate([(1 - af) * R1 + af * R0, (1 - af) * V1 + af * V0, (1 - af) * A1 + af * A0])
        else:
            # predictor a_{n+1} = a_n in the Newmark updates (Chung & Hulbert 1993 eqs. 2-3)
            R1 = R0 + h * V0 + h * h * 0.5 * A0
            V1 = V0 + h * A0
            x = np.concatenate([(1 - af) * R1 + af * R0, (1 - af) * V1 + af * V0, A0])
        B = BODY_DOF  # x = (R, V, A) of the body at the alpha level, B entries each
        scale = np.repeat(np.array([1.0, h, h * h]), B)
        ta = t + (1.0 - af) * h
        omega = float(s.coupling_omega)
        res_old = None
        for _ in range(s.max_coupling):
            self.coupling_iterations += 1
            f, jac = self.hydro.force(t, h, ta, x[0:B].copy(), x[B:2 * B].copy(), x[2 * B:3 * B].copy())
            self._set_ext(f, jac, x[B:2 * B])
            trial = copy_state(self.S)
            if not galpha_step(self.P, trial, t, h, self.alpha, False, True, s.newton_tol, s.max_newton, self.work,
                               self._Apres):
                return False
            R, V, A = trial.R, trial.V, trial.A
            xn = np.concatenate([(1 - af) * R + af * R0, (1 - af) * V + af * V0, (1 - af) * A + af * A0])
            res = xn - x
            if not np.all(np.isfinite(res)):
                return False
            if np.max(np.abs(res) * scale) < s.coupling_tol:
                for x, y in zip(self.S, trial):
                    x[...] = y
                self.hydro.accept(t + h, R.copy(), V.copy(), A.copy())
                self.pred = (A0, h)
                return True
            if s.coupling_relaxation == "aitken" and res_old is not None:
                d = (res - res_old) * scale
                dd = float(d @ d)
                if dd > 0.0:
                    omega = -omega * float((res_old * scale) @ d) / dd
            res_old = res
            x = x + omega * res
        return False
