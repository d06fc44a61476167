"""The sync model's fit to the flow solver's forced-motion data (moorsweep.studies.fit_sync): the
model driven along a prescribed path, against the analytic locked state and against itself (the
linear decomposition the fit relies on); the stored set against its data."""

import math

import numpy as np
import pytest

from moorsweep.studies import fit_sync as fs

POINTS = [{"f_D_over_U": 0.18, "A_over_D": 0.5}, {"f_D_over_U": 0.08, "A_over_D": 1.1},
          {"f_D_over_U": 0.20, "A_over_D": 0.5, "X_over_D": 0.25, "theta_deg": 90.0},
          {"f_D_over_U": 0.30, "A_over_D": 0.1}]


@pytest.fixture(scope="module")
def params():
    return {d: fs.base_params(1.1, 0.2, d) for d in fs.DAF_OPTIONS}


def test_the_decomposition_adds_up_to_the_full_model(params):
    # the fit's premise: with the phase independent of every coefficient, C_L,v, C_D,v and the mean
    # C_D are linear in (C_v, C_v,x cos theta_x, C_v,x sin theta_x) for each drag option.  Tolerance
    # 1e-12: the two sides differ only by floating-point rounding (measured 9e-16)
    B = fs.basis(params, 0.18, 0.08, POINTS)
    cv, a, b = 0.7, 0.2, -0.1
    for d in fs.DAF_OPTIONS:
        sp = fs.with_sync(params[d], 0.18, 0.08, [(0.0, cv)], math.hypot(a, b), math.atan2(b, a))
        for i, p in enumerate(POINTS):
            full = fs.respond(sp, p)
            for k in ("C_Lv", "C_Dv", "C_D_mean"):
                lin = B["G"][k][i] @ np.array([cv, a, b]) + B["H"][d][k][i]
                assert abs(full[k] - lin) < 1e-12, (d, p, k)


@pytest.mark.parametrize("fstar", [0.14, 0.18, 0.23])
def test_small_motion_in_the_band_gives_the_locked_lift(params, fstar):
    # Adler's locked state (docs/sync_model.md §2): inside the band the vortex force lags the body's
    # velocity by Delta, sin Delta = (f - f0)/df, so its part in phase with y' is C_L,v = C_v cos Delta.
    # At A/D 0.02 the relative velocity is U within 0.03 % (y'/U = 2 pi f A/D), so the lift's y
    # component is C_v cos(phi) U^2; after 20 discarded cycles (the running r.m.s. window, 2 Strouhal
    # periods, has converged to 1e-4) the measured value is within 1 % of cos Delta
    sp = fs.with_sync(params["none"], 0.18, 0.08, [(0.0, 1.0)])
    nodrag = __import__("dataclasses").replace(sp, cd=0.0)
    r = fs.respond(nodrag, {"f_D_over_U": fstar, "A_over_D": 0.02}, n_phases=1, skip=20.0, cycles=4)
    expect = math.sqrt(1.0 - ((fstar - 0.18) / 0.08) ** 2)
    assert r["C_Lv"] == pytest.approx(expect, rel=0.01)


def test_outside_the_band_the_lift_does_no_net_work(params):
    # outside the band the phase slips through every value against the body's (Adler); over whole
    # slip cycles the lift in phase with y' averages out.  Averaged over 8 start phases and 40
    # cycles the residue is below 0.02 (against C_v = 1 inside the band)
    sp = fs.with_sync(params["none"], 0.18, 0.08, [(0.0, 1.0)])
    nodrag = __import__("dataclasses").replace(sp, cd=0.0)
    r = fs.respond(nodrag, {"f_D_over_U": 0.30, "A_over_D": 0.02}, n_phases=8, skip=4.0, cycles=40)
    assert abs(r["C_Lv"]) < 0.02


def test_stored_set_reproduces_its_residuals_and_beats_the_published_set():
    """The package data set (moorsweep/app/data/sync_cfd24.json) is what `hydro.coefficients: cfd24`
    loads, and run again on the stored forced-motion data it gives the stored residuals
    (docs/sync_cfd24.csv; 1e-6: the CSV keeps 6 significant digits).  Trained on those data, it must
    fit them better than MoorDyn's published set in C_L,v and C_D,v (r.m.s. over every point);
    how it does on the free cases it was not fitted to is the design map's gate (docs/design_map.md)."""
    import csv
    import json
    from pathlib import Path

    from moorsweep.app.config import COEFFICIENT_SETS, SYNC_CFD24_PATH

    root = Path(__file__).resolve().parents[1]
    cset = {k: v for k, v in json.loads(SYNC_CFD24_PATH.read_text()).items() if not k.startswith("_")}
    assert all(COEFFICIENT_SETS["cfd24"][k] == v for k, v in cset.items())
    data = fs.load(root / "docs")
    fitted = fs.evaluate(cset, data["points"])
    pub = fs.evaluate(fs.published_set(), data["points"])
    stored = list(csv.DictReader(open(root / "docs" / "sync_cfd24.csv")))
    res = {"C_Lv": ([], []), "C_Dv": ([], [])}
    i = 0
    for p, mf, mp in zip(data["points"], fitted, pub):
        for key in ("C_Lv", "C_Dv", "C_D_mean"):
            cfd = p["C_D_mean_forced"] if key == "C_D_mean" else p[key]
            if not math.isfinite(cfd):
                continue
            row = stored[i]
            i += 1
            assert row["quantity"] == key and float(row["cfd24_set"]) == pytest.approx(mf[key], rel=1e-5, abs=1e-6)
            if key in res:
                res[key][0].append(mf[key] - cfd)
                res[key][1].append(mp[key] - cfd)
    assert i == len(stored)
    for key, (a, b) in res.items():
        assert np.sqrt(np.mean(np.square(a))) < np.sqrt(np.mean(np.square(b))), key
