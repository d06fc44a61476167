"""Compiled time integrators of the coupled cable + AUV + wake system.

Two integrators share the force kernels of :mod:`moorsweep.core.kernels`:

* ``explicit``: classical RK4 on the first-order system, the cross-check reference.  Its step is
  bound by the cable's axial waves (dt <= 2.6/|lambda|max, :meth:`SystemParams.explicit_dt_limit`).
* ``implicit``: generalised-alpha (Chung & Hulbert 1993, J. Appl. Mech. 60, 371) on the
  second-order system, Newton on the accelerations of all nodes, the AUV and the wake
  variables.  Each line's Jacobian is block-tridiagonal (2x2 blocks) and is eliminated by the
  block Thomas algorithm; the lines meet only in the (BODY_DOF + 2)-square AUV+wake block, 4x4 for
  the 2-DOF slice (Schur complement).
  Its step is set by accuracy, not by the axial stiffness.  A step whose Newton iteration fails
  is retried as 2, 4, ... 64 sub-steps.

The same generalised-alpha step with zero start velocity and backward-Euler parameters is the
pseudo-transient continuation used by :mod:`moorsweep.core.statics` for equilibria.

Layout of the wake vector ``wk``: (q, dq/dt, p, dp/dt); ``wa``: (d2q/dt2, d2p/dt2).

Arguments: ``P`` the parameters (:class:`moorsweep.core.model.Params`), ``S`` the state of the
implicit integrator (:class:`State`), ``W`` the scratch arrays (:class:`Work`), ``ga`` the
generalised-alpha parameters (:class:`GAlpha`), ``daf`` the drag-amplification memory.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from moorsweep.core.kernels import (
    body_hydro, body_seabed, body_totals, line_forces, solve2, sync_phase_update, update_daf, wake_rhs,
)
from typing import NamedTuple

from moorsweep.core.model import BODY_DOF, HM_SYNC, HM_WAKE2DOF, LINE_DX, LINE_DY, N_EXT, N_WAKE_ACC, State
from moorsweep.core.outputs import (  # noqa: F401  (N_OUT, OUT_COLUMNS re-exported)
    COL_FCX, COL_FCY, COL_FHX, COL_FHY, COL_P, COL_Q, COL_SLACK, COL_T, COL_TMAX, COL_VX, COL_VY, COL_X, COL_Y, N_OUT,
    OUT_COLUMNS,
)

_CACHE = True
# The named steps of the generalised-alpha step (ga_*) are inlined at the numba IR level
# (inline="always"), which is a little faster than separate calls.  The compiled
# functions use numpy's error model (a division by zero gives inf/nan, which the run's
# divergence check reports, instead of a branch before every division): 6 % faster, results
# otherwise bit for bit the same.
# What the hot loop pays besides arithmetic is numba's reference counting: every array argument
# of a call (each array field of a NamedTuple argument too) costs an atomic increment and
# decrement unless numba can prune them, which it does only in a function whose array arguments
# are neither first nor last used inside a branch, with no early return, no temporary array, no
# array view and no call that LLVM does not inline (line_forces, body_hydro, body_totals,
# block_thomas, solve4, wake_rhs are free of them; check with ``inspect_llvm()`` and count
# ``NRT_incref``).  Hence Params keeps its per-line properties in one array and block_thomas
# allocates nothing: about 145 increments per time step on the paper case (139 before the water
# and the body became data; ``python benchmarks/refcounts.py`` counts them with NUMBA_DEBUG_NRT=1,
# which prints each one).  The same holds for a function inlined by LLVM: the water's functions
# (kernels.current_at, current_profile) read every field of P before any branch for that reason.

# status codes returned by the compiled loops
OK, NAN, STRAIN, NEWTON = 0, 1, 2, 3

# unknowns of the reduced Newton system after the lines' elimination: the body's accelerations
# (BODY_DOF) and the wake oscillators' (N_WAKE_ACC), in that order (ga_body_block, solve4)
N_BLOCK = BODY_DOF + N_WAKE_ACC
# wake state wk: (q, dq/dt, p, dp/dt)
N_WAKE = 2 * N_WAKE_ACC
STATUS_REASON = {
    NAN: "non-finite state (NaN/inf): the integration diverged",
    STRAIN: "runaway cable strain (> max strain limit): the integration diverged",
    NEWTON: "Newton iteration did not converge even with 64 sub-steps",
}


class Work(NamedTuple):
    """Scratch arrays of the compiled kernels (:func:`make_work`); contents are overwritten by
    every force evaluation.  F, M: node forces [N] and mass matrices [kg]; Ks, Ds: segment
    stiffness / damping Jacobians; Kn, Cn: node-local Jacobians; T: segment tensions [N]; Fh,
    dFdV, dFdw: AUV hydrodynamic force and its Jacobians; ext: external hydro input
    (model.EXT_*); Mb, Fb: slice mass matrix [kg] and force [N]."""

    F: np.ndarray
    M: np.ndarray
    Ks: np.ndarray
    Ds: np.ndarray
    Kn: np.ndarray
    Cn: np.ndarray
    T: np.ndarray
    Fh: np.ndarray
    dFdV: np.ndarray
    dFdw: np.ndarray
    ext: np.ndarray
    Mb: np.ndarray
    Fb: np.ndarray


def make_work(nl: int, N: int) -> Work:
    """Scratch arrays for a system with ``nl`` lines of ``N`` segments."""
    return Work(F=np.zeros((nl, N + 1, 2)), M=np.zeros((nl, N + 1, 2, 2)), Ks=np.zeros((nl, N, 2, 2)),
                Ds=np.zeros((nl, N, 2, 2)), Kn=np.zeros((nl, N + 1, 2, 2)), Cn=np.zeros((nl, N + 1, 2, 2)),
                T=np.zeros((nl, N)), Fh=np.zeros(BODY_DOF), dFdV=np.zeros((BODY_DOF, BODY_DOF)),
                dFdw=np.zeros((BODY_DOF, N_WAKE_ACC)), ext=np.zeros(N_EXT), Mb=np.zeros((BODY_DOF, BODY_DOF)),
                Fb=np.zeros(BODY_DOF))


class GAlpha(NamedTuple):
    """Generalised-alpha parameters (:func:`alpha_parameters`) [-]."""

    am: float
    af: float
    beta: float
    gamma: float


@njit(cache=_CACHE, inline="always", error_model="numpy")
def _no(n):
    """False, typed as a plain bool (n >= 0 is a count): a flag written as the constant True/False in a
    compiled caller is typed Literal[bool] and compiles the callee once per value (docs/startup.md)."""
    return n < 0


@njit(cache=_CACHE, error_model="numpy")
def forces_at(P, r, v, R, V, wk, daf, t, W):
    """Put every fairlead node on the AUV, at its attachment point ``R + (dx, dy)`` (the slice
    translates without rotating: the fairlead moves with the centre's velocity), then cable and
    AUV hydrodynamic forces; max strain."""
    N = r.shape[1] - 1
    for li in range(r.shape[0]):
        r[li, N, 0] = R[0] + P.line[LINE_DX, li]
        r[li, N, 1] = R[1] + P.line[LINE_DY, li]
        v[li, N, 0] = V[0]
        v[li, N, 1] = V[1]
    emax = line_forces(P, r, v, t, W.F, W.M, W.Ks, W.Ds, W.Kn, W.Cn, W.T, _no(N))
    body_hydro(P, R, V, wk, daf, t, W.Fh, W.dFdV, W.dFdw, W.ext)
    return emax


@njit(cache=_CACHE, error_model="numpy")
def accelerations(P, r, v, R, V, wk, daf, t, W, ar, aR, aw, lock_body, lock_wake):
    """Accelerations of every node, the AUV and the wake variables at one state.

    The AUV acceleration is solved first (it depends on q, not on q''), then the wake
    oscillators take it as their forcing (Facchinetti et al. 2004's acceleration coupling; no implicit loop).
    Returns the largest cable strain [-].
    """
    nl = r.shape[0]
    N = r.shape[1] - 1
    emax = forces_at(P, r, v, R, V, wk, daf, t, W)
    F, M, Mb, Fb = W.F, W.M, W.Mb, W.Fb
    body_totals(P, F, M, W.Fh, Mb, Fb, R, V, W.ext)
    if lock_body:
        aR[0] = 0.0
        aR[1] = 0.0
    elif P.fix_x > 0:
        aR[0] = 0.0
        aR[1] = Fb[1] / Mb[1, 1]
    else:
        aR[0], aR[1] = solve2(Mb, Fb[0], Fb[1])
    for li in range(nl):
        ar[li, 0, 0] = 0.0
        ar[li, 0, 1] = 0.0
        for i in range(1, N):
            ar[li, i, 0], ar[li, i, 1] = solve2(M[li, i], F[li, i, 0], F[li, i, 1])
        ar[li, N, 0] = aR[0]
        ar[li, N, 1] = aR[1]
    if lock_wake:
        aw[0] = 0.0
        aw[1] = 0.0
    else:
        gq, gp, _a, _b, _c, _d = wake_rhs(P, R, wk, t)
        aw[0] = gq + P.a_y / P.body_d * aR[1]
        aw[1] = (gp + P.a_x / P.body_d * aR[0]) if P.inline > 0 else 0.0
    return emax


@njit(cache=_CACHE, error_model="numpy")
def _record_forces(P, W, k, out, tens):
    """Output columns Fc_x, Fc_y, Fh_x, Fh_y, T_max, slack and ``tens[k]`` from the forces now in
    ``W`` (cable forces on the slice, slice fraction applied)."""
    F, T, Fh = W.F, W.T, W.Fh
    nl = F.shape[0]
    N = F.shape[1] - 1
    f = P.frac
    fcx = 0.0
    fcy = 0.0
    tmax = 0.0
    slack = 0.0
    for li in range(nl):
        fcx += f * F[li, N, 0]
        fcy += f * F[li, N, 1]
        tens[k, li] = T[li, N - 1]
        if T[li, N - 1] <= 0.0:
            slack = 1.0
        for s in range(N):
            if T[li, s] > tmax:
                tmax = T[li, s]
    out[k, COL_FCX] = fcx
    out[k, COL_FCY] = fcy
    out[k, COL_FHX] = Fh[0]
    out[k, COL_FHY] = Fh[1]
    out[k, COL_TMAX] = tmax
    out[k, COL_SLACK] = slack


@njit(cache=_CACHE, error_model="numpy")
def record(P, r, v, R, V, wk, daf, t, k, W, out, tens):
    """Store output sample k: t, X, Y, VX, VY, Fc_x, Fc_y, Fh_x, Fh_y, q, p, T_max, slack.

    ``tens[k, l]`` receives the elastic tension of line l's top (fairlead) segment [N].
    Cable forces are those the cables exert on the slice (slice fraction applied), evaluated at
    the state given.  Returns the largest strain.  (The implicit integrator overwrites the force
    columns with :func:`alpha_force_row` values, see there.)
    """
    emax = forces_at(P, r, v, R, V, wk, daf, t, W)
    _record_forces(P, W, k, out, tens)
    out[k, COL_T] = t
    out[k, COL_X] = R[0]
    out[k, COL_Y] = R[1]
    out[k, COL_VX] = V[0]
    out[k, COL_VY] = V[1]
    out[k, COL_Q] = wk[0]
    out[k, COL_P] = wk[2]
    return emax


@njit(cache=_CACHE, error_model="numpy")
def force_row(k, out, tens, row):
    """The force columns of output sample k (Fc_x, Fc_y, Fh_x, Fh_y, T_max, slack, then the
    fairlead tension of every line) as one row."""
    row[0] = out[k, COL_FCX]
    row[1] = out[k, COL_FCY]
    row[2] = out[k, COL_FHX]
    row[3] = out[k, COL_FHY]
    row[4] = out[k, COL_TMAX]
    row[5] = out[k, COL_SLACK]
    for li in range(tens.shape[1]):
        row[6 + li] = tens[k, li]


@njit(cache=_CACHE, error_model="numpy")
def alpha_force_row(P, W, scratch_out, scratch_tens, row):
    """The forces still in ``W`` after an implicit step, i.e. at its alpha level t_{n+1} - af dt
    where the balance M a_{n+1-am} = F_{n+1-af} holds (Chung & Hulbert 1993 eq. 4), as a
    :func:`force_row`."""
    k = scratch_out.shape[0] - 1  # 0, typed int64 (a literal 0 would compile a second copy)
    _record_forces(P, W, k, scratch_out, scratch_tens)
    force_row(k, scratch_out, scratch_tens, row)


@njit(cache=_CACHE, error_model="numpy")
def put_alpha_forces(k, out, tens, cur, prev, w):
    """Force columns of sample k from alpha-level rows, carried to the end of the step:
    ``F(t_{n+1}) = cur + w (cur - prev)`` (linear through the previous alpha level, or through the
    start state for the first step; ``w = af`` or ``af / (1 - af)``), O(dt^2) like the state.

    Why: with stiff cables (EA 1e9-1e10 N) the end-of-step state carries the unresolved axial
    modes, which the scheme only damps by rho_inf per step; forces re-evaluated there chatter
    (peak tension 12x, mean body balance 43 % off at 1e10 N).  At the alpha level such a mode
    (d_{n+1} = -rho_inf d_n) cancels exactly, (1 - af)(-rho_inf) + af = 0 for
    af = rho_inf/(1 + rho_inf), and so it does in any combination of alpha-level values; the
    extrapolation removes the af dt lag of the alpha level.  The slack flag is the alpha level's;
    tensions are kept >= 0.
    """
    vals = cur + w * (cur - prev)
    out[k, COL_FCX] = vals[0]
    out[k, COL_FCY] = vals[1]
    out[k, COL_FHX] = vals[2]
    out[k, COL_FHY] = vals[3]
    out[k, COL_TMAX] = max(vals[4], 0.0)
    out[k, COL_SLACK] = cur[5]
    for li in range(tens.shape[1]):
        tens[k, li] = max(vals[6 + li], 0.0)




@njit(cache=_CACHE, error_model="numpy")
def _snapshot(r, T, j, snap_r, snap_T):
    nl = r.shape[0]
    N = r.shape[1] - 1
    for li in range(nl):
        for i in range(N + 1):
            snap_r[j, li, i, 0] = r[li, i, 0]
            snap_r[j, li, i, 1] = r[li, i, 1]
            # node tension: mean of the adjacent segments' tensions
            if i == 0:
                snap_T[j, li, i] = T[li, 0]
            elif i == N:
                snap_T[j, li, i] = T[li, N - 1]
            else:
                snap_T[j, li, i] = 0.5 * (T[li, i - 1] + T[li, i])


@njit(cache=_CACHE, error_model="numpy")
def _bad(R, V, wk, emax, strain_limit):
    for a in range(BODY_DOF):
        if not (np.isfinite(R[a]) and np.isfinite(V[a])):
            return NAN
    for a in range(N_WAKE):
        if not np.isfinite(wk[a]):
            return NAN
    if not np.isfinite(emax):
        return NAN
    if emax > strain_limit:
        return STRAIN
    return OK


@njit(cache=_CACHE, error_model="numpy")
def run_explicit(P, r, v, R, V, wk, daf, t0, dt, nsteps, out_every, snap_every, strain_limit,
                 W, out, tens, snap_r, snap_T):
    """Integrate ``nsteps`` RK4 steps of size ``dt`` [s] from the given state (modified in place).

    Records an output sample every ``out_every`` steps (and at step 0) and a cable snapshot
    every ``snap_every`` steps.  Returns (status, time of failure).
    """
    nl = r.shape[0]
    N = r.shape[1] - 1
    n = nl * (N + 1) * 2
    iR = 2 * n  # layout of y: node positions, node velocities, R, V, wk
    iV = iR + BODY_DOF
    iw = iV + BODY_DOF
    ny = iw + N_WAKE
    y = np.empty(ny)
    y0 = np.empty(ny)
    acc = np.empty(ny)
    kk = np.empty(ny)
    ar = np.zeros((nl, N + 1, 2))
    aR = np.zeros(BODY_DOF)
    aw = np.zeros(N_WAKE_ACC)
    # pack
    y[:n] = r.ravel()
    y[n:2 * n] = v.ravel()
    y[iR:iV] = R
    y[iV:iw] = V
    y[iw:ny] = wk
    t = t0
    # np.int64(0), not 0: numba types a literal 0 as Literal[int](0) on its first pass through the loop
    # and compiles record/_snapshot/force_row/put_alpha_forces once more for it
    k_out = np.int64(0)
    k_snap = np.int64(0)
    for step in range(nsteps + 1):
        rr = y[:n].reshape((nl, N + 1, 2))
        vv = y[n:2 * n].reshape((nl, N + 1, 2))
        RR = y[iR:iV]
        VV = y[iV:iw]
        ww = y[iw:ny]
        if step % out_every == 0:
            emax = record(P, rr, vv, RR, VV, ww, daf, t, k_out, W, out, tens)
            k_out += 1
            st = _bad(RR, VV, ww, emax, strain_limit)
            if st != OK:
                return st, t
        if step % snap_every == 0:
            line_forces(P, rr, vv, t, W.F, W.M, W.Ks, W.Ds, W.Kn, W.Cn, W.T, False)
            _snapshot(rr, W.T, k_snap, snap_r, snap_T)
            k_snap += 1
        if step == nsteps:
            break
        y0[:] = y
        acc[:] = 0.0
        for stage in range(4):
            if stage == 0:
                ts = t
            elif stage < 3:
                ts = t + 0.5 * dt
            else:
                ts = t + dt
            rr = y[:n].reshape((nl, N + 1, 2))
            vv = y[n:2 * n].reshape((nl, N + 1, 2))
            RR = y[iR:iV]
            VV = y[iV:iw]
            ww = y[iw:ny]
            lock_wake = P.hydro_model != HM_WAKE2DOF
            accelerations(P, rr, vv, RR, VV, ww, daf, ts, W, ar, aR, aw, False, lock_wake)
            # derivative kk
            kk[:n] = vv.ravel()
            for li in range(nl):
                kk[(li * (N + 1)) * 2] = 0.0
                kk[(li * (N + 1)) * 2 + 1] = 0.0
            kk[n:2 * n] = ar.ravel()
            for c in range(BODY_DOF):
                kk[iR + c] = VV[c]
                kk[iV + c] = aR[c]
            for j in range(N_WAKE_ACC):
                kk[iw + 2 * j] = ww[2 * j + 1]
                kk[iw + 2 * j + 1] = aw[j]
            wgt = 1.0 if (stage == 0 or stage == 3) else 2.0
            acc += wgt * kk
            if stage < 2:
                y[:] = y0 + 0.5 * dt * kk
            elif stage == 2:
                y[:] = y0 + dt * kk
        y[:] = y0 + dt / 6.0 * acc
        update_daf(P, daf, y[iR + 1], dt)
        # the sync phase from the end velocity and the last stage's acceleration (at t + dt)
        if P.hydro_model == HM_SYNC:
            sync_phase_update(P, daf, y[iR:iV], y[iV:iw], aR, t + dt, dt)
        t = t0 + (step + 1) * dt
    # unpack final state
    r[:] = y[:n].reshape((nl, N + 1, 2))
    v[:] = y[n:2 * n].reshape((nl, N + 1, 2))
    R[:] = y[iR:iV]
    V[:] = y[iV:iw]
    wk[:] = y[iw:ny]
    return OK, t


# ----------------------------------------------------------------------------------------
# implicit generalised-alpha
# ----------------------------------------------------------------------------------------


def alpha_parameters(rho_inf: float) -> GAlpha:
    """(alpha_m, alpha_f, beta, gamma) of Chung & Hulbert (1993) for spectral radius rho_inf.

    ``alpha_m = (2 rho_inf - 1)/(rho_inf + 1)``, ``alpha_f = rho_inf/(rho_inf + 1)`` (eq. 25),
    ``gamma = 1/2 - alpha_m + alpha_f`` (eq. 17, second-order accuracy) and
    ``beta = (1 - alpha_m + alpha_f)^2 / 4`` (their choice that maximises the high-frequency
    dissipation at a given rho_inf).
    """
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    return GAlpha(am, af, beta, gamma)


@njit(cache=_CACHE, error_model="numpy")
def solve4(A, b):
    """Solve the N_BLOCK x N_BLOCK (4 x 4: body + wake) system A x = b in place (x goes to ``b``,
    ``A`` is overwritten): Gaussian elimination with partial pivoting, as LAPACK's dgesv, without
    its call and copies (and its 2.8-6.6 s of compiling under numba; docs/startup.md).  The size is
    the compile-time constant, so the loops are as unrolled as with a literal 4."""
    n = N_BLOCK
    for k in range(n):
        p = k
        amax = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > amax:
                amax = abs(A[i, k])
                p = i
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
        piv = A[k, k]
        for i in range(k + 1, n):
            m = A[i, k] / piv
            if m != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= m * A[k, j]
                b[i] -= m * b[k]
    for k in range(n - 1, -1, -1):
        acc = b[k]
        for j in range(k + 1, n):
            acc -= A[k, j] * b[j]
        b[k] = acc / A[k, k]


@njit(cache=_CACHE, error_model="numpy")
def block_thomas(Dg, Up, Lo, B, X, li, Cp):
    """Solve a block-tridiagonal system with 2x2 blocks and several right-hand sides.

    ``Dg[i]`` diagonal, ``Up[i]`` = block (i, i+1), ``Lo[i]`` = block (i+1, i); ``B`` (n, 2, m)
    right-hand sides; the solution goes to ``X[li]`` (X: (n_lines, n, 2, m)); ``Cp`` (n, 2, 2)
    scratch.  No pivoting: the iteration matrix of the implicit step is dominated by its mass and
    stiffness diagonal.  No allocation and no array view inside (2x2 blocks as scalars): it runs
    for every line in every Newton iteration, and each temporary array costs an allocation and
    atomic reference counts.
    """
    n = Dg.shape[0]
    m = B.shape[2]
    for i in range(n):
        d00 = Dg[i, 0, 0]
        d01 = Dg[i, 0, 1]
        d10 = Dg[i, 1, 0]
        d11 = Dg[i, 1, 1]
        if i > 0:
            d00 -= Lo[i - 1, 0, 0] * Cp[i - 1, 0, 0] + Lo[i - 1, 0, 1] * Cp[i - 1, 1, 0]
            d01 -= Lo[i - 1, 0, 0] * Cp[i - 1, 0, 1] + Lo[i - 1, 0, 1] * Cp[i - 1, 1, 1]
            d10 -= Lo[i - 1, 1, 0] * Cp[i - 1, 0, 0] + Lo[i - 1, 1, 1] * Cp[i - 1, 1, 0]
            d11 -= Lo[i - 1, 1, 0] * Cp[i - 1, 0, 1] + Lo[i - 1, 1, 1] * Cp[i - 1, 1, 1]
        det = d00 * d11 - d01 * d10
        i00 = d11 / det
        i01 = -d01 / det
        i10 = -d10 / det
        i11 = d00 / det
        if i < n - 1:
            for b in range(2):
                Cp[i, 0, b] = i00 * Up[i, 0, b] + i01 * Up[i, 1, b]
                Cp[i, 1, b] = i10 * Up[i, 0, b] + i11 * Up[i, 1, b]
        for c in range(m):
            t0 = B[i, 0, c]
            t1 = B[i, 1, c]
            if i > 0:
                t0 -= Lo[i - 1, 0, 0] * X[li, i - 1, 0, c] + Lo[i - 1, 0, 1] * X[li, i - 1, 1, c]
                t1 -= Lo[i - 1, 1, 0] * X[li, i - 1, 0, c] + Lo[i - 1, 1, 1] * X[li, i - 1, 1, c]
            X[li, i, 0, c] = i00 * t0 + i01 * t1
            X[li, i, 1, c] = i10 * t0 + i11 * t1
    for i in range(n - 2, -1, -1):
        for a in range(2):
            for c in range(m):
                X[li, i, a, c] -= Cp[i, a, 0] * X[li, i + 1, 0, c] + Cp[i, a, 1] * X[li, i + 1, 1, c]


@njit(cache=_CACHE, inline="always", error_model="numpy")
def newmark(d0, v0, a0, an, dt, c1, c2, beta, gamma):
    """Newmark updates of one coordinate (Chung & Hulbert 1993 eqs. 2-3), with c1 = dt^2 (1/2 - beta)
    and c2 = dt (1 - gamma): returns (d_{n+1}, v_{n+1}) from (d_n, v_n, a_n) and a_{n+1}."""
    return d0 + dt * v0 + c1 * a0 + dt * dt * beta * an, v0 + c2 * a0 + dt * gamma * an


@njit(cache=_CACHE, inline="always", error_model="numpy")
def ga_predict(a0, A0, wa0, lock_body, lock_wake, Apres):
    """Predictor: start values of the unknown accelerations at t_{n+1}.

    The Newton unknowns of the step are the accelerations a_{n+1} (Chung & Hulbert 1993 take
    the displacement form; with eqs. (2)-(3) the two are equivalent).  Start: a_{n+1} = a_n for
    the nodes, the body and the wake, the constant-acceleration predictor; a held or forced body
    starts (and stays) at its prescribed ``Apres``; locked wake variables at 0.  Returns copies
    (an, An, wan).
    """
    an = a0.copy()
    An = A0.copy()
    wan = wa0.copy()
    if lock_body:
        An[0] = Apres[0]
        An[1] = Apres[1]
    if lock_wake:
        wan[0] = 0.0
        wan[1] = 0.0
    return an, An, wan


@njit(cache=_CACHE, inline="always", error_model="numpy")
def ga_alpha_state(P, r0, v0, a0, an, R0, V0, A0, An, wk0, wa0, wan, dt, af, beta, gamma, ra, va, Ra, Va, wka):
    """Positions and velocities at t_{n+1-alpha_f} from the acceleration iterate a_{n+1}.

    Newmark updates (Chung & Hulbert 1993 eqs. 2-3):
    ``d_{n+1} = d_n + dt v_n + dt^2 [(1/2 - beta) a_n + beta a_{n+1}]``,
    ``v_{n+1} = v_n + dt [(1 - gamma) a_n + gamma a_{n+1}]``; then the alpha level of eq. (5):
    ``d_{n+1-af} = (1 - af) d_{n+1} + af d_n`` and the same for v.  For every internal node, the
    AUV (every fairlead node at its attachment point ``R + (dx, dy)``, with the AUV's velocity)
    and the wake variables; anchors stay put.
    """
    nl = r0.shape[0]
    N = r0.shape[1] - 1
    c1 = dt * dt * (0.5 - beta)
    c2 = dt * (1.0 - gamma)
    for li in range(nl):
        for i in range(1, N):
            for c in range(2):
                xn1, vn1 = newmark(r0[li, i, c], v0[li, i, c], a0[li, i, c], an[li, i, c], dt, c1, c2, beta, gamma)
                ra[li, i, c] = (1.0 - af) * xn1 + af * r0[li, i, c]
                va[li, i, c] = (1.0 - af) * vn1 + af * v0[li, i, c]
        for c in range(2):
            ra[li, 0, c] = r0[li, 0, c]
            va[li, 0, c] = 0.0
    for c in range(BODY_DOF):
        xn1, vn1 = newmark(R0[c], V0[c], A0[c], An[c], dt, c1, c2, beta, gamma)
        Ra[c] = (1.0 - af) * xn1 + af * R0[c]
        Va[c] = (1.0 - af) * vn1 + af * V0[c]
    for j in range(N_WAKE_ACC):
        xn1, vn1 = newmark(wk0[2 * j], wk0[2 * j + 1], wa0[j], wan[j], dt, c1, c2, beta, gamma)
        wka[2 * j] = (1.0 - af) * xn1 + af * wk0[2 * j]
        wka[2 * j + 1] = (1.0 - af) * vn1 + af * wk0[2 * j + 1]
    for li in range(nl):
        ra[li, N, 0] = Ra[0] + P.line[LINE_DX, li]
        ra[li, N, 1] = Ra[1] + P.line[LINE_DY, li]
        va[li, N, 0] = Va[0]
        va[li, N, 1] = Va[1]


@njit(cache=_CACHE, inline="always", error_model="numpy")
def ga_body_block(P, An, A0, wan, wa0, am, ck, cc, lock_body, lock_wake, Ks, Ds, Kn, Cn, Mb, Fb,
                  dFdV, dFdw, gq, gp, dq, dqd, dp, dpd, Jb, rb, Ra, Va):
    """The AUV + wake rows (X, Y, q, p) of the Newton system: Jacobian ``Jb`` and ``rb = -G``.

    Residual of the alpha-level balance (Chung & Hulbert 1993 eq. 4, with eq. 5's
    ``a_{n+1-am} = (1 - am) a_{n+1} + am a_n``): ``G = M a_{n+1-am} - F(d_{n+1-af}, v_{n+1-af},
    t_{n+1-af})`` for the slice (its mass matrix and force from :func:`body_totals`, the
    fairlead nodes' share included), and for the wake ``q_{n+1-am} - (A_y/D) Y_{n+1-am} - G_q``
    (and p, in-line).  Its derivative with respect to a_{n+1}: ``(1 - am) M - ck K - cc C`` with
    ``ck = (1 - af) beta dt^2`` and ``cc = (1 - af) gamma dt`` (chain rule through eqs. 2, 3, 5);
    K, C the force's position and velocity Jacobians (fairlead segment, node, drag, springs,
    wake lift, the hull's seabed contact at (Ra, Va)).  A locked body or wake gets identity rows
    and zero residuals.  The coupling to the
    lines' internal nodes is added by :func:`ga_line_elimination`.
    """
    nl = Ks.shape[0]
    N = Ks.shape[1]
    f = P.frac
    cm = 1.0 - am
    Ay = P.a_y / P.body_d
    Ax = P.a_x / P.body_d
    for x in range(N_BLOCK):
        rb[x] = 0.0
        for y in range(N_BLOCK):
            Jb[x, y] = 0.0
    AmX = cm * An[0] + am * A0[0]
    AmY = cm * An[1] + am * A0[1]
    if lock_body:
        Jb[0, 0] = 1.0
        Jb[1, 1] = 1.0
    else:
        rb[0] = -(Mb[0, 0] * AmX + Mb[0, 1] * AmY - Fb[0])
        rb[1] = -(Mb[1, 0] * AmX + Mb[1, 1] * AmY - Fb[1])
        for x in range(BODY_DOF):
            for y in range(BODY_DOF):
                kxy = 0.0
                cxy = dFdV[x, y]
                for li in range(nl):
                    kxy += f * (-Ks[li, N - 1, x, y] + Kn[li, N, x, y])
                    cxy += f * (-Ds[li, N - 1, x, y] + Cn[li, N, x, y])
                Jb[x, y] = cm * Mb[x, y] - ck * kxy - cc * cxy
            Jb[x, x] += ck * (P.kx if x == 0 else P.ky) + cc * (P.cx if x == 0 else P.cy)
            if not lock_wake:
                for j in range(N_WAKE_ACC):
                    Jb[x, BODY_DOF + j] = -ck * dFdw[x, j]
        _f, kbed, cbed = body_seabed(P, Ra, Va)  # dF_y/dy, dF_y/dv_y of the hull's seabed contact
        Jb[1, 1] -= ck * kbed + cc * cbed
    iq = BODY_DOF  # rows and columns of the wake accelerations q'', p''
    ip = BODY_DOF + 1
    if lock_wake:
        Jb[iq, iq] = 1.0
        Jb[ip, ip] = 1.0
    else:
        qm = cm * wan[0] + am * wa0[0]
        pm = cm * wan[1] + am * wa0[1]
        rb[iq] = -(qm - Ay * AmY - gq)
        Jb[iq, iq] = cm - ck * dq - cc * dqd
        Jb[iq, 1] = -cm * Ay
        if P.inline > 0:
            rb[ip] = -(pm - Ax * AmX - gp)
            Jb[ip, ip] = cm - ck * dp - cc * dpd
            Jb[ip, 0] = -cm * Ax
        else:
            Jb[ip, ip] = 1.0


@njit(cache=_CACHE, inline="always", error_model="numpy")
def ga_line_elimination(P, an, a0, am, ck, cc, lock_body, F, M, Ks, Ds, Kn, Cn, Dg, Up, Lo, Bm, Cp, Xs, Jb, rb):
    """Eliminate every line's internal nodes from the Newton system (Schur complement).

    Rows of node i: the alpha-level balance of Chung & Hulbert (1993) eq. 4,
    ``M_i a_{i,n+1-am} - F_i = 0``, differentiated as in :func:`ga_body_block`; a line couples
    only neighbouring nodes, so its block is tridiagonal with 2x2 blocks, and its last internal
    node couples to the AUV.  :func:`block_thomas` solves it for three right-hand sides (the
    residual, and the columns of the coupling to X and Y): ``Xs[l, k, :, 0]`` is node k's
    correction at a fixed body, ``Xs[l, k, :, 1:]`` its sensitivity to the body's correction.
    The fairlead rows of ``Jb``, ``rb`` receive the Schur complement (the slice carries
    ``slice_fraction`` of the fairlead node).
    """
    nl = F.shape[0]
    N = F.shape[1] - 1
    ni = N - 1
    f = P.frac
    cm = 1.0 - am
    if ni <= 0:
        return
    for li in range(nl):
        for k in range(ni):
            i = k + 1
            amx = cm * an[li, i, 0] + am * a0[li, i, 0]
            amy = cm * an[li, i, 1] + am * a0[li, i, 1]
            Bm[k, 0, 0] = -(M[li, i, 0, 0] * amx + M[li, i, 0, 1] * amy - F[li, i, 0])
            Bm[k, 1, 0] = -(M[li, i, 1, 0] * amx + M[li, i, 1, 1] * amy - F[li, i, 1])
            for x in range(2):
                Bm[k, x, 1] = 0.0
                Bm[k, x, 2] = 0.0
                for y in range(2):
                    kd = -Ks[li, i - 1, x, y] - Ks[li, i, x, y] + Kn[li, i, x, y]
                    cd = -Ds[li, i - 1, x, y] - Ds[li, i, x, y] + Cn[li, i, x, y]
                    Dg[k, x, y] = cm * M[li, i, x, y] - ck * kd - cc * cd
                    off = -ck * Ks[li, i, x, y] - cc * Ds[li, i, x, y]
                    if k < ni - 1:
                        Up[k, x, y] = off
                        Lo[k, x, y] = off
                    else:
                        # coupling of the last internal node to the AUV (columns X, Y)
                        Bm[k, x, 1 + y] = off
        block_thomas(Dg, Up, Lo, Bm, Xs, li, Cp)
        if not lock_body:
            # Schur complement into the AUV rows: J_b,node = f * (-ck Ks - cc Ds); the node's
            # coordinate y is the body's DOF y because d fairlead / d R = I (a translating body
            # with its attachment offsets constant; a rotating one adds d(Rot offset)/d theta)
            for x in range(2):
                for y in range(2):
                    cpl = -f * (ck * Ks[li, N - 1, x, y] + cc * Ds[li, N - 1, x, y])
                    rb[x] -= cpl * Xs[li, ni - 1, y, 0]
                    for z in range(2):
                        Jb[x, z] -= cpl * Xs[li, ni - 1, y, 1 + z]


@njit(cache=_CACHE, inline="always", error_model="numpy")
def ga_correct(P, an, An, wan, lock_body, lock_wake, Jb, rb, Xs):
    """Newton correction of the accelerations a_{n+1}: solve the reduced N_BLOCK x N_BLOCK (4x4) AUV + wake system,
    then back-substitute every line's internal nodes (``Xs`` from :func:`ga_line_elimination`).

    With ``fix_x`` the X row becomes ``A_X = 0`` (the 1-DOF rig).  Updates (an, An, wan) in place;
    returns (largest acceleration correction of body and nodes, largest wake correction).
    """
    nl = an.shape[0]
    ni = an.shape[1] - 2
    if P.fix_x > 0 and not lock_body:
        for y in range(N_BLOCK):
            Jb[0, y] = 0.0
        Jb[0, 0] = 1.0
        rb[0] = -An[0]
    solve4(Jb, rb)
    db = rb
    if lock_body:
        for c in range(BODY_DOF):
            db[c] = 0.0
    if lock_wake:
        for j in range(N_WAKE_ACC):
            db[BODY_DOF + j] = 0.0
    # max(|d0|, |d1|, ...) in this order (as the 2-DOF code always took it: a NaN is kept where it was)
    dmax = abs(db[0])
    for c in range(1, BODY_DOF):
        dmax = max(dmax, abs(db[c]))
    dw = abs(db[BODY_DOF])
    for j in range(1, N_WAKE_ACC):
        dw = max(dw, abs(db[BODY_DOF + j]))
    for c in range(BODY_DOF):
        An[c] += db[c]
    for j in range(N_WAKE_ACC):
        wan[j] += db[BODY_DOF + j]
    if ni > 0:
        for li in range(nl):
            for k in range(ni):
                for c in range(2):
                    dv = Xs[li, k, c, 0] - Xs[li, k, c, 1] * db[0] - Xs[li, k, c, 2] * db[1]
                    an[li, k + 1, c] += dv
                    if abs(dv) > dmax:
                        dmax = abs(dv)
    return dmax, dw


@njit(cache=_CACHE, inline="always", error_model="numpy")
def ga_accept(P, r, v, a, R, V, A, wk, wa, r0, v0, a0, R0, V0, A0, wk0, wa0, an, An, wan, dt, beta, gamma):
    """Accept the step: the state at t_{n+1} from the converged a_{n+1} by the Newmark updates
    (Chung & Hulbert 1993 eqs. 2-3), written in place; fairlead nodes follow the AUV, each at its
    attachment point ``R + (dx, dy)`` with the AUV's velocity and acceleration."""
    nl = r.shape[0]
    N = r.shape[1] - 1
    c1 = dt * dt * (0.5 - beta)
    c2 = dt * (1.0 - gamma)
    for li in range(nl):
        for i in range(1, N):
            for c in range(2):
                r[li, i, c], v[li, i, c] = newmark(r0[li, i, c], v0[li, i, c], a0[li, i, c], an[li, i, c], dt, c1, c2,
                                                   beta, gamma)
                a[li, i, c] = an[li, i, c]
    for c in range(BODY_DOF):
        R[c], V[c] = newmark(R0[c], V0[c], A0[c], An[c], dt, c1, c2, beta, gamma)
        A[c] = An[c]
    for j in range(N_WAKE_ACC):
        wk[2 * j], wk[2 * j + 1] = newmark(wk0[2 * j], wk0[2 * j + 1], wa0[j], wan[j], dt, c1, c2, beta, gamma)
        wa[j] = wan[j]
    for li in range(nl):
        r[li, N, 0] = R[0] + P.line[LINE_DX, li]
        r[li, N, 1] = R[1] + P.line[LINE_DY, li]
        for c in range(2):
            v[li, N, c] = V[c]
            a[li, N, c] = A[c]


@njit(cache=_CACHE, error_model="numpy")
def galpha_step(P, S, t, dt, ga, lock_body, lock_wake, tol, max_iter, W, Apres):
    """One generalised-alpha step from t to t + dt, in place on the state ``S`` (its ``daf``
    memory is read, not advanced: see :func:`implicit_step`).

    Chung & Hulbert (1993): parameters ``ga`` = (am, af, beta, gamma) from :func:`alpha_parameters`;
    Newton on a_{n+1} of the alpha-level balance (eq. 4) in named steps:
    :func:`ga_predict`, then per iteration :func:`ga_alpha_state` (eqs. 2-3, 5), the forces,
    :func:`ga_body_block`, :func:`ga_line_elimination`, :func:`ga_correct`; on convergence
    :func:`ga_accept` (eqs. 2-3).

    With ``lock_body`` the AUV's acceleration at t + dt is prescribed as ``Apres`` (zero for a
    held body; a forced motion otherwise) instead of solved for.

    On failure (no convergence) the state is left unchanged and False is returned.
    ``tol`` [m]: converged when the last Newton correction moves every position by less
    (``beta dt^2`` times the acceleration correction, eq. 2).
    """
    r, v, a, R, V, A, wk, wa, daf = S
    am, af, beta, gamma = ga
    F, M, Ks, Ds, Kn, Cn, T, Fh, dFdV, dFdw, ext, Mb, Fb = W
    nl = r.shape[0]
    N = r.shape[1] - 1
    ni = N - 1  # internal nodes per line
    # start values
    r0 = r.copy()
    v0 = v.copy()
    a0 = a.copy()
    R0 = R.copy()
    V0 = V.copy()
    A0 = A.copy()
    wk0 = wk.copy()
    wa0 = wa.copy()
    an, An, wan = ga_predict(a0, A0, wa0, lock_body, lock_wake, Apres)
    ra = np.empty_like(r)
    va = np.empty_like(v)
    Ra = np.empty(BODY_DOF)
    Va = np.empty(BODY_DOF)
    wka = np.empty(N_WAKE)
    Dg = np.empty((max(ni, 1), 2, 2))
    Up = np.empty((max(ni, 1), 2, 2))
    Lo = np.empty((max(ni, 1), 2, 2))
    Bm = np.empty((max(ni, 1), 2, 1 + BODY_DOF))
    Cp = np.empty((max(ni, 1), 2, 2))
    Xs = np.empty((nl, max(ni, 1), 2, 1 + BODY_DOF))
    Jb = np.empty((N_BLOCK, N_BLOCK))
    rb = np.empty(N_BLOCK)
    ck = (1.0 - af) * beta * dt * dt
    cc = (1.0 - af) * gamma * dt
    ta = t + (1.0 - af) * dt
    for it in range(max_iter):
        ga_alpha_state(P, r0, v0, a0, an, R0, V0, A0, An, wk0, wa0, wan, dt, af, beta, gamma, ra, va, Ra, Va, wka)
        line_forces(P, ra, va, ta, F, M, Ks, Ds, Kn, Cn, T, not _no(N))
        body_hydro(P, Ra, Va, wka, daf, ta, Fh, dFdV, dFdw, ext)
        body_totals(P, F, M, Fh, Mb, Fb, Ra, Va, ext)
        gq, gp, dq, dqd, dp, dpd = wake_rhs(P, Ra, wka, ta)
        ga_body_block(P, An, A0, wan, wa0, am, ck, cc, lock_body, lock_wake, Ks, Ds, Kn, Cn, Mb, Fb,
                      dFdV, dFdw, gq, gp, dq, dqd, dp, dpd, Jb, rb, Ra, Va)
        ga_line_elimination(P, an, a0, am, ck, cc, lock_body, F, M, Ks, Ds, Kn, Cn, Dg, Up, Lo, Bm, Cp, Xs, Jb, rb)
        dmax, dw = ga_correct(P, an, An, wan, lock_body, lock_wake, Jb, rb, Xs)
        if not np.isfinite(dmax):
            break
        if dt * dt * beta * dmax < tol and dt * dt * beta * dw < tol:
            ga_accept(P, r, v, a, R, V, A, wk, wa, r0, v0, a0, R0, V0, A0, wk0, wa0, an, An, wan, dt, beta, gamma)
            return True
    return False


@njit(cache=_CACHE, error_model="numpy")
def copy_state(S):
    """A deep copy of a :class:`~moorsweep.core.model.State` (compiled; callable from Python too)."""
    return State(S.r.copy(), S.v.copy(), S.a.copy(), S.R.copy(), S.V.copy(), S.A.copy(), S.wk.copy(),
               S.wa.copy(), S.daf.copy())


@njit(cache=_CACHE, error_model="numpy")
def _copy1(dst, src):
    """dst[:] = src for 1-D arrays (an explicit loop: numba's broadcasting setitem costs seconds
    of compiling, docs/startup.md)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@njit(cache=_CACHE, error_model="numpy")
def _copy3(dst, src):
    """dst[...] = src for 3-D arrays of the same shape (explicit loops, see :func:`_copy1`)."""
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            for k in range(src.shape[2]):
                dst[i, j, k] = src[i, j, k]


@njit(cache=_CACHE, error_model="numpy")
def restore_dyn(S, saved):
    """Copy the contents of ``saved`` into ``S`` (in place)."""
    _copy3(S.r, saved.r)
    _copy3(S.v, saved.v)
    _copy3(S.a, saved.a)
    _copy1(S.R, saved.R)
    _copy1(S.V, saved.V)
    _copy1(S.A, saved.A)
    _copy1(S.wk, saved.wk)
    _copy1(S.wa, saved.wa)
    _copy1(S.daf, saved.daf)


@njit(cache=_CACHE, error_model="numpy")
def implicit_step(P, S, t, dt, ga, lock_body, lock_wake, tol, max_iter, W, A0):
    """One accepted generalised-alpha step of ``dt`` [s] from t, in place on ``S``, then the
    updates of the slow memory ``S.daf``: drag amplification, and the sync model's phase
    (:func:`moorsweep.core.kernels.sync_phase_update`, from the accepted end state).

    A step whose Newton iteration fails is retried from the saved state as 2, 4, ... 64 equal
    sub-steps.  Returns 0 (plain step), 1 (sub-stepped) or -1 (failed even with 64 sub-steps;
    the state is then the start state).  ``A0`` is an unused prescribed-acceleration slot (the
    body is free).  :func:`run_implicit` and :class:`moorsweep.core.stepper.Stepper` both step
    through here, so the two give the same trajectory bit for bit.
    """
    ok = galpha_step(P, S, t, dt, ga, lock_body, lock_wake, tol, max_iter, W, A0)
    sub = 0
    if not ok:
        sub = 1
        nsub = 2
        while not ok and nsub <= 64:
            # restart the step as nsub sub-steps from the saved state
            saved = copy_state(S)
            ok = True
            h = dt / nsub
            for j in range(nsub):
                if not galpha_step(P, S, t + j * h, h, ga, lock_body, lock_wake, tol, max_iter, W, A0):
                    ok = False
                    break
            if not ok:
                restore_dyn(S, saved)
                nsub *= 2
        if not ok:
            return -1
    update_daf(P, S.daf, S.R[1], dt)
    if P.hydro_model == HM_SYNC:  # guarded here: a call passes every array of P with its reference counts
        sync_phase_update(P, S.daf, S.R, S.V, S.A, t + dt, dt)
    return sub


@njit(cache=_CACHE, error_model="numpy")
def run_implicit(P, S, t0, dt, nsteps, out_every, snap_every, strain_limit, ga, tol, max_iter,
                 W, out, tens, snap_r, snap_T, lock_body=False):
    """Integrate ``nsteps`` generalised-alpha steps of ``dt`` [s] from state ``S`` (in place);
    records like run_explicit.

    Returns (status, time of failure or end, number of sub-stepped steps).
    """
    lock_wake = P.hydro_model != HM_WAKE2DOF
    t = t0
    # np.int64(0), not 0: numba types a literal 0 as Literal[int](0) on its first pass through the loop
    # and compiles record/_snapshot/force_row/put_alpha_forces once more for it
    k_out = np.int64(0)
    k_snap = np.int64(0)
    n_sub = 0
    A0 = np.zeros(BODY_DOF)
    nrow = 6 + tens.shape[1]
    cur = np.zeros(nrow)  # alpha-level forces of the last step (see put_alpha_forces)
    prev = np.zeros(nrow)
    so = np.zeros((1, out.shape[1]))
    st_ = np.zeros((1, tens.shape[1]))
    af = ga.af
    w_first = af / (1.0 - af)
    for step in range(nsteps + 1):
        if step % out_every == 0:
            emax = record(P, S.r, S.v, S.R, S.V, S.wk, S.daf, t, k_out, W, out, tens)
            if step > 0:
                put_alpha_forces(k_out, out, tens, cur, prev, w_first if step == 1 else af)
            else:
                force_row(k_out, out, tens, cur)  # the start state: where the first step's line goes through
            k_out += 1
            st = _bad(S.R, S.V, S.wk, emax, strain_limit)
            if st != OK:
                return st, t, n_sub
        if step % snap_every == 0:
            line_forces(P, S.r, S.v, t, W.F, W.M, W.Ks, W.Ds, W.Kn, W.Cn, W.T, _no(nsteps))
            _snapshot(S.r, W.T, k_snap, snap_r, snap_T)
            k_snap += 1
        if step == nsteps:
            break
        sub = implicit_step(P, S, t, dt, ga, lock_body, lock_wake, tol, max_iter, W, A0)
        if sub < 0:
            return NEWTON, t, n_sub
        n_sub += sub
        _copy1(prev, cur)  # after step 0: the start state's forces (the sample at t0 always exists)
        alpha_force_row(P, W, so, st_, cur)
        t = t0 + (step + 1) * dt
    return OK, t, n_sub
