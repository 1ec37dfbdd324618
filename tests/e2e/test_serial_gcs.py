"""Issue 7 over a telemetry radio: `akrod --sim --gcs serial:PATH:57600` next to a UDP GCS.

The radio is a socat pseudo-terminal pair (`link=` gives both ends fixed paths, so it can be
unplugged and plugged in again at the same path). A pty has no baud rate, so the ground end
(`Radio`) reads no faster than a 57600-baud 8N1 line carries (57600 / 10 = 5760 B/s) and writes
no faster either: what the daemon offers beyond that piles up in the pty buffers exactly as it
would in a radio's, and shows up as command latency.

Binary: $AKROD_BIN (default <repo>/target/release/akrod). Skipped only if socat is missing."""
import math
import os
import queue
import random
import re
import select
import shutil
import subprocess
import threading
import time

import pytest
from pymavlink import mavutil

from conftest import Daemon, command, download, keepalive, mission_items, same_items, upload, wait_for
from test_board import drain
from conftest import stop_process as stop

# Line rates per wall second and ACKs within 0.5 s wall: alone under xdist (conftest.py at the top).
pytestmark = pytest.mark.serial

mav = mavutil.mavlink
BAUD = 57600
LINE_B_S = BAUD / 10.0       # 8N1: ten bits a byte
SPEEDUP = 10
CHUNK = 64                   # bytes the ground radio takes off the pty at a time (11 ms of line)
ACK_LIMIT_S = 0.5            # the brief: COMMAND_ACK within 0.5 s wall while telemetry streams


@pytest.fixture
def needs_socat():
    if shutil.which("socat") is None:
        pytest.skip("socat is not installed (apt-get install socat): no pseudo-terminal pair for the radio")


# ---- the radio ---------------------------------------------------------------------------------

def plug(tmp_path):
    """socat pty pair with fixed paths (daemon end, ground end); returns (proc, daemon_path, ground_path)."""
    air, ground = str(tmp_path / "tty_air"), str(tmp_path / "tty_ground")
    proc = subprocess.Popen(["socat", "-d", "-d", f"pty,raw,echo=0,link={air}", f"pty,raw,echo=0,link={ground}"],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    lines = []
    end = time.time() + 5
    while time.time() < end:
        line = proc.stderr.readline()
        lines.append(line)
        if not line or "starting data transfer loop" in line:
            break
    assert os.path.exists(air) and os.path.exists(ground), f"socat made no pty pair: {lines!r} rc={proc.poll()}"
    drain(proc)
    return proc, air, ground


class Radio:
    """The ground end of the radio, with the `.mav` / `.recv_match` face of a pymavlink connection
    so that conftest's upload/download/command/wait_for work over it. A reader thread takes bytes
    off the pty at LINE_B_S at most, parses them and time-stamps every message on arrival."""

    def __init__(self, path, source_system=255):
        self.fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
        self.mav = mav.MAVLink(self, srcSystem=source_system, srcComponent=190)
        self.rx = mav.MAVLink(None)
        self.rx.robust_parsing = True
        self.inbox = queue.Queue()
        self.bytes_in = 0
        self.log = []                 # (arrival wall s, type, frame length) of everything received
        self.target_system, self.target_component = 1, 1
        self.tx_lock = threading.Lock()
        self.line_free = 0.0
        self.closed = threading.Event()
        threading.Thread(target=self._read, daemon=True).start()

    # pymavlink's MAVLink.send() writes the packed frame here. Paced to the line rate: a frame
    # waits for the line to be free, takes len / LINE_B_S to cross it and only then reaches the
    # daemon's end (a pty delivers at once); `line_free` is when the line is free again.
    def write(self, buf):
        with self.tx_lock:
            start = max(self.line_free, time.time())
            self.line_free = start + len(buf) / LINE_B_S
            wait = self.line_free - time.time()
            if wait > 0:
                time.sleep(wait)
            os.write(self.fd, bytes(buf))

    def _read(self):
        # The air-to-ground line: a chunk of up to CHUNK bytes takes len / LINE_B_S to cross it;
        # what the daemon sends meanwhile waits in the pty, as in a radio's buffer. The line is
        # busy without a break while bytes wait (the last read was a full chunk); otherwise the
        # next bytes came after the last read.
        rx_free, t_read, full = 0.0, 0.0, False
        while not self.closed.is_set():
            try:
                ready, _, _ = select.select([self.fd], [], [], 0.1)
                if not ready:
                    continue
                data = os.read(self.fd, CHUNK)
            except OSError:
                return
            if not data:
                return
            start = rx_free if full else max(rx_free, t_read)
            t_read, full = time.time(), len(data) == CHUNK
            rx_free = max(start, t_read - 1.0) + len(data) / LINE_B_S
            wait = rx_free - time.time()
            if wait > 0:
                time.sleep(wait)
            self.bytes_in += len(data)
            now = time.time()
            for msg in self.rx.parse_buffer(data) or []:
                self.log.append((now, msg.get_type(), len(msg.get_msgbuf())))
                self.inbox.put((now, msg))

    def recv_timed(self, types=None, timeout=1.0):
        """Next message (of the given types) with its arrival time, or (None, None)."""
        if isinstance(types, str):
            types = [types]
        end = time.time() + timeout
        while True:
            try:
                t, msg = self.inbox.get(timeout=max(0.0, end - time.time()))
            except queue.Empty:
                return None, None
            if types is None or msg.get_type() in types:
                return t, msg

    def recv_match(self, type=None, blocking=True, timeout=1.0):
        return self.recv_timed(type, timeout if blocking else 0.0)[1]

    def drain_inbox(self):
        while not self.inbox.empty():
            self.inbox.get_nowait()

    def close(self):
        self.closed.set()
        try:
            os.close(self.fd)
        except OSError:
            pass


@pytest.fixture
def rig(tmp_path, needs_socat):
    """akrod with a UDP GCS and the radio; yields (daemon, udp connection, radio, replug state)."""
    socat, air, ground = plug(tmp_path)
    d = Daemon(tmp_path / "state", extra=["--gcs", f"serial:{air}:{BAUD}"], speedup=SPEEDUP).start()
    state = {"socat": socat, "tmp": tmp_path, "air": air, "ground": ground}
    radio = Radio(ground)
    stop_ka = None
    try:
        udp = d.connect()
        stop_ka = keepalive(udp)
        yield d, udp, radio, state
    finally:
        if stop_ka is not None:
            stop_ka.set()
        radio.close()
        d.stop()
        stop(state["socat"])


def radio_heartbeat(radio):
    radio.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def vehicle_heartbeat(m, timeout=5.0):
    return wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == 1, timeout)


def flush(m):
    while m.recv_match(blocking=False) is not None:
        pass


def pct(xs, p):
    s = sorted(xs)
    return s[min(len(s) - 1, int(math.ceil(p / 100.0 * len(s))) - 1)]


# ---- tests -------------------------------------------------------------------------------------

@pytest.mark.timeout(60)
def test_radio_and_udp_both_see_the_vehicle_and_routes_between_them(rig):
    d, udp, radio, _ = rig
    radio_heartbeat(radio)
    for name, m in (("radio", radio), ("udp", udp)):
        hb = vehicle_heartbeat(m)
        assert hb is not None and hb.type == mav.MAV_TYPE_HELICOPTER, (name, hb)
        for t in ("ATTITUDE", "GLOBAL_POSITION_INT", "SYS_STATUS"):
            assert wait_for(m, t, timeout=3.0) is not None, f"{name}: no {t}"

    # PARAM_SET over the radio: PARAM_VALUE with the new value on both links.
    radio.mav.param_set_send(1, 1, b"LIM_CLIMB", 3.5, mav.MAV_PARAM_TYPE_REAL32)
    is_new = lambda p: p.param_id == "LIM_CLIMB" and abs(p.param_value - 3.5) < 1e-6
    assert wait_for(radio, "PARAM_VALUE", is_new, timeout=3.0) is not None, "radio: no PARAM_VALUE"
    assert wait_for(udp, "PARAM_VALUE", is_new, timeout=3.0) is not None, "udp: no PARAM_VALUE after a set over the radio"

    # A mission uploaded over the radio downloads identically over UDP.
    items = mission_items(50)
    t = time.time()
    assert upload(radio, items) == mav.MAV_MISSION_ACCEPTED, getattr(radio, "upload_texts", None)
    t_up = time.time() - t
    # At --speedup 10 the UDP GCS gets ≈ 700 datagrams/s: the 0.3 s it was not read during the
    # upload overflow its socket buffer, which would swallow the MISSION_COUNT. A GCS reads on.
    flush(udp)
    t = time.time()
    got = download(udp)
    t_down = time.time() - t
    print(f"mission of {len(items)} items: upload over the radio {t_up:.2f} s, download over UDP {t_down:.2f} s")
    assert same_items(items, got), got
    assert d.alive()


@pytest.mark.timeout(60)
def test_default_telemetry_fits_57600_and_commands_ack_within_half_a_second(rig):
    d, udp, radio, _ = rig
    radio_heartbeat(radio)
    assert vehicle_heartbeat(radio) is not None
    time.sleep(4.0)                               # telemetry streams; a backlog would build up now
    t0, b0, n0 = time.time(), radio.bytes_in, len(radio.log)
    time.sleep(4.0)
    dt = time.time() - t0
    rate = (radio.bytes_in - b0) / dt
    window = radio.log[n0:]
    per_type = {}
    for _, typ, n in window:
        c, b = per_type.get(typ, (0, 0))
        per_type[typ] = (c + 1, b + n)
    print(f"radio at {BAUD} baud: {rate:.0f} B/s received of {LINE_B_S:.0f} B/s ({100 * rate / LINE_B_S:.0f} %), speedup {SPEEDUP}")
    print("  " + ", ".join(f"{k} {c / dt:.1f}/s" for k, (c, b) in sorted(per_type.items(), key=lambda kv: -kv[1][1])))

    # Commands while telemetry streams: REQUEST_MESSAGE(AUTOPILOT_VERSION) answered with an ACK.
    lat = []
    for i in range(20):
        radio.drain_inbox()
        t_sent = time.time()              # handed to the ground radio; the ACK's last byte has arrived at t
        radio.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, i, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        end = t_sent + 2.0
        t_ack = None
        while time.time() < end:
            t, a = radio.recv_timed("COMMAND_ACK", timeout=end - time.time())
            if a is not None and a.command == mav.MAV_CMD_REQUEST_MESSAGE:
                assert a.result == mav.MAV_RESULT_ACCEPTED, a
                t_ack = t
                break
        lat.append(math.inf if t_ack is None else t_ack - t_sent)
        if sum(map(math.isinf, lat)) >= 3:
            break                         # no point waiting out the rest
        time.sleep(0.1)
    print(f"COMMAND_ACK over the radio: p50 {1000 * pct(lat, 50):.0f} ms, p99 {1000 * pct(lat, 99):.0f} ms, max {1000 * max(lat):.0f} ms ({len(lat)} commands)")
    assert max(lat) < ACK_LIMIT_S, lat
    # It fits: the line is not saturated, and the usual set still arrives.
    assert rate < 0.9 * LINE_B_S, rate
    for t in ("HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT", "SYS_STATUS"):
        assert per_type.get(t, (0, 0))[0] > 0, f"no {t} in the window"
    assert vehicle_heartbeat(udp) is not None and d.alive()


@pytest.mark.timeout(60)
def test_garbage_on_the_radio_is_survived(rig):
    d, udp, radio, _ = rig
    radio_heartbeat(radio)
    assert vehicle_heartbeat(radio) is not None
    rng = random.Random(7)
    good = radio.mav.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(radio.mav)
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0x5A
    injected = {"random_bytes": 0, "bad_crc_frames": 0, "truncated_frames": 0, "start_bytes": 0}
    t0 = time.time()
    udp_hb0 = []
    stop_watch = threading.Event()

    def watch_udp():
        while not stop_watch.is_set():
            if vehicle_heartbeat(udp, timeout=0.5) is not None:
                udp_hb0.append(time.time())

    watcher = threading.Thread(target=watch_udp, daemon=True)
    watcher.start()
    # ≈ 3 s of a noisy line: random bursts, stray start bytes, corrupt and cut frames.
    for _ in range(60):
        burst = bytes(rng.randrange(256) for _ in range(rng.randrange(50, 200)))
        radio.write(burst)
        injected["random_bytes"] += len(burst)
        radio.write(bytes([0xFD, 0xFE] * 4))
        injected["start_bytes"] += 8
        radio.write(bytes(bad_crc))
        injected["bad_crc_frames"] += 1
        radio.write(good[: rng.randrange(3, len(good) - 1)])
        injected["truncated_frames"] += 1
    noisy_s = time.time() - t0
    # Heartbeats seen on the radio link during the noise.
    radio_hb = sum(1 for t, typ, _ in radio.log if typ == "HEARTBEAT" and t >= t0)
    # The link still works: a PARAM_SET and a command over the radio.
    radio.mav.param_set_send(1, 1, b"LIM_VZ", 1.5, mav.MAV_PARAM_TYPE_REAL32)
    pv = wait_for(radio, "PARAM_VALUE", lambda p: p.param_id == "LIM_VZ", timeout=3.0)
    ack = command(radio, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, timeout=3.0)
    stop_watch.set()
    watcher.join()
    # The daemon's own count of the noise (a warning at most once a second, on the next bytes).
    time.sleep(1.1)
    radio_heartbeat(radio)
    noise = None
    end = time.time() + 3.0
    while noise is None and time.time() < end:
        hits = [re.search(r"line noise: (\d+) bytes skipped, (\d+) corrupt frames, (\d+) frames good", l) for l in d.proc.log]
        hits = [h for h in hits if h]
        noise = tuple(map(int, hits[-1].groups())) if hits else None
        time.sleep(0.1)
    udp_rate = len([t for t in udp_hb0 if t0 <= t <= t0 + noisy_s]) / noisy_s
    print(f"garbage over {noisy_s:.1f} s: {injected}; vehicle heartbeats during it: radio {radio_hb}, "
          f"UDP {udp_rate:.1f}/s (speedup {SPEEDUP}); after: PARAM_VALUE {pv is not None}, COMMAND_ACK result {None if ack is None else ack.result}; daemon counted (skipped bytes, corrupt frames, good frames): {noise}")
    assert d.alive()
    assert noise is not None, "the daemon reported no line noise"
    assert noise[0] >= injected["random_bytes"] and noise[1] >= injected["bad_crc_frames"], (noise, injected)
    # Heartbeats are 1 Hz in simulated time; how fast that runs in wall time depends on the
    # machine's load, so the clean UDP link over the same window is the yardstick.
    udp_hb = udp_rate * noisy_s
    assert udp_hb >= 3, udp_hb
    assert radio_hb >= 0.5 * udp_hb, (radio_hb, udp_hb)
    assert pv is not None and abs(pv.param_value - 1.5) < 1e-6, pv
    assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED, ack


@pytest.mark.timeout(60)
def test_unplug_and_replug_the_radio(rig):
    d, udp, radio, state = rig
    radio_heartbeat(radio)
    assert vehicle_heartbeat(radio) is not None
    # Unplug: socat ends, both ptys and their paths go away.
    radio.close()
    stop(state["socat"])
    assert not os.path.exists(state["air"])
    t0 = time.time()
    n_hb = 0
    while time.time() - t0 < 2.0:
        if vehicle_heartbeat(udp, timeout=0.5) is not None:
            n_hb += 1
    ack = command(udp, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, timeout=2.0)
    print(f"unplugged: daemon alive {d.alive()}, UDP heartbeats {n_hb / 2.0:.1f}/s, UDP COMMAND_ACK {ack is not None}")
    assert d.alive()
    assert n_hb >= 0.5 * SPEEDUP * 2.0, n_hb
    assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED, ack

    # Replug at the same path.
    socat, air, ground = plug(state["tmp"])
    state["socat"] = socat
    radio2 = Radio(ground)
    try:
        t0 = time.time()
        hb = None
        while hb is None and time.time() - t0 < 5.0:
            radio_heartbeat(radio2)
            hb = vehicle_heartbeat(radio2, timeout=0.5)
        reopened_s = time.time() - t0
        print(f"replugged at {air}: daemon reopened the port: {hb is not None}" + (f" after {reopened_s:.2f} s" if hb else ""))
        assert hb is not None, "the daemon did not reopen the serial port after the replug"
        radio2.mav.param_set_send(1, 1, b"LIM_CLIMB", 2.5, mav.MAV_PARAM_TYPE_REAL32)
        assert wait_for(radio2, "PARAM_VALUE", lambda p: p.param_id == "LIM_CLIMB" and abs(p.param_value - 2.5) < 1e-6, timeout=3.0) is not None
        assert wait_for(udp, "PARAM_VALUE", lambda p: p.param_id == "LIM_CLIMB" and abs(p.param_value - 2.5) < 1e-6, timeout=3.0) is not None
    finally:
        radio2.close()
    assert d.alive()
