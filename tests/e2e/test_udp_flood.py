"""Telemetry volume at high --speedup on a UDP ground-station link (docs/akrod.md "Telemetry at
high --speedup"). The stream rates follow simulated time, so the datagram rate grows with the
speedup; a client that stops reading loses datagrams in ITS OWN kernel receive buffer (on
loopback every datagram costs ≈ 2 kB of SO_RCVBUF whatever its size: the default 208 kB hold
≈ 115 datagrams, 0.2 s at --speedup 10). The daemon sends every reply: a request answered
while the client's buffer is full is dropped by the client's kernel (Udp RcvbufErrors), and the
same pause with a 4 MB buffer loses nothing."""
import socket
import tempfile
import time

import pytest
from pymavlink import mavutil

from conftest import AKROD_BIN, start_akrod

# Datagrams per wall second and a paused client's buffer: alone under xdist (conftest.py at the top).
pytestmark = pytest.mark.serial

mav = mavutil.mavlink
BIG_RCVBUF = 4 * 1024 * 1024  # net.core.rmem_max here; a GCS can ask for it


def rcvbuf_errors():
    """Udp RcvbufErrors of the whole machine (only ever grows)."""
    rows = [line.split() for line in open("/proc/net/snmp") if line.startswith("Udp:")]
    return int(rows[1][rows[0].index("RcvbufErrors")])


class Client:
    """A bare UDP GCS socket (no pymavlink connection: it would read in the background)."""

    def __init__(self, port, rcvbuf=None):
        self.s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        if rcvbuf:
            self.s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        self.s.bind(("127.0.0.1", 0))
        self.dest = ("127.0.0.1", port)
        self.enc = mav.MAVLink(None, srcSystem=255, srcComponent=190)

    def send(self, msg):
        self.s.sendto(msg.pack(self.enc), self.dest)

    def heartbeat(self):
        self.send(self.enc.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0))

    def rate(self, seconds=3.0):
        """(datagrams per wall second, datagrams per simulated second) over `seconds` of wall time;
        simulated time from the messages' time_boot_ms."""
        self.s.settimeout(2.0)
        parser = mav.MAVLink(None)
        self.s.recv(4096)
        t0, n, boot = time.time(), 0, []
        while time.time() - t0 < seconds:
            b = self.s.recv(4096)
            n += 1
            for m in parser.parse_buffer(b) or []:
                if hasattr(m, "time_boot_ms"):
                    boot.append(m.time_boot_ms)
        wall = time.time() - t0
        sim = (max(boot) - min(boot)) / 1000.0
        return n / wall, n / sim

    def drain(self):
        self.s.settimeout(0.0)
        try:
            while True:
                self.s.recv(4096)
        except BlockingIOError:
            pass

    def paused_request(self, pause_s):
        """Not reading for pause_s, then MISSION_REQUEST_LIST: did MISSION_COUNT come back?"""
        self.heartbeat()
        time.sleep(pause_s)
        self.send(self.enc.mission_request_list_encode(1, 1))
        parser = mav.MAVLink(None)
        end = time.time() + 2.0 + pause_s
        self.s.settimeout(0.2)
        while time.time() < end:
            try:
                b = self.s.recv(4096)
            except socket.timeout:
                continue
            if any(m.get_type() == "MISSION_COUNT" for m in parser.parse_buffer(b) or []):
                self.drain()
                return True
        return False


def start(speedup):
    proc = start_akrod([AKROD_BIN, "--sim", "--gcs", "udpin:127.0.0.1:0", "--speedup", str(speedup),
                        "--state-dir", tempfile.mkdtemp()])
    return proc, proc.ports[0]


def test_datagram_rate_follows_the_speedup_and_paused_clients_lose_in_their_own_buffer():
    wall_rate, sim_rate = {}, {}
    for speedup in (1, 10):
        proc, port = start(speedup)
        try:
            c = Client(port)
            c.heartbeat()
            wall_rate[speedup], sim_rate[speedup] = c.rate()
            if speedup == 10:
                # Default buffer: a 1 s pause overflows it (the kernel counts the drops).
                e0 = rcvbuf_errors()
                default_ok = sum(c.paused_request(1.0) for _ in range(5))
                drops = rcvbuf_errors() - e0
                # The same pauses with a 4 MB buffer (≈ 2000 datagrams, 3.5 s at 10x): no loss.
                big = Client(port, rcvbuf=BIG_RCVBUF)
                big.heartbeat()
                big.rate(0.5)
                big_ok = sum(big.paused_request(1.0) for _ in range(5))
        finally:
            proc.terminate()
            proc.wait()
    achieved = {k: wall_rate[k] / sim_rate[k] for k in wall_rate}
    print(f"UDP datagrams per simulated second: {sim_rate[1]:.0f} at --speedup 1, {sim_rate[10]:.0f} at --speedup 10; "
          f"per wall second {wall_rate[1]:.0f} / {wall_rate[10]:.0f} (speedup achieved {achieved[1]:.1f} / {achieved[10]:.1f}); "
          f"after a 1 s pause at 10x: {default_ok}/5 MISSION_COUNT with the default SO_RCVBUF ({drops} datagrams dropped by "
          f"the kernel), {big_ok}/5 with 4 MB")
    # The stream rates follow simulated time: the same per simulated second at any speedup (what
    # the machine achieves in wall time depends on its load, and is only reported).
    assert 45 < sim_rate[1] < 80 and 45 < sim_rate[10] < 80, sim_rate
    assert 0.8 < sim_rate[10] / sim_rate[1] < 1.25, sim_rate
    # ≈ 115 datagrams fill the default buffer: a pause that receives twice that must overflow it.
    if wall_rate[10] * 1.0 > 230:
        assert drops > 0, "the default buffer overflows in a 1 s pause at 10x"
    assert big_ok == 5, big_ok
