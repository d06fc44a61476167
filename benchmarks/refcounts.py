"""Reference-count increments per time step of the paper case (implicit, wake2dof, N = 20).

Run:  python benchmarks/refcounts.py [--max N]

What the compiled hot loop pays besides arithmetic is numba's reference counting (the note on
counts in ``moorsweep/core/integrate.py``): each increment is an atomic operation, about 7 ns on
the 2-core machine, so 150 extra increments per step cost the paper case ~1 microsecond per step,
~8 % at N = 20.  A change that makes a kernel keep its counts (an array of ``Params`` read inside
a branch, an early return, a row view) shows here long before it shows in a timing.

Method: numba's ``NUMBA_DEBUG_NRT=1`` makes the compiled code print every increment; two runs of
20 s and 40 s simulated (400 steps of 0.05 s apart) in fresh processes with an empty cache (the
debug build is compiled anew: ~1.5 min each, in parallel), and the difference of their counts
over the difference of their steps is the count per step, free of the start-up.  Exits 1 when the
count per step exceeds ``--max``.

Measured 2026-12-24 on the 2-core machine: 139 per step at e3205f1 (before the water and the body
became data), 298 at c31d8e3 (the water's functions kept the counts of the Params arrays in
line_forces, body_hydro and wake_rhs), 145 after the fix.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DT = 0.05  # s, solver.dt of configs/paper.yaml
DURATIONS = (20.0, 40.0)  # s simulated

CHILD = """
import sys
from moorsweep.app.sweep import load_plan
from moorsweep.examples import EXAMPLES_DIR
from moorsweep.core.simulate import simulate
case = load_plan(EXAMPLES_DIR / "paper.yaml", {"solver.duration": float(sys.argv[1]), "solver.dt": %r,
                 "cable.segments": 20, "analysis.window": None}).jobs[0].case
simulate(case.to_params(), case.run_settings())
""" % DT


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max", type=float, default=None, help="fail above this many increments per step")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_DEBUG_NRT": "1", "MOORSWEEP_CACHE": tmp, "PYTHONPATH": str(ROOT)}
        env.pop("NUMBA_CACHE_DIR", None)
        procs = [subprocess.Popen([sys.executable, "-c", CHILD, str(d)], cwd=ROOT, env=env,
                                  stdout=subprocess.PIPE, stderr=subprocess.DEVNULL) for d in DURATIONS]
        counts = []
        for p in procs:
            n = sum(1 for line in p.stdout if line.startswith(b"*** NRT_Incref"))
            if p.wait() != 0:
                raise SystemExit(f"the child run exited {p.returncode}")
            counts.append(n)
    per_step = (counts[1] - counts[0]) / ((DURATIONS[1] - DURATIONS[0]) / DT)
    print(f"increments: {counts[0]} ({DURATIONS[0]:g} s), {counts[1]} ({DURATIONS[1]:g} s): {per_step:.1f} per step")
    if a.max is not None and per_step > a.max:
        print(f"MISSED: {per_step:.1f} increments per step > {a.max:g}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
