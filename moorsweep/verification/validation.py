"""``moorsweep validate``: every validation case in one table, with its reference and source.

Rows: case, quantity, reference value and source, moorsweep value, error, tolerance, pass.
Groups (issue 5; ``cfd`` issue 10): statics (exact elastic catenary via MoorPy, analytic truss and spring rig),
wake oscillator V0-V4 (the experiments of Govardhan & Williamson 2000/2006 and Jauvtis & Williamson 2004) on the spring rig (the literature coefficient set
against the experiments as a comparison, and against an independent implementation, ``wake impl``),
convergence in segments
and time step (the analogue of Hu 2025 Tables 2-3), and the paper comparison (which is a
comparison, not a validation: its rows carry no pass/fail).  ``quick`` is the CI subset.

Writes ``validation.parquet``, ``validation.md`` and one figure per group into the output
directory; returns the table.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from moorsweep.core.metrics import response_metrics
from moorsweep.examples import EXAMPLES_DIR
from moorsweep.app.config import default_params
from moorsweep.core.model import SystemParams
from moorsweep.core.simulate import SolverSettings, simulate
from moorsweep.core.statics import compute_statics
# issue 11 item 5: the fast model against the stored CFD-coupled runs of the same cases, with the
# study's table and tolerances (relative: Y amplitude, half peak-to-peak, 25 %; Y period 5 %)
from moorsweep.verification.paper_cfd import TABLE as PAPER_CFD_TABLE
from moorsweep.verification.viv_rig import griffin_peak, rig_params, rig_response

GW = "Govardhan & Williamson 2006, J. Fluid Mech. 561, Griffin-plot fit (V1)"


@dataclass
class Row:
    group: str
    case: str
    quantity: str
    reference: float
    source: str
    value: float
    tolerance: str
    passed: bool | None  # None: comparison only
    known: str = ""  # a documented model limitation: its failure does not fail the run

    @property
    def error(self) -> float:
        if self.reference == 0 or not np.isfinite(self.reference):
            return float(self.value - self.reference)
        return float((self.value - self.reference) / abs(self.reference))


def _rel(group, case, qty, ref, src, val, tol):
    ok = bool(np.isfinite(val) and abs(val - ref) <= tol * abs(ref))
    return Row(group, case, qty, float(ref), src, float(val), f"±{100 * tol:g} %", ok)


def _range(group, case, qty, ref, src, val, lo, hi):
    ok = bool(np.isfinite(val) and lo <= val <= hi)
    return Row(group, case, qty, float(ref), src, float(val), f"[{lo:.3g}, {hi:.3g}]", ok)


# ---- 1. statics -------------------------------------------------------------------------------


def statics_rows(quick: bool, figs: dict | None = None) -> list[Row]:
    from moorsweep.core.integrate import make_work
    from moorsweep.core.kernels import line_forces
    from moorsweep.core.model import compile_params
    from moorsweep.core.statics import initial_guess, solve_equilibrium

    rows = []
    try:
        from moorpy.Catenary import catenary
    except ImportError:  # pragma: no cover
        catenary = None
    if catenary is not None:
        for case, anchor, kw, cb in (("suspended", (-50.0, 0.0), {}, -100.0),
                                     ("partly on seabed", (-50.0, -20.0), {"seabed_y": -20.0}, 0.0)):
            base = dict(anchors=np.array([anchor]), current=0.0, hydro_model="none", seabed_y=-100.0, length=60.0,
                        mass_per_length=60.0, cable_diameter=0.1, axial_stiffness=5e8, slice_fraction=1.0,
                        net_buoyancy=0.0)
            base.update(kw)
            p0 = default_params(segments=10, **base)
            _, _, fbh, fbv, _ = catenary(-anchor[0], -anchor[1], p0.length, p0.axial_stiffness, p0.cable_wet_weight,
                                         CB=cb)
            ref = float(np.hypot(fbh, fbv))
            errs = []
            for N in ((10, 50) if quick else (5, 10, 20, 50, 100)):
                p = default_params(segments=N, **base)
                s = solve_equilibrium(p, initial_guess(p), lock_body=True)
                w = make_work(1, N)
                line_forces(compile_params(p), s.r, s.v, 1e9, w.F, w.M, w.Ks, w.Ds, w.Kn, w.Cn, w.T, False)
                val = float(np.hypot(*w.F[0, -1]))
                tol = (1e-3 if case == "suspended" else 3e-3) if N >= 50 else 0.05
                rows.append(_rel("statics", f"catenary {case}, N = {N}", "fairlead reaction [N]", ref,
                                 "exact elastic catenary (MoorPy 1.3 catenary)", val, tol))
                errs.append((N, abs(val - ref) / ref))
            if figs is not None:
                figs.setdefault("catenary", {})[case] = errs
    if catenary is not None:
        rows += moorpy_current_rows()
    # taut two-line truss, analytic
    rho, g, vol, m = 1025.0, 9.81, 0.5, 200.0
    p = default_params(anchors=np.array([[-30.0, -30.0], [30.0, -30.0]]), current=0.0, hydro_model="morison", cd=0.0,
                     seabed_y=-30.0, length=41.97, segments=20, mass_per_length=0.08, cable_diameter=0.01,
                     axial_stiffness=2e5, slice_fraction=1.0, body_mass=m, body_diameter=np.sqrt(4 * vol / np.pi),
                     net_buoyancy=(rho * vol - m) * g)
    st = compute_statics(p)
    from scipy.optimize import brentq

    L, EA, B = p.length, p.axial_stiffness, p.net_buoyancy
    z = brentq(lambda z: 2 * EA * (np.hypot(30, z + 30) / L - 1) * (z + 30) / np.hypot(30, z + 30) - B, -29, 10)
    ls = np.hypot(30, z + 30)
    T = EA * (ls / L - 1)
    K = sum(EA / L * np.outer(e, e) + T / ls * (np.eye(2) - np.outer(e, e))
            for e in (np.array([sx * 30, z + 30]) / ls for sx in (-1, 1)))
    M = p.body_mass + p.body_added_mass
    src = "analytic taut truss (elastic strings)"
    rows.append(_rel("statics", "two-line truss", "fairlead tension [N]", T, src, float(np.max(st.fairlead_tension_eq)),
                     1e-3))
    rows.append(_rel("statics", "two-line truss", "natural period x [s]", 2 * np.pi * np.sqrt(M / K[0, 0]), src,
                     st.period_nx, 5e-3))
    rows.append(_rel("statics", "two-line truss", "natural period y [s]", 2 * np.pi * np.sqrt(M / K[1, 1]), src,
                     st.period_ny, 5e-3))
    return rows


def moorpy_current_rows() -> list[Row]:
    """The paper's two-line mooring (default geometry, whole AUV, 0.0809 m/s) vs a MoorPy System.

    MoorPy solves the same statics with exact elastic catenaries and its quasi-static current
    drag on the lines (``currentMod = 1``: setting ``ms.current`` alone leaves the lines without
    drag, issue 22 item 27); the AUV's mean drag 1/2 rho C_D D L U^2 is given to MoorPy as an
    external force.  Tolerances: fairlead reactions 0.3 %, height 1 mm (MoorPy's catenary is
    exact, our N = 40 discretisation error is ~0.1 mm); the current offset x (25 mm) 2 %: MoorPy
    sums each line's drag over its previous catenary's segments and spreads the total as a uniform
    load along the line (moorpy/line.py ``fCurrent``), where moorsweep applies each node's own
    normal and tangential drag (Hall 2015, MoorDyn's line model); measured +0.57 %.
    """
    import moorpy as mp

    from moorsweep.app.config import DEFAULT_ANCHORS, DEFAULT_SEABED_Y
    from moorsweep.core.integrate import make_work
    from moorsweep.core.kernels import line_forces
    from moorsweep.core.model import compile_params

    rho, g, U, L, w, d, EA, cd, D, span = 1025.0, 9.81, 0.0809, 12.0, 1.56, 0.02, 1e7, 1.2, 0.534, 7.0
    B = 49.0 * 7.0
    surf = 20.0  # MoorPy's z = y - surf
    ms = mp.System(depth=surf - DEFAULT_SEABED_Y, rho=rho, g=g)
    ms.setLineType(name="wire", lineType=dict(m=w, d_vol=d, EA=EA, w=(w - rho * np.pi * d * d / 4) * g, d_nom=d,
                                             Cd=1.2, CdAx=0.008, Ca=1.0, CaAx=0.0, material="wire"))
    for ax, ay in DEFAULT_ANCHORS:
        ms.addPoint(1, [ax, 0.0, ay - surf])
    ms.addPoint(0, [0.0, 0.0, 0.2 - surf], m=0.0, v=B / (rho * g),
                fExt=np.array([0.5 * rho * cd * D * span * U**2, 0.0, 0.0]))
    for k in (1, 2):
        ms.addLine(L, "wire", nSegs=40, pointA=k, pointB=3)
    ms.current = np.array([U, 0.0, 0.0])
    ms.currentMod = 1  # without it MoorPy puts no current drag on the lines (issue 22 item 27)
    ms.initialize()
    ms.solveEquilibrium(tol=1e-6)
    ref_r = ms.pointList[2].r
    p = default_params(anchors=np.array(DEFAULT_ANCHORS), current=U, seabed_y=DEFAULT_SEABED_Y, length=L, segments=40,
                     mass_per_length=w, cable_diameter=d, axial_stiffness=EA, slice_fraction=1.0, net_buoyancy=B,
                     body_mass=1438.0, body_diameter=D, body_span=span, hydro_model="morison", cd=cd)
    st = compute_statics(p)
    s = st.equilibrium
    wk = make_work(2, 40)
    line_forces(compile_params(p), s.r, s.v, 1e9, wk.F, wk.M, wk.Ks, wk.Ds, wk.Kn, wk.Cn, wk.T, False)
    src = "MoorPy 1.3 System (exact catenaries, quasi-static current drag on the lines)"
    case = "two-line paper mooring in 0.0809 m/s current, whole AUV"
    rows = [_rel("statics", case, "current offset x_eq [m]", float(ref_r[0]), src, st.x_eq, 0.02),
            Row("statics", case, "height y_eq [m]", float(ref_r[2] + surf), src, st.y_eq, "±1 mm",
                bool(abs(st.y_eq - ref_r[2] - surf) < 1e-3))]
    for k, ln in enumerate(ms.lineList):
        rows.append(_rel("statics", case, f"fairlead reaction line {k + 1} [N]", float(ln.TB), src,
                         float(np.hypot(*wk.F[k, -1])), 3e-3))
    return rows


# ---- 2. cable dynamics against MoorDyn ------------------------------------------------------------


def moordyn_rows(quick: bool, figs: dict | None = None) -> list[Row]:
    """Release and forced-surge cases against MoorDyn 2.7.2 (tests/test_vs_moordyn.py has more)."""
    try:
        import moordyn  # noqa: F401
    except ImportError:  # pragma: no cover
        return [Row("dynamics", "MoorDyn not installed (pip install 'moorsweep[test]')", "-", np.nan, "-", np.nan,
                    "-", None)]
    from moorsweep.verification.moordyn_ref import TRUSS_CASE, MDCase, paired, run_moordyn
    from moorsweep.core.simulate import simulate_forced

    rows = []
    src = "MoorDyn 2.7.2 (RK2, CFL 0.1), same lines and body"

    def rel_rms(a, ref):
        return float(np.sqrt(np.mean((a - ref) ** 2)) / np.ptp(ref))

    if not quick:  # release of the taut truss 0.32 m off equilibrium, still water, 20 s
        p, md = paired(**TRUSS_CASE, EA=2e5, release=(0.3, -19.9))
        ref = run_moordyn(MDCase(**md, ic="none", duration=20.0, dt_out=0.05))
        r = simulate(p, SolverSettings(duration=20.0, dt=0.01, output_dt=0.05, initial="held")).series
        n = min(len(r["t"]), len(ref["t"]))
        for k in ("x", "y"):
            rows.append(Row("dynamics", "truss release, implicit dt 0.01 s", f"RMS({k}) / range", 0.0, src,
                            rel_rms(r[k][:n], ref[k][:n]), "< 6.8e-4 ((omega_n dt)^2)",
                            rel_rms(r[k][:n], ref[k][:n]) < 6.8e-4))
    y0 = -20.0
    p, md = paired(**TRUSS_CASE, EA=2e5, release=(0.0, y0))
    p = replace(p, hydro_model="none", net_buoyancy=0.0)
    w = 2 * np.pi / 10.0

    def motion(t):
        return (np.sin(w * t), y0, w * np.cos(w * t), 0.0, -w * w * np.sin(w * t), 0.0)

    ours = simulate_forced(p, SolverSettings(duration=20.0, dt=0.005, output_dt=0.05), motion)
    ref = run_moordyn(MDCase(**md, duration=20.0, dt_out=0.05, forced_motion=lambda t: motion(t)[:2]))
    n = min(len(ours["t"]), len(ref["t"]))
    if figs is not None:
        figs["forced"] = (ours["t"][:n], ours["fline_x"][:n], ours["fline_y"][:n], ref["fline_x"][:n],
                          ref["fline_y"][:n])
    for k in ("fline_x", "fline_y"):
        e = rel_rms(ours[k][1:n], ref[k][1:n])
        rows.append(Row("dynamics", "forced surge 1 m / 10 s (slack-snap)", f"RMS({k}) / range", 0.0, src, e,
                        "< 5e-3", e < 5e-3))
    rows.append(_rel("dynamics", "forced surge 1 m / 10 s (slack-snap)", "peak fairlead tension [N]",
                     float(ref["tension_fairlead"][1:n].max()), src, float(ours["tension_fairlead"][1:n].max()), 2e-3))
    return rows


# ---- 3. wake oscillator V0-V4 -------------------------------------------------------------------


def vdp_frequency_factor(eps: float) -> float:
    """omega/Omega of the van der Pol limit cycle: 1 - e^2/16 + 17 e^4/3072 + 35 e^6/884736.

    Lindstedt-Poincare series (e.g. Nayfeh & Mook 1979); its next term is ~1e-5 at eps = 0.8.
    """
    return 1.0 - eps**2 / 16.0 + 17.0 * eps**4 / 3072.0 + 35.0 * eps**6 / 884736.0


# Documented limitations of the reduced-order model (docs/calibration.md): shown as
# failures in the table, with the reason, but they do not make `moorsweep validate` fail.
KNOWN_LIMITATIONS = (
    (lambda r: r.group == "wake V1" and "m* = 2.4, alpha = 0.5 " in r.case and "calibrated" in r.case,
     "the wake-oscillator Griffin curve falls faster with damping than the G&W formula; one (C_L0, eps) "
     "set cannot fit both ends (docs/calibration.md)"),
    (lambda r: r.group == "wake V3" and r.quantity.startswith(("peak A*_y", "A*_x")),
     "the 2-DOF 'super-upper' branch and the in-line amplitude are not reached: the set is fitted to 1-DOF "
     "data; the joint fit to V1-V3 (docs/calibration.md 'Joint fit', 99 points) reaches them only with "
     "C_L0 0.9-0.98 and A_y 4-5, at the band edge (A*_y 1.26-1.33 against 1.25) and above the fixed-cylinder "
     "lift, and agrees less with the CFD-coupled paper cases: not adopted; the in-line oscillator refitted "
     "alone at this set passes V3 at 2 of 64 points, both beside the in-line runaway (calibration.md)"),
    (lambda r: r.group == "wake V2",
     "the synchronisation range and lower-branch frequency are not fitted (V1 only); in the joint fit to "
     "V1-V3 (docs/calibration.md 'Joint fit') every good point fails m* 0.9 (A* stays above 1/4 of its "
     "peak to U* 25) and m* 2.4's f/f_n is won only by the not-adopted A_y 4-5 sets: a limit of one "
     "van der Pol oscillator with a constant St"),
    (lambda r: r.group in ("sync V1", "sync V3") and r.quantity.startswith("peak A*_y"),
     "MoorDyn's published sync set has a constant C_v = 0.8 and f0 = 0.18: locked in, the lift's power "
     "(1/2 rho D U^2 C_v Y'/2) balances the relative-velocity drag's (1/2 rho D U C_D Y'^2/2), so "
     "A* = C_v / (2 pi f^ C_D) = 0.59, whatever m* and zeta (measured peaks 0.58-0.61 at m* 0.9-2.6, "
     "0.34-0.38 at alpha 0.5 where the structural damping adds): the upper branch needs an A/D-dependent "
     "C_v(A/D) (Thorsen et al. 2016), whose published values were not retrievable here "
     "(hydro.sync.cv_curve takes them; docs/sync_model.md)"),
    (lambda r: r.group == "sync V3" and r.quantity.startswith("A*_x"),
     "no in-line vortex force: the in-line extension (Ulveseter et al. 2018/2019, hydro.sync.cv_inline) is "
     "off, its published coefficients not being retrievable, so A*_x (0.02) comes from the fluctuating "
     "relative-velocity drag alone (docs/sync_model.md)"),
    (lambda r: r.group == "sync V2",
     "with a constant C_v the force keeps its amplitude outside the synchronisation band: the phase slips "
     "(Adler) but the mass is still driven at f^ ~ f0 - df above its resonance, A* ~ C_v / (2 (m* + C_a) "
     "(pi/4) (2 pi f^)^2 (1 - f_n^2/f^2)) ~ 0.4, measured 0.36 (m* 2.4) and 0.48 (m* 0.9) at U* 25, above "
     "1/4 of the peak: the synchronisation never ends in this test's sense (docs/sync_model.md)"),
    (lambda r: r.group == "wake V4" and "DAF none" in r.case,
     "by design: relative-velocity drag alone amplifies the mean drag too little (Blevins 1990; Vandiver 1983); "
     "use hydro.drag_amplification"),
)


def mark_known(rows: list[Row]) -> list[Row]:
    """Attach the reason of a documented limitation to the rows it covers."""
    for r in rows:
        for pred, why in KNOWN_LIMITATIONS:
            if r.passed is not None and pred(r):
                r.known = why
                break
    return rows


def verdict(r: Row) -> str:
    """pass / FAIL / known limitation (fails, documented) / XPASS (a known limitation passed)."""
    if r.passed is None:
        return "-"
    if r.known:
        return "XPASS" if r.passed else "known limitation"
    return "pass" if r.passed else "FAIL"


# The spring-rig grids of the wake rows (quick: the CI subset).  Also used by the joint calibration
# (moorsweep.studies.calibration --joint), which fits the coefficient set to exactly these rows.
V1_GRID = {"quick": dict(m_stars=(2.4,), alphas=(0.01, 0.1, 0.5), ustars=(4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0)),
           "full": dict(m_stars=(2.4, 0.9), alphas=(0.01, 0.02, 0.05, 0.1, 0.2, 0.5),
                        ustars=(3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 12.0, 14.0))}
V2_TARGETS = {2.4: (12.5, 1.35), 0.9: (21.3, 2.30)}  # m*: (end of synchronisation U*, f/f_n there)
V2_USTARS = tuple(np.arange(4.0, 26.0, 1.0))
V3_USTARS = {"quick": (5.0, 6.0, 7.0, 8.0, 10.0), "full": (4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 12.0)}


def _nanmax(v) -> float:
    v = np.asarray(v, float)
    return float(np.nanmax(v)) if np.isfinite(v).any() else float("nan")


def wake_v1_rows(base: SystemParams, label: str, m_stars, alphas, ustars, response=rig_response, group="wake V1"):
    """V1, the modified Griffin plot (1-DOF): peak A*_y over ``ustars`` for each m* and alpha.

    ``response`` runs one rig point (:func:`rig_response`; the joint calibration passes one that
    turns a diverged run into NaN).  Returns (rows, curves)."""
    rows, curves = [], {}
    for ms_ in m_stars:
        pk = []
        for a in alphas:
            zeta = a / (ms_ + base.body_ca)
            amps = [response(rig_params(base, ms_, zeta, u))["A_y"] for u in ustars]
            pk.append(_nanmax(amps))
            rows.append(_rel(group, f"1-DOF m* = {ms_}, alpha = {a} ({label})", "peak A*_y [-]", griffin_peak(a), GW,
                             pk[-1], 0.20))
        curves[f"griffin m*={ms_}"] = (alphas, pk)
    return rows, curves


def end_of_synchronisation(ustars, amps) -> tuple[int | None, float]:
    """The last U* whose A*_y is above 1/4 of the peak: (its index, U*); U* is inf where that is the
    last U* of the sweep, and (None, nan) where every point diverged (V2's definition)."""
    amps = np.asarray(amps, float)
    if not np.isfinite(amps).any():
        return None, float("nan")
    last = int(np.nonzero(amps > 0.25 * np.nanmax(amps))[0].max())
    return last, (float(ustars[last]) if last < len(ustars) - 1 else np.inf)


def wake_v2_rows(base: SystemParams, label: str, targets=None, ustars=V2_USTARS, response=rig_response,
                 group="wake V2"):
    """V2, the mass-ratio trend (1-DOF, zeta = 0): end of synchronisation (last U* with A* above
    1/4 of the peak; inf where that is the last U* of the sweep) and f/f_n there.  (rows, curves)"""
    rows, curves = [], {}
    for ms_, (uend, fl) in (V2_TARGETS if targets is None else targets).items():
        us = np.array(ustars)
        res = [response(rig_params(base, ms_, 0.0, u)) for u in us]
        amps = np.array([r["A_y"] for r in res])
        last, u_end = end_of_synchronisation(us, amps)
        f_last = res[last]["f_ratio"] if last is not None else float("nan")
        rows.append(_rel(group, f"1-DOF m* = {ms_}, zeta = 0 ({label})", "end of synchronisation U* "
                         "(A* > 1/4 of peak)", uend, "Govardhan & Williamson 2000/2002 (V2)", u_end, 0.20))
        rows.append(_rel(group, f"1-DOF m* = {ms_}, zeta = 0 ({label})", "f/f_n at the last synchronised U*",
                         fl, "Williamson & Govardhan 2004 (V2)", f_last, 0.10))
        curves[f"trend m*={ms_}"] = (us, amps)
    return rows, curves


def wake_v3_rows(base: SystemParams, label: str, ustars3, response=rig_response, group="wake V3"):
    """V3, 2-DOF low mass (m* 2.6, f_nx = f_ny, zeta = 0): peak A*_y over ``ustars3``, f_x/f_y and
    A*_x there.  (rows, curves, index of the peak U*)"""
    res3 = [response(rig_params(base, 2.6, 0.0, u, two_dof=True)) for u in ustars3]
    ay = np.array([r["A_y"] for r in res3], float)
    j = int(np.nanargmax(ay)) if np.isfinite(ay).any() else 0
    rows = [_rel(group, f"2-DOF m* = 2.6 ({label})", "peak A*_y [-]", 1.5,
                 "Jauvtis & Williamson 2004 (V3)", res3[j]["A_y"], 0.25 / 1.5),
            _rel(group, f"2-DOF m* = 2.6 ({label})", "f_x / f_y at the peak", 2.0,
                 "Jauvtis & Williamson 2004 (V3)", res3[j]["fx_fy"], 0.05 / 2.0),
            _range(group, f"2-DOF m* = 2.6 ({label})", "A*_x at the peak", 0.25,
                   "Jauvtis & Williamson 2004, order 0.1-0.4 (V3)", res3[j]["A_x"], 0.1, 0.4)]
    return rows, {"2dof m*=2.6": (ustars3, [r["A_y"] for r in res3])}, j


# LIT_IMPL_REF: an independent implementation, run during the model research, of the same 2-DOF relative-velocity model
# (scipy solve_ivp, continuation up-sweep, statistics over the last 40 % of each run) with the
# literature coefficients (C_L0 0.3, eps 0.3, A 12, C_D = 1.2 + 0.1 p) on linear springs, f_nx = f_ny,
# zeta 0.  Its numbers check moorsweep's implementation of that set, code against code.
LIT_IMPL = ("independent solve_ivp implementation of the same 2-DOF model with the "
            "literature coefficients [C]")
LIT_IMPL_USTARS = (4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 12.0)
# Tolerances (chosen here from how the reference quotes its numbers, not from moorsweep's values):
# A*_y +-10 %: two digits, an unstated U* step (the m* 2.6 peak is quoted at "U* 6-7") and
# continuation there against a start from rest on the rig; A*_x +-25 %: one significant digit
# (0.02); f_y/f_n +-5 %: three digits, the spectral peak of a finite window; the end of
# synchronisation: the quoted range 8-9, with V2's definition (A*_y above 1/4 of the peak).
LIT_IMPL_TOL = {"A_y": 0.10, "A_x": 0.25, "f_ratio": 0.05}
LIT_IMPL_REF = {2.6: {"A_y": 0.53, "A_x": 0.02, "u_end": (8.0, 9.0)},
                0.9: {"A_y": 0.54, "A_x": 0.045, "f_ratio": (10.0, 1.43)}}


def wake_impl_rows(lit: SystemParams, response=rig_response) -> list[Row]:
    """The literature set on the 2-DOF rig against an independent solve_ivp implementation of it (its quoted numbers: LIT_IMPL_REF in moorsweep/verification/validation.py)."""
    rows = []
    for ms_, ref in LIT_IMPL_REF.items():
        us = np.array(LIT_IMPL_USTARS)
        res = [response(rig_params(lit, ms_, 0.0, u, two_dof=True)) for u in us]
        case = f"2-DOF m* = {ms_}, zeta = 0 (literature)"
        ay = np.array([r["A_y"] for r in res])
        rows.append(_rel("wake impl", case, "peak A*_y over U* 4-12 [-]", ref["A_y"], LIT_IMPL, _nanmax(ay),
                         LIT_IMPL_TOL["A_y"]))
        rows.append(_rel("wake impl", case, "max A*_x over U* 4-12 [-]", ref["A_x"], LIT_IMPL,
                         _nanmax([r["A_x"] for r in res]), LIT_IMPL_TOL["A_x"]))
        if "u_end" in ref:
            lo, hi = ref["u_end"]
            rows.append(_range("wake impl", case, "end of synchronisation U* (A* > 1/4 of peak)", 0.5 * (lo + hi),
                               LIT_IMPL, end_of_synchronisation(us, ay)[1], lo, hi))
        if "f_ratio" in ref:
            u, fr = ref["f_ratio"]
            rows.append(_rel("wake impl", case, f"f_y/f_n at U* = {u:g}", fr, LIT_IMPL,
                             res[int(np.nonzero(us == u)[0][0])]["f_ratio"], LIT_IMPL_TOL["f_ratio"]))
    return rows


def as_comparison(rows: list[Row], why: str) -> list[Row]:
    """Turn rows into comparisons (no verdict), keeping their reference, value and error."""
    for r in rows:
        r.source, r.tolerance, r.passed = f"{r.source}; comparison only: {why}", "-", None
    return rows


# The literature set against the experiments (V1-V3): shown, not judged.  The set is Facchinetti's
# published one; moorsweep claims for it only that it is implemented right (group 'wake impl').
LIT_COMPARISON = ("the literature set is not calibrated for low m* and under-predicts it 2-3x "
                  "(Facchinetti et al. 2004 under-predict light cylinders 2-3x, docs/calibration.md), which is why the default is calibrated; its implementation is "
                  "checked in 'wake impl'")


def wake_rows(base: SystemParams, quick: bool, label: str) -> tuple[list[Row], dict]:
    rows, curves = [], {}
    # V0: clamped cylinder
    p = rig_params(base, 1.0, 0.0, 5.0, two_dof=True, clamped=True)
    r = simulate(p, SolverSettings(duration=400.0 / (p.strouhal * p.current / p.body_diameter) / 20, initial="held"))
    s = r.series
    win = s["t"] > 0.5 * s["t"][-1]
    q0 = 0.5 * p.rho * p.current**2 * p.body_diameter
    from moorsweep.core.metrics import dominant_frequency

    rows.append(_rel("wake V0", f"clamped ({label})", "q amplitude [-]", 2.0, "van der Pol limit cycle, amplitude 2 (analytic)",
                     0.5 * np.ptp(s["q"][win]), 0.01))
    rows.append(_rel("wake V0", f"clamped ({label})", "lift amplitude / (1/2 rho U^2 D C_L0)", 1.0, "analytic (the wake force of the limit cycle)",
                     0.5 * np.ptp(s["fhyd_y"][win]) / (q0 * p.cl0), 0.01))
    f_vdp = p.strouhal * p.current / p.body_diameter * vdp_frequency_factor(p.eps_y)
    rows.append(_rel("wake V0", f"clamped ({label})", "lift frequency [Hz]", f_vdp,
                     "St U/D x van der Pol frequency series (Lindstedt-Poincare)",
                     dominant_frequency(s["t"][win], s["fhyd_y"][win]), 2e-3))
    rows.append(_rel("wake V0", f"clamped ({label})", "mean drag / (1/2 rho U^2 D C_D0)", 1.0, "analytic (the wake force of the limit cycle)",
                     s["fhyd_x"][win].mean() / (q0 * p.cd), 5e-3))
    quick_or_full = "quick" if quick else "full"
    r1, c1 = wake_v1_rows(base, label, **V1_GRID[quick_or_full])
    rows += r1
    curves.update(c1)
    # V2: mass-ratio trend (1-DOF, zeta = 0): end of synchronisation and lower-branch frequency
    if not quick:
        r2, c2 = wake_v2_rows(base, label)
        rows += r2
        curves.update(c2)
    # V3: 2-DOF low mass, f_nx = f_ny, zeta = 0
    ustars3 = V3_USTARS[quick_or_full]
    r3, c3, j = wake_v3_rows(base, label, ustars3)
    rows += r3
    curves.update(c3)
    # V4: mean drag amplification at the V3 peak, with and without the DAF option
    for daf in ("none", "blevins"):
        b = replace(base, drag_amplification=daf)
        r4 = rig_response(rig_params(b, 2.6, 0.0, ustars3[j], two_dof=True))
        a = r4["A_y"]
        lo = 1 + 1.043 * (2 * a / np.sqrt(2)) ** 0.65  # Vandiver with A_rms = A/sqrt(2)
        hi = 1 + 2.1 * a  # Blevins
        rows.append(_range("wake V4", f"2-DOF m* = 2.6, DAF {daf} ({label})", f"C_D,mean / C_D0 at A* = {a:.2f}",
                           0.5 * (lo + hi), "between Vandiver and Blevins +-15 % (V4)", r4["cd_mean"] / b.cd,
                           0.85 * lo, 1.15 * hi))
    return rows, curves


def sync_rows(base: SystemParams, quick: bool, label: str = "sync, MoorDyn set") -> tuple[list[Row], dict]:
    """The synchronisation model (``hydro.model: sync``, docs/sync_model.md) against the same
    experiments as the wake oscillator: V1 (modified Griffin plot, Govardhan & Williamson 2006),
    V2 (end of synchronisation and lower-branch frequency, Govardhan & Williamson 2000/2002) and V3
    (2-DOF low mass, Jauvtis & Williamson 2004), with the tolerances of the wake rows
    (docs/validation.md).  ``base``: rig parameters with the sync model's published set; nothing is fitted to these
    targets, so the rows are judged (pass/fail) as they come."""
    q = "quick" if quick else "full"
    rows, curves = [], {}
    r1, c1 = wake_v1_rows(base, label, **V1_GRID[q], group="sync V1")
    rows += r1
    curves.update({f"sync {k}": v for k, v in c1.items()})
    if not quick:
        r2, c2 = wake_v2_rows(base, label, group="sync V2")
        rows += r2
        curves.update({f"sync {k}": v for k, v in c2.items()})
    r3, c3, _j = wake_v3_rows(base, label, V3_USTARS[q], group="sync V3")
    rows += r3
    curves.update({f"sync {k}": v for k, v in c3.items()})
    return rows, curves


# ---- 4. convergence ------------------------------------------------------------------------------


def convergence_rows(paper: SystemParams, settings: SolverSettings, window, quick: bool) -> tuple[list[Row], dict]:
    rows, data = [], {}
    segs = (10, 20, 40) if quick else (10, 20, 40, 80)
    dts = (0.1, 0.05, 0.025) if quick else (0.1, 0.05, 0.025, 0.0125)

    def run(p, s):
        r = simulate(p, s).series
        m = response_metrics(r["t"], r["x"], r["y"], r["fcable_x"], r["fcable_y"], r["tension_max"],
                             r["fairlead_slack"], window=window)
        return 1.0 / m["period_y_s"], m["amp_y_m"]

    for name, values, make in (("segments", segs, lambda v: (replace(paper, segments=v), settings)),
                               ("dt [s]", dts, lambda v: (paper, replace(settings, dt=v)))):
        out = [run(*make(v)) for v in values]
        data[name] = (values, out)
        for k in range(1, len(values)):
            for qi, qty in enumerate(("f_y", "amp_y")):
                prev, cur = out[k - 1][qi], out[k][qi]
                change = abs(cur - prev) / abs(cur)
                default = (name == "segments" and values[k - 1] == paper.segments) or \
                          (name == "dt [s]" and np.isclose(values[k - 1], 0.05))
                rows.append(Row("convergence", f"paper case, {name} {values[k - 1]} -> {values[k]}",
                                f"relative change of {qty}", 0.0, "Hu 2025 Tables 2-3 analogue; default must be < 2 %",
                                float(change), "< 2 % at the default" if default else "-",
                                bool(change < 0.02) if default else None))
    return rows, data


# ---- paper comparison ------------------------------------------------------------------------------


PAPER = {"amp_y_v0809": 1.112, "amp_y_L14": 1.431, "fcable_y": 49.0, "cycle_s": 100.0}


def _case_metrics(case) -> tuple[dict, dict]:
    """Simulate one validated case; (its window metrics, its series)."""
    p, s = case.to_params(), case.run_settings()
    ser = simulate(p, s).series
    m = response_metrics(ser["t"], ser["x"], ser["y"], ser["fcable_x"], ser["fcable_y"], ser["tension_max"],
                         ser["fairlead_slack"], window=case.analysis.window, y_release=p.release[1])
    return m, ser


def paper_rows(root: Path) -> tuple[list[Row], dict]:
    """Run the bundled velocity.yaml and length.yaml examples (``root``) and compare with Hu 2025."""
    from moorsweep.app.sweep import load_plan

    rows, series = [], {}
    src = "Hu 2025 (URANS CFD); comparison, not validation"
    for sweep in ("velocity", "length"):
        plan = load_plan(root / f"{sweep}.yaml")
        res = []
        for job in plan.jobs:
            m, ser = _case_metrics(job.case)
            res.append((job.coords, m, ser))
        series[sweep] = res
        key = "current.velocity" if sweep == "velocity" else "cable.length"
        for coords, m, ser in res:
            v = coords[key]
            lab = f"{sweep}: {key} = {v}"
            if (sweep == "velocity" and np.isclose(v, 0.0809)) or (sweep == "length" and np.isclose(v, 14.0)):
                ref = PAPER["amp_y_v0809"] if sweep == "velocity" else PAPER["amp_y_L14"]
                for q in ("amp_y_m", "amp_y_rms_m", "y_dev_max_m"):
                    rows.append(Row("paper", lab, f"Y amplitude as {q}", ref, src, m[q], "-", None))
                rows.append(Row("paper", lab, "f_y / f_x (paper: 2)", 2.0, src, m["freq_ratio_y_x"], "-", None))
                rows.append(Row("paper", lab, "figure-8 cycle = 1/f_x [s] (paper ~100)", PAPER["cycle_s"], src,
                                m["period_x_s"], "-", None))
            rows.append(Row("paper", lab, "-Fcable_y mean [N] (paper ~49)", PAPER["fcable_y"], src,
                            -m["fcable_y_mean_n"], "-", None))
            rows.append(Row("paper", lab, f"trajectory class: {m['trajectory']}", np.nan, src, np.nan, "-", None))
        amps = [m["amp_y_m"] for _, m, _ in res]
        if sweep == "velocity":
            mono = float(np.all(np.diff(amps) > 0))
            rows.append(Row("paper", "velocity sweep", "amp_y increases with v (1 = yes)", 1.0, src, mono, "-", None))
        else:
            rows.append(Row("paper", "length sweep", "amp_y largest at L = 14 m (1 = yes)", 1.0, src,
                            float(int(np.argmax(amps)) == 1), "-", None))
    return rows, series


# ---- CFD-coupled paper cases (stored campaign) -----------------------------------------------------


def paper_cfd_rows(root: Path, table: Path = PAPER_CFD_TABLE) -> list[Row]:
    """The stored CFD-coupled campaign (``moorsweep run paper_cfd``, written by
    ``python -m moorsweep.studies.paper_compare``) against Hu 2025 (comparison rows), and the
    fast model, run here on the same cases (``root/paper_cfd.yaml`` with ``hydro.model: wake2dof``,
    coefficient sets ``calibrated`` and ``cfd2d``), against it (issue 11 item 5: Y amplitude within
    25 %, Y period within 5 %).  Without the table (a build that does not ship it) there are no rows."""
    import pandas as pd

    from moorsweep.app.sweep import load_plan

    if not Path(table).is_file():
        return []
    df = pd.read_csv(table)
    cfd = df[df["model"] == "cfd"].set_index("case")
    rev = str(df.get("git_revision", pd.Series(["?"])).iloc[0])[:10]
    src = f"stored CFD-coupled run (moorsweep run paper_cfd, D/dx 16, git {rev}; {Path(table).name})"
    rows: list[Row] = []
    # the D/dx-16 campaign (model "cfd") and the finer runs (models "cfd-dxNN", NN = D/dx)
    cells = {m: (16 if m == "cfd" else int(m[len("cfd-dx"):])) for m in dict.fromkeys(df["model"])
             if m == "cfd" or re.fullmatch(r"cfd-dx\d+", m)}
    grids = {m: f"D/dx {n}" for m, n in cells.items()}
    for model, grid in grids.items():
        tab = df[df["model"] == model].set_index("case")
        gsrc = src.replace("D/dx 16", grid)
        for case, ref_amp in (("v0.0809 L12 a10", PAPER["amp_y_v0809"]), ("v0.0648 L14 a10", PAPER["amp_y_L14"])):
            if case not in tab.index or not np.isfinite(tab.loc[case, "amp_y_m"]):
                continue
            c = tab.loc[case]
            lab = f"CFD-coupled ({grid}) {case}"
            for q in ("amp_y_m", "range_y_m", "amp_y_rms_m", "y_dev_max_m"):
                rows.append(Row("paper (CFD)", lab, f"Y amplitude as {q}", ref_amp, "Hu 2025; " + gsrc, float(c[q]),
                                "-", None))
            rows.append(Row("paper (CFD)", lab, "f_y / f_x (paper: 2)", 2.0, "Hu 2025; " + gsrc,
                            float(c["freq_ratio_y_x"]), "-", None))
            rows.append(Row("paper (CFD)", lab, f"trajectory class: {c['trajectory']}", np.nan, "Hu 2025; " + gsrc,
                            np.nan, "-", None))
    return rows


def design_map_rows() -> list[Row]:
    """The fast models against the CFD-verified design map (issue 21 item 4;
    :mod:`moorsweep.verification.design_map`: every stored D/dx-24, 700-s CFD-coupled case), with
    the gate of :mod:`moorsweep.verification.gate`: per case the r.m.s. Y amplitude (25 %), the Y
    period (max(10 %, twice the flow solver's own spread from the perturbed-release runs)), the
    mean offset x, y and the mean vertical cable force (10 %; offsets under 1 cm in absolute
    terms), the orbit class; over the map the fractions (amplitude 80 %, period 70 %, orbit 80 %)
    and the cable length of maximum amplitude at each velocity.  The default model (wake2dof,
    calibrated), sync with MoorDyn's published set and sync with the cfd24 set (trained on the flow
    solver's forced-motion data, never on these free cases).  No row is a known limitation: a miss
    fails."""
    from moorsweep.verification import design_map as dm

    df = dm.load_map()
    if not len(df):
        return []
    spread, _ = dm.period_spread(df)
    rows: list[Row] = []
    src = "CFD-coupled design map, D/dx 24, 700 s (verification/data: paper_cfd.csv cfd-dx24, design_map_cfd.csv)"
    models = [("wake2dof", None, "wake2dof, calibrated (default)"), ("sync", None, "sync, MoorDyn set"),
              ("sync", "cfd24", "sync, cfd24 set")]  # cfd24: trained on forced-motion CFD, judged on free cases
    for model, cset, name in models:
        per, t = dm.judge(df, model, {"hydro.coefficients": cset} if cset else None)
        for c in per:
            lab = f"{c['case']} ({name})"
            for key, qty in (("amp_y_rms_m", "amp_y_rms [m]"), ("period_y_s", "period_y [s]"),
                             ("x_mean_m", "x_mean [m]"), ("y_mean_m", "y_mean [m]"),
                             ("fcable_y_mean_n", "fcable_y_mean [N]")):
                ref, val, tol = c[f"{key}_cfd"], c[f"{key}_fast"], c[f"{key}_tol"]
                tol_txt = f"±{100 * tol:g} %" + (" or 1 mm" if key in ("x_mean_m", "y_mean_m") else "")
                if np.isfinite(ref):
                    rows.append(Row("fast vs CFD", lab, f"{qty}, fast against CFD", float(ref), src + "; gate",
                                    float(val), tol_txt, bool(c[f"{key}_ok"])))
                else:  # the CFD run has no such value in its window (no dominant period): counted as a miss above
                    rows.append(Row("fast vs CFD", lab, f"{qty}, fast against CFD (CFD: no value; a miss in the "
                                    f"fractions)", float(ref), src + "; gate", float(val), "-", None))
            rows.append(Row("fast vs CFD", lab, f"orbit class: fast {c['orbit_fast']}, CFD {c['orbit_cfd']}",
                            np.nan, src + "; gate", np.nan, "same", bool(c["orbit_ok"])))
        tot = f"map, {t['n']} cases ({name})"
        for key, qty, target in (("amp_frac", "fraction of cases with amp_y_rms within 25 %", 0.8),
                                 ("period_frac", f"fraction with period_y within max(10 %, 2 x spread {spread:.3f})", 0.7),
                                 ("orbit_frac", "fraction with the CFD's orbit class", 0.8)):
            rows.append(Row("fast vs CFD", tot, qty, target, "issue 21 item 4 (gate)", float(t[key]), f">= {target:g}",
                            bool(t[key] >= target)))
        for v, (lf, lc, ls) in t["lmax"].items():
            rows.append(Row("fast vs CFD", tot, f"L of max amp_y_rms at v = {v:g} m/s over {ls} m", float(lc),
                            "CFD design map; gate", float(lf), "same L", bool(lf == lc)))
    return rows


# ---- driver ---------------------------------------------------------------------------------------


def cfd_rows(quick: bool) -> list[Row]:
    """Group ``cfd``: the flow solver's benchmarks (:func:`moorsweep.cfd.validation.rows`; the
    quick variant at D/dx 12 in ``quick``, about 1.5 min on 2 cores), as table rows: the
    reference is the middle of the pass band, the tolerance the band, the source the row's note."""
    from moorsweep.cfd.validation import rows as flow_rows

    out = []
    for r in flow_rows(quick=quick):
        name = r["name"]
        case, _, qty = name.partition(": ")
        out.append(Row("cfd", case, qty or name, 0.5 * (r["low"] + r["high"]), r["note"], r["value"],
                       f"[{r['low']:.3g}, {r['high']:.3g}]", bool(r["passed"])))
    return out


def run_validation(out: Path, quick: bool = False, root: Path | None = None):
    """Run the cases, write the table and figures; returns a pandas DataFrame."""
    import pandas as pd

    from moorsweep.app.config import Case, load_case

    root = EXAMPLES_DIR if root is None else Path(root)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figs: dict = {}
    rows: list[Row] = statics_rows(quick, figs) + moordyn_rows(quick, figs)
    calibrated = Case().to_params()
    lit = Case.model_validate({"hydro": {"coefficients": "literature"}}).to_params()
    rig = dict(anchors=np.zeros((0, 2)))
    w_rows, curves = wake_rows(replace(calibrated, **rig), quick, "calibrated")
    rows += w_rows
    rows += wake_impl_rows(replace(lit, **rig))
    sync = Case.model_validate({"hydro": {"model": "sync"}}).to_params()
    rows += sync_rows(replace(sync, **rig), quick)[0]
    if not quick:
        w_lit, curves_lit = wake_rows(replace(lit, **rig), quick, "literature")
        as_comparison([r for r in w_lit if r.group in ("wake V1", "wake V2", "wake V3")], LIT_COMPARISON)
        rows += w_lit
    else:
        curves_lit = {}
    paper_case = load_case(root / "paper.yaml")
    c_rows, conv = convergence_rows(paper_case.to_params(), paper_case.to_settings(), paper_case.analysis.window, quick)
    rows += c_rows
    series = {}
    if not quick:
        p_rows, series = paper_rows(root)
        rows += p_rows + paper_cfd_rows(root) + design_map_rows()
    rows += cfd_rows(quick)
    mark_known(rows)
    df = pd.DataFrame([{**r.__dict__, "error": r.error, "result": verdict(r)} for r in rows])
    df.to_parquet(out / "validation.parquet", index=False)
    _figures(out, curves, curves_lit, conv, series, figs)
    _markdown(out, df, quick)
    return df


def _figures(out: Path, curves, curves_lit, conv, series, figs) -> None:
    from matplotlib.figure import Figure

    if "catenary" in figs:
        fig = Figure(figsize=(5, 3.5))
        ax = fig.subplots()
        for case, errs in figs["catenary"].items():
            ax.loglog([e[0] for e in errs], [max(e[1], 1e-7) for e in errs], "o-", label=case)
        ax.axhline(1e-3, color="k", ls=":", label="0.1 % (issue 2, N = 50)")
        ax.set_xlabel("segments N [-]")
        ax.set_ylabel("|fairlead reaction error| [-]")
        ax.set_title("lumped mass vs exact elastic catenary (MoorPy)")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "statics.png", dpi=110)
    if "forced" in figs:
        t, ox, oy, rx, ry = figs["forced"]
        fig = Figure(figsize=(8, 3.5))
        ax = fig.subplots()
        ax.plot(t, rx, "k-", lw=2, label="MoorDyn 2.7.2, F_x")
        ax.plot(t, ox, "C1--", label="moorsweep, F_x")
        ax.plot(t, ry, "0.5", lw=2, label="MoorDyn 2.7.2, F_y")
        ax.plot(t, oy, "C0--", label="moorsweep, F_y")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("line force on the fairlead [N]")
        ax.set_title("forced surge 1 m / 10 s of the taut truss (slack-snap)")
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(out / "dynamics.png", dpi=110)

    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    a_grid = np.linspace(0.005, 0.6, 100)
    ax1.semilogx(a_grid, griffin_peak(a_grid), "k-", label="Govardhan & Williamson 2006")
    for name, (x, y) in curves.items():
        if name.startswith("griffin"):
            ax1.semilogx(x, y, "o-", label=f"moorsweep calibrated, {name.split()[1]}")
    for name, (x, y) in curves_lit.items():
        if name.startswith("griffin"):
            ax1.semilogx(x, y, "s--", label=f"moorsweep literature, {name.split()[1]}")
    ax1.set_xlabel("mass-damping alpha = (m* + C_A) zeta [-]")
    ax1.set_ylabel("peak A*_y [-]")
    ax1.set_title("V1 modified Griffin plot (1-DOF)")
    ax1.legend(fontsize=7)
    for name, (x, y) in {**curves, **{k + " (lit.)": v for k, v in curves_lit.items()}}.items():
        if not name.startswith("griffin"):
            ax2.plot(x, y, "o-", label=name)
    ax2.set_xlabel("U* = U / (f_n D) [-]")
    ax2.set_ylabel("A*_y [-]")
    ax2.set_title("V2/V3 response curves")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "wake_oscillator.png", dpi=110)
    convergence_figure(conv).savefig(out / "convergence.png", dpi=110)
    if series:
        fig = Figure(figsize=(10, 6))
        axs = fig.subplots(2, 2)
        for col, sweep in enumerate(("velocity", "length")):
            for coords, m, ser in series[sweep]:
                lab = ", ".join(f"{k} = {v}" for k, v in coords.items())
                axs[0, col].plot(ser["t"], ser["y"], label=lab, lw=0.8)
                w = ser["t"] >= 500
                axs[1, col].plot(ser["x"][w], ser["y"][w], label=f"{lab} ({m['trajectory']})", lw=0.8)
            axs[0, col].set_xlabel("t [s]")
            axs[0, col].set_ylabel("y [m]")
            axs[0, col].set_title(f"{sweep} sweep (configs/{sweep}.yaml)")
            axs[1, col].set_xlabel("x [m]")
            axs[1, col].set_ylabel("y [m]")
            axs[0, col].legend(fontsize=7)
            axs[1, col].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "paper_comparison.png", dpi=110)


#: The default of each convergence parameter (marked in convergence.png).
CONVERGENCE_DEFAULTS = {"segments": 20, "dt [s]": 0.05}


def convergence_figure(conv: dict, defaults: dict = CONVERGENCE_DEFAULTS):
    """``convergence.png``: for each parameter of :func:`convergence_rows`, the deviation of f_y
    and amp_y from the finest run's value in percent (log scale: the values differ in their 4th
    to 6th digit, which the raw values with matplotlib's offset notation hid), with a legend,
    plain tick labels at the values run, the default marked and the 2 % tolerance drawn."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import FixedLocator, NullLocator

    fig = Figure(figsize=(10, 4), layout="constrained")
    axs = fig.subplots(1, len(conv), squeeze=False)[0]
    for ax, (name, (vals, res)) in zip(axs, conv.items()):
        vals = np.asarray(vals, dtype=float)
        finest = int(np.argmax(vals)) if name == "segments" else int(np.argmin(vals))  # more segments, smaller dt
        for qi, (qty, mk, ls, color) in enumerate((("f_y", "s", "--", "C1"), ("amp_y", "o", "-", "C0"))):
            ref = res[finest][qi]
            dev = np.array([abs(r[qi] - ref) / abs(ref) * 100 if ref else np.nan for r in res])
            keep = np.arange(len(vals)) != finest
            ax.plot(vals[keep], dev[keep], marker=mk, ls=ls, color=color,
                    label=f"{qty}: |value / finest - 1|")
        if name in defaults:
            ax.axvline(defaults[name], color="0.5", lw=1, ls=":", label=f"default ({defaults[name]:g})")
        ax.axhline(2.0, color="C3", lw=1, ls="-.", label="2 %: the tolerance on the change at the default")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_major_locator(FixedLocator(vals))
        ax.xaxis.set_minor_locator(NullLocator())
        ax.set_xticklabels([f"{v:g}" for v in vals])
        ax.set_xlabel(name + f" (finest: {vals[finest]:g})")
        ax.set_ylabel("deviation from the finest run [%]")
        ax.set_title(f"paper case: convergence in {name}")
        ax.grid(True, which="both", lw=0.4, alpha=0.5)
        ax.legend(fontsize=7, loc="lower left" if name == "segments" else "lower right")
    return fig


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    return f"{v:.4g}"


def _markdown(out: Path, df, quick: bool) -> None:
    lines = ["# moorsweep validation", "",
             f"Generated by `moorsweep validate{' --quick' if quick else ''}`; do not edit by hand.", "",
             "Figures: `statics.png`, `dynamics.png`, `wake_oscillator.png`, `convergence.png`"
             + ("" if quick else ", `paper_comparison.png`") + ".",
             "", "| group | case | quantity | reference | source | moorsweep | error | tolerance | result |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in df.itertuples():
        res = {"FAIL": "**FAIL**", "known limitation": f"known limitation: {r.known}"}.get(r.result, r.result)
        err = "-" if not np.isfinite(r.error) or r.group == "paper" and not np.isfinite(r.reference) else \
            (f"{100 * r.error:+.2f} %" if r.reference != 0 else _fmt(r.error))
        lines.append(f"| {r.group} | {r.case} | {r.quantity} | {_fmt(r.reference)} | {r.source} | {_fmt(r.value)} | "
                     f"{err} | {r.tolerance} | {res} |")
    (out / "validation.md").write_text("\n".join(lines) + "\n")
