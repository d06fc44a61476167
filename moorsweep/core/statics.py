"""Static equilibria and linearised natural periods of the moored system.

Equilibria are found by pseudo-transient continuation (Kelley & Keyes 1998): implicit
(backward-Euler) pseudo-time steps from rest, ``(M/h^2 - K) dx = F``, with the pseudo step h
growing geometrically until the update is a plain Newton step.  The mass term regularises the
slack-cable and seabed-contact states where the static Jacobian is singular.  The forces are
the dynamic ones of :mod:`moorsweep.core.kernels` at zero velocity (so the current's drag on the
cables and the mean drag ``1/2 rho C_D D U^2`` on the AUV are included; the wake oscillators are
held at q = p = 0).

Natural periods: the quasi-static mooring stiffness of the slice, K_ij = -dF_i/dx_j, from
central differences of the cable equilibrium about the static AUV position (as MoorPy's
``getCoupledStiffness`` does), with the slice's mass, added mass and its share of the fairlead
node masses; T = 2 pi / sqrt(eig(M^-1 K)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from moorsweep.errors import SolverError
from moorsweep.core.integrate import GAlpha, copy_state, forces_at, galpha_step, make_work
from moorsweep.core.kernels import body_totals
from moorsweep.core.model import (
    BODY_DOF, DAF_FACTOR, N_DAF, N_WAKE_ACC, State, SystemParams, compile_params, current_speed, rest_state,
)

# pseudo-transient continuation schedule
PTC_H0 = 0.05  # first pseudo step [s]
PTC_GROWTH = 1.6  # growth per accepted step [-]
PTC_HMAX = 1.0e8  # largest pseudo step [s]: the mass term becomes a mere regulariser
PTC_TOL = 1e-10  # converged when a step moves no node by more than this [m]
PTC_MAX_STEPS = 4000
STIFFNESS_DX = 1e-3  # displacement for the finite-difference stiffness [m]
MIN_GUESS_SEGMENT = 1e-3  # first-guess segments shorter than this fraction of L/N count as degenerate [-]


def initial_line_shape(anchor, fairlead, length: float, segments: int, seabed_y: float):
    """Nodes (N+1, 2) of a first guess: a V with the cable's arc length, clipped at the seabed.

    The V sags straight down; where that shape is degenerate (a chord close to vertical, an
    anchor directly below the fairlead, or an anchor at the fairlead: the legs overlap and
    clipping at the seabed stacks nodes on one point, a zero-length segment) the apex moves
    sideways, perpendicular to the chord, instead.
    """
    a = np.asarray(anchor, float)
    b = np.asarray(fairlead, float)
    nodes = _v_shape(a, b, length, segments, seabed_y, np.array([0.0, -1.0]))
    seg = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
    if seg.min() < MIN_GUESS_SEGMENT * length / segments:
        c = b - a
        chord = np.linalg.norm(c)
        side = np.array([1.0, 0.0]) if chord == 0.0 else np.array([c[1], -c[0]]) / chord
        if side[1] > 0.0 or (side[1] == 0.0 and side[0] < 0.0):  # the normal pointing down (or downstream)
            side = -side
        nodes = _v_shape(a, b, length, segments, seabed_y, side)
    return nodes


def _v_shape(a, b, length, segments, seabed_y, sag_dir):
    chord = np.linalg.norm(b - a)
    mid = 0.5 * (a + b)
    if chord >= length:
        pts = [a, b]
    else:
        lo, hi = 0.0, length
        for _ in range(100):  # bisection on the sag of the V's apex
            h = 0.5 * (lo + hi)
            p = mid + h * sag_dir
            if np.linalg.norm(p - a) + np.linalg.norm(b - p) > length:
                hi = h
            else:
                lo = h
        pts = [a, mid + lo * sag_dir, b]
    pts = np.array(pts)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    u = np.linspace(0.0, s[-1], segments + 1)
    nodes = np.column_stack([np.interp(u, s, pts[:, 0]), np.interp(u, s, pts[:, 1])])
    nodes[:, 1] = np.maximum(nodes[:, 1], seabed_y)
    nodes[0] = a
    nodes[-1] = b
    return nodes


def initial_guess(p: SystemParams, body=None) -> State:
    """Rest state with V-shaped lines from each anchor to its attachment point on the AUV, whose
    centre is at ``body`` (default release): line l ends at ``R + attachments[l]``."""
    R = np.array(p.release if body is None else body, float)
    nl, N = p.n_lines, p.segments
    r = np.zeros((nl, N + 1, 2))
    lengths = p.line_values("length")
    fairleads = p.fairleads(R)
    for li, anc in enumerate(np.asarray(p.anchors, float)):
        r[li] = initial_line_shape(anc, fairleads[li], lengths[li], N, p.seabed_y)
    return rest_state(r, R)


def solve_equilibrium(p: SystemParams, state: State, lock_body: bool, P=None, work=None,
                      t_eval: float = 1e9) -> State:
    """Static equilibrium from ``state`` (AUV held where it is if ``lock_body``).

    ``t_eval`` [s] is the time at which the water is taken (its ramp and tide; the profile in
    height as it is): the default is after any ramp, i.e. the full current.  The water is
    frozen at that time for the whole pseudo-transient (whose steps would otherwise move the
    ramp and the tide on by their pseudo time).
    """
    P = compile_params(p) if P is None else P
    P = P._replace(current=current_speed(P, t_eval), current_ramp=0.0, tide_amp=0.0)
    nl, N = p.n_lines, p.segments
    work = make_work(nl, N) if work is None else work
    s = copy_state(state)
    for x in (s.v, s.V, s.wk, s.a, s.A, s.wa, s.daf):
        x[:] = 0.0
    s.daf[DAF_FACTOR] = 1.0  # no drag amplification (and, C_v = 0, no sync lift) in the statics
    S, a, A = s, s.a, s.A
    backward_euler = GAlpha(0.0, 0.0, 1.0, 1.0)
    h = PTC_H0
    folded = False
    for _ in range(PTC_MAX_STEPS):
        r_old = s.r.copy()
        R_old = s.R.copy()
        ok = galpha_step(P, S, t_eval, h, backward_euler, lock_body, True, 1e-12, 30, work, np.zeros(BODY_DOF))
        if ok and not (np.all(np.isfinite(s.r)) and np.all(np.isfinite(s.R))):
            # a Newton iterate put two nodes of a slack line on one point: a zero-length segment
            # (the kernels' numpy error model gives inf/nan there): reject the pseudo step
            s.r[:], s.R[:] = r_old, R_old
            s.v[:], s.V[:], a[:], A[:] = 0.0, 0.0, 0.0, 0.0
            ok, folded = False, True
        if not ok:
            h *= 0.25
            if h < 1e-6:
                raise SolverError("static equilibrium: pseudo-transient continuation stalled"
                                  + (FOLDED_HINT if folded else ""), 0.0)
            continue
        move = max(np.abs(s.r - r_old).max(initial=0.0), np.abs(s.R - R_old).max())
        s.v[:] = 0.0
        s.V[:] = 0.0
        a[:] = 0.0
        A[:] = 0.0
        if not np.all(np.isfinite(s.r)):
            raise SolverError("static equilibrium: non-finite node positions", 0.0)
        if move < PTC_TOL and h >= PTC_HMAX:
            return s
        h = min(h * PTC_GROWTH, PTC_HMAX)
    raise SolverError(f"static equilibrium not converged in {PTC_MAX_STEPS} pseudo steps; {_no_convergence_hint(p)}",
                      0.0)


FOLDED_HINT = ("; a slack line folds onto itself (two nodes on one point: the lumped-mass line has no "
               "bending stiffness to keep them apart): use a line closer to taut (cable.length against the "
               "anchor distance) or fewer cable.segments")
STIFF_EA = 3e10  # [N] the largest EA measured to converge (paper geometry, 20 segments; 1e11 does not)


def _no_convergence_hint(p: SystemParams) -> str:
    """What to change when the static equilibrium does not converge."""
    if p.axial_stiffness > STIFF_EA:
        return (f"cable.axial_stiffness = {p.axial_stiffness:.3g} N is so stiff that a line's strain is near "
                f"round-off: lower it to {STIFF_EA:.0e} N or less (a 20 mm steel wire rope has ~1e7 N)")
    return ("check that the lines can hold the AUV (cable.length against the anchor distances, "
            "auv.net_buoyancy), or try fewer cable.segments (a long slack line of many segments may not settle)")


def body_force(p: SystemParams, s: State, P=None, work=None):
    """Net static force on the slice [N] (cables, buoyancy, mean drag), its mass matrix [kg]."""
    P = compile_params(p) if P is None else P
    work = make_work(p.n_lines, p.segments) if work is None else work
    daf = np.zeros(N_DAF)
    daf[DAF_FACTOR] = 1.0  # no drag amplification (and, C_v = 0, no sync lift) in the statics
    forces_at(P, s.r, s.v, s.R, s.V, np.zeros(2 * N_WAKE_ACC), daf, 1e9, work)
    body_totals(P, work.F, work.M, work.Fh, work.Mb, work.Fb, s.R, s.V, work.ext)
    return work.Fb.copy(), work.Mb.copy(), work.T.copy()


@dataclass
class Statics:
    """Static equilibrium of the whole system and the linearised natural periods about it."""

    held: State  # cables at rest with the AUV held at the release point
    equilibrium: State  # whole system at rest
    x_eq: float  # [m]
    y_eq: float  # [m]
    fairlead_tension_eq: np.ndarray  # [N] per line
    stiffness: np.ndarray  # (BODY_DOF, BODY_DOF) [N/m], K_ij = -dF_i/dx_j on the slice
    mass: np.ndarray  # (BODY_DOF, BODY_DOF) [kg]
    period_nx: float  # [s]
    period_ny: float  # [s]


def natural_periods(K: np.ndarray, Mb: np.ndarray) -> tuple[float, float]:
    """(T_x, T_y) [s] of the 2-DOF slice from stiffness K [N/m] and mass Mb [kg].

    Each eigenmode is assigned to the axis its eigenvector points along most; a non-positive
    eigenvalue (no restoring force) gives NaN.  Two translations only (BODY_DOF = 2): a body with
    a rotation needs the periods of every mode, not an x and a y one.
    """
    if K.shape != (2, 2) or Mb.shape != (2, 2):
        raise ValueError(f"natural_periods: a 2-DOF slice (x, y), got K {K.shape}, M {Mb.shape}")
    lam, vec = np.linalg.eig(np.linalg.solve(Mb, K))
    share_y = np.abs(vec[1, :]) / (np.abs(vec[0, :]) + np.abs(vec[1, :]))
    jy = int(np.argmax(share_y))
    periods = []
    for j in (1 - jy, jy):
        lj = float(np.real(lam[j]))
        periods.append(2.0 * np.pi / np.sqrt(lj) if lj > 0 else float("nan"))
    return periods[0], periods[1]


def compute_statics(p: SystemParams) -> Statics:
    """Held-cable equilibrium, whole-system equilibrium and natural periods of ``p``.

    The held state sees the water at t = 0 (none yet if the current ramps up; the tide at its
    phase at 0); the equilibrium, stiffness and natural periods are those of the steady water:
    after the ramp, without the tide (its mean), with the current's profile in height."""
    P = compile_params(p)
    work = make_work(p.n_lines, p.segments)
    held = solve_equilibrium(p, initial_guess(p), lock_body=True, P=P, work=work, t_eval=0.0)
    P = P._replace(tide_amp=0.0)  # the mean water of a tidal current
    eq = solve_equilibrium(p, held, lock_body=False, P=P, work=work)
    _, Mb, T = body_force(p, eq, P, work)
    K = np.zeros((BODY_DOF, BODY_DOF))
    for j in range(BODY_DOF):
        fs = []
        for sign in (1.0, -1.0):
            s = copy_state(eq)
            s.R[j] += sign * STIFFNESS_DX
            s = solve_equilibrium(p, s, lock_body=True, P=P, work=work)
            fs.append(body_force(p, s, P, work)[0])
        K[:, j] = -(fs[0] - fs[1]) / (2.0 * STIFFNESS_DX)
    tx, ty = natural_periods(K, Mb)
    tf = T[:, -1].copy() if T.shape[0] else np.zeros(0)
    return Statics(held, eq, float(eq.R[0]), float(eq.R[1]), tf, K, Mb, tx, ty)
