"""Strict tlog reader: MAVProxy framing (`>Q` µs wall timestamp + one raw MAVLink frame).

pymavlink's `mavlink_connection` silently skips garbage, so the framing is walked here and each
frame is decoded (CRC-checked) by pymavlink's own MAVLink parser; the first bad record raises
`TlogFormatError` with its byte offset. The time axis is the vehicle's simulated time
(`time_boot_ms` / `time_usec` of the messages), not the tlog wall stamp, which at `--speedup 0`
is compressed; SIM_STATE has no time field and takes the last vehicle time seen before it."""
import math
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pymavlink import mavutil

from .errors import EmptyLogError, TlogFormatError

MAGIC_V1, MAGIC_V2 = 0xFE, 0xFD
# Plausible wall-clock stamps: 2000-01-01 .. 2100-01-01 in µs; a flipped high byte falls outside.
STAMP_MIN_US, STAMP_MAX_US = 946_684_800_000_000, 4_102_444_800_000_000
# One session's stamps only go forward (a clock step of a minute back is tolerated); a mid byte
# flipped makes them jump by days or years.
STAMP_BACK_MAX_US, STAMP_FWD_MAX_US = 60_000_000, 86_400_000_000
WGS84_A_M = 6_378_137.0
WGS84_F = 1.0 / 298.257_223_563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)

# Fields kept per message type (others are ignored); "t" is added from the vehicle clock.
FIELDS = {
    "ATTITUDE": ("roll", "pitch", "yaw", "rollspeed", "pitchspeed", "yawspeed"),
    "LOCAL_POSITION_NED": ("x", "y", "z", "vx", "vy", "vz"),
    "GLOBAL_POSITION_INT": ("lat", "lon", "alt", "relative_alt"),
    "SIM_STATE": ("roll", "pitch", "yaw", "xgyro", "ygyro", "zgyro", "lat", "lon", "alt", "vn", "ve", "vd"),
    "NAV_CONTROLLER_OUTPUT": ("nav_roll", "nav_pitch", "nav_bearing", "target_bearing", "wp_dist",
                              "alt_error", "xtrack_error"),
    "SERVO_OUTPUT_RAW": ("servo1_raw", "servo2_raw", "servo3_raw", "servo4_raw"),
    "VFR_HUD": ("groundspeed", "alt", "climb", "throttle"),
    "MISSION_CURRENT": ("seq",),
    "HOME_POSITION": ("latitude", "longitude", "altitude"),
    # The reference path R* (akrod streams it while a trajectory is flown; older logs lack it).
    "POSITION_TARGET_LOCAL_NED": ("x", "y", "z", "vx", "vy", "vz"),
    "ATTITUDE_TARGET": ("roll", "pitch", "yaw", "body_roll_rate", "body_pitch_rate", "body_yaw_rate", "thrust"),
    # The main rotor speed (akrod streams it when the RPM sensor reads; no time field: the last
    # vehicle time seen, as SIM_STATE).
    "RAW_RPM": ("index", "frequency"),
}


def euler_zyx(q):
    """Roll, pitch, yaw [rad] of a quaternion [w, x, y, z] (ZYX, as the daemon's ATTITUDE)."""
    w, x, y, z = (float(v) for v in q)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


# Message types whose kept values are derived rather than copied (ATTITUDE_TARGET carries q_ref).
DERIVED = {
    "ATTITUDE_TARGET": lambda m: (*euler_zyx(m.q), m.body_roll_rate, m.body_pitch_rate, m.body_yaw_rate, m.thrust),
}


@dataclass
class Flight:
    """Decoded telemetry: per message type a dict of numpy arrays (key "t" = vehicle time, s)."""
    path: str
    n_frames: int
    series: dict = field(default_factory=dict)
    reached: list = field(default_factory=list)      # (t_s, mission seq) of MISSION_ITEM_REACHED
    texts: list = field(default_factory=list)        # (t_s, severity, STATUSTEXT text)
    modes: list = field(default_factory=list)        # (t_s, HEARTBEAT custom_mode) at each change
    home_lat_lon_alt: tuple = None

    def has(self, mtype):
        return mtype in self.series and len(self.series[mtype]["t"]) > 0

    def get(self, mtype):
        return self.series[mtype]

    @property
    def has_truth(self):
        return self.has("SIM_STATE")

    @property
    def has_reference(self):
        """The logged reference path R* (POSITION_TARGET_LOCAL_NED / ATTITUDE_TARGET) is present."""
        return self.has("POSITION_TARGET_LOCAL_NED") or self.has("ATTITUDE_TARGET")

    def reference_ned_m(self):
        s = self.get("POSITION_TARGET_LOCAL_NED")
        return np.column_stack([s["x"], s["y"], s["z"]])

    def truth_ned_m(self):
        """SIM_STATE position as NED metres from home."""
        s = self.get("SIM_STATE")
        return ned_from_geodetic(s["lat"], s["lon"], s["alt"], self.home_lat_lon_alt)

    def cropped(self, t0_s, t1_s):
        """The same flight restricted to vehicle time [t0_s, t1_s] (events too)."""
        if not t0_s < t1_s:
            raise ValueError(f"empty time window [{t0_s}, {t1_s}] s")
        out = Flight(self.path, self.n_frames, home_lat_lon_alt=self.home_lat_lon_alt)
        for mtype, d in self.series.items():
            keep = (d["t"] >= t0_s) & (d["t"] <= t1_s)
            out.series[mtype] = {k: v[keep] for k, v in d.items()}
        out.reached = [r for r in self.reached if t0_s <= r[0] <= t1_s]
        out.texts = [x for x in self.texts if t0_s <= x[0] <= t1_s]
        out.modes = [m for m in self.modes if t0_s <= m[0] <= t1_s]
        if not (out.has("LOCAL_POSITION_NED") and out.has("ATTITUDE")):
            raise EmptyLogError(self.path, f"no ATTITUDE and LOCAL_POSITION_NED telemetry in [{t0_s}, {t1_s}] s")
        return out

    def estimate_ned_m(self):
        s = self.get("LOCAL_POSITION_NED")
        return np.column_stack([s["x"], s["y"], s["z"]])


def _ecef_m(lat_deg, lon_deg, alt_m):
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)   # prime-vertical radius
    return np.stack([(n + alt_m) * np.cos(lat) * np.cos(lon), (n + alt_m) * np.cos(lat) * np.sin(lon),
                     (n * (1.0 - WGS84_E2) + alt_m) * np.sin(lat)], axis=-1)


def ned_from_geodetic(lat_deg, lon_deg, alt_m, home_lat_lon_alt):
    """WGS-84 geodetic → NED metres about home, exact via ECEF as the daemon does (nav/src/geo.rs),
    so truth and estimate positions are comparable to centimetres over kilometres."""
    lat_deg, lon_deg, alt_m = (np.asarray(v, dtype=float) for v in (lat_deg, lon_deg, alt_m))
    lat0, lon0, alt0 = (float(v) for v in home_lat_lon_alt)
    d = _ecef_m(lat_deg, lon_deg, alt_m) - _ecef_m(lat0, lon0, alt0)
    sl, cl, so, co = math.sin(math.radians(lat0)), math.cos(math.radians(lat0)), math.sin(math.radians(lon0)), math.cos(math.radians(lon0))
    c_ne = np.array([[-sl * co, -sl * so, cl], [-so, co, 0.0], [-cl * co, -cl * so, -sl]])
    return np.atleast_2d(d) @ c_ne.T


def _frame_len(buf, pos):
    """Total length of the MAVLink frame starting at buf[pos], or a reason string."""
    magic = buf[pos]
    if magic == MAGIC_V2:
        if pos + 3 > len(buf):
            return None
        signed = buf[pos + 2] & 0x01
        return 12 + buf[pos + 1] + (13 if signed else 0)
    if magic == MAGIC_V1:
        if pos + 2 > len(buf):
            return None
        return 8 + buf[pos + 1]
    return f"no MAVLink start byte (0x{magic:02x}, expected 0xfd or 0xfe)"


def iter_frames(path):
    """Yield (offset, wall_stamp_us, pymavlink message); raise TlogFormatError on the first bad record."""
    path = Path(path)
    buf = path.read_bytes()
    if not buf:
        raise EmptyLogError(path, "the file has 0 bytes")
    parser = mavutil.mavlink.MAVLink(None)
    parser.robust_parsing = False
    pos, prev_us = 0, None
    while pos < len(buf):
        if pos + 9 > len(buf):
            raise TlogFormatError(path, pos, f"truncated record: {len(buf) - pos} byte(s) left, a record needs at least 9")
        (stamp_us,) = struct.unpack_from(">Q", buf, pos)
        if not STAMP_MIN_US <= stamp_us <= STAMP_MAX_US:
            raise TlogFormatError(path, pos, f"implausible timestamp {stamp_us} µs (not a tlog record)")
        if prev_us is not None and not -STAMP_BACK_MAX_US <= stamp_us - prev_us <= STAMP_FWD_MAX_US:
            raise TlogFormatError(path, pos, f"implausible timestamp: jumps {(stamp_us - prev_us) * 1e-6:.0f} s "
                                             "from the previous record")
        prev_us = stamp_us
        length = _frame_len(buf, pos + 8)
        if isinstance(length, str):
            raise TlogFormatError(path, pos + 8, length)
        if length is None or pos + 8 + length > len(buf):
            raise TlogFormatError(path, pos, f"truncated MAVLink frame: needs {length or 'more'} bytes, "
                                             f"{len(buf) - pos - 8} left")
        frame = bytearray(buf[pos + 8: pos + 8 + length])
        try:
            msg = parser.decode(frame)
        except Exception as e:  # pymavlink raises MAVError (CRC, unknown id, bad length)
            raise TlogFormatError(path, pos + 8, f"undecodable MAVLink frame: {e}") from None
        yield pos, stamp_us, msg
        pos += 8 + length


def read_tlog(path):
    """Decode a tlog into a Flight; raises TlogFormatError / EmptyLogError."""
    rows = {k: [] for k in FIELDS}
    flight = Flight(path=str(path), n_frames=0)
    t_s, last_mode = None, None
    for _offset, _stamp, msg in iter_frames(path):
        flight.n_frames += 1
        mtype = msg.get_type()
        if msg.get_srcSystem() == 255:       # our own GCS traffic (commands, mission upload)
            continue
        if hasattr(msg, "time_boot_ms"):
            t_s = msg.time_boot_ms * 1e-3
        elif mtype in ("SERVO_OUTPUT_RAW", "HOME_POSITION") and getattr(msg, "time_usec", 0):
            t_s = msg.time_usec * 1e-6
        if t_s is None:                      # nothing time-stamped yet
            continue
        if mtype in DERIVED:
            rows[mtype].append((t_s,) + tuple(float(v) for v in DERIVED[mtype](msg)))
        elif mtype in rows:
            rows[mtype].append((t_s,) + tuple(float(getattr(msg, f)) for f in FIELDS[mtype]))
        elif mtype == "MISSION_ITEM_REACHED":
            flight.reached.append((t_s, msg.seq))
        elif mtype == "STATUSTEXT":
            flight.texts.append((t_s, msg.severity, msg.text))
        elif mtype == "HEARTBEAT" and msg.custom_mode != last_mode:
            last_mode = msg.custom_mode
            flight.modes.append((t_s, msg.custom_mode))
    for mtype, r in rows.items():
        if r:
            a = np.asarray(r, dtype=float)
            flight.series[mtype] = {"t": a[:, 0], **{f: a[:, i + 1] for i, f in enumerate(FIELDS[mtype])}}
    if not (flight.has("LOCAL_POSITION_NED") and flight.has("ATTITUDE")):
        raise EmptyLogError(path, f"{flight.n_frames} MAVLink frame(s) but no ATTITUDE and LOCAL_POSITION_NED "
                                  "telemetry to plot")
    _scale_units(flight)
    return flight


def _scale_units(flight):
    """MAVLink integer units to SI; home from HOME_POSITION, else the first GLOBAL_POSITION_INT."""
    s = flight.series
    if "GLOBAL_POSITION_INT" in s:
        g = s["GLOBAL_POSITION_INT"]
        g["lat"], g["lon"], g["alt"], g["relative_alt"] = g["lat"] * 1e-7, g["lon"] * 1e-7, g["alt"] * 1e-3, g["relative_alt"] * 1e-3
    if "HOME_POSITION" in s:
        h = s["HOME_POSITION"]
        flight.home_lat_lon_alt = (h["latitude"][-1] * 1e-7, h["longitude"][-1] * 1e-7, h["altitude"][-1] * 1e-3)
    elif "GLOBAL_POSITION_INT" in s:
        g = s["GLOBAL_POSITION_INT"]
        flight.home_lat_lon_alt = (g["lat"][0], g["lon"][0], g["alt"][0] - g["relative_alt"][0])
    elif "SIM_STATE" in s:
        st = s["SIM_STATE"]
        flight.home_lat_lon_alt = (st["lat"][0], st["lon"][0], st["alt"][0])
    if "SERVO_OUTPUT_RAW" in s:
        # 1000..2000 µs PWM back to the normalised commands [-1, 1] (telemetry.rs servo_output_raw).
        so = s["SERVO_OUTPUT_RAW"]
        for i, name in enumerate(("d_lat", "d_lon", "d_col", "d_yaw"), start=1):
            so[name] = (so[f"servo{i}_raw"] - 1500.0) / 500.0
