"""Design plants reproduce the checks of NOTES §1."""

import numpy as np

from tools.synth import config, plants


def rate_dc(g):
    sub = g.A[1:, 1:], g.B[1:, :]
    return float(-np.linalg.solve(sub[0], sub[1])[0, 0])


def test_notes_eigenvalues_and_gains():
    p = config.load_params()
    ev = np.linalg.eigvals(plants.roll(p).A)
    assert np.any(np.isclose(ev, -3.835 + 41.69j, atol=0.01))
    assert abs(rate_dc(plants.roll(p)) - 2.514) < 2e-3
    ev = np.linalg.eigvals(plants.pitch(p).A)
    assert np.any(np.isclose(ev, -3.156 + 13.83j, atol=0.01))
    assert abs(rate_dc(plants.pitch(p)) - 2.572) < 2e-3
    ev = np.linalg.eigvals(plants.yaw(p).A)
    assert np.any(np.isclose(ev, -5.470 + 7.674j, atol=0.01)) and np.any(np.isclose(ev, -9.720, atol=0.01))
    assert abs(rate_dc(plants.yaw(p)) - 6.838) < 2e-3
    h = plants.heave(p)
    assert abs(float(-(h.C @ np.linalg.solve(h.A, h.B))[0, 0]) + 17.0) < 0.02
    assert np.allclose(sorted(np.linalg.eigvals(h.A).real), [-32.455, -2.525], atol=2e-3)


def test_lpv_input_gain():
    p = config.load_params()
    assert np.isclose(plants.roll(p, 10.0, 0.0).B[2, 0], 1.0616 * 1.5)
    assert np.isclose(plants.pitch(p, 0.0, -10.0).B[2, 0], 0.9815 * 1.5)


def test_scaling_is_eq_7_34():
    g = plants.position()
    gs = plants.scaled(g, [3.0], [6.0], [6.0])  # 3X: Gs = Ty⁻¹·G·Tu = 0.5/s
    assert np.isclose((gs.C @ gs.B)[0, 0], 0.5)
