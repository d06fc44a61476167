"""Run planned jobs (in parallel with joblib), cache them by content, assemble tidy tables.

Layout under the output root ``DIR`` (default ``results/``)::

    DIR/.jobs/<case_id>/        one directory per unique job, shared by every sweep
        case.json               the fully resolved case (its sha256 is the id)
        row.json                the job's summary row
        timeseries.parquet      one row per output time
        cables.parquet          decimated cable node snapshots
        log.txt                 traceback of a failed job
        status.json             written last: {"status": "ok" | "failed", ...}
    DIR/<sweep name>/
        summary.parquet, timeseries.parquet, cables.parquet, sweep.yaml, metadata.json

A job is complete when its status says ``ok`` and its products exist; reruns skip complete jobs
and rerun failed or missing ones (``force`` reruns all).  Every file is written to a temporary
name and renamed into place, so an interrupted run leaves no half-written file.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import tempfile
import time
import traceback
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import yaml

from moorsweep import __version__
from moorsweep.config import Case
from moorsweep.metrics import METRIC_KEYS, response_metrics
from moorsweep.sweep import Job, Plan

JOBS_DIR = ".jobs"
# parameter columns every summary row carries (the public key paths), besides the swept ones
PARAM_COLUMNS = ("current.velocity", "cable.length", "cable.segments", "cable.axial_stiffness",
                 "hydro.model", "solver.duration")
TIMESERIES_COLUMNS = {
    "t": "t_s", "x": "x_m", "y": "y_m", "vx": "vx_m_s", "vy": "vy_m_s",
    "fcable_x": "fcable_x_n", "fcable_y": "fcable_y_n", "fhyd_x": "fhyd_x_n", "fhyd_y": "fhyd_y_n",
    "q": "q", "p": "p", "tension_max": "tension_max_n", "fairlead_slack": "fairlead_slack",
}


# ---- provenance and atomic files -----------------------------------------------------------


def git_revision() -> str | None:
    """The git revision of the moorsweep source tree, if it is a checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent, capture_output=True,
                             text=True, timeout=5)
        return out.stdout.strip() or None if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None


def provenance() -> dict:
    """moorsweep version, git revision and the versions of the numerical packages."""
    import numba
    import scipy

    return {"moorsweep_version": __version__, "git_revision": git_revision(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "numba": numba.__version__,
            "pandas": pd.__version__, "pyarrow": pa.__version__}


def _atomic(path: Path, write: Callable[[Path], None]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path: Path, text: str) -> None:
    """Write a text file atomically."""
    _atomic(path, lambda p: p.write_text(text))


def write_json(path: Path, obj) -> None:
    """Write JSON atomically (NaN as null), keys in insertion order."""
    write_text(path, json.dumps(_jsonable(obj), indent=1))


def write_parquet(path: Path, df: pd.DataFrame, meta: dict) -> None:
    """Write a parquet table atomically with ``meta`` in the schema metadata (key 'moorsweep')."""
    table = pa.Table.from_pandas(df, preserve_index=False)
    md = dict(table.schema.metadata or {})
    md[b"moorsweep"] = json.dumps(_jsonable(meta)).encode()
    table = table.replace_schema_metadata(md)
    _atomic(path, lambda p: pq.write_table(table, p))


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return None if not np.isfinite(obj) else float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    return obj


# ---- one job --------------------------------------------------------------------------------


def case_value(case_dump: dict, key: str):
    """Value of a dotted key path in a dumped case (None when absent)."""
    node = case_dump
    for part in key.split("."):
        if isinstance(node, list):
            node = node[int(part)]
        elif isinstance(node, dict) and part in node:
            node = node[part]
        else:
            return None
    return node


def run_job(case_data: dict, case_id: str, job_dir: str, meta: dict) -> dict:
    """Simulate one case and write its products; returns its summary row. Never raises."""
    from moorsweep.simulate import simulate

    t0 = time.perf_counter()
    job_dir = Path(job_dir)
    job_dir.mkdir(parents=True, exist_ok=True)
    row: dict = {"case_id": case_id, "status": "failed", "error": ""}
    try:
        case = Case.model_validate(case_data)
        p, s = case.to_params(), case.to_settings()
        res = simulate(p, s)
        ser = res.series
        st = res.statics
        m = response_metrics(ser["t"], ser["x"], ser["y"], ser["fcable_x"], ser["fcable_y"],
                             ser["tension_max"], ser["fairlead_slack"], window=case.analysis.window,
                             y_release=p.release[1])
        fny = 1.0 / st.period_ny if np.isfinite(st.period_ny) else np.nan
        row.update(m)
        row.update({
            "x_eq_m": st.x_eq, "y_eq_m": st.y_eq,
            "period_nx_s": st.period_nx, "period_ny_s": st.period_ny,
            "stiffness_xx_n_m": st.stiffness[0, 0], "stiffness_yy_n_m": st.stiffness[1, 1],
            "fairlead_tension_eq_n": float(np.max(st.fairlead_tension_eq)),
            "mass_ratio": p.mass_ratio,
            "reduced_velocity": p.current / (fny * p.body_diameter) if fny > 0 else np.nan,
            "strouhal_period_s": 2 * np.pi / p.shedding_omega() if p.shedding_omega() > 0 else np.nan,
            "dt_s": res.dt, "n_substeps": res.n_substeps,
        })
        ts = pd.DataFrame({TIMESERIES_COLUMNS[k]: v for k, v in ser.items()})
        for li in range(p.n_lines):
            ts[f"tension_fairlead_{li + 1}_n"] = res.fairlead_tension[:, li]
        ts.insert(0, "case_id", case_id)
        nsn, nl, nn = res.snapshot_tension.shape
        cab = pd.DataFrame({
            "case_id": case_id,
            "t_s": np.repeat(res.snapshot_t, nl * nn),
            "line": np.tile(np.repeat(np.arange(1, nl + 1), nn), nsn),
            "node": np.tile(np.arange(nn), nsn * nl),
            "x_m": res.snapshot_r[..., 0].ravel(),
            "y_m": res.snapshot_r[..., 1].ravel(),
            "tension_n": res.snapshot_tension.ravel(),
        })
        jm = dict(meta, case_id=case_id)
        write_parquet(job_dir / "timeseries.parquet", ts, jm)
        write_parquet(job_dir / "cables.parquet", cab, jm)
        row["status"] = "ok"
    except Exception as exc:  # a failed case is a recorded failure, not a crash
        row["error"] = f"{type(exc).__name__}: {exc}"
        write_text(job_dir / "log.txt", traceback.format_exc())
    row["wall_s"] = time.perf_counter() - t0
    write_json(job_dir / "row.json", row)
    write_json(job_dir / "status.json", {"status": row["status"], "error": row["error"], "wall_s": row["wall_s"],
                                         "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S"), **meta})
    return row


def job_complete(job_dir: Path) -> bool:
    """True when the job finished ``ok`` and all its products exist."""
    try:
        status = json.loads((job_dir / "status.json").read_text())
    except (OSError, ValueError):
        return False
    return status.get("status") == "ok" and all(
        (job_dir / f).is_file() for f in ("row.json", "timeseries.parquet", "cables.parquet"))


# ---- a plan -----------------------------------------------------------------------------------


def run_plan(plan: Plan, out_root: Path, n_jobs: int = -1, force: bool = False,
             on_result: Callable[[Job, dict], None] | None = None, backend: str = "loky",
             scheduler: str | None = None) -> pd.DataFrame:
    """Run every job not yet complete, then write the sweep's tables; returns the summary."""
    from joblib import Parallel, delayed, parallel_config

    out_root = Path(out_root)
    meta = provenance()
    todo = [j for j in plan.jobs if force or not job_complete(out_root / JOBS_DIR / j.case_id)]
    seen: set[str] = set()
    unique = [j for j in todo if not (j.case_id in seen or seen.add(j.case_id))]
    by_id = {j.case_id: j for j in plan.jobs}
    try:
        if unique:
            tasks = (delayed(run_job)(j.case.model_dump(mode="json"), j.case_id,
                                      str(out_root / JOBS_DIR / j.case_id), meta) for j in unique)
            n = 1 if len(unique) == 1 else n_jobs
            with parallel_config(backend=backend, inner_max_num_threads=1):
                for row in Parallel(n_jobs=n, return_as="generator_unordered")(tasks):
                    if on_result is not None:
                        on_result(by_id[row["case_id"]], row)
    finally:
        summary = assemble(plan, out_root, meta)
    return summary


def _read_row(job_dir: Path, case_id: str) -> dict:
    try:
        return json.loads((job_dir / "row.json").read_text())
    except (OSError, ValueError):
        return {"case_id": case_id, "status": "missing", "error": "not run (interrupted?)"}


def assemble(plan: Plan, out_root: Path, meta: dict | None = None) -> pd.DataFrame:
    """Write DIR/<name>/{summary,timeseries,cables}.parquet, sweep.yaml, metadata.json."""
    meta = provenance() if meta is None else meta
    sweep_dir = Path(out_root) / plan.name
    rows, ts, cab = [], [], []
    for j in plan.jobs:
        jd = Path(out_root) / JOBS_DIR / j.case_id
        row = _read_row(jd, j.case_id)
        dump = j.case.model_dump(mode="json")
        params = {k: case_value(dump, k) for k in list(plan.swept) + [c for c in PARAM_COLUMNS if c not in plan.swept]}
        rows.append({"case_id": j.case_id, **params, "status": row.get("status"), "error": row.get("error", ""),
                     "wall_s": row.get("wall_s", np.nan),
                     **{k: v for k, v in row.items() if k not in ("case_id", "status", "error", "wall_s")}})
        if row.get("status") == "ok":
            for name, acc in (("timeseries.parquet", ts), ("cables.parquet", cab)):
                f = jd / name
                if f.is_file():
                    acc.append(pq.read_table(f).to_pandas())
    summary = pd.DataFrame(rows)
    for k in METRIC_KEYS:
        if k not in summary:
            summary[k] = np.nan
    smeta = dict(meta, name=plan.name, swept=plan.swept)
    write_parquet(sweep_dir / "summary.parquet", summary, smeta)
    if ts:
        write_parquet(sweep_dir / "timeseries.parquet", pd.concat(ts, ignore_index=True), smeta)
    if cab:
        write_parquet(sweep_dir / "cables.parquet", pd.concat(cab, ignore_index=True), smeta)
    write_text(sweep_dir / "sweep.yaml", yaml.safe_dump(_jsonable(plan.resolved), sort_keys=False))
    window = plan.jobs[0].case.analysis.window if plan.jobs else None
    write_json(sweep_dir / "metadata.json", {**smeta, "source": plan.source, "n_cases": len(plan.jobs),
                                              "analysis_window": list(window) if window else None})
    return summary


def iter_failures(summary: pd.DataFrame) -> Iterable[tuple[str, list[str]]]:
    """Failed cases grouped by error message: (message, [case ids])."""
    failed = summary[summary["status"] != "ok"]
    for msg, grp in failed.groupby("error", sort=True):
        yield str(msg), list(grp["case_id"])
