"""Synthetic identification flights simulated from the thesis models (NOTES §1), independent of
the tool's own discretisation: 1 ms sub-steps of the exact exponential, a servo with 20 ms
transport delay and 10 1/s rate limit, 50 Hz command hold, IMU outputs averaged over the tick
(delta angle), gyro white noise 0.003 rad/s with a random-walk bias, accelerometer noise
0.05 m/s², and a low-frequency 'pilot/controller' input on top of the chirp (eqs. 5.4-5.7)."""
import struct
import tomllib
from pathlib import Path

import numpy as np
from pymavlink import mavutil
from scipy.linalg import expm
from scipy.signal import lfilter, ss2tf

from tools.sysid.chirp import chirp
from tools.sysid.models import AXES
from tools.sysid.segments import CHANNEL_OF_AXIS
from tools.sysid.tlog import IdentLog, dcm_eb

ROOT = Path(__file__).resolve().parents[3]
REFERENCE = ROOT / "params" / "akroheli.toml"
DT = 0.02
SUB = 20                       # 1 ms sub-steps
G = 9.80665
CHIRP = {"roll": (0.05, 2.0, 60.0), "pitch": (0.05, 1.0, 40.0), "yaw": (0.04, 1.0, 30.0), "heave": (0.04, 0.5, 30.0)}


def reference_phys():
    raw = tomllib.loads(REFERENCE.read_text())
    return {sec: {k: v["value"] for k, v in tab.items()} for sec, tab in raw.items()}


def simulate_axis(axis, phys, u_cmd, gain=1.0, delay_s=0.02, rate_limit=10.0):
    """Tick-mean output of one axis model for the 50 Hz command sequence u_cmd (deviation from
    u_cmd[0]); servo delay and slew limit at the 1 ms sub-step."""
    m = AXES[axis]
    a, b, c = m.phys_ss({k: phys[m.section][k] for k in m.phys_names})
    n = a.shape[0]
    h = DT / SUB
    aa = np.zeros((n + 2, n + 2))
    aa[:n, :n], aa[:n, n], aa[n + 1, :n] = a, b * gain, c
    e = expm(aa * h)
    phi, gam, zrow, zu = e[:n, :n], e[:n, n], e[n + 1, :n], e[n + 1, n]
    d_sub = int(round(delay_s / h))
    cmd = np.repeat(np.asarray(u_cmd, float) - u_cmd[0], SUB)
    delayed = np.concatenate([np.zeros(d_sub), cmd[: len(cmd) - d_sub]])
    servo = np.empty_like(delayed)
    pos, step = 0.0, rate_limit * h
    for i, target in enumerate(delayed.tolist()):
        dv = target - pos
        pos += step if dv > step else (-step if dv < -step else dv)
        servo[i] = pos
    num, den = ss2tf(phi, gam.reshape(-1, 1), zrow.reshape(1, -1), np.array([[zu]]))
    z_inc = lfilter(num[0], den, servo)               # ∫ C x dt over each sub-step
    y = np.zeros(len(u_cmd))
    y[1:] = z_inc.reshape(-1, SUB).sum(axis=1)[:-1] / DT   # mean over (k, k+1], stamped at k+1
    return y


def lowfreq(n, rng, std):
    """A slow 'controller' input: filtered noise, ≤ 0.5 Hz."""
    w = rng.standard_normal(n + 200)
    k = np.ones(100) / 100
    s = np.convolve(w, k, mode="same")[100:100 + n]
    return std * s / (np.std(s) + 1e-12)


def flight(phys=None, seed=0, t1_s=15.0, axes=("roll", "pitch", "yaw", "heave"), speeds=(),
           steady=(), amp_scale=1.0, gyro_noise=0.003, quiet_s=3.0, controller_std=0.005):
    """A log with one chirp per axis in hover, then roll+pitch chirps at each (u_B, v_B) of
    `speeds`, then steady legs [(direction 'fwd'|'bwd'|'swd', speed m/s)] for the tilt law."""
    phys = phys or reference_phys()
    rng = np.random.default_rng(seed)
    blocks = [(ax, (0.0, 0.0)) for ax in axes] + [(ax, uv) for uv in speeds for ax in ("roll", "pitch")]
    t_list, u_list, du_list, ch_list, gyro_list, acc_list, vel_list, q_list = [], [], [], [], [], [], [], []
    trim = np.array([0.0, 0.0, 0.35, 0.0])
    t0 = 10.0
    for ax, (ub, vb) in blocks:
        amp, w0, w1 = CHIRP[ax]
        n_q = int(quiet_s / DT)
        n = int(2 * t1_s / DT) + 2 * n_q
        tt = np.arange(n) * DT
        du = chirp(tt - quiet_s, amp * amp_scale, w0, w1, t1_s)
        ch = np.where((tt >= quiet_s) & (tt <= quiet_s + 2 * t1_s), CHANNEL_OF_AXIS[ax], 0)
        u = np.tile(trim, (n, 1)) + np.column_stack([lowfreq(n, rng, controller_std) for _ in range(4)])
        idx = AXES[ax].extra["input"]
        u[:, idx] += du
        tl = phys["tilt"]
        if ub > 0:         # the attitude of steady flight at this speed (eq. 5.16)
            q0 = _quat(0.0, tl["c1_fwd"] * ub + tl["c2_fwd"] * ub ** 2, 0.0)
        elif vb > 0:
            q0 = _quat(-(tl["c1_swd"] * vb + tl["c2_swd"] * vb ** 2), 0.0, 0.0)
        else:
            q0 = [1.0, 0.0, 0.0, 0.0]
        # the LPV gains are scheduled on the body-axis velocity (as in the plant)
        ub_b, vb_b, _ = dcm_eb(np.array([q0]))[0].T @ np.array([ub, vb, 0.0])
        gyro = np.zeros((n, 3))
        acc = np.tile([0.0, 0.0, -G], (n, 1))
        for other in ("roll", "pitch", "yaw", "heave"):
            m = AXES[other]
            g = 1.0
            if other == "roll":
                g = 1 + phys["roll"]["k_up"] * abs(ub_b) + phys["roll"]["k_vp"] * abs(vb_b)
            elif other == "pitch":
                g = 1 + phys["pitch"]["k_uq"] * abs(ub_b) + phys["pitch"]["k_vq"] * abs(vb_b)
            y = simulate_axis(other, phys, u[:, m.extra["input"]], gain=g)
            if other == "heave":
                acc[:, 2] += y
            else:
                gyro[:, m.extra["gyro"]] += y
        bias = 0.01 + np.cumsum(rng.standard_normal((n, 3)) * 1e-4 * np.sqrt(DT), axis=0)
        gyro += bias + gyro_noise * rng.standard_normal((n, 3))
        acc += 0.05 * rng.standard_normal((n, 3))
        vel = np.tile([ub, vb, 0.0], (n, 1))          # heading north: body = NED
        t_list.append(t0 + tt)
        u_list.append(u)
        du_list.append(du)
        ch_list.append(ch)
        gyro_list.append(gyro)
        acc_list.append(acc)
        vel_list.append(vel)
        q_list.append(np.tile(q0, (n, 1)))
        t0 += n * DT
    for direction, speed in steady:
        n = int(8.0 / DT)
        tt = np.arange(n) * DT
        tl = phys["tilt"]
        alpha = tl[f"c1_{direction}"] * speed + tl[f"c2_{direction}"] * speed ** 2
        # heading north; velocity along +x (fwd), -x (bwd), +y (swd); thrust tilted into the motion
        if direction == "fwd":
            vel, pitch, roll = [speed, 0, 0], alpha, 0.0
        elif direction == "bwd":
            vel, pitch, roll = [-speed, 0, 0], -alpha, 0.0
        else:
            vel, pitch, roll = [0, speed, 0], 0.0, -alpha
        q = np.array([_quat(roll + 0.002 * rng.standard_normal(), pitch + 0.002 * rng.standard_normal(), 0.0)
                      for _ in range(n)])
        t_list.append(t0 + tt)
        u_list.append(np.tile(trim, (n, 1)))
        du_list.append(np.zeros(n))
        ch_list.append(np.zeros(n, int))
        gyro_list.append(0.003 * rng.standard_normal((n, 3)))
        acc_list.append(np.tile([0.0, 0.0, -G], (n, 1)) + 0.05 * rng.standard_normal((n, 3)))
        vel_list.append(np.tile(vel, (n, 1)) + 0.02 * rng.standard_normal((n, 3)))
        q_list.append(q)
        t0 += n * DT
    cat = np.concatenate
    return IdentLog(path="<synthetic>", t_s=cat(t_list), u=cat(u_list), chirp_du=cat(du_list),
                    chirp_ch=cat(ch_list).astype(int), gyro_b_rad_s=cat(gyro_list), accel_b_m_s2=cat(acc_list),
                    q_eb=cat(q_list), vel_ned_m_s=cat(vel_list))


def _quat(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = (np.cos(roll / 2), np.sin(roll / 2), np.cos(pitch / 2), np.sin(pitch / 2),
                              np.cos(yaw / 2), np.sin(yaw / 2))
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy]


def write_tlog(log: IdentLog, path, stamp0_us=1_700_000_000_000_000):
    """The log as akrod would write it: MAVProxy framing, one message set per tick."""
    mav = mavutil.mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    out = bytearray()

    def put(msg, t_us):
        out.extend(struct.pack(">Q", stamp0_us + t_us))
        out.extend(msg.pack(mav))

    for k in range(len(log)):
        t_us = int(round(log.t_s[k] * 1e6))
        ms = int(round(log.t_s[k] * 1e3))
        if k % 50 == 0:
            put(mavutil.mavlink.MAVLink_heartbeat_message(4, 0, 0x81, 3, 4, 3), t_us)
        g, a = log.gyro_b_rad_s[k], log.accel_b_m_s2[k]
        put(mavutil.mavlink.MAVLink_highres_imu_message(t_us, a[0], a[1], a[2], g[0], g[1], g[2],
                                                        0.2, 0.0, 0.4, 955.0, 0.0, 500.0, 20.0, 0x1FFF), t_us)
        q = log.q_eb[k]
        put(mavutil.mavlink.MAVLink_attitude_quaternion_message(ms, *q, 0.0, 0.0, 0.0), t_us)
        v = log.vel_ned_m_s[k]
        put(mavutil.mavlink.MAVLink_local_position_ned_message(ms, 0.0, 0.0, -20.0, v[0], v[1], v[2]), t_us)
        c = [*log.u[k], log.chirp_du[k], float(log.chirp_ch[k]), 1.0, 0.0]
        put(mavutil.mavlink.MAVLink_actuator_control_target_message(t_us, 0, c), t_us)
    Path(path).write_bytes(bytes(out))
    return path
