"""Identification flight programme for any akrod (pymavlink). It only drives the daemon; the
data are the daemon's own tlog (<state-dir>/logs/*.tlog).

Programme: takeoff to --alt; hover chirps on each axis (roll, pitch, yaw, heave); for each speed of
--speeds a forward leg and a sideways leg (nose 90° off the track) with a roll and a pitch chirp
once the speed is steady; steady legs forward, backward and sideways at each speed for the tilt
law (the steady part of each leg before its chirps, plus backward legs); back home and land.
Chirps are started with COMMAND_LONG MAV_CMD_USER_1 (31010: p1 1 start, p2 channel 1 δlat, 2 δlon,
3 δcol, 4 δyaw, p3 amplitude) after setting ID_W0, ID_W1, ID_T1. Times are the vehicle's clock
(time_boot_ms), so the script works at any --speedup."""
import math
import sys
import time

MAV_CMD_IDENT_CHIRP = 31010
CHANNEL = {"roll": 1, "pitch": 2, "heave": 3, "yaw": 4}
# amplitude, ω0, ω1 [rad/s]: the sweep covers each axis's resonance (NOTES §1) while the rate
# stays well below the gyro limit 2.12 rad/s
BANDS = {"roll": (0.05, 2.0, 60.0), "pitch": (0.05, 1.0, 40.0), "yaw": (0.04, 1.0, 30.0), "heave": (0.04, 0.5, 30.0)}
LAT0, LON0 = 47.397742, 8.545594


class FlightError(RuntimeError):
    pass


def add_arguments(ap):
    ap.add_argument("--connect", required=True, help="pymavlink connection string, e.g. udpin:0.0.0.0:14550")
    ap.add_argument("--t1", type=float, default=15.0, help="up-sweep time t1 [s] (the chirp lasts 2·t1)")
    ap.add_argument("--alt", type=float, default=25.0, help="flight altitude above home [m]")
    ap.add_argument("--speeds", type=float, nargs="*", default=[5.0, 10.0, 15.0], help="leg speeds [m/s]")
    ap.add_argument("--sideways-speeds", type=float, nargs="*", default=[5.0, 10.0],
                    help="speeds of the sideways legs (at 15 m/s sideways the tilt is ≈ 0.75 rad and the "
                         "simulated helicopter does not settle within the leg)")
    ap.add_argument("--hover-axes", nargs="*", default=["roll", "pitch", "yaw", "heave"], choices=list(BANDS),
                    help="axes chirped in hover")
    ap.add_argument("--leg-axes", nargs="*", default=["roll", "pitch"], choices=list(BANDS),
                    help="axes chirped on the forward and sideways legs (the k gains need roll and pitch)")
    ap.add_argument("--no-backward", action="store_true", help="skip the backward steady legs")
    ap.add_argument("--timeout", type=float, default=3600.0, help="wall-clock limit [s]")


class Vehicle:
    """Thin pymavlink wrapper that tracks the vehicle clock and state."""

    def __init__(self, conn_str, wall_timeout_s):
        from pymavlink import mavutil
        self.mavutil = mavutil
        self.m = mavutil.mavlink_connection(conn_str, source_system=255, source_component=190)
        if hasattr(self.m, "port") and hasattr(self.m.port, "setsockopt"):
            # UDP: telemetry at a high --speedup outruns the default 208 kB receive buffer in a
            # fraction of a second of not reading (docs/akrod.md "Telemetry at high --speedup").
            import socket
            self.m.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 * 1024 * 1024)
        self.deadline = time.time() + wall_timeout_s
        self.t_s, self.speed, self.alt, self.seq, self.armed, self.pos = 0.0, 0.0, 0.0, -1, False, (0.0, 0.0, 0.0)
        self.texts = []
        self._hb = 0.0
        self.m.mav.heartbeat_send(6, 8, 0, 0, 0)
        if self.m.wait_heartbeat(timeout=15) is None:
            raise FlightError(f"no heartbeat on {conn_str}")
        self.m.target_system, self.m.target_component = self.m.target_system or 1, 1

    def pump(self, timeout=0.2):
        if time.time() > self.deadline:
            raise FlightError("wall-clock timeout")
        if time.time() - self._hb > 0.5:
            self.m.mav.heartbeat_send(6, 8, 0, 0, 0)
            self._hb = time.time()
        msg = self.m.recv_match(blocking=True, timeout=timeout)
        if msg is None:
            return None
        t = msg.get_type()
        if hasattr(msg, "time_boot_ms") and msg.get_srcSystem() == self.m.target_system:
            self.t_s = max(self.t_s, msg.time_boot_ms * 1e-3)
        if t == "LOCAL_POSITION_NED":
            self.speed = math.hypot(msg.vx, msg.vy)
            self.alt = -msg.z
            self.pos = (msg.x, msg.y, msg.z)
        elif t == "MISSION_CURRENT":
            self.seq = msg.seq
        elif t == "HEARTBEAT" and msg.get_srcSystem() == self.m.target_system:
            self.armed = bool(msg.base_mode & 0x80)
        elif t == "STATUSTEXT":
            self.texts.append(msg.text)
            print(f"  [{self.t_s:7.1f} s] {msg.text}", flush=True)
        return msg

    def wait(self, cond, what, vehicle_s=None):
        t_end = None if vehicle_s is None else self.t_s + vehicle_s
        while not cond():
            self.pump()
            if t_end is not None and self.t_s > t_end:
                raise FlightError(f"timeout waiting for {what}")

    def sleep(self, vehicle_s):
        t_end = self.t_s + vehicle_s
        self.wait(lambda: self.t_s >= t_end, "time")

    def command(self, cmd, *p, timeout_s=5.0):
        p = list(p) + [0.0] * (7 - len(p))
        self.m.mav.command_long_send(self.m.target_system, 1, cmd, 0, *p)
        end = time.time() + timeout_s
        while time.time() < end:
            msg = self.pump()
            if msg is not None and msg.get_type() == "COMMAND_ACK" and msg.command == cmd:
                if msg.result != 0:
                    raise FlightError(f"command {cmd} refused (result {msg.result}): {self.texts[-3:]}")
                return
        raise FlightError(f"no COMMAND_ACK for {cmd}")

    def set_param(self, name, value, timeout_s=5.0):
        self.m.mav.param_set_send(self.m.target_system, 1, name.encode(), float(value), 9)
        end = time.time() + timeout_s
        while time.time() < end:
            msg = self.pump()
            if msg is not None and msg.get_type() == "PARAM_VALUE" and msg.param_id.rstrip("\x00") == name:
                if abs(msg.param_value - value) > 1e-4 * max(1.0, abs(value)):
                    raise FlightError(f"parameter {name}={value} refused (is {msg.param_value})")
                return
        raise FlightError(f"no PARAM_VALUE for {name}")

    def chirp(self, axis, t1_s):
        amp, w0, w1 = BANDS[axis]
        self.set_param("ID_W0", w0)
        self.set_param("ID_W1", w1)
        self.set_param("ID_T1", t1_s)
        t0 = self.t_s
        print(f"  [{t0:7.1f} s] chirp {axis}: A={amp} ω {w0}..{w1} rad/s, 2·t1 = {2 * t1_s:.0f} s", flush=True)
        n_texts = len(self.texts)
        self.command(MAV_CMD_IDENT_CHIRP, 1, CHANNEL[axis], amp)
        # akrod announces the end: "ident: done d_lat" or "ident: aborted d_lat: <reason>"
        end = lambda: any(t.startswith(("ident: done", "ident: aborted")) for t in self.texts[n_texts:])
        try:
            self.wait(end, f"the end of the {axis} sweep", vehicle_s=2 * t1_s + 10.0)
        except FlightError:
            self.command(MAV_CMD_IDENT_CHIRP, 0)
            raise
        ok = any(t.startswith("ident: done") for t in self.texts[n_texts:])
        self.sleep(2.0)                         # let the response decay before the next chirp
        return ok


def _ll(n, e):
    return (int(round((LAT0 + n / 111320.0) * 1e7)), int(round((LON0 + e / (111320.0 * math.cos(math.radians(LAT0)))) * 1e7)))


def plan(a):
    """Mission items (cmd, frame, p1..p4, lat, lon, alt) and per item the leg description."""
    rel, mis, nan = 3, 2, float("nan")
    hover_s = len(a.hover_axes) * (2 * a.t1 + 3.0 + 2.0) + 20.0
    items = [(22, rel, [0, 0, 0, nan], 0, 0, a.alt), (19, rel, [hover_s, 0, 0, 0.0], 0, 0, a.alt)]
    legs = {1: ("hover", 0.0, a.hover_axes)}
    north = 0.0
    side = a.sideways_speeds
    runs = [("forward", s, 0.0) for s in a.speeds] + [("sideways", s, 90.0) for s in side]
    if not a.no_backward:
        runs += [("backward", s, 180.0) for s in a.speeds]
    for kind, speed, rel_heading in runs:
        axes = a.leg_axes if kind != "backward" else []
        dur = 25.0 + 8.0 + len(axes) * (2 * a.t1 + 3.0 + 2.0) + 10.0
        length = speed * dur
        direction = 1.0 if north <= 0 else -1.0        # alternate north/south of home
        north_new = north + direction * length
        track = 0.0 if direction > 0 else 180.0
        heading = (track + rel_heading) % 360.0
        items.append((178, mis, [0, speed, -1, 0], 0, 0, 0.0))
        items.append((16, rel, [0, 0, 0, heading], *_ll(north_new, 0.0), a.alt))
        legs[len(items) - 1] = (kind, speed, axes)
        north = north_new
    items.append((178, mis, [0, 5.0, -1, 0], 0, 0, 0.0))
    if abs(north) > 20.0:                       # back home unless the last leg ended there
        items.append((16, rel, [0, 0, 0, nan], *_ll(0.0, 0.0), a.alt))
    items.append((21, rel, [0, 0, 0, nan], 0, 0, 0.0))          # land here (home)
    return items, legs


def upload(v, items, timeout_s=30.0):
    mav = v.mavutil.mavlink
    v.m.mav.mission_count_send(v.m.target_system, 1, len(items), 0)
    end = time.time() + timeout_s
    while time.time() < end:
        msg = v.pump()
        if msg is None:
            continue
        t = msg.get_type()
        if t in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            cmd, frame, p, lat, lon, alt = items[msg.seq]
            v.m.mav.mission_item_int_send(v.m.target_system, 1, msg.seq, frame, cmd, 0, 1, *p, lat, lon, alt, 0)
        elif t == "MISSION_ACK":
            if msg.type != mav.MAV_MISSION_ACCEPTED:
                raise FlightError(f"mission refused (ack {msg.type}): {v.texts[-3:]}")
            return
    raise FlightError("mission upload timed out")


def fly(a):
    v = Vehicle(a.connect, a.timeout)
    items, legs = plan(a)
    v.set_param("LOG_IDENT", 1)            # 50 Hz identification data also in steady flight (tilt law)
    upload(v, items)
    mode = v.m.mode_mapping().get("AUTO", 3) if v.m.mode_mapping() else 3
    v.m.mav.set_mode_send(v.m.target_system, 1, mode)
    v.sleep(1.0)
    arm_until = v.t_s + 60.0                # the pre-arm checks pass once the EKF has converged
    while True:
        try:
            v.command(400, 1)                  # arm
            break
        except FlightError:
            if v.t_s > arm_until:
                raise
            v.sleep(1.0)
    v.command(300, 0, 0)                   # MISSION_START
    done, missed = set(), []
    while True:
        v.pump()
        if v.seq == len(items) - 1 and not v.armed:
            break
        if v.seq in legs and v.seq not in done:
            kind, speed, axes = legs[v.seq]
            done.add(v.seq)
            seq = v.seq
            if kind == "hover":
                print(f"  [{v.t_s:7.1f} s] hover at {v.alt:.1f} m", flush=True)
                v.sleep(5.0)
            else:
                print(f"  [{v.t_s:7.1f} s] {kind} leg at {speed} m/s", flush=True)
                stable_since = None

                def steady():
                    nonlocal stable_since
                    if abs(v.speed - speed) < 0.3:
                        stable_since = stable_since if stable_since is not None else v.t_s
                    else:
                        stable_since = None
                    return stable_since is not None and v.t_s - stable_since > 3.0
                v.wait(lambda: steady() or v.seq != seq, f"{speed} m/s on the {kind} leg")
                v.sleep(8.0)                  # steady flight for the tilt law
            for ax in axes:
                if v.seq != seq:
                    print(f"  leg {seq} ended before the {ax} chirp", flush=True)
                    missed.append(f"{kind} {speed:g} m/s {ax}")
                    break
                if not v.chirp(ax, a.t1):
                    missed.append(f"{kind} {speed:g} m/s {ax} (aborted)")
    v.set_param("LOG_IDENT", 0)
    print(f"  [{v.t_s:7.1f} s] landed", flush=True)
    if missed:
        print(f"  chirps not flown: {', '.join(missed)}", flush=True)
    return 0


def run(a):
    try:
        return fly(a)
    except FlightError as e:
        print(f"sysid fly: {e}", file=sys.stderr)
        return 1
