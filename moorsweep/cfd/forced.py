"""Forced-motion mode (issue 10 item 3): prescribed body motion, force history out.

``motion`` is one of::

    {"kind": "fixed"}
    {"kind": "harmonic", "axis": "x" | "y", "amplitude": A [m], "frequency": f [Hz], "phase": rad}
    {"kind": "series", "t": [s], "x": [m], "y": [m]}      (linear interpolation; velocity from
                                                           the interpolant's slope)
    {"kind": "sum", "components": [motion, ...]}          (positions and velocities added: e.g. a
                                                           cross-flow harmonic plus an in-line one at
                                                           twice its frequency, a figure-8 orbit)

Positions in the mooring frame (x along the current, y up).  This is how hydrodynamic
coefficient databases are built (e.g. Gopalkrishnan 1993 forced cross-flow oscillations).
"""

from __future__ import annotations

import math
import os
from typing import Callable

import numpy as np

from moorsweep.cfd.snapshots import write_snapshots
from moorsweep.cfd.solver import CFDSettings, FlowSolver

HISTORY_KEYS = ("t", "x", "y", "vx", "vy", "Fx", "Fy", "C_D", "C_L")


def motion_state(motion: dict, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Body position [m] and velocity [m/s] of the prescribed motion at time t [s]."""
    kind = motion.get("kind", "fixed")
    if kind == "fixed":
        return np.zeros(2), np.zeros(2)
    if kind == "harmonic":
        a, f = float(motion["amplitude"]), float(motion["frequency"])
        ph = float(motion.get("phase", 0.0))
        w = 2.0 * math.pi * f
        k = {"x": 0, "y": 1}[motion.get("axis", "y")]
        p, v = np.zeros(2), np.zeros(2)
        p[k] = a * math.sin(w * t + ph)
        v[k] = a * w * math.cos(w * t + ph)
        return p, v
    if kind == "series":
        ts = np.asarray(motion["t"], dtype=float)
        p = np.array([np.interp(t, ts, motion["x"]), np.interp(t, ts, motion["y"])])
        i = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2))
        dtt = ts[i + 1] - ts[i]
        v = np.array([(motion["x"][i + 1] - motion["x"][i]) / dtt, (motion["y"][i + 1] - motion["y"][i]) / dtt])
        return p, v
    if kind == "sum":
        p, v = np.zeros(2), np.zeros(2)
        for c in motion["components"]:
            pc, vc = motion_state(c, t)
            p += pc
            v += vc
        return p, v
    raise ValueError(f"unknown motion kind {kind!r}")


def run_forced(settings: CFDSettings, motion: dict, duration: float, diameter: float = 0.534,
               span: float = 1.0, current: float = 0.0809, dt: float = 0.05,
               snapshot_path=None, checkpoint_path=None,
               progress: Callable[[float, float], None] | None = None,
               return_solver: bool = False) -> dict:
    """Run the flow with the body on a prescribed path for ``duration`` [s], output every ``dt``
    [s] (the solver sub-steps to its CFL limit).  Returns the force history as a dict of arrays
    (t, x, y, vx, vy, Fx, Fy, C_D, C_L); C = F / (1/2 rho U^2 D span).

    ``checkpoint_path``: the flow state and the history so far are saved there every
    ``settings.checkpoint_dt``; if the file exists the run resumes from it (bit-exact).
    ``snapshot_path``: flow snapshots every ``settings.snapshot_dt`` into one .npz.
    ``progress(t, duration)`` is called after every output step (progress bar / ETA).
    ``return_solver``: also return the FlowSolver under key "solver" (for further runs)."""
    q = 0.5 * settings.rho * current ** 2 * diameter * span
    hist = {k: [] for k in HISTORY_KEYS}
    snaps = []
    if checkpoint_path is not None and os.path.exists(checkpoint_path):
        fs = FlowSolver.load(checkpoint_path)
        for k in HISTORY_KEYS:
            hist[k] = list(fs.extra.get(k, []))
        n0 = len(hist["t"])
    else:
        fs = FlowSolver(settings, diameter, span, current)
        p0, v0 = motion_state(motion, 0.0)
        fs.vb, fs.pos = v0, p0
        n0 = 0
    n = int(round(duration / dt))
    next_ckpt = (n0 * dt) + settings.checkpoint_dt
    next_snap = n0 * dt
    if snapshot_path is not None and n0 == 0:
        snaps.append(fs.snapshot())
        next_snap += settings.snapshot_dt
    for k in range(n0, n):
        t1 = (k + 1) * dt
        p, v = motion_state(motion, t1)
        f = fs.advance(dt, p, v)
        for key, val in zip(HISTORY_KEYS, (t1, p[0], p[1], v[0], v[1], f[0], f[1], f[0] / q, f[1] / q)):
            hist[key].append(val)
        if snapshot_path is not None and t1 >= next_snap - 1e-9:
            snaps.append(fs.snapshot())
            next_snap += settings.snapshot_dt
        if checkpoint_path is not None and t1 >= next_ckpt - 1e-9:
            fs.save(checkpoint_path, **{kk: np.asarray(vv) for kk, vv in hist.items()})
            next_ckpt += settings.checkpoint_dt
        if progress is not None:
            progress(t1, duration)
    out = {k: np.asarray(v, dtype=float) for k, v in hist.items()}
    if snapshot_path is not None:
        write_snapshots(snapshot_path, snaps, meta={"motion": str(motion.get("kind")), "D": diameter,
                                                    "U": current})
    if return_solver:
        out["solver"] = fs
    return out
