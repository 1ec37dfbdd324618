"""Acceptance: the thesis's robustness figures are reproduced within 1 dB by the reduced
controllers (continuous and discretised at 50 Hz); every sampled loop is stable."""

import numpy as np
import pytest

from tools.synth.pipeline import THESIS_PEAKS_DB

# Table 7.1 (exact values)
ATTITUDE = {"roll": (0.97, 0.31), "pitch": (0.76, 0.06), "yaw": (2.63, 0.09)}


@pytest.mark.parametrize("name", list(ATTITUDE))
def test_attitude_table_7_1_within_1_db(by_name, name):
    r = by_name[name]
    su, tu = ATTITUDE[name]
    for s, t in (r.peaks_full, r.peaks_reduced, r.discrete[50.0]["peaks"]):
        assert abs(s - su) < 1.0, (name, s, su)
        assert abs(t - tu) < 1.0, (name, t, tu)


@pytest.mark.parametrize("name", ["pos_1x", "pos_2x", "pos_3x", "vel_1x", "vel_2x"])
def test_guidance_loop_peaks_below_the_thesis_bounds_plus_1_db(by_name, name):
    r = by_name[name]
    s_max, t_max = THESIS_PEAKS_DB[name]
    for s, t in (r.peaks_reduced, r.discrete[50.0]["peaks"]):
        assert s < s_max + 1.0 and t < t_max + 1.0, (name, s, t)
    # continuous reduced controllers meet the published bounds (velocity: Se 0.72 vs "< 0.7")
    assert r.peaks_reduced[0] < s_max + 0.05 and r.peaks_reduced[1] < t_max + 0.05


def test_gamma_close_to_one_and_controllers_reduced(synthesis):
    for r in synthesis[1]:
        d = r.design
        assert 0.85 < d.gamma_min < 1.0, (d.name, d.gamma_min)
        assert d.cl_norm <= d.gamma * 1.001
        assert r.Kred.nstates < d.K.nstates


def test_sampled_loops_stable_with_margins(synthesis):
    settings, results = synthesis
    for r in results:
        for rate in settings["rates_hz"]:
            dd = r.discrete[rate]
            assert dd["spectral_radius"] < 1.0
            m = dd["margins"]
            assert m["phase_margin_deg"] > 60.0, (r.design.name, rate, m)
            assert m["gain_margin_db"] > 10.0, (r.design.name, rate, m)


def test_step_prediction_is_consistent(synthesis):
    for r in synthesis[1]:
        st = r.discrete[50.0]["step"]
        assert len(st["samples"]) * st["stride"] == st["n_sim"]
        assert np.isclose(st["y_final"], 1.0, atol=2e-3), r.design.name  # integral action
        assert 0.3 < st["rise_time_s"] < 10.0


def test_step_prediction_agrees_with_python_control(by_name):
    # independent route: python-control's feedback interconnection and step response
    import control as ct

    r = by_name["roll"]
    dd = r.discrete[50.0]
    Gd, Kd = dd["Gd"], dd["Kd"]
    ny = Gd.noutputs
    E = np.zeros((ny, 1))
    E[0, 0] = 1.0
    # reference on the first error channel: u = Kd(E r − y)
    fwd = ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((ny, 0)), E, dt=Gd.dt)
    cl = ct.feedback(ct.series(Kd, Gd), np.eye(ny), sign=-1)  # r_vec -> y
    cl_r = ct.series(fwd, cl)
    st = dd["step"]
    t = np.arange(st["n_sim"]) * Gd.dt
    y = ct.forced_response(cl_r, T=t, U=np.ones_like(t)).outputs[0]
    assert np.allclose(y[:: st["stride"]], st["samples"], atol=1e-9)


def test_rise_time_of_first_order_lag():
    from tools.synth import analysis

    tau, dt = 0.5, 0.001
    y = 1.0 - np.exp(-np.arange(5000) * dt / tau)
    assert abs(analysis.rise_time(y, 1.0, dt) - tau * np.log(9.0)) < 1e-6
