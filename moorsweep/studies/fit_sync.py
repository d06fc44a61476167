"""Coefficient set ``hydro.coefficients: cfd24`` of the sync model, fitted to the flow solver's own
forced-motion data at the design map's grid (issue 21 item 2).

Data (committed, written by ``python -m moorsweep.studies.forced_cfd --part map24``, all at Re 4.3e4:
D 0.534 m, U 0.0809 m/s, D/dx 24, 1 cycle discarded and 2 analysed per run):

* docs/forced_fixed.csv, the D/dx-24 row of 240 s: the fixed body's mean C_D (-> ``hydro.cd``) and St;
* docs/forced_crossflow24.csv: harmonic cross-flow motion over A/D 0.1-1.5 x f D/U 0.08-0.30,
  C_L,v = 2 <F_y y'> / (1/2 rho U^2 D s w A) (> 0: the flow feeds the motion) and the mean C_D;
* docs/forced_combined24.csv: y = A sin(w t'), x = X sin(2 w t' + theta) at A/D 0.5, f D/U 0.20,
  X/D 0 / 0.25 / 0.5, theta every 45 deg: C_L,v and the in-line C_D,v = 2 <F_x x'> / (1/2 rho U^2 D
  s 2w X).

The model's response to the same prescribed motions is computed with the model's own compiled
kernels (:func:`moorsweep.core.kernels.sync_phase_update`, ``update_daf``, ``body_hydro``: the code
every sweep runs, driven by the prescribed motion instead of the mooring) and post-processed by
the very functions of :mod:`moorsweep.studies.forced_cfd` (same 0.25-s samples, same cycles
discarded and analysed), averaged over 4 start phases of the vortex force (the CFD wake's phase at
the start is not stored).

What is fitted, and how:

* ``hydro.cd`` = the D/dx-24 fixed body's mean C_D; ``hydro.strouhal`` = its St (the
  drag-amplification window's time scale);
* the synchronisation band (f0, df): a grid search (step 0.02, then 0.005 around the best);
* for each (f0, df) and drag-amplification option, the rest is linear: the force is
  ``1/2 rho D s |u| (C_D u + C_L J u)``, ``C_L = C_v cos phi``, ``C_D = C_D0 DAF + C_v,x cos(2 phi +
  theta_x)``, and the phase phi does not depend on any coefficient, so every measured quantity is
  linear in the C_v(A/D) curve's node values and in ``(a, b) = C_v,x (cos theta_x, sin theta_x)``:
  bounded linear least squares (scipy.optimize.lsq_linear; 0 <= C_v <= 3, C_v,x <= C_D0: :func:`solve`) on C_L,v (all points) and
  C_D,v (the X > 0 points), each weighted by its standard error from the pooled cycle-to-cycle
  noise model of :func:`moorsweep.studies.fit_cfd2d.noise_model`;
* the drag-amplification option (none / blevins / vandiver): the one whose mean C_D under the
  cross-flow motions fits the map's mean C_D best.

The residuals of the stored set are those of the full model (C_v evaluated at the model's running
amplitude estimate, as in a sweep), not of the linear basis.

Run ``python -m moorsweep.studies.fit_sync [--data docs] [--out docs]``: writes the package data
moorsweep/app/data/sync_cfd24.json (the set), docs/sync_cfd24.md (the report), docs/sync_cfd24.csv
(every residual) and docs/sync_cfd24.png; prints the set.  About 3 min on one core.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
from numba import njit

from moorsweep.core import kernels
from moorsweep.core.model import N_EXT, compile_params, initial_daf
from moorsweep.studies.fit_cfd2d import noise_model
from moorsweep.studies.forced_cfd import D, DT_OUT, RHO, SPAN, U, lift_in_phase_with_velocity, read_rows, whole_cycles

GRID = 24                    # D/dx of the design map and of the training data
SKIP, CYCLES = 1.0, 2        # forced_cfd --part map24
DT = 0.05                    # s: the fast model's default step (solver.dt)
N_PHASES = 4                 # start phases of the vortex force averaged over
CV_NODES = (0.1, 0.5, 1.0, 1.5)   # A/D of the C_v(A/D) curve's points (hydro.sync.cv_curve: at most 4)
DAF_OPTIONS = ("none", "blevins", "vandiver")
SET_PATH = Path(__file__).resolve().parents[1] / "app" / "data" / "sync_cfd24.json"
COARSE_F0 = tuple(np.round(np.arange(0.10, 0.301, 0.02), 3))
COARSE_DF = tuple(np.round(np.arange(0.02, 0.201, 0.02), 3))


# ------------------------------------------------------------------ the model under a prescribed motion
@njit(cache=False)
def _drive(P, daf, R, V, A, t, F):
    """The sync model's force F [N] along the prescribed path (R, V, A at the times t), with the
    slow memory ``daf`` advanced exactly as the integrators do after each accepted step."""
    wk = np.zeros(4)
    ext = np.zeros(N_EXT)
    Fh = np.zeros(2)
    dFdV = np.zeros((2, 2))
    dFdw = np.zeros((2, 2))
    for k in range(t.shape[0]):
        if k > 0:
            dt = t[k] - t[k - 1]
            kernels.update_daf(P, daf, R[k, 1], dt)
            kernels.sync_phase_update(P, daf, R[k], V[k], A[k], t[k], dt)
        kernels.body_hydro(P, R[k], V[k], wk, daf, t[k], Fh, dFdV, dFdw, ext)
        F[k, 0] = Fh[0]
        F[k, 1] = Fh[1]


def motion(point: dict, dt: float = DT, skip: float = SKIP, cycles: int = CYCLES):
    """(t, R, V, A, w, T) of a data point's prescribed motion: y = -A cos(w t), x = X sin(2 w t +
    theta - pi) (forced_cfd.combined_motion), over skip + cycles periods."""
    w = 2.0 * math.pi * point["f_D_over_U"] * U / D
    period = 2.0 * math.pi / w
    n = int(round((skip + cycles) * period / dt))
    t = np.arange(n + 1) * dt
    ay, ax = point["A_over_D"] * D, point.get("X_over_D", 0.0) * D
    th = math.radians(point.get("theta_deg", 0.0)) - math.pi
    R = np.zeros((n + 1, 2))
    V = np.zeros((n + 1, 2))
    A = np.zeros((n + 1, 2))
    R[:, 1], V[:, 1], A[:, 1] = -ay * np.cos(w * t), ay * w * np.sin(w * t), ay * w * w * np.cos(w * t)
    R[:, 0] = ax * np.sin(2 * w * t + th)
    V[:, 0] = 2 * w * ax * np.cos(2 * w * t + th)
    A[:, 0] = -4 * w * w * ax * np.sin(2 * w * t + th)
    return t, R, V, A, w, period


def base_params(cd: float, strouhal: float, daf: str = "none"):
    """SystemParams of the paper case at U 0.0809 m/s with ``hydro.model: sync`` (the training's Re)."""
    from moorsweep.app.sweep import load_plan
    from moorsweep.examples import EXAMPLES_DIR

    case = load_plan(EXAMPLES_DIR / "paper.yaml", {
        "hydro.model": "sync", "current.velocity": U, "hydro.cd": cd, "hydro.strouhal": strouhal,
        "hydro.drag_amplification": daf}).jobs[0].case
    return case.to_params()


def respond(sp, point: dict, n_phases: int = N_PHASES, skip: float = SKIP, cycles: int = CYCLES) -> dict:
    """C_L,v, C_D,v and the mean C_D of the model ``sp`` (SystemParams) under a data point's motion,
    averaged over ``n_phases`` start phases of the vortex force (the CFD's analysis: ``skip`` cycles
    discarded, ``cycles`` analysed, 0.25-s samples)."""
    t, R, V, A, w, period = motion(point, skip=skip, cycles=cycles)
    every = int(round(DT_OUT / DT))
    ts = t[::every]
    m = whole_cycles(ts, period, skip, cycles)
    q = 0.5 * RHO * U * U * D * SPAN
    out = {"C_Lv": 0.0, "C_Dv": 0.0, "C_D_mean": 0.0}
    F = np.zeros((t.shape[0], 2))
    for i in range(n_phases):
        p = dataclasses.replace(sp, sync_phi0=2.0 * math.pi * i / n_phases)
        P = compile_params(p)
        daf = initial_daf(p)
        _drive(P, daf, R, V, A, t, F)
        Fs, Vs = F[::every], V[::every]
        out["C_Lv"] += lift_in_phase_with_velocity(ts[m], Fs[m, 1], Vs[m, 1], w, point["A_over_D"] * D) / n_phases
        if point.get("X_over_D", 0.0) > 0:
            out["C_Dv"] += lift_in_phase_with_velocity(ts[m], Fs[m, 0], Vs[m, 0], 2 * w,
                                                       point["X_over_D"] * D) / n_phases
        out["C_D_mean"] += float(np.mean(Fs[m, 0])) / q / n_phases
    return out


def hat(a: float, nodes=CV_NODES) -> np.ndarray:
    """Weights of the piecewise-linear C_v(A/D) curve's node values at A/D = a (constant beyond the ends)."""
    w = np.zeros(len(nodes))
    if a <= nodes[0]:
        w[0] = 1.0
    elif a >= nodes[-1]:
        w[-1] = 1.0
    else:
        i = int(np.searchsorted(nodes, a)) - 1
        s = (a - nodes[i]) / (nodes[i + 1] - nodes[i])
        w[i], w[i + 1] = 1.0 - s, s
    return w


def with_sync(sp, f0: float, df: float, cv_curve, cvx: float = 0.0, thx: float = 0.0):
    return dataclasses.replace(sp, sync_f0=float(f0), sync_df=float(df),
                               sync_cv_curve=tuple((float(a), float(c)) for a, c in cv_curve),
                               sync_cv_inline=float(cvx), sync_inline_phase=float(thx))


def drag_only(sp_by_daf: dict, points: list[dict]) -> dict:
    """Per drag-amplification option, each point's response to the mean drag alone (C_v = C_v,x = 0;
    it does not depend on the band, the phase enters only through the vortex forces)."""
    keys = ("C_Lv", "C_Dv", "C_D_mean")
    H = {d: {k: np.zeros(len(points)) for k in keys} for d in sp_by_daf}
    for d, spd in sp_by_daf.items():
        for i, pt in enumerate(points):
            r = respond(with_sync(spd, 0.18, 0.08, [(0.0, 0.0)]), pt)
            for k in keys:
                H[d][k][i] = r[k]
    return H


def basis(sp_by_daf: dict, f0: float, df: float, points: list[dict], H: dict | None = None) -> dict:
    """The linear pieces at (f0, df): per point, the response to C_v = 1 and to (a, b) = (1, 0) and
    (0, 1), each less the reference run with C_D0 = 1 and no vortex force (the reference's unit
    mean drag keeps C_D = 1 + cos(.) >= 0 clear of the clamp, so the pieces add exactly while the
    model's own C_D0 DAF >= C_v,x); plus :func:`drag_only`.  Returns G (n, 3) per output (columns
    C_v, a, b) and H per option; outputs C_Lv, C_Dv, C_D_mean."""
    sp0 = dataclasses.replace(sp_by_daf["none"], cd=1.0, drag_amplification="none")
    keys = ("C_Lv", "C_Dv", "C_D_mean")
    G = {k: np.zeros((len(points), 3)) for k in keys}
    for i, pt in enumerate(points):
        ref = respond(with_sync(sp0, f0, df, [(0.0, 0.0)]), pt)
        for j, sp in enumerate((with_sync(sp0, f0, df, [(0.0, 1.0)]),
                                with_sync(sp0, f0, df, [(0.0, 0.0)], 1.0, 0.0),
                                with_sync(sp0, f0, df, [(0.0, 0.0)], 1.0, 0.5 * math.pi))):
            r = respond(sp, pt)
            for k in keys:
                G[k][i, j] = r[k] - ref[k]
    return {"G": G, "H": H if H is not None else drag_only(sp_by_daf, points)}


def design(points: list[dict], B: dict, daf: str, sig_l, sig_d):
    """Weighted design matrix and target of the linear problem in (C_v nodes, a, b)."""
    rows, rhs = [], []
    for i, pt in enumerate(points):
        hw = hat(pt["A_over_D"])
        for key, sig in (("C_Lv", sig_l[i]), ("C_Dv", sig_d[i])):
            if key == "C_Dv" and pt.get("X_over_D", 0.0) <= 0:
                continue
            g = B["G"][key][i]
            rows.append(np.concatenate([g[0] * hw, g[1:]]) / sig)
            rhs.append((pt[key] - B["H"][daf][key][i]) / sig)
    return np.array(rows), np.array(rhs)


def solve(points, B, daf, sig_l, sig_d, cd0: float):
    """Bounded linear least squares: 0 <= C_v <= 3 at each node (3: twice the largest C_L rms of a
    forced cylinder in Gopalkrishnan's data is about 1.5), |a|, |b| <= C_D0/sqrt(2) so that
    C_v,x <= C_D0 and the drag C_D0 DAF + C_v,x cos(.) never reaches the clamp at 0 (DAF >= 1),
    where the decomposition would stop being exact."""
    from scipy.optimize import lsq_linear

    M, b = design(points, B, daf, sig_l, sig_d)
    n = len(CV_NODES)
    ab = cd0 / math.sqrt(2.0)
    lo = np.concatenate([np.zeros(n), [-ab, -ab]])
    hi = np.concatenate([np.full(n, 3.0), [ab, ab]])
    r = lsq_linear(M, b, bounds=(lo, hi))
    return r.x, float(np.sum((M @ r.x - b) ** 2))


# ------------------------------------------------------------------ data
def load(data_dir: Path) -> dict:
    def f(rows):
        return [{k: float(v) for k, v in r.items()} for r in rows]

    fixed = [r for r in f(read_rows(data_dir / "forced_fixed.csv")) if int(r["cells_per_d"]) == GRID]
    fixed = max(fixed, key=lambda r: r["t_end_s"])
    cross = f(read_rows(data_dir / "forced_crossflow24.csv"))
    comb = f(read_rows(data_dir / "forced_combined24.csv"))
    for r in cross:
        r.update(X_over_D=0.0, theta_deg=0.0, C_Dv=float("nan"), C_Dv_std=float("nan"), kind="cross")
    for r in comb:
        r["kind"] = "combined"
    return {"fixed": fixed, "points": cross + comb}


def sigmas(points) -> tuple[np.ndarray, np.ndarray, dict]:
    """Standard errors of C_L,v and C_D,v: the pooled noise model s = a + b |C| over the points'
    cycle-to-cycle s.d.s (one 2-cycle s.d. alone is too rough), divided by sqrt(cycles); and the
    noise models' (a, b)."""
    cl = [p for p in points if math.isfinite(p["C_Lv_std"])]
    al, bl = noise_model(cl)
    cdp = [{"C_Lv": p["C_Dv"], "C_Lv_std": p["C_Dv_std"]} for p in points
           if p.get("X_over_D", 0) > 0 and math.isfinite(p["C_Dv_std"])]
    ad, bd = noise_model(cdp) if len(cdp) >= 3 else (al, bl)
    floor = 0.01  # the noise model's intercept may fit below zero: never a weight above 1/0.01^2
    sl = np.array([max(floor, al + bl * abs(p["C_Lv"])) / math.sqrt(p["cycles"]) for p in points])
    sd = np.array([max(floor, ad + bd * abs(p["C_Dv"])) / math.sqrt(p["cycles"]) if p.get("X_over_D", 0) > 0
                   else np.inf for p in points])
    return sl, sd, {"C_Lv": (al, bl), "C_Dv": (ad, bd)}


# ------------------------------------------------------------------ fit
def fit(data: dict, verbose: bool = True) -> dict:
    fx = data["fixed"]
    cd, st = fx["C_D_mean"], fx["St"]
    # the fixed body's St sets only the drag-amplification window (daf_window Strouhal periods);
    # without a measured St (too short a record) the schema's default 0.2
    strouhal = st if math.isfinite(st) else 0.2
    pts = data["points"]
    sig_l, sig_d, noise = sigmas(pts)
    sp_by = {d: base_params(cd, strouhal, d) for d in DAF_OPTIONS}
    H = drag_only(sp_by, pts)
    # the drag-amplification option: its mean C_D under the cross-flow motions against the map's
    # (the mean drag alone: it does not depend on the band, and C_v, C_v,x barely move it)
    cdm = {d: float(sum((H[d]["C_D_mean"][i] - p["C_D_mean_forced"]) ** 2
                        for i, p in enumerate(pts) if p["kind"] == "cross")) for d in DAF_OPTIONS}
    daf = min(cdm, key=cdm.get)
    found = []

    def scan(f0s, dfs):
        for f0 in f0s:
            for df in dfs:
                x, chi2 = solve(pts, basis(sp_by, f0, df, pts, H), daf, sig_l, sig_d, cd)
                found.append({"f0": float(f0), "df": float(df), "daf": daf, "x": x, "chi2": chi2})
                if verbose:
                    print(f"  f0 {f0:.3f} df {df:.3f} ({daf}): chi2 {chi2:.1f}", flush=True)

    scan(COARSE_F0, COARSE_DF)
    coarse = min(found, key=lambda c: c["chi2"])
    f0s = np.round(np.arange(coarse["f0"] - 0.015, coarse["f0"] + 0.0151, 0.005), 4)
    dfs = np.round(np.arange(max(0.005, coarse["df"] - 0.015), coarse["df"] + 0.0151, 0.005), 4)
    scan(f0s, dfs)
    best = min(found, key=lambda c: c["chi2"])
    x = best["x"]
    a, b = float(x[-2]), float(x[-1])
    cset = {"cd": round(cd, 3), "strouhal": round(strouhal, 3), "drag_amplification": daf,
            "sync": {"f0": round(best["f0"], 4), "df": round(best["df"], 4),
                     "cv_curve": [[a_, round(float(c), 3)] for a_, c in zip(CV_NODES, x[:-2])],
                     "cv_inline": round(math.hypot(a, b), 3),
                     "inline_phase": round(math.atan2(b, a), 3)}}
    return {"set": cset, "best": best, "cd_misfit": cdm, "noise": noise, "scan": found,
            "sig_l": sig_l, "sig_d": sig_d}


def evaluate(cset: dict, pts: list[dict]) -> list[dict]:
    """The full model of a set (C_v at the model's own running amplitude) at every data point."""
    sp = base_params(cset["cd"], cset["strouhal"], cset["drag_amplification"])
    s = cset["sync"]
    sp = with_sync(sp, s["f0"], s["df"], s["cv_curve"], s["cv_inline"], s["inline_phase"])
    return [respond(sp, p) for p in pts]


def published_set() -> dict:
    """MoorDyn v2's published band and coefficient: the schema's defaults of hydro.cd, strouhal,
    drag_amplification and hydro.sync (moorsweep.app.config)."""
    from moorsweep.app.config import Hydro

    h = Hydro(model="sync")
    return {"cd": h.cd, "strouhal": h.strouhal, "drag_amplification": h.drag_amplification,
            "sync": {"f0": h.sync.f0, "df": h.sync.df, "cv_curve": [list(x) for x in h.sync.cv_curve],
                     "cv_inline": h.sync.cv_inline, "inline_phase": h.sync.inline_phase}}


def write_outputs(res: dict, data: dict, out: Path, set_path: Path = SET_PATH) -> list[dict]:
    pts = data["points"]
    cset = res["set"]
    fitted = evaluate(cset, pts)
    pub = evaluate(published_set(), pts)
    rows = []
    for p, mf, mp, sl, sd in zip(pts, fitted, pub, res["sig_l"], res["sig_d"]):
        for key, sig in (("C_Lv", sl), ("C_Dv", sd), ("C_D_mean", None)):
            cfd = p["C_D_mean_forced"] if key == "C_D_mean" else p[key]
            if not math.isfinite(cfd):
                continue
            rows.append({"kind": p["kind"], "f_D_over_U": p["f_D_over_U"], "A_over_D": p["A_over_D"],
                         "X_over_D": p["X_over_D"], "theta_deg": p["theta_deg"], "quantity": key, "cfd": cfd,
                         "sigma": sig if sig is not None and math.isfinite(sig) else float("nan"),
                         "cfd24_set": mf[key], "residual": mf[key] - cfd,
                         "moordyn_set": mp[key], "residual_moordyn": mp[key] - cfd})
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "sync_cfd24.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    summ = {}
    for key in ("C_Lv", "C_Dv", "C_D_mean"):
        rr = [r for r in rows if r["quantity"] == key]
        summ[key] = {"n": len(rr), "rms_cfd24": float(np.sqrt(np.mean([r["residual"] ** 2 for r in rr]))),
                     "rms_moordyn": float(np.sqrt(np.mean([r["residual_moordyn"] ** 2 for r in rr])))}
    doc = dict(cset)
    doc["_about"] = {
        "fitted_to": "the 2-D flow solver moorsweep.cfd at D/dx 24, Re 4.3e4: docs/forced_fixed.csv (D/dx 24, "
                     "240 s), docs/forced_crossflow24.csv, docs/forced_combined24.csv",
        "command": "python -m moorsweep.studies.fit_sync",
        "residual_rms": summ, "residuals": "docs/sync_cfd24.csv",
        "noise_model": {k: [round(v, 4) for v in ab] for k, ab in res["noise"].items()},
        "drag_amplification_misfit": {k: round(v, 4) for k, v in res["cd_misfit"].items()}}
    set_path.parent.mkdir(parents=True, exist_ok=True)
    set_path.write_text(json.dumps(doc, indent=1) + "\n")
    plot(rows, out / "sync_cfd24.png")
    return rows


def plot(rows: list[dict], png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, 3, figsize=(15, 4.6))
    cr = [r for r in rows if r["kind"] == "cross" and r["quantity"] == "C_Lv"]
    ads = sorted({r["A_over_D"] for r in cr})
    cmap = plt.get_cmap("viridis")
    for i, ad in enumerate(ads):
        rr = sorted((r for r in cr if r["A_over_D"] == ad), key=lambda r: r["f_D_over_U"])
        c = cmap(i / max(len(ads) - 1, 1))
        f = [r["f_D_over_U"] for r in rr]
        axs[0].errorbar(f, [r["cfd"] for r in rr], yerr=[r["sigma"] for r in rr], fmt="o", color=c,
                        label=f"CFD A/D {ad:g}")
        axs[0].plot(f, [r["cfd24_set"] for r in rr], "-", color=c)
        axs[0].plot(f, [r["moordyn_set"] for r in rr], ":", color=c)
    axs[0].axhline(0, color="k", lw=0.5)
    axs[0].set(xlabel="f D/U", ylabel="C_L,v", title="cross-flow map: CFD (dots), cfd24 (line), MoorDyn set (dotted)")
    axs[0].legend(fontsize=7)
    for ax, key in ((axs[1], "C_Lv"), (axs[2], "C_Dv")):
        cb = [r for r in rows if r["kind"] == "combined" and r["quantity"] == key and r["X_over_D"] > 0]
        for xd, mk in ((0.25, "o"), (0.5, "s")):
            rr = sorted((r for r in cb if r["X_over_D"] == xd), key=lambda r: r["theta_deg"])
            th = [r["theta_deg"] for r in rr]
            ax.errorbar(th, [r["cfd"] for r in rr], yerr=[r["sigma"] for r in rr], fmt=mk, label=f"CFD X/D {xd:g}")
            ax.plot(th, [r["cfd24_set"] for r in rr], "-", label=f"cfd24 X/D {xd:g}")
            ax.plot(th, [r["moordyn_set"] for r in rr], ":", label=f"MoorDyn set X/D {xd:g}")
        ax.axhline(0, color="k", lw=0.5)
        ax.set(xlabel="theta [deg]", ylabel=key, title=f"2:1 combined motion, A/D 0.5, f D/U 0.20: {key}")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def write_md(res: dict, rows: list[dict], data: dict, path: Path) -> None:
    """docs/sync_cfd24.md: the data, the method, the set, the residuals (from the rows of
    :func:`write_outputs`)."""
    cs, fx = res["set"], data["fixed"]
    sy = cs["sync"]

    def rms(key, col):
        rr = [r[col] for r in rows if r["quantity"] == key]
        return float(np.sqrt(np.mean(np.square(rr)))) if rr else float("nan")

    L = ["# The sync model trained on the flow solver (`hydro.coefficients: cfd24`)", "",
         "Issue 21 item 2. Written by `python -m moorsweep.studies.fit_sync` (moorsweep/studies/fit_sync.py), from the "
         "forced-motion data of `python -m moorsweep.studies.forced_cfd --part map24` (docs/forced_crossflow24.csv, "
         "docs/forced_combined24.csv, the D/dx-24 row of docs/forced_fixed.csv). The set is package data: "
         "`moorsweep/app/data/sync_cfd24.json`; use it with `hydro: {model: sync, coefficients: cfd24}`. "
         "Every residual is in docs/sync_cfd24.csv; the figure is docs/sync_cfd24.png.", "",
         "## Data: forced motions of the 2-D flow solver at the design map's grid", "",
         f"D = 0.534 m, U = 0.0809 m/s, ν = 1e-6 m²/s (Re 4.3e4), D/dx 24, the body moved along a prescribed path "
         f"from a developed fixed-body flow (240 s; C_D {fx['C_D_mean']:.3f}, C_L rms {fx['C_L_rms']:.3f}, "
         f"St {fx['St']:.3f}); 1 cycle discarded, 2 analysed. Cross-flow map: y = A sin ωt over A/D "
         f"{', '.join(f'{a:g}' for a in sorted({p['A_over_D'] for p in data['points'] if p['kind'] == 'cross'}))} × "
         f"f D/U {', '.join(f'{f:g}' for f in sorted({p['f_D_over_U'] for p in data['points'] if p['kind'] == 'cross'}))} "
         f"({sum(p['kind'] == 'cross' for p in data['points'])} runs). Combined 2:1 motion: y = A sin ωt', "
         "x = X sin(2ωt' + θ) at A/D 0.5, f D/U 0.20, X/D 0 / 0.25 / 0.5, θ every 45° "
         f"({sum(p['kind'] == 'combined' for p in data['points'])} runs). Measured: C_L,v = 2⟨F_y ẏ⟩/(½ρU²Ds ωA) "
         "(> 0: the flow feeds the cross-flow motion), C_D,v = 2⟨F_x ẋ⟩/(½ρU²Ds 2ωX) (the same for the in-line "
         "motion) and the mean C_D. 2-cycle records are noisy: the pooled cycle-to-cycle s.d. is "
         f"s = {res['noise']['C_Lv'][0]:.3f} + {res['noise']['C_Lv'][1]:.3f}|C_L,v| for C_L,v and "
         f"s = {res['noise']['C_Dv'][0]:.3f} + {res['noise']['C_Dv'][1]:.3f}|C_D,v| for C_D,v.", "",
         "## Method", "",
         "The model is driven along the same paths by its own compiled kernels (`sync_phase_update`, `update_daf`, "
         "`body_hydro`: the code a sweep runs) and analysed by the same functions, averaged over 4 start phases. "
         "The force is ½ρDs|u|(C_D u + C_L Ju) with C_L = C_v cos φ and C_D = C_D0·DAF + C_v,x cos(2φ + θ_x); "
         "φ does not depend on any coefficient, so for a given band (f̂0, Δf̂) and drag option every measured "
         "quantity is linear in the C_v(A/D) nodes and in C_v,x(cos θ_x, sin θ_x) (exact, tests/test_fit_sync.py). "
         "The fit: C_D0 = the fixed body's C_D; the drag-amplification option by the mean C_D under the cross-flow "
         "motions; a grid over the band (f̂0 0.10–0.30, Δf̂ 0.02–0.20 in steps of 0.02, then 0.005 around the best) "
         "with bounded linear least squares for the rest at each point, weighted by the pooled standard errors. "
         "No free (mooring-coupled) case enters the fit: the design map judges it ([design_map.md](design_map.md)).",
         "", "## The set", "",
         "| field | cfd24 (this fit) | MoorDyn v2 set (the `sync` default) |", "|---|---|---|",
         f"| hydro.cd | {cs['cd']} | 1.2 (the schema's) |",
         f"| hydro.strouhal (drag-amplification window) | {cs['strouhal']} | 0.2 |",
         f"| hydro.drag_amplification | {cs['drag_amplification']} | none |",
         f"| hydro.sync.f0 | {sy['f0']} | 0.18 |", f"| hydro.sync.df | {sy['df']} | 0.08 |",
         f"| hydro.sync.cv_curve [A/D, C_v] | {sy['cv_curve']} | [[0, 0.8]] |",
         f"| hydro.sync.cv_inline | {sy['cv_inline']} | 0 |", f"| hydro.sync.inline_phase [rad] | {sy['inline_phase']} | 0 |",
         "", "Drag-amplification misfit (sum of squares of the mean C_D over the cross-flow runs): "
         + ", ".join(f"{k} {v:.3f}" for k, v in res["cd_misfit"].items()) + ".", "",
         "## Residuals (model − CFD)", "",
         "| quantity | points | r.m.s. residual, cfd24 | r.m.s. residual, MoorDyn set |", "|---|---|---|---|"]
    for key in ("C_Lv", "C_Dv", "C_D_mean"):
        n = sum(r["quantity"] == key for r in rows)
        L.append(f"| {key} | {n} | {rms(key, 'residual'):.3f} | {rms(key, 'residual_moordyn'):.3f} |")
    L += ["", "Cross-flow map, C_L,v: CFD / cfd24 / MoorDyn set (rows A/D, columns f D/U):", ""]
    cr = {(r["A_over_D"], r["f_D_over_U"]): r for r in rows if r["kind"] == "cross" and r["quantity"] == "C_Lv"}
    fs_ = sorted({k[1] for k in cr})
    L += ["| A/D | " + " | ".join(f"{f:g}" for f in fs_) + " |", "|---|" + "---|" * len(fs_)]
    for ad in sorted({k[0] for k in cr}):
        L.append(f"| {ad:g} | " + " | ".join(
            (f"{cr[ad, f]['cfd']:+.2f} / {cr[ad, f]['cfd24_set']:+.2f} / {cr[ad, f]['moordyn_set']:+.2f}"
             if (ad, f) in cr else "–") for f in fs_) + " |")
    L += ["", "Combined 2:1 motion (A/D 0.5, f D/U 0.20): C_L,v and C_D,v, CFD / cfd24 / MoorDyn set:", "",
          "| X/D | θ [deg] | C_L,v | C_D,v |", "|---|---|---|---|"]
    cb = [r for r in rows if r["kind"] == "combined"]
    for (xd, th) in sorted({(r["X_over_D"], r["theta_deg"]) for r in cb}):
        def cell(key):
            rr = [r for r in cb if r["X_over_D"] == xd and r["theta_deg"] == th and r["quantity"] == key]
            return f"{rr[0]['cfd']:+.2f} / {rr[0]['cfd24_set']:+.2f} / {rr[0]['moordyn_set']:+.2f}" if rr else "–"
        L.append(f"| {xd:g} | {th:g} | {cell('C_Lv')} | {cell('C_Dv')} |")
    L += ["", "![fit](sync_cfd24.png)", ""]
    path.write_text("\n".join(L) + "\n")


def main(argv=None) -> None:  # pragma: no cover - a command
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=Path("docs"), help="directory of the forced-motion CSVs")
    ap.add_argument("--out", type=Path, default=Path("docs"), help="directory of sync_cfd24.csv/.png")
    ap.add_argument("--set-path", type=Path, default=SET_PATH)
    a = ap.parse_args(argv)
    data = load(a.data)
    res = fit(data)
    rows = write_outputs(res, data, a.out, a.set_path)
    write_md(res, rows, data, a.out / "sync_cfd24.md")
    print(json.dumps(res["set"], indent=1))
    for key in ("C_Lv", "C_Dv", "C_D_mean"):
        rr = [r for r in rows if r["quantity"] == key]
        print(f"{key}: {len(rr)} points, rms residual cfd24 {np.sqrt(np.mean([r['residual'] ** 2 for r in rr])):.3f}, "
              f"MoorDyn set {np.sqrt(np.mean([r['residual_moordyn'] ** 2 for r in rr])):.3f}")


if __name__ == "__main__":  # pragma: no cover
    main()
