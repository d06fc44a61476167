"""Compiled force kernels: lumped-mass cables, AUV hydrodynamics, wake oscillators.

Everything here is plain numpy arrays in, arrays out, compiled with numba (on-disk cache, so
parallel workers and later runs reuse the machine code).  SI units; 2-D, x along the current,
y up.  Array layout:

* ``r, v`` : (n_lines, N+1, 2) node positions [m] and velocities [m/s]; node 0 is the anchor
  (fixed), node N the fairlead, which moves with the AUV centre at its line's attachment offset
  (``Params.line`` rows ``LINE_DX``, ``LINE_DY``; set by ``integrate.forces_at``, ``ga_alpha_state``, ``ga_accept``).
* ``R, V`` : (BODY_DOF,) = (2,) AUV slice position and velocity; ``wk`` : (4,) wake states (q, dq/dt, p, dp/dt).

Cable formulation (MoorDyn v2 ``Line::getStateDeriv``, transcribed in
MoorDyn v2 source/Line.cpp; Hall & Goupee 2015, Ocean Eng. 104), per line:

* tension ``T = EA (l_s - l)/l`` along the segment when stretched, 0 when slack (Hu 2025 eq. for
  T = f(eps), "T_i = 0" for eps < 0);
* internal damping ``C = BA (dl_s/dt)/l``, applied also on slack segments (as MoorDyn does);
* node mass from half segments, ``m_i = w (l_{i-1} + l_i)/2`` (Hu 2025 section 2.2.3), added mass
  ``rho V_i [Can (I - q q^T) + Cat q q^T]`` with ``Can = k = 1`` (Hu 2025 section 2.2.2), node
  tangent ``q_i`` from ``r_{i+1} - r_{i-1}``;
* wet weight ``-(m_i - rho V_i) g`` (Hu 2025 B_i + G_i);
* drag on the velocity relative to the current: normal ``1/2 rho Cdn d l |v_n| v_n``, tangential
  ``1/2 rho Cdt pi d l |v_t| v_t`` (Hu 2025 D_ni, D_ti; MoorDyn item 6);
* seabed: vertical spring-damper ``[(y_bed - y) kBot - dy/dt cBot r] d l`` on nodes below the bed
  (MoorDyn item 8, without friction), with two departures: the damping fades in linearly over
  the first ``SEABED_RAMP`` of penetration (r = min(1, pen/SEABED_RAMP)), and the contact force
  is never negative.  MoorDyn's force jumps by cBot v d l at first contact and can pull a
  rising node down; the continuous form lets Newton converge through touch-downs.

AUV slice (Facchinetti, de Langre & Biolley 2004, J. Fluids Struct. 19; the in-line oscillator after Srinil & Zanganeh 2012, Ocean Eng. 53): drag and lift on the relative velocity
``U_rel = U e_x - V``: ``F = 1/2 rho D s |U_rel| [C_D U_rel + C_L e_z x U_rel]`` with
``C_D = C_D0 + (C_D'/2) p`` and ``C_L = (C_L0/2) q``; added mass enters the mass matrix.
Wake oscillators (Facchinetti et al. 2004; in-line at 2 Omega_f after Srinil & Zanganeh 2012)::

    q'' + eps_y Om (q^2 - 1) q' + Om^2 q = (A_y / D) Y''
    p'' + 2 eps_x Om (p^2 - 1) p' + 4 Om^2 p = (A_x / D) X''

Synchronisation model ``sync`` (Thorsen, Saevik & Larsen 2014, 2016; MoorDyn v2 ``Line.cpp``;
docs/sync_model.md): ``C_L = C_v(A/D) cos(phi)`` with the phase advanced once per accepted step by
:func:`sync_phase_update`, ``dphi/dt = 2 pi (|U_rel|/D) [f^_0 + Delta f^ sin(phi_y' - phi)]``.

Passivity in still water: the vortex (wake or sync) force terms are scaled by
:func:`shedding_weight` (0 without shedding, below Re = 47) and the drag coefficient is never
negative, so at U = 0 the fluid force is pure drag ``-1/2 rho D s C_D |V| V`` (C_D >= 0): it does no
positive work, and pushes a symmetric motion only along itself.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from moorsweep.core import model as _model
from moorsweep.core.model import (
    DAF_AMS, DAF_CV, DAF_FACTOR, DAF_MS, DAF_OMEGA, DAF_PHI, DAF_T, DAF_VMS, DAF_YM, EXT_F, EXT_J, EXT_MA, EXT_V,
    HM_EXTERNAL, HM_NONE, HM_SYNC, HM_WAKE2DOF, LINE_BA, LINE_CAN, LINE_CAT, LINE_CDN, LINE_CDT, LINE_D, LINE_EA,
    LINE_LENGTH, LINE_W,
)

_CACHE = True  # error_model="numpy" below: see moorsweep.core.integrate
SEABED_RAMP = 1.0e-3  # penetration over which the seabed damping fades in [m] (assumed; 5x the static 0.2 mm)


# the water (moorsweep.core.model: one definition, plain Python there, compiled here): the
# current's speed at time t (ramp and tide), its profile factor at height y, and their product.
# Plain compiled functions that LLVM inlines; each reads every field of P it needs before its
# first branch, so numba prunes all their reference counts (line_forces asks for the profile at
# every node: see the note on counts in moorsweep.core.integrate).  inline="always" (numba's IR
# level) would copy P, and the copy costs an increment of every array of P per call.
current_at = njit(cache=_CACHE, error_model="numpy")(_model.current_speed)
current_profile = njit(cache=_CACHE, error_model="numpy")(_model.current_profile)


@njit(cache=_CACHE, error_model="numpy")
def water_velocity(P, x, y, t):
    """Water velocity along +x [m/s] at (x, y) [m], time t [s]: ``model.water_velocity``
    compiled (written out here because a compiled function can only call compiled ones)."""
    return current_at(P, t) * current_profile(P, y)


@njit(cache=_CACHE, error_model="numpy")
def shedding_weight(P, U):
    """Weight [-] of the vortex-shedding forces at free-stream speed U [m/s].

    A fixed cylinder sheds no vortices below Re_c = 47 (a Hopf bifurcation; Provansal, Mathis &
    Boyer 1987, J. Fluid Mech. 182, 1-22); above it the Stuart-Landau saturated amplitude grows as
    sqrt(Re/Re_c - 1) (same source).  That growth, capped at 1 (reached at Re = 2 Re_c, 94: for the
    AUV, U = 1.8e-4 m/s), scales the wake-oscillator and sync forces.  With
    ``u0 = P.u_onset = Re_c nu / D``: ``w = min(1, sqrt(max(0, |U|/u0 - 1)))``; 1 at any design current.
    """
    u0 = P.u_onset
    if u0 <= 0.0:
        return 1.0 if U != 0.0 else 0.0
    r = abs(U) / u0 - 1.0
    if r <= 0.0:
        return 0.0
    return min(1.0, np.sqrt(r))


@njit(cache=_CACHE, error_model="numpy")
def sync_cv(P, a):
    """Excitation coefficient C_v [-] of the sync model at cross-flow amplitude ratio a = A/D [-]:
    piecewise linear through the points (P.sync_cv_a*, P.sync_cv_c*), constant beyond its ends."""
    n = P.sync_cv_n
    xs = (P.sync_cv_a0, P.sync_cv_a1, P.sync_cv_a2, P.sync_cv_a3)
    cs = (P.sync_cv_c0, P.sync_cv_c1, P.sync_cv_c2, P.sync_cv_c3)
    if n <= 1 or a <= xs[0]:
        return cs[0]
    for i in range(1, 4):
        if i < n and a <= xs[i]:
            return cs[i - 1] + (cs[i] - cs[i - 1]) * (a - xs[i - 1]) / (xs[i] - xs[i - 1])
    return cs[min(n, 4) - 1]


@njit(cache=_CACHE, error_model="numpy")
def sync_force_coefficient(P, daf, t):
    """Lift coefficient C_L [-] of the sync model at time t [s], before the shedding weight.

    ``C_L = C_v cos(phi(t))`` with ``phi(t) = phi_n + (t - t_n) (dphi/dt)_n``, the phase of the last
    accepted step carried linearly to t (the memory ``daf[DAF_PHI, DAF_T, DAF_OMEGA]`` of
    :func:`sync_phase_update`; inside a step t_n <= t <= t_n + dt).  C_v = C_v(A/D) of that step.
    """
    phi = daf[DAF_PHI] + (t - daf[DAF_T]) * daf[DAF_OMEGA]
    return daf[DAF_CV] * np.cos(phi)


@njit(cache=_CACHE, error_model="numpy")
def sync_inline_coefficient(P, daf, t):
    """In-line vortex-force coefficient [-] of the sync model at time t [s], before the shedding
    weight: ``C_v,x cos(2 phi(t) + theta_x)``, an oscillating drag phase-locked at twice the
    cross-flow phase (the in-line extension of Ulveseter et al. 2018/2019; the figure-8 of a
    cylinder free in both directions, f_x = 2 f_y, Jauvtis & Williamson 2004).  0 when C_v,x = 0."""
    phi = daf[DAF_PHI] + (t - daf[DAF_T]) * daf[DAF_OMEGA]
    return P.sync_cvx * np.cos(2.0 * phi + P.sync_thx)


@njit(cache=_CACHE, error_model="numpy")
def sync_phase_update(P, daf, R, V, A, t1, dt):
    """Advance the sync model's phase memory over one accepted step of dt [s] ending at t1 [s].

    Thorsen, Saevik & Larsen (2014, 2016), as in MoorDyn v2 ``Line.cpp`` (written anew here for
    the rigid slice): with the relative velocity u = U e_x - V and the cross-flow unit vector
    ``e = e_z x u / |u|``, the body's cross-flow velocity ``y' = V . e`` [m/s] and acceleration
    ``y'' = A . e`` [m/s^2] have running mean squares (exponential, time constant P.daf_tau: the
    rolling RMS of Thorsen / MoorDyn, there over 500 steps); the instantaneous phase of y' is
    ``phi_y = atan2(-y''/y''_rms, y'/y'_rms)`` (y' = Y' cos phi_y), and the vortex-force phase obeys::

        dphi/dt = 2 pi (|u|/D) [f^_0 + Delta f^ sin(phi_y - phi)]       [rad/s]

    integrated by Heun's rule (trapezoidal, second order) from the rate stored at the step's start
    and the rate at its end state.  The amplitude ratio for C_v is ``A/D = sqrt(2) y'_rms^2 /
    (y''_rms D)`` (exact for a harmonic y: y'_rms = A w / sqrt 2, y''_rms = A w^2 / sqrt 2).
    Only for ``hydro_model == HM_SYNC``.
    """
    if P.hydro_model != HM_SYNC:
        return
    U = water_velocity(P, R[0], R[1], t1)  # the water at the slice's centre R [m]
    ux = U - V[0]
    uy = -V[1]
    un = np.sqrt(ux * ux + uy * uy)
    ex, ey = 0.0, 0.0
    if un > 1e-12:
        ex = -uy / un
        ey = ux / un
    yd = V[0] * ex + V[1] * ey
    ydd = A[0] * ex + A[1] * ey
    a = min(1.0, dt / P.daf_tau)
    daf[DAF_VMS] += a * (yd * yd - daf[DAF_VMS])
    daf[DAF_AMS] += a * (ydd * ydd - daf[DAF_AMS])
    vr = np.sqrt(max(daf[DAF_VMS], 0.0))
    ar = np.sqrt(max(daf[DAF_AMS], 0.0))
    # phi_y is undefined while the body has not moved across the flow (y' and y'' identically 0):
    # no synchronisation term then, so a fixed body sheds at exactly f^_0 |U|/D (MoorDyn takes
    # atan2(0, 0) = 0 there, which pulls the phase towards 0 and shifts a fixed body's frequency to
    # sqrt(f0^2 - df^2) |U|/D)
    moving = vr > 0.0 and ar > 0.0
    phi_y = np.arctan2(-ydd / ar, yd / vr) if moving else 0.0
    dfs = P.sync_df if moving else 0.0
    k = 2.0 * np.pi * un / P.body_d
    phi0 = daf[DAF_PHI]
    w0 = daf[DAF_OMEGA]
    w1 = k * (P.sync_f0 + dfs * np.sin(phi_y - (phi0 + dt * w0)))
    phi = phi0 + 0.5 * dt * (w0 + w1)
    phi -= 2.0 * np.pi * np.floor(phi / (2.0 * np.pi))
    daf[DAF_PHI] = phi
    daf[DAF_T] = t1
    daf[DAF_OMEGA] = k * (P.sync_f0 + dfs * np.sin(phi_y - phi))
    amp = np.sqrt(2.0) * vr * vr / (ar * P.body_d) if ar > 0.0 else 0.0
    daf[DAF_CV] = sync_cv(P, amp)


@njit(cache=_CACHE, error_model="numpy")
def line_forces(P, r, v, t, F, M, Kseg, Dseg, Kn, Cn, Tseg, jac):
    """Forces, mass matrices and (optionally) Jacobians of all cable nodes.

    Fills ``F[l, i]`` [N] and ``M[l, i]`` [kg] for nodes i = 1..N (node N is the fairlead),
    ``Tseg[l, s]`` [N] the elastic tension of segment s (nodes s, s+1).  Each line has its own
    cable properties (length, w, d, EA, BA, Cdn, Cdt, Can, Cat: ``P.line[LINE_LENGTH, l]`` ...).  With ``jac``:
    ``Kseg[l, s]`` = dS/dr_{s+1} and ``Dseg[l, s]`` = dS/dv_{s+1} where S is the segment force
    acting on node s (node s+1 gets -S); ``Kn, Cn`` the node-local stiffness and damping
    (dF_i/dr_i, dF_i/dv_i) from seabed and drag.  Returns the largest strain [-].
    """
    nl = r.shape[0]
    N = r.shape[1] - 1
    rho = P.rho
    g = P.g
    Ut = current_at(P, t)  # the current's speed now; each node takes its height's share
    ybed = P.seabed_y
    kb = P.seabed_k
    cb = P.seabed_c
    emax = -1.0
    for li in range(nl):
        # this line's cable
        l0 = P.line[LINE_LENGTH, li] / N
        w = P.line[LINE_W, li]
        d = P.line[LINE_D, li]
        area = np.pi * d * d / 4.0
        EA = P.line[LINE_EA, li]
        BA = P.line[LINE_BA, li]
        cdn = P.line[LINE_CDN, li]
        cdt = P.line[LINE_CDT, li]
        can = P.line[LINE_CAN, li]
        cat = P.line[LINE_CAT, li]
        for i in range(N + 1):
            F[li, i, 0] = 0.0
            F[li, i, 1] = 0.0
        # segments
        for s in range(N):
            dx = r[li, s + 1, 0] - r[li, s, 0]
            dy = r[li, s + 1, 1] - r[li, s, 1]
            ls = np.sqrt(dx * dx + dy * dy)
            qx = dx / ls
            qy = dy / ls
            dvx = v[li, s + 1, 0] - v[li, s, 0]
            dvy = v[li, s + 1, 1] - v[li, s, 1]
            lsdot = qx * dvx + qy * dvy
            strain = (ls - l0) / l0
            if strain > emax:
                emax = strain
            taut = strain > 0.0
            Tm = EA * strain if taut else 0.0
            Tseg[li, s] = Tm
            Cm = BA * lsdot / l0
            S = Tm + Cm
            F[li, s, 0] += S * qx
            F[li, s, 1] += S * qy
            F[li, s + 1, 0] -= S * qx
            F[li, s + 1, 1] -= S * qy
            if jac:
                # d(S q)/d r_{s+1} = q (dS/dr)^T + S (I - q q^T)/ls
                kt = EA / l0 if taut else 0.0
                px = dvx - lsdot * qx  # (I - q q^T) dv
                py = dvy - lsdot * qy
                c1 = BA / l0 / ls
                gx = kt * qx + c1 * px
                gy = kt * qy + c1 * py
                sl = S / ls
                Kseg[li, s, 0, 0] = qx * gx + sl * (1.0 - qx * qx)
                Kseg[li, s, 0, 1] = qx * gy - sl * qx * qy
                Kseg[li, s, 1, 0] = qy * gx - sl * qx * qy
                Kseg[li, s, 1, 1] = qy * gy + sl * (1.0 - qy * qy)
                cba = BA / l0
                Dseg[li, s, 0, 0] = cba * qx * qx
                Dseg[li, s, 0, 1] = cba * qx * qy
                Dseg[li, s, 1, 0] = cba * qx * qy
                Dseg[li, s, 1, 1] = cba * qy * qy
        # nodes 1..N
        for i in range(1, N + 1):
            if i < N:
                tx = r[li, i + 1, 0] - r[li, i - 1, 0]
                ty = r[li, i + 1, 1] - r[li, i - 1, 1]
                ln = l0
            else:
                tx = r[li, N, 0] - r[li, N - 1, 0]
                ty = r[li, N, 1] - r[li, N - 1, 1]
                ln = 0.5 * l0
            tn = np.sqrt(tx * tx + ty * ty)
            tx /= tn
            ty /= tn
            m = w * ln
            vol = area * ln
            ma_n = rho * vol * can
            ma_t = rho * vol * cat
            M[li, i, 0, 0] = m + ma_n * (1.0 - tx * tx) + ma_t * tx * tx
            M[li, i, 0, 1] = -ma_n * tx * ty + ma_t * tx * ty
            M[li, i, 1, 0] = M[li, i, 0, 1]
            M[li, i, 1, 1] = m + ma_n * (1.0 - ty * ty) + ma_t * ty * ty
            # wet weight
            F[li, i, 1] -= g * (m - rho * vol)
            # drag on the velocity relative to the water at the node (the profile's slope dU/dy
            # is left out of the Jacobian: its drag stiffness is ~1e-7 of the axial one)
            ux = Ut * current_profile(P, r[li, i, 1]) - v[li, i, 0]
            uy = -v[li, i, 1]
            uq = ux * tx + uy * ty
            vqx = uq * tx
            vqy = uq * ty
            vpx = ux - vqx
            vpy = uy - vqy
            vp = np.sqrt(vpx * vpx + vpy * vpy)
            vq = abs(uq)
            kn = 0.5 * rho * cdn * d * ln
            kt = 0.5 * rho * cdt * np.pi * d * ln
            F[li, i, 0] += kn * vp * vpx + kt * vq * vqx
            F[li, i, 1] += kn * vp * vpy + kt * vq * vqy
            if jac:
                for a in range(2):
                    for b in range(2):
                        Kn[li, i, a, b] = 0.0
                        Cn[li, i, a, b] = 0.0
                # d(|vp| vp)/dv = -(|vp| I + vp vp^T/|vp|) P,  P = I - t t^T (tangent held)
                pxx = 1.0 - tx * tx
                pxy = -tx * ty
                pyy = 1.0 - ty * ty
                ax = vpx / vp if vp > 1e-12 else 0.0
                ay = vpy / vp if vp > 1e-12 else 0.0
                gxx = vp + vp * ax * ax
                gxy = vp * ax * ay
                gyy = vp + vp * ay * ay
                Cn[li, i, 0, 0] -= kn * (gxx * pxx + gxy * pxy)
                Cn[li, i, 0, 1] -= kn * (gxx * pxy + gxy * pyy)
                Cn[li, i, 1, 0] -= kn * (gxy * pxx + gyy * pxy)
                Cn[li, i, 1, 1] -= kn * (gxy * pxy + gyy * pyy)
                # tangential: d(|uq| uq t)/dv = -2 |uq| t t^T
                Cn[li, i, 0, 0] -= 2.0 * kt * vq * tx * tx
                Cn[li, i, 0, 1] -= 2.0 * kt * vq * tx * ty
                Cn[li, i, 1, 0] -= 2.0 * kt * vq * tx * ty
                Cn[li, i, 1, 1] -= 2.0 * kt * vq * ty * ty
            # seabed contact: spring kBot and damping cBot per contact area (MoorDyn), but the
            # damping fades in over the first SEABED_RAMP of penetration and the force never
            # pulls down (MoorDyn's jumps to -cBot v at first contact and can adhere); a force
            # continuous in position is what lets Newton converge through touch-downs
            pen = ybed - r[li, i, 1]
            if pen > 0.0:
                ramp = min(1.0, pen / SEABED_RAMP)
                fb = (pen * kb - v[li, i, 1] * cb * ramp) * d * ln
                if fb > 0.0:
                    F[li, i, 1] += fb
                    if jac:
                        dramp = 1.0 / SEABED_RAMP if pen < SEABED_RAMP else 0.0
                        Kn[li, i, 1, 1] -= (kb - v[li, i, 1] * cb * dramp) * d * ln
                        Cn[li, i, 1, 1] -= cb * ramp * d * ln
    return emax


@njit(cache=_CACHE, error_model="numpy")
def body_hydro(P, R, V, wk, daf, t, Fh, dFdV, dFdw, ext):
    """Hydrodynamic force on the AUV slice [N], without added mass (which is in the mass matrix).

    The water velocity is the one at the slice's centre ``R`` [m] (:func:`water_velocity`).
    Returns the force in ``Fh``; ``dFdV`` (2x2) its derivative with respect to the slice
    velocity and ``dFdw`` (2x2) with respect to (q, p).  The mean drag is amplified by the
    factor in the run's drag-amplification memory ``daf[DAF_FACTOR]`` (1 without).

    ``wake2dof``: ``C_L = w (C_L0/2) q``, ``C_D = max(0, C_D0 DAF + w (C_D'/2) p)``; ``sync``:
    ``C_L = w C_v cos(phi)`` (:func:`sync_force_coefficient`), ``C_D = max(0, C_D0 DAF + w C_v,x
    cos(2 phi + theta_x))`` (:func:`sync_inline_coefficient`); w the
    :func:`shedding_weight` of the free stream.  The lift acts along ``e_z x U_rel``, normal to the
    relative velocity, so at U = 0 (U_rel = -V) it does no work on the body; the clamp C_D >= 0
    makes the drag's work non-positive for every wake state.

    External mode (``hydro_model`` slot = ``HM_EXTERNAL``, the seam of
    :mod:`moorsweep.core.hydro`): the force is the provider's trial force linearised about the
    velocity it was evaluated at, ``F = F_ext + J_ext (V - V_ext)`` [N], with ``J_ext`` [N s/m]
    its velocity Jacobian; all three come in through ``ext`` (layout ``EXT_*``,
    :mod:`moorsweep.core.model`).  The linearisation is what makes the coupling iteration of
    :class:`moorsweep.core.stepper.Stepper` converge like a Newton method.
    """
    # straight-line data flow: every input read before the branches, every output written after
    # them.  numba can then prune the reference counts of the array arguments (an array first or
    # last used inside a branch, or an early return, costs an atomic increment + decrement per
    # array and call, every Newton iteration)
    vx, vy = V[0], V[1]
    xb, yb = R[0], R[1]
    q, pw = wk[0], wk[2]
    famp = daf[DAF_FACTOR]
    csync = sync_force_coefficient(P, daf, t)
    cxsync = sync_inline_coefficient(P, daf, t)
    ef0, ef1, ev0, ev1 = ext[EXT_F], ext[EXT_F + 1], ext[EXT_V], ext[EXT_V + 1]
    j00, j01, j10, j11 = ext[EXT_J], ext[EXT_J + 1], ext[EXT_J + 2], ext[EXT_J + 3]
    model = P.hydro_model
    U = water_velocity(P, xb, yb, t)
    wsh = shedding_weight(P, U)  # vortex forces fade out where no vortices are shed (still water)
    k = 0.5 * P.rho * P.body_d * P.span
    cd0, cl0, inline, cd_osc = P.cd, P.cl0, P.inline, P.cd_osc
    f0 = f1 = 0.0  # Fh
    d00 = d01 = d10 = d11 = 0.0  # dFdV
    w00 = w01 = w10 = w11 = 0.0  # dFdw
    if model == HM_EXTERNAL:
        d00, d01, d10, d11 = j00, j01, j10, j11
        f0 = ef0
        f0 += d00 * (vx - ev0)
        f0 += d01 * (vy - ev1)
        f1 = ef1
        f1 += d10 * (vx - ev0)
        f1 += d11 * (vy - ev1)
    elif model != HM_NONE:
        ux = U - vx
        uy = -vy
        un = np.sqrt(ux * ux + uy * uy)
        cd = cd0 * famp
        cl = 0.0
        dcd_dp = 0.0  # d C_D / d p (0 where C_D is clamped at 0)
        if model == HM_WAKE2DOF:
            cl = wsh * 0.5 * cl0 * q
            if inline > 0:
                cd += wsh * 0.5 * cd_osc * pw
                dcd_dp = wsh * 0.5 * cd_osc
        elif model == HM_SYNC:
            cl = wsh * csync
            cd += wsh * cxsync
        if cd < 0.0:  # a drag coefficient is never negative (thrust from drag is not passive)
            cd = 0.0
            dcd_dp = 0.0
        # g(u) = |u| (cd u + cl J u), J u = (-uy, ux)
        gx = cd * ux - cl * uy
        gy = cd * uy + cl * ux
        f0 = k * un * gx
        f1 = k * un * gy
        if un > 1e-12:
            ex = ux / un
            ey = uy / un
            # dg/du = (g/|u|) e^T |u| ... = g e^T + |u| (cd I + cl J)
            d00 = -k * (gx * ex + un * cd)
            d01 = -k * (gx * ey - un * cl)
            d10 = -k * (gy * ex + un * cl)
            d11 = -k * (gy * ey + un * cd)
        if model == HM_WAKE2DOF:
            w00 = k * un * (-0.5 * wsh * cl0 * uy)
            w10 = k * un * (0.5 * wsh * cl0 * ux)
            if inline > 0:
                w01 = k * un * dcd_dp * ux
                w11 = k * un * dcd_dp * uy
    Fh[0] = f0
    Fh[1] = f1
    dFdV[0, 0] = d00
    dFdV[0, 1] = d01
    dFdV[1, 0] = d10
    dFdV[1, 1] = d11
    dFdw[0, 0] = w00
    dFdw[0, 1] = w01
    dFdw[1, 0] = w10
    dFdw[1, 1] = w11


@njit(cache=_CACHE, error_model="numpy")
def wake_rhs(P, R, wk, t):
    """Wake-oscillator right-hand sides without the structure coupling; the shedding frequency
    is that of the water velocity at the slice's centre ``R`` [m].

    Returns (Gq, Gp, dGq/dq, dGq/dq', dGp/dp, dGp/dp') where q'' = Gq + (A_y/D) Y'' and
    p'' = Gp + (A_x/D) X''.  Zero when the model has no wake.
    """
    x, y = R[0], R[1]  # the arrays read before the early return: their counts are pruned then
    q, qd, p, pd = wk[0], wk[1], wk[2], wk[3]
    if P.hydro_model != HM_WAKE2DOF:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    om = 2.0 * np.pi * P.strouhal * abs(water_velocity(P, x, y, t)) / P.body_d
    ey = P.eps_y
    gq = -ey * om * (q * q - 1.0) * qd - om * om * q
    dq = -2.0 * ey * om * q * qd - om * om
    dqd = -ey * om * (q * q - 1.0)
    if P.inline > 0:
        ex = P.eps_x
        gp = -2.0 * ex * om * (p * p - 1.0) * pd - 4.0 * om * om * p
        dp = -4.0 * ex * om * p * pd - 4.0 * om * om
        dpd = -2.0 * ex * om * (p * p - 1.0)
    else:
        gp = 0.0
        dp = 0.0
        dpd = 0.0
    return gq, gp, dq, dqd, dp, dpd


@njit(cache=_CACHE, error_model="numpy")
def update_daf(P, daf, y, dt):
    """Advance the running mean and mean square of y [m] by dt [s]; set the drag amplification.

    ``daf`` is the drag-amplification memory of the run state (layout ``model.DAF_*``), updated in place.

    Exponential averages with time constant ``daf_window`` Strouhal periods; A_rms = sqrt(ms).
    Blevins: DAF = 1 + 2.1 sqrt(2) A_rms / D; Vandiver: 1 + 1.043 (2 A_rms / D)^0.65
    (Blevins 1990, Flow-Induced Vibration; Vandiver 1983).  Lagged by one step in both integrators (the averages are slow).
    """
    kind = P.daf_kind
    if kind == 0:
        return
    a = min(1.0, dt / P.daf_tau)
    daf[DAF_YM] += a * (y - daf[DAF_YM])
    dev = y - daf[DAF_YM]
    daf[DAF_MS] += a * (dev * dev - daf[DAF_MS])
    arms = np.sqrt(max(daf[DAF_MS], 0.0)) / P.body_d
    if kind == 1:
        daf[DAF_FACTOR] = 1.0 + 2.1 * np.sqrt(2.0) * arms
    else:
        daf[DAF_FACTOR] = 1.0 + 1.043 * (2.0 * arms) ** 0.65


@njit(cache=_CACHE, error_model="numpy")
def body_seabed(P, R, V):
    """Seabed contact of the AUV hull: (vertical force [N], dF/dy [N/m], dF/dv_y [N s/m]).

    The cable nodes' contact law (MoorDyn kBot, cBot per unit contact area, damping faded in over
    ``SEABED_RAMP``, never pulling down) applied to the hull's lowest point ``y - D/2`` with the
    slice's projected area ``D * span`` as the contact area.  Zero while the hull is clear.
    """
    pen = P.seabed_y - (R[1] - 0.5 * P.body_d)
    if pen <= 0.0:
        return 0.0, 0.0, 0.0
    area = P.body_d * P.span
    ramp = min(1.0, pen / SEABED_RAMP)
    fb = (pen * P.seabed_k - V[1] * P.seabed_c * ramp) * area
    if fb <= 0.0:
        return 0.0, 0.0, 0.0
    dramp = 1.0 / SEABED_RAMP if pen < SEABED_RAMP else 0.0
    return fb, -(P.seabed_k - V[1] * P.seabed_c * dramp) * area, -P.seabed_c * ramp * area


@njit(cache=_CACHE, error_model="numpy")
def body_totals(P, F, M, Fh, Mb, Fb, R, V, ext):
    """Mass matrix ``Mb`` [kg] and force ``Fb`` [N] of the slice, cables' end nodes included.

    The slice carries ``slice_fraction`` of every line's fairlead-node force and inertia
    (Hu 2025: (F1 + F2)/7), plus its net buoyancy, the hydrodynamic force and, on the spring
    rig, the linear spring-dampers ``-k (R - R_release) - c V``, and the hull's seabed contact
    (:func:`body_seabed`).  The added mass is the built-in
    isotropic ``C_a rho pi D^2/4 span``, or in external hydro mode the provider's (2, 2) matrix
    [kg] from ``ext[EXT_MA:EXT_MA + 4]``.
    """
    N = F.shape[1] - 1
    f = P.frac
    # ext read before the branch: an array argument last used inside a branch keeps numba from
    # pruning the reference counts of all the arguments (one atomic pair per array and call)
    ma00, ma01, ma10, ma11 = ext[EXT_MA], ext[EXT_MA + 1], ext[EXT_MA + 2], ext[EXT_MA + 3]
    if P.hydro_model == HM_EXTERNAL:
        Mb[0, 0] = P.body_mass + ma00
        Mb[0, 1] = ma01
        Mb[1, 0] = ma10
        Mb[1, 1] = P.body_mass + ma11
    else:
        mb = P.body_mass + P.body_added_mass
        Mb[0, 0] = mb
        Mb[0, 1] = 0.0
        Mb[1, 0] = 0.0
        Mb[1, 1] = mb
    Fb[0] = Fh[0] - P.kx * (R[0] - P.release_x) - P.cx * V[0]
    Fb[1] = Fh[1] + P.net_buoyancy - P.ky * (R[1] - P.release_y) - P.cy * V[1]
    fbed, _k, _c = body_seabed(P, R, V)
    Fb[1] += fbed
    for li in range(F.shape[0]):
        for a in range(2):
            Fb[a] += f * F[li, N, a]
            for b in range(2):
                Mb[a, b] += f * M[li, N, a, b]


@njit(cache=_CACHE, error_model="numpy")
def solve2(A, b0, b1):
    """Solve a 2x2 system A x = (b0, b1)."""
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    return (A[1, 1] * b0 - A[0, 1] * b1) / det, (A[0, 0] * b1 - A[1, 0] * b0) / det
