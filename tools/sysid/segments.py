"""Cutting an IdentLog into chirp segments (one channel excited, eqs. 5.4-5.6) and steady-flight
segments (no chirp, small accelerations and rates, constant velocity) for the tilt law."""
from dataclasses import dataclass

import numpy as np

from .tlog import CHANNELS, IdentLog

AXIS_OF_CHANNEL = {1: "roll", 2: "pitch", 3: "heave", 4: "yaw"}
CHANNEL_OF_AXIS = {v: k for k, v in AXIS_OF_CHANNEL.items()}
LEAD_IN_S = 1.0           # input history simulated before the chirp starts (not in the cost)
MIN_CHIRP_S = 4.0
HOVER_MAX_SPEED_M_S = 1.5


@dataclass
class Segment:
    """A contiguous piece of the log: samples [i0, i1); the cost uses [i_fit, i1)."""
    log: IdentLog
    i0: int
    i_fit: int
    i1: int
    axis: str = ""

    @property
    def sl(self):
        return slice(self.i0, self.i1)

    @property
    def t_s(self):
        return self.log.t_s[self.sl]

    @property
    def duration_s(self):
        return float(self.log.t_s[self.i1 - 1] - self.log.t_s[self.i_fit])

    def mean_vel_b_m_s(self):
        return np.nanmean(self.log.vel_b_m_s()[self.i_fit:self.i1], axis=0)

    def mean_abs_vel_b_m_s(self):
        """Mean |u_B|, |v_B| over the fitted part (the scheduling variables of eq. 5.19)."""
        return np.nanmean(np.abs(self.log.vel_b_m_s()[self.i_fit:self.i1, :2]), axis=0)

    @property
    def condition(self):
        """'hover', 'forward', 'backward' or 'sideways' from the mean body velocity."""
        u, v = self.mean_vel_b_m_s()[:2]
        if np.hypot(u, v) < HOVER_MAX_SPEED_M_S:
            return "hover"
        if abs(u) >= abs(v):
            return "forward" if u > 0 else "backward"
        return "sideways"

    def describe(self):
        u, v = self.mean_vel_b_m_s()[:2]
        return (f"{self.axis} chirp t={self.log.t_s[self.i_fit]:.1f}..{self.log.t_s[self.i1 - 1]:.1f} s, "
                f"{self.condition} (u_B {u:+.1f}, v_B {v:+.1f} m/s)")


def _runs(mask):
    """(start, stop) of the runs of True in a boolean array."""
    m = np.concatenate([[False], mask, [False]]).astype(int)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def _valid(log: IdentLog):
    """Ticks with every needed signal present and no time gap to the previous tick."""
    ok = np.all(np.isfinite(log.u), axis=1) & np.all(np.isfinite(log.gyro_b_rad_s), axis=1)
    ok &= np.all(np.isfinite(log.accel_b_m_s2), axis=1) & np.all(np.isfinite(log.q_eb), axis=1)
    ok &= np.all(np.isfinite(log.vel_ned_m_s), axis=1)
    dt = log.dt_s
    gap = np.concatenate([[False], np.abs(np.diff(log.t_s) - dt) > 0.25 * dt])
    return ok, gap


def chirp_segments(log: IdentLog, axis=None):
    """Chirp segments (optionally of one axis), each with up to LEAD_IN_S of contiguous lead-in."""
    ok, gap = _valid(log)
    dt = log.dt_s
    out = []
    for ch, name in AXIS_OF_CHANNEL.items():
        if axis is not None and name != axis:
            continue
        for a, b in _runs((log.chirp_ch == ch) & ok):
            # split at time gaps
            cuts = [a] + [int(k) for k in np.flatnonzero(gap[a + 1:b]) + a + 1] + [b]
            for s0, s1 in zip(cuts[:-1], cuts[1:]):
                if (s1 - s0) * dt < MIN_CHIRP_S:
                    continue
                lead = s0
                while lead > 0 and s0 - lead < round(LEAD_IN_S / dt) and ok[lead - 1] and not gap[lead]:
                    lead -= 1
                out.append(Segment(log, lead, s0, s1, axis=name))
    return out


def steady_segments(log: IdentLog, min_s=3.0, max_acc_m_s2=0.3, max_rate_rad_s=0.05, max_dv_m_s=0.3):
    """Steady level flight without chirp: |dv/dt| (smoothed over 1 s), |ω| small and the speed
    within ±max_dv_m_s of the segment's mean, for at least min_s."""
    ok, gap = _valid(log)
    dt = log.dt_s
    n_win = max(int(round(1.0 / dt)), 1)
    kern = np.ones(n_win) / n_win
    v = np.nan_to_num(log.vel_ned_m_s)
    acc = np.gradient(v, dt, axis=0)
    acc_s = np.column_stack([np.convolve(acc[:, i], kern, mode="same") for i in range(3)])
    rate_s = np.column_stack([np.convolve(np.nan_to_num(log.gyro_b_rad_s[:, i]), kern, mode="same") for i in range(3)])
    steady = ok & (log.chirp_ch == 0) & ~gap
    steady &= np.linalg.norm(acc_s, axis=1) < max_acc_m_s2
    steady &= np.linalg.norm(rate_s, axis=1) < max_rate_rad_s
    out = []
    for a, b in _runs(steady):
        a, b = a + n_win, b - n_win          # away from the edges of the smoothing window
        if (b - a) * dt < min_s:
            continue
        sp = np.linalg.norm(v[a:b, :2], axis=1)
        if np.max(np.abs(sp - sp.mean())) > max_dv_m_s:
            continue
        out.append(Segment(log, a, a, b, axis="tilt"))
    return out
