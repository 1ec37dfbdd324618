"""Identification of synthetic flights simulated from the thesis models (tests/synthetic.py:
20 ms servo delay, rate limit, tick-mean IMU, gyro noise 0.003 rad/s + bias walk)."""
import numpy as np
import pytest

from tools.sysid.errors import NotIdentifiableError
from tools.sysid.identify import identify, identify_axis
from tools.sysid.models import AXES
from tools.sysid.pem import axis_data, sensitivity_singular_values
from tools.sysid.segments import chirp_segments
from tools.sysid.tests import synthetic

from .conftest import T1


def _truth_theta(phys, axis):
    m = AXES[axis]
    return m.quantities(m.theta_from_phys({k: phys[m.section][k] for k in m.phys_names}))


# The quantities the data pin down best (narrow intervals); the others (e.g. the yaw real pole,
# ±9 % at 95 % from a 20 s sweep) must lie within tol or within their own 95 % interval.
PRIMARY = {"roll": ("omega_n", "zeta", "dc_gain", "den_s0", "num_s0", "pole_im"),
           "pitch": ("omega_n", "zeta", "dc_gain", "den_s0", "num_s0", "pole_im"),
           "yaw": ("omega_n", "zeta", "dc_gain"),
           "heave": ("pole_slow", "pole_fast", "w_dc_gain")}


def _check(res, phys, tol):
    worst, bad = {}, {}
    for axis, ar in res.axes.items():
        truth = _truth_theta(phys, axis)
        for r in ar.quantities:
            if r.key not in truth:
                continue
            t = truth[r.key][0]
            err = abs(r.value / t - 1)
            worst[f"{axis}.{r.key}"] = err
            ok = err <= tol if r.key in PRIMARY[axis] else (err <= tol or abs(r.value - t) <= r.ci95)
            if not ok:
                bad[f"{axis}.{r.key}"] = f"{100 * err:.2f} % (CI ±{100 * r.ci95 / abs(t):.2f} %)"
    assert not bad, bad
    return worst


@pytest.fixture(scope="module")
def nominal(nominal_log, reference):
    return identify(nominal_log, reference)


@pytest.fixture(scope="module")
def perturbed(perturbed_log, reference):
    return identify(perturbed_log, reference)      # the NOMINAL file as start values and priors


def test_identifiable_quantities_within_2_percent(nominal, reference):
    assert set(nominal.axes) == {"roll", "pitch", "yaw", "heave"}
    worst = _check(nominal, reference, 0.02)
    assert len(worst) >= 20
    for ar in nominal.axes.values():
        assert min(ar.fit.vaf) > 95.0
        d = next(r for r in ar.quantities if r.key == "delay_s")
        assert d.value == pytest.approx(0.02, abs=0.003)        # the servo's transport delay


def test_confidence_intervals_cover_truth(nominal, reference):
    """95 % intervals of the main quantities contain the true value (with a 3x margin for the
    coloured residuals of a bias walk)."""
    for axis in ("roll", "pitch"):
        truth = _truth_theta(reference, axis)
        for r in nominal.axes[axis].quantities:
            if r.key in ("omega_n", "dc_gain"):
                assert abs(r.value - truth[r.key][0]) < 3 * r.ci95 + 1e-3 * abs(truth[r.key][0]), (axis, r)


def test_perturbed_airframe_identified_to_perturbed_values(perturbed, perturbed_phys, reference):
    _check(perturbed, perturbed_phys, 0.02)
    # and away from the nominal ones: the tool measures
    nom = _truth_theta(reference, "heave")
    slow = next(r for r in perturbed.axes["heave"].quantities if r.key == "pole_slow")
    assert abs(slow.value / nom["pole_slow"][0] - 1) > 0.1
    for axis in ("roll", "pitch"):
        phys = {r.key: r.value for r in perturbed.axes[axis].physical}
        for k, v in phys.items():
            assert v == pytest.approx(perturbed_phys[axis][k], rel=0.02), (axis, k)
    phys = {r.key: r.value for r in perturbed.axes["heave"].physical}
    for k in ("zw", "zaz", "zdcol"):
        assert phys[k] == pytest.approx(perturbed_phys["heave"][k], rel=0.02)


def test_velocity_gains(nominal, perturbed, reference, perturbed_phys):
    for res, ph in ((nominal, reference), (perturbed, perturbed_phys)):
        k = {r.key: r.value for r in res.gains}
        for sec, key in (("roll", "k_up"), ("roll", "k_vp"), ("pitch", "k_uq"), ("pitch", "k_vq")):
            assert k[key] == pytest.approx(ph[sec][key], rel=0.05), key


def test_tilt_law(nominal, reference):
    c = {r.key: r for r in nominal.tilt}
    assert set(c) == {"c1_fwd", "c2_fwd", "c1_bwd", "c2_bwd", "c1_swd", "c2_swd"}
    for key in ("fwd", "bwd", "swd"):
        for u in (5.0, 10.0):
            a_id = c[f"c1_{key}"].value * u + c[f"c2_{key}"].value * u * u
            a_ref = reference["tilt"][f"c1_{key}"] * u + reference["tilt"][f"c2_{key}"] * u * u
            assert a_id == pytest.approx(a_ref, rel=0.05, abs=0.002), (key, u)


def test_roll_physical_set_is_rank_deficient(nominal, reference):
    """With p as the only output the 4 roll parameters have a null direction (rank 3)."""
    for axis in ("roll", "pitch"):
        s, null = nominal.axes[axis].rank
        assert s[2] > 1e-3 and s[3] < 1e-6, s
    s_yaw, _ = nominal.axes["yaw"].rank
    assert np.sum(s_yaw > 1e-6) == 6                # 12 entries, 6 coefficients


def test_fixed_entry_reported_as_fixed_and_prior_changes_the_rest(nominal_log, reference):
    segs = chirp_segments(nominal_log, "roll")
    a = identify_axis("roll", segs, reference)
    b = identify_axis("roll", segs, reference, fixed={"a_beta1s": 35.0})
    ka = {r.key: r for r in a.physical}
    kb = {r.key: r for r in b.physical}
    assert ka["a_beta1s"].kind == "fixed" and ka["a_beta1s"].ci95 == 0.0
    assert kb["a_beta1s"].value == 35.0
    assert kb["lp"].value == pytest.approx(ka["lp"].value + 45.28 - 35.0, rel=1e-3)
    # the identifiable quantities do not depend on the prior
    assert [r.value for r in a.quantities] == pytest.approx([r.value for r in b.quantities], rel=1e-9)


def test_no_chirp_is_not_identifiable(reference):
    log = synthetic.flight(seed=5, t1_s=T1, axes=(), steady=[("fwd", 5)])
    with pytest.raises(NotIdentifiableError, match="no chirp segment"):
        identify(log, reference)


def test_zero_chirp_amplitude_is_not_identifiable(reference):
    log = synthetic.flight(seed=6, t1_s=T1, axes=("roll",), amp_scale=2e-3)      # A = 1e-4
    with pytest.raises(NotIdentifiableError, match="chirp amplitude .*too small"):
        identify(log, reference, axes=("roll",))


def test_too_little_input_power_is_not_identifiable(reference):
    """A = 2.5e-4 and no controller activity: the rate response is at the gyro noise level; the
    95 % interval of ζ exceeds the 20 % limit, so no numbers."""
    log = synthetic.flight(seed=6, t1_s=T1, axes=("roll",), amp_scale=5e-3, controller_std=0.0)
    with pytest.raises(NotIdentifiableError, match="too little excitation: 95 % interval"):
        identify(log, reference, axes=("roll",))


def test_sensitivity_detects_exact_null_direction(nominal_log, reference):
    m = AXES["roll"]
    data = [axis_data(m, s) for s in chirp_segments(nominal_log, "roll")]
    ph = {k: reference["roll"][k] for k in m.phys_names}
    s, null = sensitivity_singular_values(m, ph, list(m.phys_names), 0.02, data)
    assert s[-1] < 1e-6 < s[-2]
    # the null direction moves Lp and Aβ1s against each other (Lp + Aβ1s is identified)
    i_lp, i_ab = m.phys_names.index("lp"), m.phys_names.index("a_beta1s")
    d_lp, d_ab = null[i_lp] / ph["lp"], null[i_ab] / ph["a_beta1s"]
    assert d_lp * d_ab < 0
