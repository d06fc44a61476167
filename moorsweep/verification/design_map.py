"""The CFD-verified design map (issue 21 item 3): the flow solver's answer at D/dx 24, 700 s, over
v x L at the default anchors and at other anchor layouts, and the fast models judged against it
with the gate of :mod:`moorsweep.verification.gate` (issue 21 item 4).

Two stored tables make the map, both package data made by resumable commands:

* ``data/paper_cfd.csv``, model ``cfd-dx24`` (``moorsweep run paper_cfd24``): five grid points
  (v 0.0809 L 12, v 0.0486 L 12, v 0.0648 L 12 / 14 / 16 m) and two 2:1 layouts (anchors at
  +-5 m, L 12 m; +-3.5 m, L 14 m);
* ``data/design_map_cfd.csv`` (``moorsweep run configs/design_map_cfd.yaml -j 2 -o
  results/design_map``, then ``python -m moorsweep.verification.design_map results/design_map``,
  which reads the finished jobs of that root, so a campaign part-way is tabulated as far as it got):
  the other grid points, a third layout and the same cases released 1 mm off (the flow solver's
  own spread).

``python -m moorsweep.verification.design_map --gate`` runs the fast models on every map case
and prints the gate's numbers (``moorsweep validate`` has them as the ``fast vs CFD`` rows).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from moorsweep.verification import gate
from moorsweep.verification.paper_cfd import TABLE as PAPER_CFD_TABLE
from moorsweep.verification.paper_cfd import case_label, half_spacing

TABLE = Path(__file__).resolve().parent / "data" / "design_map_cfd.csv"
MAP_MODEL = "cfd-dx24"  # the rows of paper_cfd.csv that belong to the map
COLUMNS = ("case", "velocity_m_s", "length_m", "anchor_half_spacing_m", "release_x_m", "status", "error",
           "period_ratio_nx_ny", "wall_s", "amp_y_m", "range_y_m", "amp_y_rms_m", "y_dev_max_m", "amp_x_m",
           "period_x_s", "period_y_s", "freq_ratio_y_x", "trajectory", "x_mean_m", "y_mean_m",
           "fcable_y_mean_n", "fcable_y_std_n", "tension_max_n", "slack_fraction", "case_id", "source")


def label(v: float, length: float, a: float, release_x: float = 0.0) -> str:
    """``v0.0809 L12 a10`` (paper_cfd.case_label), with `` x0+1mm`` for a perturbed release."""
    base = case_label(v, length, [[a, 0.0]])
    return base if release_x == 0 else f"{base} x0{1000 * release_x:+g}mm"


def tabulate(root: Path, window=(500.0, 700.0)) -> "pd.DataFrame":  # noqa: F821
    """Rows of every finished CFD job under a results root (``OUT/.jobs/<id>/``: ``case.json``,
    ``row.json``, ``status.json``, ``timeseries.parquet``), so that a campaign still running or
    interrupted is tabulated as far as it got: the summary's metrics plus the window's
    peak-to-peak Y range and the std of the vertical cable force.  A job that did not finish ok
    is left out (its case has no row yet)."""
    import pandas as pd

    rows = []
    for job in sorted(Path(root, ".jobs").iterdir()):
        try:
            case = json.loads((job / "case.json").read_text())
            status = json.loads((job / "status.json").read_text())
            r = json.loads((job / "row.json").read_text())
        except (OSError, ValueError):
            continue  # running, interrupted or not a job
        if case.get("hydro", {}).get("model") != "cfd" or status.get("status") != "ok":
            continue
        v, length = case["current"]["velocity"], case["cable"]["length"]
        a, rx = half_spacing(case["mooring"]["anchors"]), float(case["auv"]["release"][0])
        row = {"case": label(v, length, a, rx), "velocity_m_s": v, "length_m": length,
               "anchor_half_spacing_m": a, "release_x_m": rx}
        row.update({k: r.get(k, np.nan) for k in COLUMNS if k not in row and k in r})
        c = pd.read_parquet(job / "timeseries.parquet")
        w = ((c["t_s"] >= window[0]) & (c["t_s"] <= window[1])).to_numpy()
        row["range_y_m"] = float(np.ptp(c["y_m"].to_numpy()[w]))
        row["fcable_y_std_n"] = float(np.std(c["fcable_y_n"].to_numpy()[w]))
        row["source"] = (f"moorsweep run configs/design_map_cfd.yaml (moorsweep {status.get('moorsweep_version', '?')}, "
                         f"solver {str(status.get('solver_hash', '?'))[:10]})")
        rows.append(row)
    return pd.DataFrame(rows, columns=list(COLUMNS)).sort_values(["release_x_m", "anchor_half_spacing_m",
                                                                  "velocity_m_s", "length_m"])


def load_map(table: Path = TABLE, paper_table: Path = PAPER_CFD_TABLE) -> "pd.DataFrame":  # noqa: F821
    """Every map case: the ``cfd-dx24`` rows of paper_cfd.csv and the rows of design_map_cfd.csv
    (those present; either file may be missing in a build that does not ship it)."""
    import pandas as pd

    parts = []
    if Path(paper_table).is_file():
        p = pd.read_csv(paper_table)
        p = p[p["model"] == MAP_MODEL].drop(columns=["model"]).assign(release_x_m=0.0)
        rev = str(p["git_revision"].iloc[0])[:10] if len(p) and "git_revision" in p else "?"
        p["source"] = f"moorsweep run paper_cfd24 (git {rev}; paper_cfd.csv)"
        parts.append(p)
    if Path(table).is_file():
        parts.append(pd.read_csv(table))
    if not parts:
        return pd.DataFrame(columns=list(COLUMNS))
    df = pd.concat(parts, ignore_index=True)
    return df[[c for c in COLUMNS if c in df.columns]]


def period_spread(df) -> tuple[float, list[dict]]:
    """The flow solver's own spread: for each case run again from a release 1 mm off, the
    relative difference of its Y period and r.m.s. amplitude; (the largest period spread, the
    pairs)."""
    base = df[(df["release_x_m"] == 0) & (df["status"] == "ok")]
    pairs = []
    for _, r in df[(df["release_x_m"] != 0) & (df["status"] == "ok")].iterrows():
        twin = base[(base["velocity_m_s"] == r["velocity_m_s"]) & (base["length_m"] == r["length_m"])
                    & (base["anchor_half_spacing_m"] == r["anchor_half_spacing_m"])]
        if len(twin):
            b = twin.iloc[0]
            pairs.append({"case": b["case"], "period_y_s": (b["period_y_s"], r["period_y_s"]),
                          "period_rel": abs(r["period_y_s"] / b["period_y_s"] - 1.0),
                          "amp_rel": abs(r["amp_y_rms_m"] / b["amp_y_rms_m"] - 1.0)})
    finite = [p["period_rel"] for p in pairs if math.isfinite(p["period_rel"])]
    return (max(finite) if finite else 0.0), pairs


def map_case(row, model: str = "wake2dof", overrides: dict | None = None):
    """The :class:`~moorsweep.app.config.Case` of one map row (the paper case with its v, L,
    anchors and release) for a fast ``model``."""
    from moorsweep.app.sweep import load_plan
    from moorsweep.examples import EXAMPLES_DIR

    a = float(row["anchor_half_spacing_m"])
    sets = {"current.velocity": float(row["velocity_m_s"]), "cable.length": float(row["length_m"]),
            "mooring.anchors": [[-a, -6.0], [a, -6.0]], "auv.release": [float(row.get("release_x_m", 0.0)), 0.0],
            "hydro.model": model, **(overrides or {})}
    return load_plan(EXAMPLES_DIR / "paper.yaml", sets).jobs[0].case


def fast_metrics(case) -> dict:
    """The summary metrics of one fast-model case run in this process (validate's own runner)."""
    from moorsweep.verification.validation import _case_metrics

    return _case_metrics(case)[0]


def judge(df, model: str = "wake2dof", overrides: dict | None = None) -> tuple[list[dict], dict]:
    """Each unperturbed map case's gate comparison for one fast model, and the gate's totals:
    the fractions within the amplitude and period tolerances (targets 80 % and 70 %), whether the
    means pass in all cases, the orbit class fraction (target 80 %), and the length of maximum
    amplitude at each velocity of the default anchors (fast against CFD)."""
    spread, _ = period_spread(df)
    cases = df[(df["release_x_m"] == 0) & (df["status"] == "ok")]
    per = []
    for _, r in cases.iterrows():
        fm = fast_metrics(map_case(r, model, overrides))
        c = gate.compare(fm, r.to_dict(), period_spread=spread)
        c.update(case=r["case"], velocity_m_s=r["velocity_m_s"], length_m=r["length_m"],
                 anchor_half_spacing_m=r["anchor_half_spacing_m"])
        per.append(c)
    n = max(len(per), 1)
    frac = lambda k: sum(c[k] for c in per) / n  # noqa: E731
    lmax = {}
    for v in sorted({c["velocity_m_s"] for c in per if c["anchor_half_spacing_m"] == 10.0}):
        grid = [c for c in per if c["velocity_m_s"] == v and c["anchor_half_spacing_m"] == 10.0]
        if len(grid) >= 2:
            lf = max(grid, key=lambda c: c["amp_y_rms_m_fast"])["length_m"]
            lc = max(grid, key=lambda c: c["amp_y_rms_m_cfd"])["length_m"]
            lmax[v] = (lf, lc, [c["length_m"] for c in grid])
    totals = {"model": model, "n": len(per), "period_spread": spread,
              "amp_frac": frac("amp_y_rms_m_ok"), "period_frac": frac("period_y_s_ok"),
              "means_all": all(c["x_mean_m_ok"] and c["y_mean_m_ok"] and c["fcable_y_mean_n_ok"] for c in per),
              "orbit_frac": frac("orbit_ok"), "lmax": lmax,
              "lmax_all": all(f == c for f, c, _ in lmax.values()) if lmax else False}
    totals["passed"] = (totals["amp_frac"] >= 0.8 and totals["period_frac"] >= 0.7 and totals["means_all"]
                        and totals["orbit_frac"] >= 0.8 and totals["lmax_all"])
    return per, totals


def _report(models) -> str:
    df = load_map()
    lines = [f"design map: {int(((df['release_x_m'] == 0) & (df['status'] == 'ok')).sum())} cases, "
             f"CFD period spread {period_spread(df)[0]:.3f}"]
    for model in models:
        name, _, cset = model.partition(":")  # MODEL or MODEL:SET (hydro.coefficients)
        per, t = judge(df, name, {"hydro.coefficients": cset} if cset else None)
        lines.append(f"\n{model}: amplitude within 25 % in {t['amp_frac']:.0%} (target 80 %), period within "
                     f"max(10 %, 2 x spread) in {t['period_frac']:.0%} (70 %), means all within 10 %: "
                     f"{t['means_all']}, orbit class {t['orbit_frac']:.0%} (80 %), L of max amplitude "
                     f"{'same' if t['lmax_all'] else 'differs'} -> gate {'met' if t['passed'] else 'missed'}")
        for v, (lf, lc, ls) in t["lmax"].items():
            lines.append(f"  v {v:g} m/s: L of max amplitude fast {lf:g} m, CFD {lc:g} m (over {ls})")
        for c in per:
            lines.append(f"  {c['case']:<18} A_rms {c['amp_y_rms_m_fast']:.3f}/{c['amp_y_rms_m_cfd']:.3f} m "
                         f"({c['amp_y_rms_m_err']:+.0%})  T_y {c['period_y_s_fast']:.1f}/{c['period_y_s_cfd']:.1f} s "
                         f"({c['period_y_s_err']:+.0%})  x {c['x_mean_m_fast']:.3f}/{c['x_mean_m_cfd']:.3f}  "
                         f"y {c['y_mean_m_fast']:.3f}/{c['y_mean_m_cfd']:.3f}  Fy {c['fcable_y_mean_n_fast']:.1f}/"
                         f"{c['fcable_y_mean_n_cfd']:.1f}  orbit {c['orbit_fast']}/{c['orbit_cfd']}")
    return "\n".join(lines)


def main(argv=None) -> None:  # pragma: no cover - a command
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, nargs="?", help="the results root (OUT) of the campaign, finished or not; "
                    "its cases are added to the table (a case already there is replaced)")
    ap.add_argument("--table", type=Path, default=TABLE)
    ap.add_argument("--gate", nargs="*", metavar="MODEL", help="judge these fast models against the map "
                    "(MODEL or MODEL:SET with SET a hydro.coefficients set, e.g. sync:cfd24; default: wake2dof sync "
                    "sync:cfd24)")
    args = ap.parse_args(argv)
    if args.results is not None:
        import pandas as pd

        df = tabulate(args.results)
        if args.table.is_file():  # the rows of earlier campaigns stay, a case run again is replaced
            old = pd.read_csv(args.table)
            df = pd.concat([old[~old["case"].isin(df["case"])], df], ignore_index=True).sort_values(
                ["release_x_m", "anchor_half_spacing_m", "velocity_m_s", "length_m"])
        args.table.parent.mkdir(parents=True, exist_ok=True)
        df.to_csv(args.table, index=False, float_format="%.5g")
        print(f"{args.table}: {len(df)} rows ({int((df['status'] == 'ok').sum())} ok)")
    if args.gate is not None:
        print(_report(args.gate or ["wake2dof", "sync", "sync:cfd24"]))


if __name__ == "__main__":  # pragma: no cover
    main()
