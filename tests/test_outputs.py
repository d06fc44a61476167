"""Outputs named once (issue 23 item 4): the core's list of recorded quantities is what the
compiled recorder fills, what the parquet tables are named and what their field metadata
says the units are."""

from __future__ import annotations

import pyarrow.parquet as pq
from typer.testing import CliRunner

from moorsweep.app.cli import app
from moorsweep.core import outputs
from moorsweep.core.simulate import simulate
from moorsweep.app.config import default_params
from moorsweep.core.model import SolverSettings


def test_series_are_the_listed_quantities():
    r = simulate(default_params(hydro_model="morison"), SolverSettings(duration=2.0, output_dt=0.5))
    assert tuple(r.series) == outputs.OUT_COLUMNS
    assert r.series["t"][-1] == 2.0  # the time column is column COL_T
    assert abs(r.series["fcable_y"][-1]) > 1.0  # a force column holds a force [N], not a flag


def test_parquet_fields_carry_their_units(tmp_path):
    out = tmp_path / "res"
    res = CliRunner().invoke(app, ["run", "smoke", "-o", str(out), "--set", "solver.duration=20",
                                   "--set", "analysis.window=null", "-j", "1"])
    assert res.exit_code == 0, res.output
    ts = next(out.glob("*/timeseries.parquet"))
    schema = pq.read_schema(ts)
    units = {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in schema}
    assert units["x_m"] == "m" and units["fcable_y_n"] == "N" and units["t_s"] == "s" and units["q"] == "-"
    assert units["tension_fairlead_1_n"] == "N"
    listed = {q.column for q in outputs.SERIES}
    assert listed <= set(units), listed - set(units)
    cab = pq.read_schema(next(out.glob("*/cables.parquet")))
    assert {f.name for f in cab} == {"case_id"} | {q.column for q in outputs.CABLES}


def test_job_tables_without_pandas_are_the_dataframe_tables(tmp_path):
    """A job's products are written from column mappings (no pandas in the worker, issue 20
    item 5): the table read back equals the one pandas' DataFrame path writes, field types, units
    and values, and parquet's dictionary encoding is kept for every column but the floats."""
    import numpy as np
    import pandas as pd

    from moorsweep.app.workspace import write_parquet

    rng = np.random.default_rng(1)
    cols = {"t_s": np.arange(50) * 0.1, "x_m": rng.standard_normal(50), "fairlead_slack": rng.random(50) > 0.5,
            "line": np.repeat([1, 2], 25)}
    write_parquet(tmp_path / "map.parquet", {"case_id": "abc", **cols}, {"case_id": "abc"})
    df = pd.DataFrame(cols)
    df.insert(0, "case_id", "abc")
    write_parquet(tmp_path / "df.parquet", df, {"case_id": "abc"})
    a, b = pq.read_table(tmp_path / "map.parquet"), pq.read_table(tmp_path / "df.parquet")
    assert [(f.name, f.type, f.metadata) for f in a.schema] == [(f.name, f.type, f.metadata) for f in b.schema]
    assert a.equals(b)
    assert a.schema.metadata[b"moorsweep"] == b.schema.metadata[b"moorsweep"]
    encodings = {c.path_in_schema: c.encodings for c in (pq.ParquetFile(tmp_path / "map.parquet").metadata.row_group(0).column(i)
                                                          for i in range(5))}
    assert "RLE_DICTIONARY" in encodings["case_id"] and "RLE_DICTIONARY" in encodings["line"]
    assert "RLE_DICTIONARY" not in encodings["x_m"] and "RLE_DICTIONARY" not in encodings["t_s"]
