"""Fixtures of the end-to-end tests: start the real `akrod` binary on free loopback ports.

The binary is found via $AKROD_BIN (default <repo>/target/release/akrod)."""
import os
import socket
import subprocess
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

REPO = Path(__file__).resolve().parents[2]
AKROD_BIN = os.environ.get("AKROD_BIN", str(REPO / "target" / "release" / "akrod"))


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: a long campaign (e.g. kill -9 x 100): skipped unless selected with -m slow")


def pytest_collection_modifyitems(config, items):
    """Opt-in: tests marked slow run only when `-m` names them."""
    if "slow" in (config.getoption("-m") or ""):
        return
    skip = pytest.mark.skip(reason="slow: run with -m slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


def _ephemeral_range():
    try:
        lo, hi = map(int, open("/proc/sys/net/ipv4/ip_local_port_range").read().split())
        return lo, hi
    except (OSError, ValueError):
        return 32768, 60999


def free_port(kind=socket.SOCK_DGRAM):
    """A loopback port free for `kind` now, for a *client* that must listen first (a MAVSDK or
    MAVProxy `udpin`; akrod's own ports are bound to 0 and read from its ready line:
    `ready_ports`). Chosen below the kernel's ephemeral range: a port bound to 0 and closed
    again is one the kernel hands out to the next client socket before the listener binds it
    ("Address already in use")."""
    import random
    lo, _ = _ephemeral_range()
    for _ in range(200):
        port = random.randint(max(1024, lo - 12000), lo - 1)
        try:
            for k in (socket.SOCK_DGRAM, socket.SOCK_STREAM):
                s = socket.socket(socket.AF_INET, k)
                try:
                    s.bind(("127.0.0.1", port))
                finally:
                    s.close()
            return port
        except OSError:
            continue
    raise RuntimeError("no free loopback port below the ephemeral range")


# A port nobody listens on, for an akrod `udpout` whose telemetry no test reads (discard).
UNHEARD = "udpout:127.0.0.1:9"


def ready_links(line):
    """The links of akrod's ready line, as bound: `... links: udpin:127.0.0.1:40123 tcpin:...`
    (a `udpin`/`tcpin` on port 0 comes back with the port the kernel chose)."""
    return line.rsplit("links: ", 1)[1].split() if "links: " in line else []


def ready_ports(links):
    """The port of each link: bound (udpin, tcpin) or destination (udpout, tcpout); None for serial."""
    out = []
    for e in links:
        kind, _, rest = e.partition(":")
        out.append(int(rest.rsplit(":", 1)[1]) if kind in ("udpin", "tcpin", "udpout", "tcpout") else None)
    return out


def start_akrod(args):
    """Start akrod, wait for its ready line, then keep draining stderr (a full pipe would block it)."""
    import threading
    proc = subprocess.Popen(args, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    # What the start says about the state dir (damaged files, refused values) comes first.
    before = []
    line = proc.stderr.readline()
    while line and "sim ready" not in line:
        before.append(line)
        line = proc.stderr.readline()
    assert "sim ready" in line, f"akrod did not start: {before + [line]!r} rc={proc.poll()}"
    proc.before_ready = before
    proc.links = ready_links(line)
    proc.ports = ready_ports(proc.links)
    proc.log = []
    threading.Thread(target=lambda: [proc.log.append(l) for l in proc.stderr], daemon=True).start()
    return proc


def gcs_connect(port, source_system=255):
    """A pymavlink GCS (compid 190) to an akrod `--gcs udpin:127.0.0.1:PORT` link, after its first
    HEARTBEAT, targeting (1, 1)."""
    m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=source_system, source_component=190)
    # At --speedup 10 the telemetry is ≈ 580 datagrams/s and the default receive buffer holds
    # ≈ 115 of them: a test busy for 0.2 s would lose replies in its own kernel buffer
    # (test_udp_flood.py). Ask for 4 MB (the kernel caps it at net.core.rmem_max).
    m.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 * 1024 * 1024)
    # udpout needs a first packet for the daemon to learn our address.
    m.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=10)
    assert hb is not None, "no heartbeat"
    m.target_system, m.target_component = 1, 1
    return m


def stop_process(proc):
    """Terminate a started process (akrod, sim-plant), killing it after 5 s."""
    if proc and proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


class Daemon:
    """akrod --sim on loopback. Its `udpin` (and `tcpin`) links, and any `--gcs` in `extra` given
    on port 0, are bound by akrod on the first start and read back from the ready line (no port
    picked for akrod to bind: no race with other sockets); a restart binds the same ports again,
    as a GCS expects. `link_ports` holds every link's port, in `--gcs` order."""

    def __init__(self, state_dir, extra=(), speedup=10.0, tcp=False):
        self.gcs = ["udpin:127.0.0.1:0"] + (["tcpin:127.0.0.1:0"] if tcp else [])
        self.tcp = tcp
        self.other = []
        rest = list(extra)
        while rest:
            a = rest.pop(0)
            if a == "--gcs":
                self.gcs.append(rest.pop(0))
            else:
                self.other.append(a)
        self.state_dir = Path(state_dir)
        self.speedup = speedup
        self.link_ports = []
        self.proc = None

    @property
    def port(self):
        return self.link_ports[0] if self.link_ports else None

    @property
    def tcp_port(self):
        return self.link_ports[1] if self.tcp and self.link_ports else None

    @property
    def args(self):
        links = [x for g in self.gcs for x in ("--gcs", g)]
        return [AKROD_BIN, "--sim", *links, "--speedup", str(self.speedup), "--state-dir", str(self.state_dir), *self.other]

    def start(self):
        self.proc = start_akrod(self.args)
        # The links as bound: what a restart binds again.
        self.gcs = self.proc.links
        self.link_ports = self.proc.ports
        return self

    def connect(self, source_system=255, port=None):
        return gcs_connect(port or self.port, source_system)

    def stop(self):
        stop_process(self.proc)

    def alive(self):
        return self.proc.poll() is None


@pytest.fixture
def daemon(tmp_path):
    d = Daemon(tmp_path / "state").start()
    yield d
    d.stop()


def wait_for(m, type, cond=lambda msg: True, timeout=10.0):
    end = time.time() + timeout
    while time.time() < end:
        msg = m.recv_match(type=type, blocking=True, timeout=max(0.01, end - time.time()))
        if msg is not None and cond(msg):
            return msg
    return None


def command(m, cmd, *params, timeout=5.0):
    p = list(params) + [0.0] * (7 - len(params))
    m.mav.command_long_send(getattr(m, "target_system", 1) or 1, getattr(m, "target_component", 1) or 1, cmd, 0, *p)
    return wait_for(m, "COMMAND_ACK", lambda a: a.command == cmd, timeout)


def set_param(m, name, value, param_type=mavutil.mavlink.MAV_PARAM_TYPE_REAL32, timeout=5.0):
    """PARAM_SET `name` to `value` (sent as `param_type`); returns the PARAM_VALUE that echoes
    `name` (the value the table holds: the old one when it refused), or None when none came."""
    m.mav.param_set_send(1, 1, name.encode(), float(value), param_type)
    return wait_for(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout=timeout)


def wait_ready_to_arm(m, timeout=20.0):
    """Waits for a SYS_STATUS with the pre-arm check healthy (what a GCS shows as "ready")."""
    ok = wait_for(m, "SYS_STATUS", lambda s: s.onboard_control_sensors_health & mavutil.mavlink.MAV_SYS_STATUS_PREARM_CHECK, timeout=timeout)
    assert ok is not None, f"not ready to arm within {timeout} s"
    return ok


def take_off(m, alt_m, within_m=0.5, settled=False, timeout=30.0, ready_timeout=20.0):
    """From the ground: ready to arm, GUIDED, arm, NAV_TAKEOFF to alt_m, each ACCEPTED; returns the
    first LOCAL_POSITION_NED within `within_m` below alt_m (and with |vz| < 0.2 m/s if `settled`)."""
    mav = mavutil.mavlink
    wait_ready_to_arm(m, ready_timeout)
    assert command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4).result == mav.MAV_RESULT_ACCEPTED, "GUIDED"
    assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED, "arm"
    assert command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt_m).result == mav.MAV_RESULT_ACCEPTED, "takeoff"
    p = wait_for(m, "LOCAL_POSITION_NED", lambda p: p.z < -(alt_m - within_m) and (not settled or abs(p.vz) < 0.2), timeout=timeout)
    assert p is not None, f"no {'hover' if settled else 'climb'} at {alt_m} m"
    return p


def mission_items(n, home=(47.397742, 8.545594)):
    """A flyable-looking mission: takeoff, a lawnmower of waypoints 20 m apart, land."""
    items = []
    mav = mavutil.mavlink
    items.append((mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, [0, 0, 0, float("nan")], 0, 0, 20.0))
    for i in range(n - 2):
        row, col = divmod(i, 10)
        dn = 20.0 * (1 + (col if row % 2 == 0 else 9 - col))
        de = 20.0 * row
        lat = home[0] + dn / 111320.0
        lon = home[1] + de / (111320.0 * 0.6768)
        items.append((mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, [0, 0, 0, float("nan")], int(lat * 1e7), int(lon * 1e7), 20.0))
    items.append((mav.MAV_CMD_NAV_LAND, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, [0, 0, 0, float("nan")], 0, 0, 0.0))
    return items


def upload(m, items, timeout=30.0, mission_type=0):
    """MAVLink mission upload (vehicle requests each item); returns the MISSION_ACK type."""
    m.mav.mission_count_send(1, 1, len(items), mission_type)
    m.upload_texts = []
    end = time.time() + timeout
    while time.time() < end:
        msg = m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "STATUSTEXT"], blocking=True, timeout=1.0)
        if msg is None:
            continue
        if msg.get_type() == "STATUSTEXT":
            m.upload_texts.append(msg.text)
            continue
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        cmd, frame, p, x, y, z = items[msg.seq]
        m.mav.mission_item_int_send(1, 1, msg.seq, frame, cmd, 0, 1, p[0], p[1], p[2], p[3], x, y, z, mission_type)
    return None


def download(m, timeout=30.0, retry=1.0):
    """Mission download with per-item retries; returns the item tuples."""
    m.mav.mission_request_list_send(1, 1, 0)
    c = wait_for(m, "MISSION_COUNT", timeout=retry)
    end = time.time() + timeout
    while c is None and time.time() < end:
        m.mav.mission_request_list_send(1, 1, 0)
        c = wait_for(m, "MISSION_COUNT", timeout=retry)
    assert c is not None
    out = []
    for seq in range(c.count):
        it = None
        while it is None and time.time() < end:
            m.mav.mission_request_int_send(1, 1, seq, 0)
            it = wait_for(m, "MISSION_ITEM_INT", lambda i: i.seq == seq, timeout=retry)
        assert it is not None, f"item {seq} never came"
        out.append((it.command, it.frame, [it.param1, it.param2, it.param3, it.param4], it.x, it.y, it.z))
    m.mav.mission_ack_send(1, 1, 0, 0)
    return out


def same_items(a, b):
    import math
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if x[0] != y[0] or x[1] != y[1] or x[3] != y[3] or x[4] != y[4] or abs(x[5] - y[5]) > 1e-4:
            return False
        for p, q in zip(x[2], y[2]):
            if not ((math.isnan(p) and math.isnan(q)) or p == q):
                return False
    return True


def keepalive(m, period=0.5):
    """A GCS heartbeat in the background (the daemon's GCS link-loss failsafe watches it)."""
    import threading
    stop = threading.Event()

    def run():
        while not stop.is_set():
            try:
                m.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            except OSError:
                return
            stop.wait(period)

    threading.Thread(target=run, daemon=True).start()
    return stop
