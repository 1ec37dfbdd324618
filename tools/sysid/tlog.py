"""Identification data from an akrod tlog, on the 50 Hz control-tick grid.

The framing and CRC checks are those of `tools.flightplot.tlog.iter_frames` (a truncated or
corrupted record raises `TlogFormatError` naming its byte offset). While a chirp runs, or with
LOG_IDENT=1, akrod logs at every control tick, stamped with the sensor-frame time:
HIGHRES_IMU (raw gyro, specific force), ATTITUDE_QUATERNION (EKF attitude), LOCAL_POSITION_NED
(EKF velocity) and ACTUATOR_CONTROL_TARGET group 0 (servo commands δlat, δlon, δcol, δyaw,
chirp Δu, chirp channel, f_akro). The actuator ticks define the time base; the other messages are
matched to the tick with the same sensor time (± half a tick)."""
from dataclasses import dataclass

import numpy as np

from tools.flightplot.tlog import iter_frames

from .errors import EmptyLogError

# ACTUATOR_CONTROL_TARGET.controls[5]: the chirp channel (0 off).
CHANNELS = {1: "d_lat", 2: "d_lon", 3: "d_col", 4: "d_yaw"}


@dataclass
class IdentLog:
    """Per control tick k: t_s[k] and the arrays below (NaN where a message was missing)."""
    path: str
    t_s: np.ndarray
    u: np.ndarray            # (N, 4) servo commands δlat, δlon, δcol, δyaw as sent, chirp included
    chirp_du: np.ndarray     # chirp Δu
    chirp_ch: np.ndarray     # chirp channel 0..4 (int)
    gyro_b_rad_s: np.ndarray    # (N, 3) raw measured p, q, r
    accel_b_m_s2: np.ndarray    # (N, 3) specific force
    q_eb: np.ndarray            # (N, 4) EKF attitude, scalar first
    vel_ned_m_s: np.ndarray     # (N, 3) EKF velocity

    @property
    def dt_s(self):
        return float(np.median(np.diff(self.t_s))) if len(self.t_s) > 1 else float("nan")

    def __len__(self):
        return len(self.t_s)

    def vel_b_m_s(self):
        """EKF velocity rotated into the body frame: (u_B, v_B, w_B)."""
        return np.einsum("kji,kj->ki", dcm_eb(self.q_eb), self.vel_ned_m_s)

    def euler_rad(self):
        """(roll, pitch, yaw) from the EKF quaternion (ZYX)."""
        w, x, y, z = self.q_eb.T
        roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1, 1))
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return np.column_stack([roll, pitch, yaw])


def dcm_eb(q):
    """Body→NED rotation matrices for quaternions q (N, 4), scalar first."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], axis=1)


def _match(t_ref, t, values):
    """values sampled at t → on t_ref, nearest sample within half a tick, else NaN."""
    out = np.full((len(t_ref), values.shape[1]), np.nan)
    if len(t) == 0:
        return out
    order = np.argsort(t, kind="stable")
    t, values = t[order], values[order]
    i = np.clip(np.searchsorted(t, t_ref), 1, max(len(t) - 1, 1))
    lo = np.clip(i - 1, 0, len(t) - 1)
    hi = np.clip(i, 0, len(t) - 1)
    pick = np.where(np.abs(t[lo] - t_ref) <= np.abs(t[hi] - t_ref), lo, hi)
    dt = np.median(np.diff(t_ref)) if len(t_ref) > 1 else 0.02
    ok = np.abs(t[pick] - t_ref) <= 0.5 * dt + 1e-9
    out[ok] = values[pick[ok]]
    return out


def read_ident_log(path):
    """Decode the identification messages of a tlog into an IdentLog.

    Raises TlogFormatError (byte offset) on a bad record, EmptyLogError when the log holds no
    ACTUATOR_CONTROL_TARGET ticks (akrod logs them while a chirp runs or with LOG_IDENT=1)."""
    act, imu, att, pos = [], [], [], []
    n = 0
    for _offset, _stamp, msg in iter_frames(path):
        n += 1
        if msg.get_srcSystem() == 255:          # the GCS's own traffic
            continue
        mtype = msg.get_type()
        if mtype == "ACTUATOR_CONTROL_TARGET" and msg.group_mlx == 0:
            c = msg.controls
            act.append((msg.time_usec * 1e-6, c[0], c[1], c[2], c[3], c[4], c[5]))
        elif mtype == "HIGHRES_IMU":
            imu.append((msg.time_usec * 1e-6, msg.xgyro, msg.ygyro, msg.zgyro, msg.xacc, msg.yacc, msg.zacc))
        elif mtype == "ATTITUDE_QUATERNION":
            att.append((msg.time_boot_ms * 1e-3, msg.q1, msg.q2, msg.q3, msg.q4))
        elif mtype == "LOCAL_POSITION_NED":
            pos.append((msg.time_boot_ms * 1e-3, msg.vx, msg.vy, msg.vz))
    if not act:
        raise EmptyLogError(path, f"{n} MAVLink frame(s) but no ACTUATOR_CONTROL_TARGET (group 0) ticks: "
                                  "the log has no identification data (start a chirp, or set LOG_IDENT=1)")
    a = np.asarray(act, dtype=float)
    a = a[np.argsort(a[:, 0], kind="stable")]
    keep = np.concatenate([[True], np.diff(a[:, 0]) > 1e-6])     # one row per tick
    a = a[keep]
    t = a[:, 0]

    def arr(rows, width):
        r = np.asarray(rows, dtype=float).reshape(-1, width + 1)
        return _match(t, r[:, 0], r[:, 1:])

    imu_m, att_m, pos_m = arr(imu, 6), arr(att, 4), arr(pos, 3)
    return IdentLog(path=str(path), t_s=t, u=a[:, 1:5], chirp_du=a[:, 5],
                    chirp_ch=np.rint(a[:, 6]).astype(int), gyro_b_rad_s=imu_m[:, :3],
                    accel_b_m_s2=imu_m[:, 3:], q_eb=att_m, vel_ned_m_s=pos_m)
