"""The conformance rig: one `akrod --sim` with a link for the client under test and a second link
for a truth recorder of our own (SIM_STATE, HEARTBEAT, STATUSTEXT, SYS_STATUS, MISSION_CURRENT,
HOME_POSITION), and the helpers the scenarios check the flight with (sim time, distances, max
altitude, landed-and-disarmed)."""
import math
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from pymavlink import mavutil

# The e2e tests' own helpers (tests/e2e/conftest.py, imported as `conftest` there too).
from conftest import command, free_port, gcs_connect, keepalive, same_items, start_akrod, stop_process  # noqa: F401,E402

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
DATA = HERE / "data"
AKROD_BIN = os.environ.get("AKROD_BIN", str(REPO / "target" / "release" / "akrod"))
HOME = (47.397742, 8.545594, 488.0)
PY4 = sys.executable
PY3 = str(REPO / ".venv-mavsdk3" / "bin" / "python")
MAVPROXY = str(Path(sys.executable).parent / "mavproxy.py")
MAV = mavutil.mavlink
# The clients' timeouts are wall time. Measured here (2 shared cores): both MAVSDK generations
# upload missions, arm, take off and goto at --speedup 10, 20 and 30 (goto scenario 11.3 / 6.0 /
# 4.9 s wall), with ≈ 1160 datagrams/s at 20 on each link. 20 is the default; scenarios whose client
# streams setpoints or sticks at a wall-clock rate (offboard, manual control) run at 10, so that
# the stream is ≥ 1 Hz in simulated time. The daemon's GCS-loss failsafe runs on wall time.
SPEEDUP = float(os.environ.get("CONFORMANCE_SPEEDUP", "20"))
STREAM_SPEEDUP = min(SPEEDUP, 10.0)

EARTH_R_M = 6378137.0


def ne_m(lat0, lon0, lat, lon):
    """North/east offset in metres of (lat, lon) from (lat0, lon0) (flat earth, fine for < 10 km)."""
    n = math.radians(lat - lat0) * EARTH_R_M
    e = math.radians(lon - lon0) * EARTH_R_M * math.cos(math.radians(lat0))
    return n, e


def offset(lat0, lon0, n_m, e_m):
    """(lat, lon) n_m north and e_m east of (lat0, lon0)."""
    return (lat0 + math.degrees(n_m / EARTH_R_M), lon0 + math.degrees(e_m / (EARTH_R_M * math.cos(math.radians(lat0)))))


def horiz_m(a, b):
    n, e = ne_m(a[0], a[1], b[0], b[1])
    return math.hypot(n, e)


class Truth:
    """Records the daemon's telemetry on its own link; every record carries the simulated time
    (the last `time_boot_ms` seen)."""

    def __init__(self, port, speedup):
        self.speedup = speedup
        self.m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=251, source_component=190)
        self.m.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 * 1024 * 1024)
        self.t_s = 0.0
        self.samples = []   # (t_s, lat, lon, alt_msl, vn, ve, vd)
        self.modes = []     # (t_s, custom_mode, armed)
        self.texts = []     # (t_s, severity, text, chunk id)
        self.sys_status = []  # (t_s, present, enabled, health)
        self.mission_current = []  # (t_s, seq)
        self.reached = []   # (t_s, seq)
        self.home = None
        self.lock = threading.Lock()
        self.stop_ev = threading.Event()
        self._last_hb = 0.0
        self.thread = threading.Thread(target=self._run, daemon=True)

    def start(self):
        self.thread.start()
        assert self.wait(lambda: len(self.samples) > 5 and self.modes, timeout_s=30, wall=True), "truth link: no SIM_STATE/HEARTBEAT"
        return self

    def _run(self):
        while not self.stop_ev.is_set():
            now = time.time()
            if now - self._last_hb > 0.5:
                try:
                    # Our heartbeat tells the daemon where we are. MAV_TYPE_ONBOARD_CONTROLLER, not GCS:
                    # the recorder must not keep the daemon's GCS-link-loss failsafe quiet.
                    self.m.mav.heartbeat_send(MAV.MAV_TYPE_ONBOARD_CONTROLLER, MAV.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                except OSError:
                    return
                self._last_hb = now
            try:
                msg = self.m.recv_match(blocking=True, timeout=0.2)
            except (OSError, ValueError):
                continue
            if msg is None or msg.get_srcSystem() != 1:
                continue
            t = msg.get_type()
            tb = getattr(msg, "time_boot_ms", None)
            if tb is not None and t in ("ATTITUDE", "GLOBAL_POSITION_INT", "SYSTEM_TIME", "LOCAL_POSITION_NED"):
                self.t_s = tb / 1000.0
            with self.lock:
                if t == "SIM_STATE":
                    lat = msg.lat_int / 1e7 if getattr(msg, "lat_int", 0) else msg.lat
                    lon = msg.lon_int / 1e7 if getattr(msg, "lon_int", 0) else msg.lon
                    self.samples.append((self.t_s, lat, lon, msg.alt, msg.vn, msg.ve, msg.vd))
                elif t == "HEARTBEAT" and msg.get_srcComponent() == 1:
                    armed = bool(msg.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED)
                    if not self.modes or self.modes[-1][1:] != (msg.custom_mode, armed):
                        self.modes.append((self.t_s, msg.custom_mode, armed))
                elif t == "STATUSTEXT":
                    # MAVLink 2 chunks a long text (same id, chunk_seq 0, 1, ...): join them.
                    sid = getattr(msg, "id", 0)
                    if sid and getattr(msg, "chunk_seq", 0) > 0 and self.texts and self.texts[-1][3] == sid:
                        tt, sev, txt, _ = self.texts[-1]
                        self.texts[-1] = (tt, sev, txt + msg.text, sid)
                    else:
                        self.texts.append((self.t_s, msg.severity, msg.text, sid))
                elif t == "SYS_STATUS":
                    self.sys_status.append((self.t_s, msg.onboard_control_sensors_present, msg.onboard_control_sensors_enabled,
                                            msg.onboard_control_sensors_health))
                elif t == "MISSION_CURRENT":
                    if not self.mission_current or self.mission_current[-1][1] != msg.seq:
                        self.mission_current.append((self.t_s, msg.seq))
                elif t == "MISSION_ITEM_REACHED":
                    self.reached.append((self.t_s, msg.seq))
                elif t == "HOME_POSITION":
                    self.home = (msg.latitude / 1e7, msg.longitude / 1e7, msg.altitude / 1000.0)

    def close(self):
        self.stop_ev.set()
        self.thread.join(timeout=2)
        self.m.close()

    # ------------------------------------------------------------ queries

    def wait(self, pred, timeout_s, wall=False):
        """Wait until pred() holds; timeout_s is simulated seconds (wall=False) or wall seconds.
        Simulated time is read from the telemetry, so a loaded machine that runs the simulation
        slower than --speedup does not cut a wait short; the wall guard (4× the nominal wall
        time + 10 s) only ends a wait on a daemon that stopped sending."""
        now = time.time()
        wall_end = now + (timeout_s if wall else 4.0 * timeout_s / self.speedup + 10.0)
        sim_end = self.t_s + timeout_s
        while time.time() < wall_end and (wall or self.t_s < sim_end):
            with self.lock:
                ok = pred()
            if ok:
                return True
            time.sleep(0.05)
        with self.lock:
            return bool(pred())

    def wait_sim(self, dt_s):
        t0 = self.t_s
        self.wait(lambda: self.t_s >= t0 + dt_s, dt_s)

    @property
    def origin(self):
        """The first truth sample (on the ground at the start point)."""
        return self.samples[0]

    def rel_alt(self, s):
        return s[3] - self.samples[0][3]

    def since(self, t0=0.0, t1=float("inf")):
        with self.lock:
            return [s for s in self.samples if t0 <= s[0] <= t1]

    def max_rel_alt(self, t0=0.0, t1=float("inf")):
        return max((self.rel_alt(s) for s in self.since(t0, t1)), default=float("nan"))

    def closest(self, lat, lon, t0=0.0, t1=float("inf"), alt_rel=None):
        """Closest horizontal approach (m) to (lat, lon) (3-D when alt_rel is given)."""
        best = float("inf")
        for s in self.since(t0, t1):
            d = horiz_m((lat, lon), s[1:3])
            if alt_rel is not None:
                d = math.hypot(d, self.rel_alt(s) - alt_rel)
            best = min(best, d)
        return best

    def armed(self):
        return bool(self.modes) and self.modes[-1][2]

    def ever_armed(self):
        return any(m[2] for m in self.modes)

    def speed_h(self, s):
        return math.hypot(s[4], s[5])

    def landed_disarmed(self, timeout_s=120.0):
        """Waits (sim time) for disarmed after having been armed and for the truth to be at rest
        on the ground; returns the final sample."""
        ok = self.wait(lambda: self.ever_armed() and not self.armed(), timeout_s)
        if not ok:
            return None
        self.wait_sim(1.0)
        s = self.samples[-1]
        return s if abs(self.rel_alt(s)) < 1.0 and math.hypot(self.speed_h(s), s[6]) < 0.5 else None

    def text_matching(self, *words, t0=0.0):
        with self.lock:
            for t, sev, txt, _ in self.texts:
                if t >= t0 and all(w.lower() in txt.lower() for w in words):
                    return txt
        return None

    def summary(self, n=12):
        """The last STATUSTEXTs and modes, for failure messages."""
        with self.lock:
            texts = [f"{t:.1f}s {txt}" for t, _, txt, _ in self.texts[-n:]]
            modes = [f"{t:.1f}s mode {m} {'armed' if a else 'disarmed'}" for t, m, a in self.modes[-6:]]
            last = self.samples[-1] if self.samples else None
            current = [f"{t:.1f}s #{seq}" for t, seq in self.mission_current[-6:]]
        pos = f"last truth t={last[0]:.1f}s alt_rel={self.rel_alt(last):.1f} m" if last else ""
        return f"{pos}; modes: {modes}; mission current: {current}; texts: {texts}"


class Rig:
    """akrod --sim with a client link and a truth link.

    client_link: 'udpout' (the daemon sends to a client listening udpin, as MAVSDK and MAVProxy
    do) or 'udpin' (the client is a pymavlink udpout socket)."""

    def __init__(self, tmp_path, client_link="udpout", speedup=SPEEDUP, extra=()):
        self.tmp = Path(tmp_path)
        self.speedup = speedup
        # A client that listens (akrod `udpout` to it: MAVSDK, MAVProxy) needs its port chosen
        # first; akrod's own `udpin` ports are bound to 0 and read back from the ready line.
        self.port = free_port() if client_link == "udpout" else 0
        self.truth_port = 0
        self.state_dir = self.tmp / "state"
        self.args = [AKROD_BIN, "--sim", "--gcs", f"{client_link}:127.0.0.1:{self.port}", "--gcs", f"udpin:127.0.0.1:{self.truth_port}",
                     "--speedup", str(speedup), "--state-dir", str(self.state_dir)] + list(extra)
        self.proc = None
        self.truth = None
        self.log = []
        self.children = []

    def start(self):
        self.proc = start_akrod(self.args)
        self.port, self.truth_port = self.proc.ports[0], self.proc.ports[1]
        self.log = self.proc.log
        try:
            self.truth = Truth(self.truth_port, self.speedup).start()
        except BaseException:
            self.stop()
            raise
        return self

    def stop(self):
        """Ends the clients registered in self.children (e.g. MAVProxy), the recorder, the daemon."""
        for c in self.children:
            try:
                c.close(force=True)
            except Exception:  # already gone
                pass
        self.children = []
        if self.truth:
            self.truth.close()
            self.truth = None
        stop_process(self.proc)

    def connect(self, source_system=255):
        """A pymavlink GCS on the client link (client_link='udpin')."""
        return gcs_connect(self.port, source_system)


def run_client(python, args, timeout_s):
    """Run a client script (its own process group, so a 3.x mavsdk_server child dies with it);
    returns (rc, output)."""
    p = subprocess.Popen([python] + args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        out, _ = p.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, 9)
        out, _ = p.communicate()
        return None, out + f"\n[client still running after {timeout_s} s wall: killed]"
    finally:
        try:
            os.killpg(p.pid, 9)
        except ProcessLookupError:
            pass
    return p.returncode, out


def read_wpl(path):
    """A QGC WPL 110 file → list of (seq, current, frame, command, p1..p4, x, y, z, autocontinue)."""
    rows = []
    for line in Path(path).read_text().splitlines()[1:]:
        if not line.strip():
            continue
        f = line.split("\t") if "\t" in line else line.split()
        rows.append((int(f[0]), int(f[1]), int(f[2]), int(f[3]), *map(float, f[4:11]), int(float(f[11]))))
    return rows


def upload(m, items, mission_type=0, timeout=30.0):
    """MAVLink mission upload of (cmd, frame, [p1..p4], x, y, z) items (the vehicle requests each);
    returns the MISSION_ACK type, or None when none came."""
    m.mav.mission_count_send(1, 1, len(items), mission_type)
    end = time.time() + timeout
    while time.time() < end:
        msg = m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True, timeout=1.0)
        if msg is None or getattr(msg, "mission_type", 0) != mission_type:
            continue
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        cmd, frame, p, x, y, z = items[msg.seq]
        m.mav.mission_item_int_send(1, 1, msg.seq, frame, cmd, 0, 1, p[0], p[1], p[2], p[3], x, y, z, mission_type)
    return None


def download(m, mission_type=0, timeout=30.0, retry=1.0):
    """Mission download (with retries) → list of (cmd, frame, [p1..p4], x, y, z)."""
    end = time.time() + timeout
    c = None
    while c is None and time.time() < end:
        m.mav.mission_request_list_send(1, 1, mission_type)
        c = m.recv_match(type="MISSION_COUNT", blocking=True, timeout=retry)
        if c is not None and getattr(c, "mission_type", 0) != mission_type:
            c = None
    assert c is not None, f"no MISSION_COUNT for mission type {mission_type}"
    out = []
    for seq in range(c.count):
        it = None
        while it is None and time.time() < end:
            m.mav.mission_request_int_send(1, 1, seq, mission_type)
            it = m.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=retry)
            if it is not None and (it.seq != seq or getattr(it, "mission_type", 0) != mission_type):
                it = None
        assert it is not None, f"item {seq} of mission type {mission_type} never came"
        out.append((it.command, it.frame, [it.param1, it.param2, it.param3, it.param4], it.x, it.y, it.z))
    m.mav.mission_ack_send(1, 1, 0, mission_type)
    return out


def arm_when_ready(m, truth, tries=60):
    """Arm, again while the pre-arm checks refuse (what a GCS user does); True when armed."""
    for _ in range(tries):
        a = command(m, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        if a is not None and a.result == MAV.MAV_RESULT_ACCEPTED:
            return True
        time.sleep(0.5)
    return False


def ll_int(p):
    return int(round(p[0] * 1e7)), int(round(p[1] * 1e7))


def set_param(m, name, value, timeout=5.0):
    """What a GCS does: read the parameter (for its type), PARAM_SET with that type, wait for the
    PARAM_VALUE echo. Returns None on success, else the reason."""
    def value_of(timeout_s):
        end = time.time() + timeout_s
        while time.time() < end:
            pv = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
            if pv is not None and pv.param_id == name:
                return pv
        return None
    m.mav.param_request_read_send(1, 1, name.encode(), -1)
    pv = value_of(timeout)
    if pv is None:
        return f"parameter {name} not found (no PARAM_VALUE)"
    m.mav.param_set_send(1, 1, name.encode(), float(value), pv.param_type)
    end = time.time() + timeout
    while time.time() < end:
        pv = value_of(end - time.time())
        if pv is not None and abs(pv.param_value - value) < 1e-6:
            return None
    return f"parameter {name}: set to {value} not echoed"
