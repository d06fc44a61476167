"""Forced-motion CFD at the paper's Re and the figure-8 candidate's periods (issue 11 item 2).

(a) In-line damping: harmonic in-line motion x = A sin(2 pi f t + phi) of the D = 0.534 m section in
    the current U = 0.0809 m/s (nu = 1e-6, Re 4.3e4) at the candidates' in-line periods; the energy
    the fluid takes from the body per cycle E = -oint F_x dx, the equivalent linear damping
    c_eq = E / (pi omega A^2) [N s/m per slice span] and the part of the force in phase with the
    acceleration (added mass), against the quasi-steady drag F = 1/2 rho D span C_D |U - x'|(U - x')
    integrated over the same motion.
(b) Cross-flow map: harmonic y motion over (A/D, f D/U); C_L,v = 2 <F_y y'> / (1/2 rho U^2 D span
    omega A), positive when the flow feeds energy into the body.

Every forced run starts from a developed fixed-body flow at the same resolution (one fixed run per
resolution, saved with FlowSolver.save; it also gives the fixed-body mean C_D), so no forced run
redoes the start-up transient.  phi = -pi/2: the body starts at rest (no velocity jump); per-cycle
quantities do not depend on the phase.  The first cycle is discarded (the wake adapts to the
motion), the next ``cycles`` are analysed.

Run ``python -m moorsweep.studies.forced_cfd [--quick] [--out docs] [--part inline|crossflow|all]``.
Resumable: the tables docs/forced_fixed.csv, docs/forced_inline.csv, docs/forced_crossflow.csv get
one row per finished case, and a case already in its table is not rerun; an interrupted case resumes
from its checkpoint under results/forced_cfd/.  ``--quick`` is a smoke run (coarse grid, one short
case of each kind) into *_quick.csv tables.
"""

from __future__ import annotations

import argparse
import csv
import math
import shutil
import time
from pathlib import Path

import numpy as np

D = 0.534          # m (Hu 2025)
U = 0.0809         # m/s (the figure-8 candidate's current)
NU = 1.0e-6        # m^2/s
RHO = 1025.0       # kg/m^3
SPAN = 1.0         # m: the mooring model's slice

# (a) in-line: periods of the candidates (README "Internal resonance": T_nx at C_D 0.4 and 1.2,
# the measured T_x of the C_D 0.4 figure-8), amplitudes (0.33 m = the figure-8's amp_x)
INLINE_PERIODS = (36.3, 40.2, 46.3)
INLINE_AMPS = (0.1, 0.33)
INLINE_AMPS_EXTRA = (0.6,)
# the statics row (figure8 example) each period belongs to: hydro.cd of the (+-5, -6) anchors row
PERIOD_ROW_CD = {36.3: 0.4, 40.2: 1.2, 46.3: 0.4}
# (b) cross-flow map
CROSS_AD = (0.25, 0.5, 0.75, 1.0)
CROSS_AD_EXTRA = (1.25,)
CROSS_FSTAR = (0.12, 0.16, 0.20, 0.24)
# the D/dx 12 fixed body sheds at f D/U = 0.28 (docs/forced_fixed.csv): one column there
CROSS_FSTAR_EXTRA = (0.28,)

# (c) issue 21 item 2: the training data of the sync model, at the grid and Re of the design map
# (D/dx 24; at D/dx 16 the fixed body sits in a low-drag state, C_D 0.71 against 1.10 at 24).
# Cross-flow map over the ranges A/D 0.1-1.5, f D/U 0.08-0.30 (5 x 5); combined motion at
# a 2:1 frequency ratio, x = X sin(2 w t' + theta), y = A sin(w t') (the y cycle's phase t' from
# y's upward zero crossing; Dahl et al. 2007's convention), at the design map's typical cross-flow
# motion (A/D 0.5, f D/U 0.20: the CFD-coupled cases sit at f D/U 0.22-0.25, A/D 0.35-0.8),
# X/D 0, 0.25, 0.5, theta every 45 deg.  1 cycle discarded, 2 analysed (short runs at D/dx 24:
# ~1.1 s of wall time per s of flow on this 2-core machine).
MAP24_CPD = 24
MAP24_AD = (0.1, 0.4, 0.75, 1.1, 1.5)
MAP24_FSTAR = (0.08, 0.13, 0.18, 0.24, 0.30)
COMB24_FSTAR, COMB24_AD = 0.20, 0.5
COMB24_XD = (0.25, 0.5)
COMB24_THETA = tuple(range(0, 360, 45))  # deg
MAP24_CYCLES = 2
FIXED24_T, FIXED24_AVG = 240.0, 120.0  # s: developed fixed flow at D/dx 24 (statistics over the last 120 s)

FIXED_T = 300.0        # s of fixed-body flow (0.1 U transverse kick in the first 2 D/U)
FIXED_AVG_FROM = 100.0  # s: fixed-body statistics over [100, 300] s (~6 shedding periods)
DT_OUT = 0.25          # s output step (the solver sub-steps to CFL 0.5)

FIXED_COLS = ["cells_per_d", "t_end_s", "avg_from_s", "C_D_mean", "C_L_rms", "St", "steps", "wall_s"]
INLINE_COLS = ["period_s", "amp_m", "cells_per_d", "f_D_over_U", "omega_A_over_U", "cycles",
               "E_cfd_J", "c_eq_cfd", "c_eq_cfd_std", "C_a_cfd", "C_D_mean_forced", "C_L_rms_forced",
               "C_D_fixed", "c_eq_qs_fixedCD", "c_eq_qs_cd1.2", "c_eq_qs_cd0.4", "c_lin_fixedCD",
               "ratio_cfd_qs_fixedCD", "ratio_cfd_qs_cd1.2", "ratio_cfd_qs_cd0.4",
               "k_xx", "M_xx", "zeta_x_cfd", "zeta_x_qs_cd1.2", "zeta_x_qs_cd0.4", "zeta_x_cfd_at_f",
               "steps", "wall_s"]
CROSS_COLS = ["f_D_over_U", "A_over_D", "cells_per_d", "period_s", "cycles", "C_Lv", "C_Lv_std",
              "C_La", "C_D_mean_forced", "C_y_rms", "steps", "wall_s"]
COMB_COLS = ["f_D_over_U", "A_over_D", "X_over_D", "theta_deg", "cells_per_d", "period_s", "cycles",
             "C_Lv", "C_Lv_std", "C_Dv", "C_Dv_std", "C_La", "C_D_mean_forced", "C_y_rms", "C_x_rms",
             "steps", "wall_s"]


# ------------------------------------------------------------------ post-processing (tested)
def whole_cycles(t, period: float, skip_cycles: float, cycles: int) -> np.ndarray:
    """Boolean mask of t in [skip * T, (skip + cycles) * T] (the analysis window)."""
    t = np.asarray(t, dtype=float)
    t0, t1 = skip_cycles * period, (skip_cycles + cycles) * period
    return (t >= t0 - 1e-9) & (t <= t1 + 1e-9)


def _trapz(y, t):
    y, t = np.asarray(y, float), np.asarray(t, float)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def energy_per_cycle(t, force, vel, period: float) -> float:
    """Energy the fluid takes from the body per cycle, E = -oint F dx = -(1/N) int F x' dt [J],
    over the samples given (which must span N = (t[-1] - t[0]) / period whole cycles)."""
    n = (t[-1] - t[0]) / period
    return -_trapz(np.asarray(force) * np.asarray(vel), t) / n


def damping_and_added_mass(t, force, vel, acc, omega: float, amp: float) -> tuple[float, float]:
    """(c_eq [N s/m], m_a [kg]) of F = -c x' - m_a x'' + (uncorrelated rest) for harmonic motion of
    amplitude ``amp`` over whole cycles: c_eq = E / (pi omega A^2) (energy per cycle E) and
    m_a = -int F x'' dt / int x''^2 dt with the exact harmonic int x''^2 dt = N T (omega^2 A)^2 / 2."""
    t = np.asarray(t, float)
    period = 2.0 * math.pi / omega
    n = (t[-1] - t[0]) / period
    e = energy_per_cycle(t, force, vel, period)
    c = e / (math.pi * omega * amp * amp)
    m = -_trapz(np.asarray(force) * np.asarray(acc), t) / (n * period * 0.5 * (omega * omega * amp) ** 2)
    return c, m


def per_cycle_damping(t, force, vel, omega: float, amp: float, t0: float, cycles: int) -> np.ndarray:
    """c_eq of each whole cycle starting at t0 (spread = noise of the irregular wake)."""
    period = 2.0 * math.pi / omega
    out = []
    for k in range(cycles):
        m = (t >= t0 + k * period - 1e-9) & (t <= t0 + (k + 1) * period + 1e-9)
        out.append(energy_per_cycle(t[m], force[m], vel[m], period) / (math.pi * omega * amp * amp))
    return np.asarray(out)


def quasi_steady_damping(cd: float, amp: float, omega: float, current: float = U, diameter: float = D,
                         span: float = SPAN, rho: float = RHO, n: int = 20000) -> float:
    """c_eq [N s/m] of the quasi-steady relative-velocity drag F = 1/2 rho D span C_D |U - x'|(U - x')
    for x = A sin(omega t): E = -oint F dx integrated exactly (periodic trapezoid, n points; the
    integrand has kinks only where U - x' changes sign), c_eq = E / (pi omega A^2)."""
    th = 2.0 * math.pi * np.arange(n) / n
    xd = amp * omega * np.cos(th)
    ur = current - xd
    f = 0.5 * rho * diameter * span * cd * np.abs(ur) * ur
    e = -np.mean(f * xd) * 2.0 * math.pi / omega   # one period
    return float(e / (math.pi * omega * amp * amp))


def linear_damping(cd: float, current: float = U, diameter: float = D, span: float = SPAN,
                   rho: float = RHO) -> float:
    """Small-amplitude linearisation of the quasi-steady drag: c_x = rho D span C_D U [N s/m]."""
    return rho * diameter * span * cd * current


def lift_in_phase_with_velocity(t, fy, vy, omega: float, amp: float, current: float = U,
                                diameter: float = D, span: float = SPAN, rho: float = RHO) -> float:
    """C_L,v = 2 <F_y y'> / (1/2 rho U^2 D span omega A) over whole cycles: the lift coefficient's
    Fourier component on cos(omega t) when y' = omega A cos(omega t); > 0: the flow feeds energy in."""
    t = np.asarray(t, float)
    mean = _trapz(np.asarray(fy) * np.asarray(vy), t) / (t[-1] - t[0])
    return 2.0 * mean / (0.5 * rho * current ** 2 * diameter * span * omega * amp)


def lift_in_phase_with_acceleration(t, fy, ay, omega: float, amp: float, current: float = U,
                                    diameter: float = D, span: float = SPAN, rho: float = RHO) -> float:
    """C_L,a = 2 <F_y (-y'')> / (1/2 rho U^2 D span omega^2 A) (> 0: an added-mass-like force)."""
    t = np.asarray(t, float)
    mean = -_trapz(np.asarray(fy) * np.asarray(ay), t) / (t[-1] - t[0])
    return 2.0 * mean / (0.5 * rho * current ** 2 * diameter * span * omega * omega * amp)


def zero_crossings(ad, clv) -> list[float]:
    """A/D where C_L,v changes sign along a frequency line (linear interpolation), ascending A/D."""
    ad, clv = np.asarray(ad, float), np.asarray(clv, float)
    o = np.argsort(ad)
    ad, clv = ad[o], clv[o]
    out = []
    for i in range(len(ad) - 1):
        if clv[i] == 0.0:
            out.append(float(ad[i]))
        elif clv[i] * clv[i + 1] < 0.0:
            out.append(float(ad[i] - clv[i] * (ad[i + 1] - ad[i]) / (clv[i + 1] - clv[i])))
    return out


# ------------------------------------------------------------------ tables
def read_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def append_row(path: Path, cols: list[str], row: dict) -> None:
    new = not path.exists()
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        if new:
            w.writeheader()
        w.writerow({k: (f"{row[k]:.6g}" if isinstance(row[k], float) else row[k]) for k in cols})


def _has(rows, **key) -> bool:
    return any(all(abs(float(r[k]) - float(v)) < 1e-9 for k, v in key.items()) for r in rows)


# ------------------------------------------------------------------ runs
def settings(cells_per_d: int):
    from moorsweep.cfd.solver import CFDSettings

    return CFDSettings(cells_per_d=cells_per_d, nu=NU, rho=RHO)


def developed_flow(cells_per_d: int, work: Path, table: Path, t_end: float = FIXED_T,
                   avg_from: float = FIXED_AVG_FROM) -> tuple[Path, float]:
    """Fixed-body flow at ``cells_per_d`` developed to ``t_end`` (kick: transverse body velocity
    0.1 U sin(pi t / (2 D/U)) for t < 2 D/U, as cfd.validation.kick); saved to
    work/developed_<cpd>.npz; its statistics go into ``table``.  Returns (path, mean C_D)."""
    from moorsweep.cfd.solver import FlowSolver
    from moorsweep.cfd.validation import shedding_stats

    path = work / f"developed_{cells_per_d}.npz"
    rows = [r for r in read_rows(table) if int(r["cells_per_d"]) == cells_per_d
            and abs(float(r["t_end_s"]) - t_end) < 1e-9]
    if rows and path.exists():
        return path, float(rows[0]["C_D_mean"])
    work.mkdir(parents=True, exist_ok=True)
    ck = work / f"developed_{cells_per_d}.partial.npz"
    if ck.exists():
        fs = FlowSolver.load(ck)
        hist = {k: list(fs.extra[k]) for k in ("t", "Fx", "Fy")}
    else:
        fs = FlowSolver(settings(cells_per_d), D, SPAN, U)
        hist = {"t": [], "Fx": [], "Fy": []}
    tu = D / U
    n = int(round(t_end / DT_OUT))
    w0 = time.perf_counter()
    s0 = fs.steps
    for k in range(len(hist["t"]), n):
        t1 = (k + 1) * DT_OUT
        vy = 0.1 * U * math.sin(math.pi * t1 / (2.0 * tu)) if t1 < 2.0 * tu else 0.0
        f = fs.advance(DT_OUT, (0.0, 0.0), (0.0, vy))
        hist["t"].append(t1)
        hist["Fx"].append(f[0])
        hist["Fy"].append(f[1])
        if (k + 1) % int(round(50.0 / DT_OUT)) == 0 and k + 1 < n:
            fs.save(ck, **{kk: np.asarray(vv) for kk, vv in hist.items()})
    wall = time.perf_counter() - w0
    fs.save(path)
    t = np.asarray(hist["t"])
    q = 0.5 * RHO * U * U * D * SPAN
    cd, cl = np.asarray(hist["Fx"]) / q, np.asarray(hist["Fy"]) / q
    m = t >= avg_from
    st = shedding_stats(t[m] * U / D, cl[m], cd[m])
    np.savez(work / f"developed_{cells_per_d}_history.npz", t=t, C_D=cd, C_L=cl)
    row = {"cells_per_d": cells_per_d, "t_end_s": t_end, "avg_from_s": avg_from,
           "C_D_mean": float(np.mean(cd[m])), "C_L_rms": float(np.std(cl[m])), "St": st["St"],
           "steps": fs.steps - s0, "wall_s": wall}
    append_row(table, FIXED_COLS, row)
    if ck.exists():
        ck.unlink()
    print(f"fixed D/dx {cells_per_d}: C_D {row['C_D_mean']:.3f}  C_L rms {row['C_L_rms']:.3f}  "
          f"St {row['St']:.3f}  {row['steps']} steps  {wall:.0f} s", flush=True)
    return path, row["C_D_mean"]


def harmonic(axis: str, amp: float, freq: float) -> dict:
    """``axis`` = A sin(2 pi f t - pi/2): the body starts at rest (no velocity jump)."""
    return {"kind": "harmonic", "axis": axis, "amplitude": amp, "frequency": freq, "phase": -0.5 * math.pi}


def forced_run(cells_per_d: int, developed: Path, motion: dict, duration: float,
               work: Path, tag: str) -> tuple[dict, float, int]:
    """The prescribed ``motion`` (moorsweep.cfd.forced) from the developed fixed flow (run_forced
    resumes from a copy of it).  Returns (history, wall [s], solver steps)."""
    from moorsweep.cfd.forced import run_forced
    from moorsweep.cfd.solver import FlowSolver

    ck = work / f"case_{tag}.npz"
    if not ck.exists():
        shutil.copyfile(developed, ck)
    steps0 = FlowSolver.load(ck).steps
    w0 = time.perf_counter()
    h = run_forced(settings(cells_per_d), motion, duration, diameter=D, span=SPAN, current=U, dt=DT_OUT,
                   checkpoint_path=str(ck), return_solver=True)
    wall = time.perf_counter() - w0
    fs = h.pop("solver")
    np.savez(work / f"case_{tag}_history.npz", **h)
    ck.unlink()
    return h, wall, fs.steps - steps0


def mooring_rows() -> dict:
    """k_xx [N/m] and M_xx [kg] of the figure8 example's (+-5, -6) anchor rows, by hydro.cd,
    from moorsweep.core.statics.compute_statics (the summary's stiffness_xx_n_m / mass_xx_kg)."""
    from moorsweep import examples
    from moorsweep.app.sweep import load_plan
    from moorsweep.core.statics import compute_statics

    out = {}
    for j in load_plan(examples.path("figure8"), {}).jobs:
        c = j.case
        if abs(c.mooring.anchors[1][0] - 5.0) > 1e-9:
            continue
        st = compute_statics(c.to_params())
        out[float(c.hydro.cd)] = (float(st.stiffness[0, 0]), float(st.mass[0, 0]), float(st.period_nx))
    return out


def inline_case(period, amp, cpd, developed, cd_fixed, moor, work, table, cycles, skip=1.0):
    freq = 1.0 / period
    w = 2.0 * math.pi * freq
    h, wall, steps = forced_run(cpd, developed, harmonic("x", amp, freq), (skip + cycles) * period, work,
                                f"x_T{period:g}_A{amp:g}_c{cpd}")
    t = h["t"]
    m = whole_cycles(t, period, skip, cycles)
    # the exact prescribed acceleration (phase -pi/2: x = -A cos(w t))
    acc = amp * w * w * np.cos(w * t)
    c, ma = damping_and_added_mass(t[m], h["Fx"][m], h["vx"][m], acc[m], w, amp)
    pc = per_cycle_damping(t, h["Fx"], h["vx"], w, amp, skip * period, cycles)
    k_xx, m_xx, _ = moor[PERIOD_ROW_CD[period]]
    zfac = 1.0 / (2.0 * math.sqrt(k_xx * m_xx))
    qs = {cd: quasi_steady_damping(cd, amp, w) for cd in (cd_fixed, 1.2, 0.4)}
    row = {"period_s": period, "amp_m": amp, "cells_per_d": cpd, "f_D_over_U": freq * D / U,
           "omega_A_over_U": w * amp / U, "cycles": cycles,
           "E_cfd_J": c * math.pi * w * amp * amp, "c_eq_cfd": c, "c_eq_cfd_std": float(np.std(pc, ddof=1)) if cycles > 1 else float("nan"),
           "C_a_cfd": ma / (RHO * math.pi * D * D / 4.0 * SPAN),
           "C_D_mean_forced": float(np.mean(h["C_D"][m])), "C_L_rms_forced": float(np.std(h["C_L"][m])),
           "C_D_fixed": cd_fixed, "c_eq_qs_fixedCD": qs[cd_fixed], "c_eq_qs_cd1.2": qs[1.2],
           "c_eq_qs_cd0.4": qs[0.4], "c_lin_fixedCD": linear_damping(cd_fixed),
           "ratio_cfd_qs_fixedCD": c / qs[cd_fixed], "ratio_cfd_qs_cd1.2": c / qs[1.2],
           "ratio_cfd_qs_cd0.4": c / qs[0.4], "k_xx": k_xx, "M_xx": m_xx,
           "zeta_x_cfd": c * zfac, "zeta_x_qs_cd1.2": qs[1.2] * zfac, "zeta_x_qs_cd0.4": qs[0.4] * zfac,
           "zeta_x_cfd_at_f": c / (2.0 * m_xx * w), "steps": steps, "wall_s": wall}
    append_row(table, INLINE_COLS, row)
    print(f"inline T {period} A {amp} D/dx {cpd}: c_eq {c:.2f} (+-{row['c_eq_cfd_std']:.2f}) "
          f"QS(C_D fixed {cd_fixed:.2f}) {qs[cd_fixed]:.2f} ratio {row['ratio_cfd_qs_fixedCD']:.3f} "
          f"zeta {row['zeta_x_cfd']:.3f} C_a {row['C_a_cfd']:.3f}  {steps} steps {wall:.0f} s", flush=True)


def cross_case(fstar, ad, cpd, developed, work, table, cycles, skip=1.0):
    freq = fstar * U / D
    period = 1.0 / freq
    w = 2.0 * math.pi * freq
    amp = ad * D
    h, wall, steps = forced_run(cpd, developed, harmonic("y", amp, freq), (skip + cycles) * period, work,
                                f"y_f{fstar:g}_A{ad:g}_c{cpd}")
    t = h["t"]
    m = whole_cycles(t, period, skip, cycles)
    acc = amp * w * w * np.cos(w * t)
    clv = lift_in_phase_with_velocity(t[m], h["Fy"][m], h["vy"][m], w, amp)
    per = []
    for k in range(cycles):
        mk = whole_cycles(t, period, skip + k, 1)
        per.append(lift_in_phase_with_velocity(t[mk], h["Fy"][mk], h["vy"][mk], w, amp))
    cla = lift_in_phase_with_acceleration(t[m], h["Fy"][m], acc[m], w, amp)
    row = {"f_D_over_U": fstar, "A_over_D": ad, "cells_per_d": cpd, "period_s": period, "cycles": cycles,
           "C_Lv": clv, "C_Lv_std": float(np.std(per, ddof=1)) if cycles > 1 else float("nan"), "C_La": cla,
           "C_D_mean_forced": float(np.mean(h["C_D"][m])), "C_y_rms": float(np.std(h["C_L"][m])),
           "steps": steps, "wall_s": wall}
    append_row(table, CROSS_COLS, row)
    print(f"cross f* {fstar} A/D {ad} D/dx {cpd}: C_Lv {clv:+.3f} (+-{row['C_Lv_std']:.3f}) C_La {cla:.2f} "
          f"C_D {row['C_D_mean_forced']:.2f}  {steps} steps {wall:.0f} s", flush=True)


def combined_motion(fstar: float, ad: float, xd: float, theta_deg: float) -> dict:
    """The 2:1 motion ``y = A sin(w t')``, ``x = X sin(2 w t' + theta)`` with ``t' = t - T/4`` (the body
    starts at y = -A at rest across the flow, like the cross-flow runs), as a ``sum`` motion."""
    freq = fstar * U / D
    y = harmonic("y", ad * D, freq)
    if xd == 0:
        return {"kind": "sum", "components": [y]}
    x = {"kind": "harmonic", "axis": "x", "amplitude": xd * D, "frequency": 2.0 * freq,
         "phase": math.radians(theta_deg) - math.pi}
    return {"kind": "sum", "components": [y, x]}


def combined_case(fstar, ad, xd, theta_deg, cpd, developed, work, table, cycles, skip=1.0):
    """One combined in-line + cross-flow forced run: C_L,v of y as in :func:`cross_case`, and the
    in-line counterpart C_D,v = 2 <F_x x'> / (1/2 rho U^2 D span 2w X) (> 0: the flow feeds the in-line
    motion), both over whole y cycles (= whole x cycles)."""
    freq = fstar * U / D
    period = 1.0 / freq
    w = 2.0 * math.pi * freq
    amp, xamp = ad * D, xd * D
    h, wall, steps = forced_run(cpd, developed, combined_motion(fstar, ad, xd, theta_deg), (skip + cycles) * period,
                                work, f"xy_f{fstar:g}_A{ad:g}_X{xd:g}_th{theta_deg:g}_c{cpd}")
    t = h["t"]
    m = whole_cycles(t, period, skip, cycles)
    ay = -w * w * h["y"]
    clv = lift_in_phase_with_velocity(t[m], h["Fy"][m], h["vy"][m], w, amp)
    cdv = lift_in_phase_with_velocity(t[m], h["Fx"][m], h["vx"][m], 2.0 * w, xamp) if xd > 0 else float("nan")
    per_y, per_x = [], []
    for k in range(cycles):
        mk = whole_cycles(t, period, skip + k, 1)
        per_y.append(lift_in_phase_with_velocity(t[mk], h["Fy"][mk], h["vy"][mk], w, amp))
        if xd > 0:
            per_x.append(lift_in_phase_with_velocity(t[mk], h["Fx"][mk], h["vx"][mk], 2.0 * w, xamp))
    row = {"f_D_over_U": fstar, "A_over_D": ad, "X_over_D": xd, "theta_deg": float(theta_deg), "cells_per_d": cpd,
           "period_s": period, "cycles": cycles, "C_Lv": clv,
           "C_Lv_std": float(np.std(per_y, ddof=1)) if cycles > 1 else float("nan"), "C_Dv": cdv,
           "C_Dv_std": float(np.std(per_x, ddof=1)) if cycles > 1 and xd > 0 else float("nan"),
           "C_La": lift_in_phase_with_acceleration(t[m], h["Fy"][m], ay[m], w, amp),
           "C_D_mean_forced": float(np.mean(h["C_D"][m])), "C_y_rms": float(np.std(h["C_L"][m])),
           "C_x_rms": float(np.std(h["C_D"][m])), "steps": steps, "wall_s": wall}
    append_row(table, COMB_COLS, row)
    print(f"combined f* {fstar} A/D {ad} X/D {xd} theta {theta_deg}: C_Lv {clv:+.3f} C_Dv {cdv:+.3f} "
          f"C_D {row['C_D_mean_forced']:.2f}  {steps} steps {wall:.0f} s", flush=True)


def map24_jobs() -> list[tuple]:
    """Every run of part (c), in order: the cross-flow map, then the combined motions."""
    jobs = [("cross", f, ad) for f in MAP24_FSTAR for ad in MAP24_AD]
    jobs += [("comb", COMB24_FSTAR, COMB24_AD, 0.0, 0.0)]
    jobs += [("comb", COMB24_FSTAR, COMB24_AD, xd, float(th)) for xd in COMB24_XD for th in COMB24_THETA]
    return jobs


def shard(jobs: list, spec: str | None) -> list:
    """``K/N``: every N-th job from the K-th (1-based), so N processes share one campaign."""
    if not spec:
        return jobs
    k, n = (int(x) for x in spec.split("/"))
    if not 1 <= k <= n:
        raise SystemExit(f"--shard {spec}: K/N with 1 <= K <= N")
    return jobs[k - 1::n]


def plot_crossflow(table: Path, out_png: Path) -> None:
    """Scatter of C_L,v over (f D/U, A/D) with the interpolated zero crossing per frequency."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_rows(table)
    if not rows:
        return
    f = np.array([float(r["f_D_over_U"]) for r in rows])
    a = np.array([float(r["A_over_D"]) for r in rows])
    c = np.array([float(r["C_Lv"]) for r in rows])
    from matplotlib.colors import TwoSlopeNorm

    norm = TwoSlopeNorm(vcenter=0.0, vmin=min(-0.05, float(c.min())), vmax=max(0.05, float(c.max())))
    fig, ax = plt.subplots(figsize=(7.0, 5.6))
    sc = ax.scatter(f, a, c=c, cmap="RdBu_r", norm=norm, s=260, edgecolors="k")
    ax.set_xlim(f.min() - 0.02, f.max() + 0.02)
    ax.set_ylim(a.min() - 0.12, a.max() + 0.15)
    for fi, ai, ci in zip(f, a, c):
        ax.annotate(f"{ci:+.2f}", (fi, ai), textcoords="offset points", xytext=(0, 14), ha="center", fontsize=7,
                    bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8))
    if len(set(f)) >= 2 and len(set(a)) >= 2:
        try:
            ax.tricontour(f, a, c, levels=[0.0], colors="k", linewidths=1.5)
        except Exception:  # degenerate triangulation: scatter only
            pass
    for fi in sorted(set(f)):
        sel = f == fi
        for z in zero_crossings(a[sel], c[sel]):
            ax.plot(fi, z, "kx", ms=9, mew=2)
    ax.axhspan(0.8, 0.9, color="0.85", zorder=0, label="zero C_L,v near A/D 0.8-0.9 at the peak (Morse & Williamson 2009; unverified)")
    ax.plot([], [], "kx", label="zero crossing of C_L,v (linear interpolation)")
    fig.colorbar(sc, ax=ax, label="C_L,v (> 0: flow feeds energy to the body)")
    ax.set_xlabel("f D / U")
    ax.set_ylabel("A / D")
    ax.set_title(f"Forced cross-flow motion, 2-D CFD, Re {U * D / NU:.2g}, D/dx {rows[0]['cells_per_d']}")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=7, ncol=1, frameon=False)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)


def _fmt(v: str, nd: int = 3) -> str:
    try:
        x = float(v)
    except ValueError:
        return v
    if x != x:
        return "-"
    return f"{x:.{nd}g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"


def markdown_tables(out: Path) -> str:
    """Markdown tables of the three CSVs (the ones docs/forced_cfd.md shows)."""
    lines = []
    fx = read_rows(out / "forced_fixed.csv")
    if fx:
        lines += ["| D/dx | t_end [s] | window [s] | mean C_D | C_L rms | St | steps | wall [s] |",
                  "|---|---|---|---|---|---|---|---|"]
        lines += [f"| {r['cells_per_d']} | {_fmt(r['t_end_s'])} | {_fmt(r['avg_from_s'])}-{_fmt(r['t_end_s'])} | "
                  f"{_fmt(r['C_D_mean'])} | {_fmt(r['C_L_rms'])} | {_fmt(r['St'])} | {r['steps']} | "
                  f"{_fmt(r['wall_s'], 3)} |" for r in fx]
        lines.append("")
    il = read_rows(out / "forced_inline.csv")
    if il:
        lines += ["| T [s] | A [m] | D/dx | f D/U | ωA/U | cycles | c_eq CFD [N s/m] (± cycle sd) | C_a CFD | "
                  "C_D forced | c_QS(C_D fixed) | c_QS(1.2) | c_QS(0.4) | CFD/QS fixed | CFD/QS 1.2 | CFD/QS 0.4 | "
                  "ζ_x CFD | ζ_x QS 1.2 | ζ_x QS 0.4 | wall [s] |",
                  "|" + "---|" * 19]
        for r in il:
            lines.append(
                f"| {_fmt(r['period_s'])} | {_fmt(r['amp_m'])} | {r['cells_per_d']} | {_fmt(r['f_D_over_U'])} | "
                f"{_fmt(r['omega_A_over_U'])} | {r['cycles']} | {_fmt(r['c_eq_cfd'])} ± {_fmt(r['c_eq_cfd_std'], 2)} | "
                f"{_fmt(r['C_a_cfd'])} | {_fmt(r['C_D_mean_forced'])} | {_fmt(r['c_eq_qs_fixedCD'])} | "
                f"{_fmt(r['c_eq_qs_cd1.2'])} | {_fmt(r['c_eq_qs_cd0.4'])} | {_fmt(r['ratio_cfd_qs_fixedCD'])} | "
                f"{_fmt(r['ratio_cfd_qs_cd1.2'])} | {_fmt(r['ratio_cfd_qs_cd0.4'])} | {_fmt(r['zeta_x_cfd'])} | "
                f"{_fmt(r['zeta_x_qs_cd1.2'])} | {_fmt(r['zeta_x_qs_cd0.4'])} | {_fmt(r['wall_s'], 3)} |")
        lines.append("")
    cf = read_rows(out / "forced_crossflow.csv")
    if cf:
        fs = sorted({float(r["f_D_over_U"]) for r in cf})
        ads = sorted({float(r["A_over_D"]) for r in cf})
        lines += ["C_L,v (± sd over the cycles), rows A/D, columns f D/U:", "",
                  "| A/D | " + " | ".join(f"f D/U {f:g}" for f in fs) + " |", "|---|" + "---|" * len(fs)]
        for ad in ads:
            cells = []
            for f in fs:
                r = [x for x in cf if abs(float(x["f_D_over_U"]) - f) < 1e-9 and abs(float(x["A_over_D"]) - ad) < 1e-9]
                cells.append(f"{float(r[0]['C_Lv']):+.3f} ± {float(r[0]['C_Lv_std']):.3f}" if r else "-")
            lines.append(f"| {ad:g} | " + " | ".join(cells) + " |")
        lines += ["", "| f D/U | zero crossing(s) of C_L,v in A/D |", "|---|---|"]
        for f in fs:
            sel = [x for x in cf if abs(float(x["f_D_over_U"]) - f) < 1e-9]
            z = zero_crossings([float(x["A_over_D"]) for x in sel], [float(x["C_Lv"]) for x in sel])
            lines.append(f"| {f:g} | {', '.join(f'{v:.2f}' for v in z) if z else 'none in the range'} |")
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs", help="directory of the CSV tables and the figure")
    ap.add_argument("--quick", action="store_true", help="smoke run: coarse grid, one short case each")
    ap.add_argument("--part", default="all", choices=("inline", "crossflow", "extra", "crossextra", "fine", "all",
                                                      "map24"),
                    help="all: (a) then (b) at the default grids; extra: in-line A 0.6 m; crossextra: "
                    "f D/U 0.28 column and A/D 1.25 row; fine: one in-line case at D/dx 24; map24: (c), the "
                    "sync model's training data at D/dx 24 (forced_crossflow24.csv, forced_combined24.csv)")
    ap.add_argument("--shard", default=None, metavar="K/N", help="map24: run every N-th case from the K-th "
                    "(N processes share the campaign; each appends its rows)")
    ap.add_argument("--work", default="results/forced_cfd", help="checkpoints and force histories")
    ap.add_argument("--tables", action="store_true", help="print the markdown tables of the CSVs and exit")
    a = ap.parse_args(argv)
    out, work = Path(a.out), Path(a.work)
    if a.tables:
        print(markdown_tables(out))
        return
    sfx = "_quick" if a.quick else ""
    fixed_t, inline_t, cross_t = (out / f"forced_fixed{sfx}.csv", out / f"forced_inline{sfx}.csv",
                                  out / f"forced_crossflow{sfx}.csv")
    if a.quick:
        work = work / "quick"
        dev, cdf = developed_flow(8, work, fixed_t, t_end=60.0, avg_from=30.0)
        moor = mooring_rows()
        if not _has(read_rows(inline_t), period_s=36.3, amp_m=0.33, cells_per_d=8):
            inline_case(36.3, 0.33, 8, dev, cdf, moor, work, inline_t, cycles=1, skip=0.5)
        if not _has(read_rows(cross_t), f_D_over_U=0.2, A_over_D=0.5, cells_per_d=8):
            cross_case(0.2, 0.5, 8, dev, work, cross_t, cycles=1, skip=0.5)
        plot_crossflow(cross_t, out / "forced_crossflow_quick.png")
        return
    if a.part in ("inline", "all", "extra"):
        dev, cdf = developed_flow(16, work, fixed_t)
        moor = mooring_rows()
        amps = INLINE_AMPS_EXTRA if a.part == "extra" else INLINE_AMPS
        for amp in amps:
            for period in INLINE_PERIODS:
                if not _has(read_rows(inline_t), period_s=period, amp_m=amp, cells_per_d=16):
                    inline_case(period, amp, 16, dev, cdf, moor, work, inline_t, cycles=4)
    if a.part in ("crossflow", "all", "crossextra"):
        dev12, _ = developed_flow(12, work, fixed_t)
        grid = [(f, ad) for f in CROSS_FSTAR for ad in CROSS_AD]
        if a.part == "crossextra":
            grid = ([(f, ad) for f in CROSS_FSTAR_EXTRA for ad in CROSS_AD]
                    + [(f, ad) for f in CROSS_FSTAR + CROSS_FSTAR_EXTRA for ad in CROSS_AD_EXTRA])
        for fstar, ad in grid:
            if not _has(read_rows(cross_t), f_D_over_U=fstar, A_over_D=ad, cells_per_d=12):
                cross_case(fstar, ad, 12, dev12, work, cross_t, cycles=4)
        plot_crossflow(cross_t, out / "forced_crossflow.png")
    if a.part == "map24":
        dev24, _ = developed_flow(MAP24_CPD, work, fixed_t, t_end=FIXED24_T, avg_from=FIXED24_AVG)
        cross24, comb24 = out / f"forced_crossflow24{sfx}.csv", out / f"forced_combined24{sfx}.csv"
        for job in shard(map24_jobs(), a.shard):
            if job[0] == "cross":
                _, f, ad = job
                if not _has(read_rows(cross24), f_D_over_U=f, A_over_D=ad, cells_per_d=MAP24_CPD):
                    cross_case(f, ad, MAP24_CPD, dev24, work, cross24, cycles=MAP24_CYCLES)
            else:
                _, f, ad, xd, th = job
                if not _has(read_rows(comb24), f_D_over_U=f, A_over_D=ad, X_over_D=xd, theta_deg=th,
                            cells_per_d=MAP24_CPD):
                    combined_case(f, ad, xd, th, MAP24_CPD, dev24, work, comb24, cycles=MAP24_CYCLES)
    if a.part == "fine":  # resolution effect: one in-line case at D/dx 24
        # shorter start-up (160 s, statistics from 80 s) to fit one case's budget; docs/cfd.md:
        # irregular shedding from ~60 s at D/dx 24
        dev24, cdf24 = developed_flow(24, work, fixed_t, t_end=160.0, avg_from=80.0)
        moor = mooring_rows()
        if not _has(read_rows(inline_t), period_s=36.3, amp_m=0.33, cells_per_d=24):
            inline_case(36.3, 0.33, 24, dev24, cdf24, moor, work, inline_t, cycles=3)


if __name__ == "__main__":  # pragma: no cover
    main()
