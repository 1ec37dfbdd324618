"""The chosen readings of the mangled weight formulas (README.md) have the gains they should."""

import math

import numpy as np

from tools.synth import weights


def mag(tf, w):
    return abs(complex(tf(1j * w)))


def test_lead_lag_dc_and_hf_gains():
    # eq. 7.38, 1X: Wr(0) = 1/Mr, Wr(∞) = 1/Br, so |Te| <= Mr = 1.2 at low frequency
    w = weights.lead_lag(0.5, 1.2, 0.001)
    assert math.isclose(mag(w, 1e-6), 1 / 1.2, rel_tol=1e-6)
    assert math.isclose(mag(w, 1e9), 1000.0, rel_tol=1e-3)


def test_performance_weight_of_heave():
    # eq. 7.59: 1/We(0) = Ae = 0.001, 1/We(∞) = Me = 1.1
    w = weights.performance(0.85, 1.1, 0.001)
    assert math.isclose(1 / mag(w, 1e-9), 0.001, rel_tol=1e-4)
    assert math.isclose(1 / mag(w, 1e9), 1.1, rel_tol=1e-6)


def test_k_ubar_puts_t_hat_in_db_at_dc():
    # eq. 7.52 with T̂ in dB: 1/Wū(0) = T̂ dB (roll: 1.2 dB)
    pu, zu = [4.2, 4.2], [1.25, 0.3]
    w = weights.relative(weights.k_ubar(1.2, zu, pu), 1.35, zu, pu)
    assert math.isclose(-20 * math.log10(mag(w, 1e-9)), 1.2, abs_tol=1e-6)
    # corners relative to ωn: zero at ωn·10^0.3 = 2.69 rad/s
    assert np.allclose(sorted(-np.real(w.zeros())), [1.35 * 10**0.3, 1.35 * 10**1.25])
    assert np.allclose(sorted(-np.real(w.poles())), [1.35 * 10**4.2] * 2)


def test_wy_of_roll_has_its_40_db_dc_gain():
    # eq. 7.53: ky·ΠωnZ/ΠωnP at DC
    w = weights.relative(2.51, 1.35, [0.2, -0.8], [1.1, -3.3])
    assert math.isclose(mag(w, 0.0), 2.51 * 10 ** (0.2 - 0.8 - 1.1 + 3.3), rel_tol=1e-9)
    assert math.isclose(mag(w, 1e9), 2.51, rel_tol=1e-6)
