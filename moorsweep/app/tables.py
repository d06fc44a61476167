"""Assemble a sweep's tidy tables (summary, time series, cable snapshots) from its jobs' products."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import yaml

from moorsweep.app.sweep import Plan
from moorsweep.app.workspace import (
    COMPLETE, JOBS_DIR, STALE, _atomic, _digest, _jsonable, _read_row, _remove_stale_tmp, dictionary_columns, provenance,
    sweep_fingerprint, write_json, job_lock, job_state, write_parquet, write_text,
)
from moorsweep.core.metrics import METRIC_KEYS, RESONANCE_KEYS, internal_resonance

# parameter columns every summary row carries (the public key paths), besides the swept ones
PARAM_COLUMNS = ("current.velocity", "cable.length", "cable.segments", "cable.axial_stiffness",
                 "hydro.model", "solver.duration")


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


def assemble(plan: Plan, out_root: Path, meta: dict | None = None) -> pd.DataFrame:
    """Write DIR/<name>/{summary,timeseries,cables}.parquet, sweep.yaml, metadata.json.

    The per-job tables are streamed into the sweep's tables (one job in memory at a time), so a
    sweep of 10^4 cases does not need its whole time series in memory.
    """
    meta = provenance() if meta is None else meta
    sweep_dir = Path(out_root) / plan.name
    sweep_dir.mkdir(parents=True, exist_ok=True)
    _remove_stale_tmp(sweep_dir)
    # before reading the jobs: a job finished meanwhile makes the fingerprint stale, never the tables
    fingerprint = sweep_fingerprint(out_root, plan.resolved, [j.case_id for j in plan.jobs])
    rows, ts, cab = [], [], []
    for j in plan.jobs:
        jd = Path(out_root) / JOBS_DIR / j.case_id
        row = _read_row(jd, j.case_id)
        if row.get("status") != "ok" and jd.is_dir() and not jd.is_symlink():
            with job_lock(jd):  # another run may be computing it again (--force): wait, then read (issue 22 item 15)
                row = _read_row(jd, j.case_id)
        if row.get("status") == "ok" and not _products_readable(jd):  # issue 22 item 10: never read unchecked files
            row = {"case_id": j.case_id, "status": "missing",
                   "error": "products corrupt or unreadable (not rerun: interrupted?): rerun to compute it again"}
        if not all(k in row for k in RESONANCE_KEYS):  # a row of older code, a worker that died, missing
            row = {**row, **internal_resonance(row.get("period_nx_s"), row.get("period_ny_s"))}
        dump = j.case.model_dump(mode="json")
        params = {k: case_value(dump, k) for k in list(plan.swept) + [c for c in PARAM_COLUMNS if c not in plan.swept]}
        rows.append({"case_id": j.case_id, **params, "status": row.get("status"), "error": row.get("error", ""),
                     "wall_s": row.get("wall_s", np.nan),
                     **{k: v for k, v in row.items() if k not in ("case_id", "status", "error", "wall_s")}})
        if row.get("status") == "ok":
            for name, acc in (("timeseries.parquet", ts), ("cables.parquet", cab)):
                f = jd / name
                if f.is_file():
                    acc.append(f)
    summary = pd.DataFrame(rows)
    for k in METRIC_KEYS:
        if k not in summary:
            summary[k] = np.nan
    # JSON has no NaN: undefined metrics come back as None; numeric columns stay float
    text = {"case_id", "status", "error", "trajectory", "hydro.model"}
    for col in summary.columns:
        if col not in text and summary[col].dtype == object:
            conv = pd.to_numeric(summary[col], errors="coerce")
            if conv.notna().sum() == summary[col].notna().sum():
                summary[col] = conv.astype(float)
    from moorsweep.app.verify import merge_verified

    summary = merge_verified(summary, sweep_dir)  # a `moorsweep verify` of this sweep keeps its columns
    smeta = dict(meta, name=plan.name, swept=plan.swept,
                 mode=(plan.resolved.get("sweep") or {}).get("mode") if plan.swept else None)
    from moorsweep.app.units import units_of

    # each table's schema metadata also names its columns' units (issue 20: swept columns had none)
    write_parquet(sweep_dir / "summary.parquet", summary, dict(smeta, units=units_of(summary.columns)))
    for name, files in (("timeseries.parquet", ts), ("cables.parquet", cab)):
        if files:
            concat_parquet(files, sweep_dir / name, smeta)
        else:
            (sweep_dir / name).unlink(missing_ok=True)  # no stale table of an earlier run
    write_text(sweep_dir / "sweep.yaml", yaml.safe_dump(_jsonable(plan.resolved), sort_keys=False))
    window = plan.jobs[0].case.analysis.window if plan.jobs else None
    tables = {n: _digest(sweep_dir / n) for n in ("summary.parquet", "timeseries.parquet", "cables.parquet")
              if (sweep_dir / n).is_file()}
    write_json(sweep_dir / "metadata.json", {**smeta, "source": plan.source, "n_cases": len(plan.jobs),
                                              "analysis_window": list(window) if window else None,
                                              "inputs_fingerprint": fingerprint, "tables": tables})
    return summary


def _products_readable(job_dir: Path) -> bool:
    """Whether an ok job's products can go into the sweep's tables: they match the status's
    manifest (:func:`~moorsweep.app.workspace.job_state` complete or stale), and its parquet files
    have a readable footer (a job of the format before manifests has no checksums)."""
    if job_state(job_dir) not in (COMPLETE, STALE):
        return False
    for name in ("timeseries.parquet", "cables.parquet"):
        f = Path(job_dir) / name
        try:
            if f.is_file():
                pq.read_schema(f)
        except (OSError, pa.ArrowException):
            return False
    return True


def concat_parquet(files: list[Path], path: Path, meta: dict, batch_rows: int = 1_000_000) -> None:
    """Concatenate parquet tables into ``path`` atomically, streaming, on the union of their
    columns (in order of first appearance; a column a table lacks is null there)."""
    schemas = [pq.read_schema(f) for f in files]
    fields: dict[str, pa.Field] = {}
    for s in schemas:
        for fld in s:
            fields.setdefault(fld.name, fld)
    from moorsweep.app.units import units_of

    md = {b"moorsweep": json.dumps(_jsonable(dict(meta, units=units_of(fields)))).encode()}
    schema = pa.schema(list(fields.values()), metadata=md)

    def write(tmp: Path) -> None:
        with pq.ParquetWriter(tmp, schema, use_dictionary=dictionary_columns(schema)) as w:
            batch, n = [], 0
            for f in files:
                with pq.ParquetFile(f) as pf:  # the file itself: read_table builds a dataset per file (2x slower)
                    t = pf.read()
                cols = [t.column(name).cast(fld.type) if name in t.column_names else pa.nulls(len(t), fld.type)
                        for name, fld in fields.items()]
                batch.append(pa.Table.from_arrays(cols, schema=schema))
                n += len(t)
                if n >= batch_rows:
                    w.write_table(pa.concat_tables(batch))
                    batch, n = [], 0
            if batch:
                w.write_table(pa.concat_tables(batch))

    _atomic(path, write)


def iter_failures(summary: pd.DataFrame) -> Iterable[tuple[str, list[str]]]:
    """Failed cases grouped by error message: (message, [case ids])."""
    failed = summary[summary["status"] != "ok"]
    for msg, grp in failed.groupby("error", sort=True):
        yield str(msg), list(grp["case_id"])
