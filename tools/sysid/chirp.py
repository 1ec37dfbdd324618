"""The identification sweep of eqs. 5.6-5.7: Δu(t) = A·sin φ(t) with
φ(t) = t1·ω0/ln(ω1/ω0)·(exp(ln(ω1/ω0)·t/t1) − 1) for 0 ≤ t ≤ t1 (up in frequency), then mirrored
back down to ω0 over another t1 (phase and frequency continuous)."""
import numpy as np


def chirp_phase(t_s, w0_rad_s, w1_rad_s, t1_s):
    t = np.asarray(t_s, float)
    if not (0 < w0_rad_s < w1_rad_s and t1_s > 0):
        raise ValueError(f"chirp needs 0 < ω0 < ω1 and t1 > 0 (got {w0_rad_s}, {w1_rad_s}, {t1_s})")
    lr = np.log(w1_rad_s / w0_rad_s)
    up = lambda tt: t1_s * w0_rad_s / lr * (np.exp(lr * tt / t1_s) - 1.0)
    tc = np.clip(t, 0.0, 2 * t1_s)
    return np.where(tc <= t1_s, up(tc), 2 * up(t1_s) - up(2 * t1_s - tc))


def chirp(t_s, amplitude, w0_rad_s, w1_rad_s, t1_s):
    """Δu(t); zero outside [0, 2·t1]."""
    t = np.asarray(t_s, float)
    on = (t >= 0) & (t <= 2 * t1_s)
    return np.where(on, amplitude * np.sin(chirp_phase(t, w0_rad_s, w1_rad_s, t1_s)), 0.0)
