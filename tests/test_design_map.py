"""The CFD design map (issue 21 items 3, 4): its tables, the flow solver's own spread, the
tabulation of a campaign's finished jobs, and the gate rows of ``moorsweep validate``."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from moorsweep.app.cli import app
from moorsweep.verification import design_map as dm
from moorsweep.verification import gate
from moorsweep.verification.paper_cfd import TABLE as PAPER_CFD


def test_map_holds_every_stored_dx24_case():
    """The map is the D/dx-24 rows of paper_cfd.csv plus design_map_cfd.csv (when stored): each
    case once per release, with the campaign's metrics and where it came from."""
    df = dm.load_map()
    paper = pd.read_csv(PAPER_CFD)
    dx24 = set(paper.loc[paper["model"] == dm.MAP_MODEL, "case"])
    assert dx24 <= set(df["case"])  # the five grid points and the two 2:1 layouts of paper_cfd24
    assert not df.duplicated(["velocity_m_s", "length_m", "anchor_half_spacing_m", "release_x_m"]).any()
    ok = df[df["status"] == "ok"]
    assert (ok["amp_y_rms_m"] > 0).all() and ok["source"].str.startswith("moorsweep run").all()
    # the lines pull the buoyant body down: -Fcable_y balances the 49 N net buoyancy plus the
    # fluid's mean vertical force, which is not zero on an oscillating body (+1.0 N, 2 %, measured
    # at v 0.10 m/s, L 14 m); 10 %: the gate's tolerance of the mean cable force (gate.MEAN_TOL)
    assert np.allclose(ok["fcable_y_mean_n"], -49.0, rtol=gate.MEAN_TOL)


def test_period_spread_is_the_largest_change_from_a_perturbed_release():
    """The spread of the flow solver is measured on twins (the same case, released 1 mm off):
    |T_perturbed / T - 1|, the largest over the twins; a case without a twin adds nothing."""
    cols = dict(status="ok", anchor_half_spacing_m=10.0, length_m=14.0, amp_y_rms_m=0.2)
    df = pd.DataFrame([dict(case="a", velocity_m_s=0.06, release_x_m=0.0, period_y_s=40.0, **cols),
                       dict(case="a'", velocity_m_s=0.06, release_x_m=0.001, period_y_s=42.0, **cols),
                       dict(case="b", velocity_m_s=0.08, release_x_m=0.0, period_y_s=30.0, **cols),
                       dict(case="b'", velocity_m_s=0.08, release_x_m=0.001, period_y_s=29.7, **cols),
                       dict(case="c", velocity_m_s=0.10, release_x_m=0.0, period_y_s=20.0, **cols)])
    spread, pairs = dm.period_spread(df)
    assert spread == pytest.approx(0.05) and len(pairs) == 2
    assert dm.label(0.0648, 14.0, 10.0, 0.001) == "v0.0648 L14 a10 x0+1mm"


def test_tabulate_reads_the_finished_cfd_jobs_of_a_root(tmp_path):
    """A coarse CFD case (D/dx 6, 8 s, as tests/test_verify.py) run by `moorsweep run`, then
    tabulated from its job folder: the row carries the summary's numbers, and the range and the
    cable-force std are those of the time series over the window (recomputed here)."""
    f = tmp_path / "s.yaml"
    f.write_text("name: m\ncase: {solver: {duration: 8.0, output_dt: 0.1}, analysis: {window: [4.0, 8.0]}, "
                 "hydro: {model: cfd}, cfd: {cells_per_d: 6, length_d: 14, width_d: 8, body_x_d: 4, snapshot_dt: 2}}\n"
                 "sweep: {mode: zip, params: {auv.release: [[0.0, 0.0], [0.001, 0.0]]}}\n")
    r = CliRunner().invoke(app, ["run", str(f), "-o", str(tmp_path / "res"), "-j", "1"])
    assert r.exit_code == 0, r.output
    t = dm.tabulate(tmp_path / "res", window=(4.0, 8.0))
    summ = pd.read_parquet(tmp_path / "res" / "m" / "summary.parquet").set_index("case_id")
    ts = pd.read_parquet(tmp_path / "res" / "m" / "timeseries.parquet")
    assert len(t) == 2 and set(t["release_x_m"]) == {0.0, 0.001}
    for _, row in t.iterrows():
        assert row["amp_y_rms_m"] == pytest.approx(summ.loc[row["case_id"], "amp_y_rms_m"], rel=1e-12)
        c = ts[(ts["case_id"] == row["case_id"]) & ts["t_s"].between(4.0, 8.0)]
        assert row["range_y_m"] == pytest.approx(c["y_m"].max() - c["y_m"].min(), rel=1e-12)
        assert row["fcable_y_std_n"] == pytest.approx(c["fcable_y_n"].std(ddof=0), rel=1e-9)


def test_gate_rows_apply_the_gate_to_every_map_case():
    """The `fast vs CFD` rows of `moorsweep validate`: per map case and fast model, each quantity
    against the stored CFD value with the gate's tolerance (issue 21 item 4), the map's fractions,
    and none of them a known limitation (a miss fails the validation)."""
    from moorsweep.verification.validation import design_map_rows, mark_known

    rows = mark_known(design_map_rows())
    df = dm.load_map()
    n = int(((df["release_x_m"] == 0) & (df["status"] == "ok")).sum())
    assert not any(r.known for r in rows)
    amp = [r for r in rows if r.quantity.startswith("amp_y_rms") and "wake2dof" in r.case]
    assert len(amp) == n
    for r in amp:  # the reference is the stored CFD value of that case; the gate's 25 %
        case = r.case.split(" (")[0]
        assert r.reference == pytest.approx(float(df.set_index("case").loc[case, "amp_y_rms_m"]))
        assert r.passed == (abs(r.value / r.reference - 1) <= gate.AMP_TOL)
    frac = [r for r in rows if r.quantity.startswith("fraction of cases with amp_y_rms") and "wake2dof" in r.case]
    assert len(frac) == 1 and frac[0].value == pytest.approx(sum(r.passed for r in amp) / n)
    assert frac[0].passed == (frac[0].value >= 0.8)
    lmax = [r for r in rows if r.quantity.startswith("L of max")]
    assert lmax and all(math.isfinite(r.value) and math.isfinite(r.reference) for r in lmax)


def test_a_new_campaign_adds_its_cases_and_replaces_only_those_it_ran_again(tmp_path, monkeypatch):
    """``python -m moorsweep.verification.design_map RESULTS``: the cases of RESULTS join the stored
    table; a case already there is replaced by its new run, the others stay as they were."""
    cols = {c: np.nan for c in dm.COLUMNS}
    row = lambda case, v, amp: {**cols, "case": case, "velocity_m_s": v, "length_m": 14.0,  # noqa: E731
                                "anchor_half_spacing_m": 10.0, "release_x_m": 0.0, "status": "ok", "amp_y_rms_m": amp}
    table = tmp_path / "map.csv"
    pd.DataFrame([row("a", 0.05, 0.1), row("b", 0.06, 0.2)], columns=list(dm.COLUMNS)).to_csv(table, index=False)
    monkeypatch.setattr(dm, "tabulate", lambda root: pd.DataFrame([row("b", 0.06, 0.25), row("c", 0.07, 0.3)],
                                                                    columns=list(dm.COLUMNS)))
    dm.main([str(tmp_path), "--table", str(table)])
    out = pd.read_csv(table).set_index("case")["amp_y_rms_m"].to_dict()
    assert out == {"a": 0.1, "b": 0.25, "c": 0.3}
