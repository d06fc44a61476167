"""Post-processing of the forced-motion CFD study (moorsweep.studies.forced_cfd), on analytic
force signals: no flow solve (< 1 s)."""

import math

import numpy as np
import pytest

from moorsweep.studies import forced_cfd as fc


def _motion(amp, omega, cycles, n_per=4000, phase=-0.5 * math.pi):
    t = np.linspace(0.0, cycles * 2.0 * math.pi / omega, cycles * n_per + 1)
    x = amp * np.sin(omega * t + phase)
    v = amp * omega * np.cos(omega * t + phase)
    a = -amp * omega * omega * np.sin(omega * t + phase)
    return t, x, v, a


@pytest.mark.parametrize("phase", [0.0, -0.5 * math.pi, 1.0])
def test_damping_and_added_mass_from_analytic_force(phase):
    amp, omega, c, ma = 0.33, 2.0 * math.pi / 36.3, 53.1, 229.6
    t, x, v, a = _motion(amp, omega, 3, phase=phase)
    # mean drag and a component at an unrelated (commensurate) frequency must not leak in
    f = 7.0 - c * v - ma * a + 0.5 * np.sin(3.0 * omega * t)
    c_eq, m_eq = fc.damping_and_added_mass(t, f, v, a, omega, amp)
    assert c_eq == pytest.approx(c, rel=1e-6)
    assert m_eq == pytest.approx(ma, rel=1e-6)
    e = fc.energy_per_cycle(t, f, v, 2.0 * math.pi / omega)
    assert e == pytest.approx(math.pi * omega * amp * amp * c, rel=1e-6)
    pc = fc.per_cycle_damping(t, f, v, omega, amp, 0.0, 3)
    np.testing.assert_allclose(pc, c, rtol=1e-6)


def test_lift_in_phase_with_velocity_and_acceleration():
    amp, fstar = 0.5 * fc.D, 0.2
    omega = 2.0 * math.pi * fstar * fc.U / fc.D
    t, y, v, a = _motion(amp, omega, 4)
    q = 0.5 * fc.RHO * fc.U ** 2 * fc.D * fc.SPAN
    clv, cla = 0.31, -1.7
    # C_y(t) = C_Lv cos(wt + phase) + C_La (-sin(...)) with y' = wA cos(...), -y'' = w^2 A sin(...)
    fy = q * (clv * v / (omega * amp) - cla * a / (omega * omega * amp)) + q * 0.8 * np.sin(5 * omega * t)
    assert fc.lift_in_phase_with_velocity(t, fy, v, omega, amp) == pytest.approx(clv, rel=1e-6)
    assert fc.lift_in_phase_with_acceleration(t, fy, a, omega, amp) == pytest.approx(cla, rel=1e-6)


def test_quasi_steady_integral_against_linearisation():
    omega = 2.0 * math.pi / 36.3
    c_lin = fc.linear_damping(1.2)
    assert c_lin == pytest.approx(fc.RHO * fc.D * 1.2 * fc.U)
    # without flow reversal (omega A < U) the x'^3 term averages out over a cycle: the exact
    # integral equals the linearisation (error far below the O((omega A / U)^2) bound)
    for amp in (0.01, 0.1, 0.33):
        r = omega * amp / fc.U
        assert r < 1.0
        assert fc.quasi_steady_damping(1.2, amp, omega) == pytest.approx(c_lin, rel=max(1e-9, 0.1 * r * r))
        assert fc.quasi_steady_damping(1.2, amp, omega) == pytest.approx(c_lin, rel=1e-9)
    # with reversal (omega A > U) the exact integral exceeds it; for omega A >> U it tends to
    # the pure-oscillation value (8 / (3 pi)) (1/2) rho D C_D omega A (no current)
    amp = 0.6
    r = omega * amp / fc.U
    assert r > 1.0
    assert fc.quasi_steady_damping(1.2, amp, omega) > c_lin
    big = 50.0 * fc.U / omega
    c_big = fc.quasi_steady_damping(1.2, big, omega)
    assert c_big == pytest.approx(8.0 / (3.0 * math.pi) * 0.5 * fc.RHO * fc.D * 1.2 * omega * big, rel=2e-3)


def test_zero_crossings_and_windows():
    assert fc.zero_crossings([0.25, 0.5, 0.75, 1.0], [0.4, 0.2, -0.2, -0.5]) == pytest.approx([0.625])
    assert fc.zero_crossings([1.0, 0.25, 0.5], [-0.1, 0.3, 0.1]) == pytest.approx([0.75])
    assert fc.zero_crossings([0.25, 0.5], [0.1, 0.2]) == []
    m = fc.whole_cycles(np.arange(0.0, 10.01, 0.25), 2.0, 1.0, 3)
    t = np.arange(0.0, 10.01, 0.25)[m]
    assert t[0] == 2.0 and t[-1] == 8.0


def test_tables_append_and_resume(tmp_path):
    p = tmp_path / "t.csv"
    fc.append_row(p, ["a", "b"], {"a": 1.0, "b": "x"})
    fc.append_row(p, ["a", "b"], {"a": 2.5, "b": "y"})
    rows = fc.read_rows(p)
    assert [r["b"] for r in rows] == ["x", "y"]
    assert fc._has(rows, a=2.5) and not fc._has(rows, a=3.0)


def test_combined_motion_is_the_2_to_1_orbit_of_its_convention():
    """Part map24's combined motion: y = A sin(w t'), x = X sin(2 w t' + theta), t' = t - T/4, as a
    'sum' motion whose position and velocity are those of its parts (exact: the closed forms)."""
    from moorsweep.cfd.forced import motion_state

    f, ad, xd, th = 0.2, 0.5, 0.25, 60.0
    m = fc.combined_motion(f, ad, xd, th)
    w = 2 * math.pi * f * fc.U / fc.D
    T = 2 * math.pi / w
    for tt in np.linspace(0.0, 2 * T, 17):
        tp = tt - T / 4
        p, v = motion_state(m, tt)
        assert p[1] == pytest.approx(ad * fc.D * math.sin(w * tp), abs=1e-12)
        assert p[0] == pytest.approx(xd * fc.D * math.sin(2 * w * tp + math.radians(th)), abs=1e-12)
        assert v[1] == pytest.approx(ad * fc.D * w * math.cos(w * tp), abs=1e-12)
        assert v[0] == pytest.approx(2 * w * xd * fc.D * math.cos(2 * w * tp + math.radians(th)), abs=1e-12)
    # the body starts at rest across the flow (y = -A, y' = 0), like the pure cross-flow runs
    p0, v0 = motion_state(fc.combined_motion(f, ad, 0.0, 0.0), 0.0)
    assert p0[1] == pytest.approx(-ad * fc.D) and v0[1] == pytest.approx(0.0, abs=1e-15) and p0[0] == 0.0


def test_shards_cover_every_map24_job_once():
    jobs = fc.map24_jobs()
    parts = [fc.shard(jobs, f"{k}/3") for k in (1, 2, 3)]
    assert sorted(map(str, sum(parts, []))) == sorted(map(str, jobs)) and len(jobs) == 25 + 1 + 16
