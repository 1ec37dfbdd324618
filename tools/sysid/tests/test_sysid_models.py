"""Models, discretisation and chirp against the thesis's numbers (NOTES §1 table)."""
import numpy as np
import pytest
from scipy.linalg import expm

from tools.sysid.chirp import chirp, chirp_phase
from tools.sysid.lti import discretise, simulate
from tools.sysid.models import AXES


def phys(reference, axis):
    m = AXES[axis]
    return {k: reference[m.section][k] for k in m.phys_names}


@pytest.mark.parametrize("axis,poles,dc", [
    ("roll", [complex(-3.835, 41.69)], 2.514), ("pitch", [complex(-3.156, 13.83)], 2.572),
    ("yaw", [complex(-5.470, 7.674), -9.720], 6.838), ("heave", [-2.525, -32.455], -17.0)])
def test_reference_models_match_notes(reference, axis, poles, dc):
    m = AXES[axis]
    num, den = m.phys_tf(phys(reference, axis))
    roots = np.roots(den)
    for p in poles:
        assert np.min(np.abs(roots - p)) < 2e-3 * abs(p)
    if axis == "heave":      # w/δcol = a_z/δcol / s
        dc_model = num[0] / den[-1]
    else:
        dc_model = num[-1] / den[-1]
    assert dc_model == pytest.approx(dc, rel=2e-3)


@pytest.mark.parametrize("fixed_key", ["lp", "l_beta1s", "a_beta1s", "a_dlat_star"])
def test_roll_physical_from_theta_with_any_prior(reference, fixed_key):
    m = AXES["roll"]
    ph = phys(reference, "roll")
    back = m.physical(m.theta_from_phys(ph), {"fixed": {fixed_key: ph[fixed_key]}})
    for k, v in ph.items():
        assert back[k] == pytest.approx(v, rel=1e-9)


def test_roll_family_same_output(reference):
    """The one-parameter family: another Aβ1s with the derived rest gives the same p/δlat."""
    m = AXES["roll"]
    th = m.theta_from_phys(phys(reference, "roll"))
    other = m.physical(th, {"fixed": {"a_beta1s": 30.0}})
    assert other["lp"] != pytest.approx(reference["roll"]["lp"], rel=0.1)
    assert np.allclose(m.theta_from_phys(other), th, rtol=1e-10)


def test_yaw_realisation_is_reference_for_reference_tf(reference):
    m = AXES["yaw"]
    ph = phys(reference, "yaw")
    back = m.physical(m.theta_from_phys(ph), {"reference": ph})
    for k, v in ph.items():
        assert back[k] == pytest.approx(v, rel=1e-8, abs=1e-9)
    # and for another TF, the realisation has that TF
    th = m.theta_from_phys(ph) * np.array([1.2, 0.9, 1.1, 1.05, 0.95, 1.1])
    real = m.physical(th, {"reference": ph})
    assert np.allclose(m.theta_from_phys(real), th, rtol=1e-8)


@pytest.mark.parametrize("delay_s", [0.0, 0.013, 0.02, 0.047])
@pytest.mark.parametrize("output", ["mean", "point"])
def test_discretisation_matches_fine_simulation(reference, delay_s, output):
    a, b, c = AXES["roll"].phys_ss(phys(reference, "roll"))
    dt, sub = 0.02, 200
    u = np.random.default_rng(0).standard_normal(300) * 0.05
    h = dt / sub
    n = a.shape[0]
    aa = np.zeros((n + 2, n + 2))
    aa[:n, :n], aa[:n, n], aa[n + 1, :n] = a, b, c
    e = expm(aa * h)
    x = np.zeros(n + 2)
    ref = np.zeros(len(u))
    for k in range(1, len(u)):
        x[n + 1] = 0.0
        for j in range(sub):
            t = (k - 1) * dt + j * h
            i = int(np.floor((t - delay_s) / dt + 1e-9))
            x[n] = u[i] if i >= 0 else 0.0
            x = e @ x
        ref[k] = x[n + 1] / dt if output == "mean" else c @ x[:n]
    y = simulate(discretise(a, b, c, dt, delay_s, output), u)
    assert np.max(np.abs(y - ref)) < 1e-3 * np.max(np.abs(ref))


def test_chirp_eq_5_7():
    w0, w1, t1 = 2.0, 60.0, 10.0
    t = np.linspace(0, 2 * t1, 200001)
    phi = chirp_phase(t, w0, w1, t1)
    w = np.gradient(phi, t)
    assert w[0] == pytest.approx(w0, rel=1e-3)
    assert w[len(t) // 2] == pytest.approx(w1, rel=1e-3)      # top of the sweep at t1
    assert w[-1] == pytest.approx(w0, rel=1e-3)               # back down
    assert np.max(np.abs(np.diff(phi))) < 0.01                # continuous phase
    assert np.all(chirp([-1.0, 2 * t1 + 0.1], 0.1, w0, w1, t1) == 0.0)
    with pytest.raises(ValueError):
        chirp_phase(t, 5.0, 2.0, t1)
