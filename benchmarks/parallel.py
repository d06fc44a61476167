"""Default ``-j`` against ``-j 1`` (issue 20 item 5), measured in one run on this machine.

Run:  python benchmarks/parallel.py [--repeat N] [--skip-regime]

Each row runs ``moorsweep run CONFIG -q --out <fresh folder>`` as a new process (its start-up and
the worker start-up included, the numba cache warm), alternating the two settings ``--repeat``
times, and takes the best wall time of each.  The package's bytecode is compiled first (into its
git-ignored ``__pycache__`` folders), as ``pip install`` compiles it: a source tree in an
environment with ``PYTHONDONTWRITEBYTECODE`` has none, and every process (the run, each worker)
would compile moorsweep's sources again (0.15 s each on the 2-core machine), which no installed
copy does.  Prints a table with the ratio ``-j 1`` / default and
exits 1 when a target is missed:

  * small sweeps (smoke: 4 cases; velocity: 3 cases): the default is never slower than ``-j 1``
    (ratio >= 0.95: 5 % is the run-to-run noise of a 5-10 s process on this 2-core machine,
    measured as the spread of the repeats, which the table prints);
  * the 100-case regime map: the default is >= 1.7x faster than ``-j 1`` on 2 cores.

For the regime map it also times a reference for what two cores of this host give at that moment:
the map split into two halves of 50 cases (5 velocities each), run as two ``-j 1`` processes side
by side.  Each half pays its own start-up, on its own core, and no process waits on another, so
that is a two-way split without parallel overheads; but its jobs run beside each other, as the
workers' do.  On the 2-core machine two jobs side by side each ran 6-38 % slower than one alone
(host contention: steal time, shared caches), which no code can remove; ``-j 1 / halves`` is the
ratio that contention leaves, and ``default / halves`` the parallel run's own overhead (1.00: none).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SMALL = ("smoke", "velocity")
SMALL_MIN_RATIO = 0.95
REGIME_MIN_RATIO = 1.7


def compile_bytecode() -> None:
    """moorsweep's bytecode, as an installed copy has it (compileall writes it whatever
    PYTHONDONTWRITEBYTECODE says; Python reads it either way)."""
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "moorsweep")], check=True,
                   stdout=subprocess.DEVNULL)


def wall(config: str, jobs: str) -> float:
    return wall_side_by_side([(config, jobs)])


def halves(tmp: Path) -> list[Path]:
    """The regime map as two sweep files of 5 velocities x 10 lengths each, on the same base case:
    its own velocities (numpy.linspace, as the sweep expands them), the first five and the last."""
    import numpy as np
    import yaml

    full = yaml.safe_load((ROOT / "moorsweep" / "examples" / "regime.yaml").read_text())
    lo, hi, n = full["sweep"]["params"]["current.velocity"]["linspace"]
    v = np.linspace(lo, hi, n).tolist()
    files = []
    for k, part in enumerate((v[: n // 2], v[n // 2:])):
        half = dict(full, name=f"regime-half{k}", case=str(ROOT / "moorsweep" / "examples" / full["case"]))
        half["sweep"] = dict(full["sweep"], params=dict(full["sweep"]["params"], **{"current.velocity": part}))
        f = tmp / f"half{k}.yaml"
        f.write_text(yaml.safe_dump(half, sort_keys=False))
        files.append(f)
    return files


def wall_side_by_side(runs: list[tuple[str, str]]) -> float:
    """Wall time of ``moorsweep run CONFIG -j JOBS`` for each (CONFIG, JOBS) of ``runs``, started
    together as new processes, until the last ends; each writes to a fresh folder."""
    with tempfile.TemporaryDirectory() as tmp:
        cmds = [[sys.executable, "-m", "moorsweep", "-q", "run", str(c), "-j", j, "--out", f"{tmp}/{k}"]
                for k, (c, j) in enumerate(runs)]
        t = time.perf_counter()
        procs = [subprocess.Popen(c, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                 for c in cmds]
        errs = [p.communicate()[1] for p in procs]
        dt = time.perf_counter() - t
        for c, p, e in zip(cmds, procs, errs):
            if p.returncode != 0:
                raise SystemExit(f"{' '.join(c)} exited {p.returncode}: {e.strip()[-400:]}")
        return dt


def measure(config: str, repeat: int, reference: list[Path] | None = None) -> dict:
    times = {"-1": [], "1": [], "halves": []}
    for _ in range(repeat):
        for j in ("-1", "1"):  # alternating, so a slow spell of the machine hits both
            times[j].append(wall(config, j))
        if reference:
            times["halves"].append(wall_side_by_side([(str(f), "1") for f in reference]))
    best = {j: min(v) for j, v in times.items() if v}
    spread = max((max(v) - min(v)) / min(v) for v in times.values() if v)
    return {"config": config, "default": best["-1"], "one": best["1"], "ratio": best["1"] / best["-1"],
            "spread": spread, "halves": best.get("halves")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-regime", action="store_true", help="only the small sweeps")
    a = ap.parse_args(argv)
    compile_bytecode()
    wall("smoke", "1")  # warm the numba cache of this install (not timed)
    wall("smoke", "2")  # and leave the parallel warm-up's marker
    rows = [measure(c, a.repeat) for c in SMALL]
    if not a.skip_regime:
        with tempfile.TemporaryDirectory() as tmp:
            rows.append(measure("regime", a.repeat, halves(Path(tmp))))
    print(f"cores: {os.cpu_count()}")
    print("| sweep | default -j [s] | -j 1 [s] | -j 1 / default | spread of repeats |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['config']} | {r['default']:.2f} | {r['one']:.2f} | {r['ratio']:.2f} | {100 * r['spread']:.0f} % |")
    for r in rows:
        if r["halves"]:
            print(f"\n{r['config']}, two -j 1 halves side by side: {r['halves']:.2f} s; "
                  f"-j 1 / halves {r['one'] / r['halves']:.2f} (what this host's two cores allow now), "
                  f"default / halves {r['default'] / r['halves']:.2f} (the parallel run's own overhead)")
    fails = [f"{r['config']}: default slower than -j 1 (ratio {r['ratio']:.2f} < {SMALL_MIN_RATIO})"
             for r in rows if r["config"] in SMALL and r["ratio"] < SMALL_MIN_RATIO]
    fails += [f"regime: default only {r['ratio']:.2f}x faster than -j 1 (target {REGIME_MIN_RATIO})"
              for r in rows if r["config"] == "regime" and r["ratio"] < REGIME_MIN_RATIO]
    for f in fails:
        print("MISSED:", f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
