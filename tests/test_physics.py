"""Physics of the core against independent references (analytic, MoorPy).

Each tolerance states where it comes from.
"""

from __future__ import annotations

import numpy as np
import pytest

from moorsweep.core.integrate import make_work
from moorsweep.core.kernels import line_forces
from moorsweep.core.metrics import dominant_frequency
from moorsweep.app.config import default_params
from moorsweep.core.model import compile_params, initial_daf
from moorsweep.core.simulate import SolverSettings, simulate
from moorsweep.core.statics import compute_statics, initial_guess, solve_equilibrium

moorpy_catenary = pytest.importorskip("moorpy.Catenary").catenary


def _line_params(anchor, N, **kw):
    base = dict(anchors=np.array([anchor], float), release=(0.0, 0.0), current=0.0, hydro_model="none",
                seabed_y=-100.0, length=60.0, segments=N, mass_per_length=60.0, cable_diameter=0.1,
                axial_stiffness=5e8, slice_fraction=1.0, net_buoyancy=0.0)
    base.update(kw)
    return default_params(**base)


def _support_force(p):
    """Force [N] the line exerts on the held fairlead at static equilibrium."""
    s = solve_equilibrium(p, initial_guess(p), lock_body=True)
    w = make_work(p.n_lines, p.segments)
    line_forces(compile_params(p), s.r, s.v, 1e9, w.F, w.M, w.Ks, w.Ds, w.Kn, w.Cn, w.T, False)
    return w.F[0, -1].copy()


@pytest.mark.parametrize("case", ["suspended", "seabed"])
def test_catenary_against_moorpy(case):
    """Lumped-mass statics converge to the exact elastic catenary (MoorPy) as N grows.

    Issue 2 asks for < 0.1 % in end tension at N = 50 on the suspended line; the line partly
    on the seabed has the spring seabed (penetration w/(kBot d) = 1.7 mm) and a touchdown point
    between nodes, so its bound is 0.3 % at N = 50 (measured: -0.0087 % at N = 50, and a
    non-monotonic +4.6, -1.36, -0.30 % at N = 5, 10, 20 as the touchdown point moves between nodes).
    """
    if case == "suspended":
        anchor, kw, cb = (-50.0, 0.0), {}, -100.0  # CB < 0: no seabed contact in MoorPy
    else:
        anchor, kw, cb = (-50.0, -20.0), {"seabed_y": -20.0}, 0.0  # seabed at the anchor, no friction
    p0 = _line_params(anchor, 10, **kw)
    wet = p0.cable_wet_weight
    fAH, fAV, fBH, fBV, info = moorpy_catenary(-anchor[0], -anchor[1], p0.length, p0.axial_stiffness, wet, CB=cb)
    t_ref = np.hypot(fBH, fBV)
    errs = []
    for N in (5, 10, 20, 50):
        f = _support_force(_line_params(anchor, N, **kw))
        errs.append(abs(np.hypot(*f) - t_ref) / t_ref)
    assert all(errs[i + 1] < errs[i] * 1.05 for i in range(len(errs) - 1)), errs  # falls with N
    assert errs[-1] < (1e-3 if case == "suspended" else 3e-3), errs


def _truss(N=20, **kw):
    # a MoorDyn-style two-line example: anchors at (+-30, -30) relative to the AUV,
    # near-neutral rope (w_wet = -0.0049 N/m), net buoyancy 3065.8 N; full body (fraction 1)
    rho, g = 1025.0, 9.81
    vol = 0.5
    m = 200.0
    base = dict(anchors=np.array([[-30.0, -30.0], [30.0, -30.0]]), release=(0.0, 0.0), current=0.0,
                hydro_model="morison", cd=0.0, seabed_y=-30.0, length=41.97, segments=N, mass_per_length=0.08,
                cable_diameter=0.01, axial_stiffness=2e5, slice_fraction=1.0, body_mass=m,
                body_diameter=np.sqrt(4 * vol / np.pi), body_span=1.0, net_buoyancy=(rho * vol - m) * g)
    base.update(kw)
    return default_params(**base)


def test_taut_truss_equilibrium_and_periods_analytic():
    """Equilibrium height, tension and natural periods of a taut two-line truss (analytic).

    Lines are straight elastic strings (wet weight 0.0049 N/m, 2e-6 of the tension): analytic
    tension T = EA (l/L - 1), stiffness K = sum EA/L e e^T + T/l (I - e e^T).  The cable mass
    (3.4 kg per line) adds inertia the analytic 2-DOF model lacks: the natural-period tolerance
    0.5 % is its estimate (1/3 of the line mass over the 400-kg body mass and added mass
    gives 0.3 %).
    """
    p = _truss()
    st = compute_statics(p)
    from scipy.optimize import brentq

    L, EA, B = p.length, p.axial_stiffness, p.net_buoyancy

    def vertical(z):
        ls = np.hypot(30.0, z + 30.0)
        return 2 * EA * (ls / L - 1) * (z + 30.0) / ls - B

    z = brentq(vertical, -29.0, 10.0)
    ls = np.hypot(30.0, z + 30.0)
    T = EA * (ls / L - 1)
    assert st.y_eq == pytest.approx(z, abs=2e-4)  # 0.2 mm: the 0.0049 N/m wet weight shifts it ~1e-5 m
    assert st.x_eq == pytest.approx(0.0, abs=1e-9)
    assert np.max(st.fairlead_tension_eq) == pytest.approx(T, rel=1e-3)  # top-segment tension, O(1/N) weight offset
    K = np.zeros((2, 2))
    for sx in (-1, 1):
        e = np.array([sx * 30.0, z + 30.0]) / ls
        K += EA / L * np.outer(e, e) + T / ls * (np.eye(2) - np.outer(e, e))
    assert st.stiffness == pytest.approx(K, rel=2e-3, abs=0.5)  # finite-difference step 1 mm
    M = p.body_mass + p.body_added_mass
    tx, ty = 2 * np.pi * np.sqrt(M / K[0, 0]), 2 * np.pi * np.sqrt(M / K[1, 1])
    assert st.period_nx == pytest.approx(tx, rel=5e-3)
    assert st.period_ny == pytest.approx(ty, rel=5e-3)


def test_wake_oscillator_clamped_body():
    """Validation case V0: free van der Pol wake on a (practically) clamped body.

    q limit cycle 2.00 +- 1 %, lift amplitude 1/2 rho U^2 D C_L0 +- 1 %, mean drag
    1/2 rho U^2 D C_D0 +- 0.5 % (analytic).  Lift frequency: V0 asks St U/D +- 0.5 %,
    but the van der Pol limit cycle itself runs at Omega (1 - eps^2/16 + 17 eps^4/3072 + O(eps^6))
    (Lindstedt-Poincare; -0.56 % for eps = 0.3), so we assert that analytic value within 0.2 %
    (O(eps^6) ~ 3e-8, plus the generalised-alpha phase error at dt = T_St/200, ~1e-3).  The body is clamped by
    giving it 1e12 kg (displacement ~1e-12 m).
    """
    U = 0.08
    p = _truss(current=U, hydro_model="wake2dof", cd=1.2, cl0=0.3, body_mass=1e12, body_diameter=0.534,
               inline_wake=True)
    s = SolverSettings(duration=2000.0, initial="equilibrium", output_dt=0.5)
    res = simulate(p, s)
    t, q, fy, fx = (res.series[k] for k in ("t", "q", "fhyd_y", "fhyd_x"))
    win = t > 1000.0
    assert 0.5 * (q[win].max() - q[win].min()) == pytest.approx(2.0, rel=0.01)
    f0 = 0.5 * p.rho * U**2 * p.body_diameter
    assert 0.5 * (fy[win].max() - fy[win].min()) == pytest.approx(f0 * p.cl0, rel=0.01)
    f_vdp = p.strouhal * U / p.body_diameter * (1.0 - p.eps_y**2 / 16.0 + 17.0 * p.eps_y**4 / 3072.0)
    assert dominant_frequency(t[win], fy[win]) == pytest.approx(f_vdp, rel=0.002)
    assert fx[win].mean() == pytest.approx(f0 * p.cd, rel=0.005)


def _energy(p, s, r, v, R, V):
    """Mechanical energy [J] of the conservative system (can = 0, fraction f scaling removed)."""
    N = p.segments
    l0 = p.length / N
    area = np.pi * p.cable_diameter**2 / 4
    f = p.slice_fraction
    e = 0.5 * ((p.body_mass + p.body_added_mass) / f) * (V @ V) - p.net_buoyancy / f * R[1]
    for li in range(p.n_lines):
        for i in range(1, N + 1):
            ln = l0 if i < N else 0.5 * l0
            m = p.mass_per_length * ln
            vi = V if i == N else v[li, i]
            ri = R if i == N else r[li, i]
            e += 0.5 * m * (vi @ vi) + (m - p.rho * area * ln) * p.g * ri[1]
        for sg in range(N):
            a = r[li, sg] if sg < N else None
            b = R if sg == N - 1 else r[li, sg + 1]
            strain = (np.linalg.norm(b - a) - l0) / l0
            if strain > 0:
                e += 0.5 * p.axial_stiffness / l0 * (strain * l0) ** 2
    return e


def test_energy_conserved_without_drag_and_damping():
    """No drag, no damping, no current, no cable added mass: mechanical energy is conserved.

    RK4 is not symplectic: its per-step energy error is O((omega dt)^6) for the fastest axial
    mode, so the test (a) bounds the drift over 20 s at 0.1 x the stability limit by 1e-3 of
    the released energy E0 - E_eq, and (b) checks that the drift shrinks by more than 8x when
    dt halves (it must vanish as dt -> 0 if the forces are conservative; a modelling error, e.g.
    a non-conservative term or a wrong slice-fraction scaling, would not shrink).
    """
    from moorsweep.core.integrate import run_explicit

    p = _truss(N=8, hydro_model="none", damping_ratio=0.0, cdn=0.0, cdt=0.0, can=0.0, cat=0.0,
               seabed_y=-1000.0, slice_fraction=0.5, axial_stiffness=2e4)
    st = compute_statics(p)
    e_eq = _energy(p, None, st.equilibrium.r, st.equilibrium.v, st.equilibrium.R, st.equilibrium.V)
    drifts = []
    for fac in (0.2, 0.1):
        s0 = st.equilibrium.copy()
        s0.R[:] += (0.3, 0.2)  # released 0.36 m off equilibrium, lines stay taut
        e0 = _energy(p, None, s0.r, s0.v, s0.R, s0.V)
        dt = fac * p.explicit_dt_limit()
        w = make_work(p.n_lines, p.segments)
        n = int(20.0 / dt)
        out, tens = np.zeros((2, 13)), np.zeros((2, 2))
        sr, sT = np.zeros((2, 2, 9, 2)), np.zeros((2, 2, 9))
        status, _ = run_explicit(compile_params(p), s0.r, s0.v, s0.R, s0.V, s0.wk, initial_daf(p), 0.0, dt, n, n, n, 1.0, w, out,
                                 tens, sr, sT)
        assert status == 0
        assert np.hypot(out[1, 1] - out[0, 1], out[1, 2] - out[0, 2]) > 0.01  # it did move
        drifts.append(abs(_energy(p, None, s0.r, s0.v, s0.R, s0.V) - e0))
    assert drifts[1] < 1e-3 * (e0 - e_eq), (drifts, e0 - e_eq)
    assert drifts[0] > 8 * drifts[1], drifts


def test_implicit_matches_explicit_reference():
    """The generalised-alpha integrator against RK4 at its stability limit, paper case, 150 s.

    Issue 4 accuracy targets: mean fairlead tension within 0.5 %, y amplitude within 2 %,
    dominant periods within 1 %; here on a short run (the benchmark checks the full 700 s).
    """
    from moorsweep.core.metrics import response_metrics

    # the literature wake coefficients and an 8 m deep seabed (the values this test was tuned on)
    p = default_params(anchors=np.array([[-8.0, -8.0], [8.0, -8.0]]), seabed_y=-8.0, cl0=0.3, eps_y=0.3)
    ms = []
    for integ in ("explicit", "implicit"):
        r = simulate(p, SolverSettings(duration=150.0, integrator=integ))
        s = r.series
        ms.append((response_metrics(s["t"], s["x"], s["y"], s["fcable_x"], s["fcable_y"], s["tension_max"],
                                    s["fairlead_slack"], window=(50.0, None)), r.fairlead_tension[s["t"] > 50].mean()))
    (me, te), (mi, ti) = ms
    assert ti == pytest.approx(te, rel=0.005)
    assert mi["amp_y_m"] == pytest.approx(me["amp_y_m"], rel=0.02)
    assert mi["period_y_s"] == pytest.approx(me["period_y_s"], rel=0.01)
    assert mi["period_x_s"] == pytest.approx(me["period_x_s"], rel=0.01)


def test_spring_rig_analytic():
    """Linear spring rig (no cables, no hydro): equilibrium B/k, T = 2 pi sqrt(m/k), damped
    frequency sqrt(1 - zeta^2) omega and decay exp(-zeta omega t) (analytic oscillator).

    Tolerances: statics to 1e-6 (finite-difference stiffness of a linear spring is exact up to
    round-off); frequency 1e-3 (periodogram refinement on ~16 cycles, metrics tests show < 3e-4);
    decay rate 2 % (fit through the sampled peaks, 0.25 s sampling of a 24 s period; the
    generalised-alpha numerical damping at omega dt = 0.013 is ~1e-5 per cycle).
    """
    p = default_params(anchors=np.zeros((0, 2)), hydro_model="none", spring_stiffness=(20.0, 30.0),
                     spring_damping_ratio=(0.0, 0.02), net_buoyancy=3.0, current=0.0)
    r = simulate(p, SolverSettings(duration=400.0, initial="held"))
    m = p.body_mass + p.body_added_mass
    assert r.statics.y_eq == pytest.approx(3.0 / 30.0, rel=1e-6)
    assert r.statics.period_nx == pytest.approx(2 * np.pi * np.sqrt(m / 20.0), rel=1e-6)
    assert r.statics.period_ny == pytest.approx(2 * np.pi * np.sqrt(m / 30.0), rel=1e-6)
    t, y = r.series["t"], r.series["y"] - 0.1
    wn = np.sqrt(30.0 / m)
    assert dominant_frequency(t, y) == pytest.approx(wn * np.sqrt(1 - 0.02**2) / (2 * np.pi), rel=1e-3)
    from scipy.signal import find_peaks

    pk, _ = find_peaks(y)
    slope = np.polyfit(t[pk], np.log(y[pk]), 1)[0]  # envelope exp(-zeta omega_n t)
    assert -slope == pytest.approx(0.02 * wn, rel=0.02)
