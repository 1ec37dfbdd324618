"""A lossy link (20 % of the datagrams dropped both ways) still uploads and downloads missions."""
import random
import socket
import threading
import time

import pytest
from pymavlink import mavutil

from conftest import Daemon, download, mission_items, same_items

mav = mavutil.mavlink


class LossyProxy:
    """UDP proxy between one client and the daemon's udpin port, dropping `loss` of the datagrams."""

    def __init__(self, daemon_port, loss=0.2, seed=3):
        self.rnd = random.Random(seed)
        self.loss = loss
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.port = self.front.getsockname()[1]
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.connect(("127.0.0.1", daemon_port))
        self.client = None
        self.dropped = self.passed = 0
        self.stop = False
        for f in (self._up, self._down):
            threading.Thread(target=f, daemon=True).start()

    def _drop(self):
        d = self.rnd.random() < self.loss
        if d:
            self.dropped += 1
        else:
            self.passed += 1
        return d

    def _up(self):
        self.front.settimeout(0.2)
        while not self.stop:
            try:
                data, addr = self.front.recvfrom(65536)
            except socket.timeout:
                continue
            self.client = addr
            if not self._drop():
                self.back.send(data)

    def _down(self):
        self.back.settimeout(0.2)
        while not self.stop:
            try:
                data = self.back.recv(65536)
            except (socket.timeout, ConnectionRefusedError):
                continue
            if self.client and not self._drop():
                self.front.sendto(data, self.client)


def robust_upload(m, items, timeout=50.0):
    """Upload like a GCS on a bad link: resend MISSION_COUNT / the last item when nothing comes back."""
    m.mav.mission_count_send(1, 1, len(items), 0)
    last = None
    end = time.time() + timeout
    while time.time() < end:
        msg = m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True, timeout=1.0)
        if msg is None:
            if last is None:
                m.mav.mission_count_send(1, 1, len(items), 0)
            else:
                send_item(m, items, last)
            continue
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        last = msg.seq
        send_item(m, items, msg.seq)
    return None


def send_item(m, items, seq):
    cmd, frame, p, x, y, z = items[seq]
    m.mav.mission_item_int_send(1, 1, seq, frame, cmd, 0, 1, p[0], p[1], p[2], p[3], x, y, z, 0)


@pytest.mark.timeout(60)
def test_mission_over_lossy_link(tmp_path):
    d = Daemon(tmp_path / "state").start()
    proxy = LossyProxy(d.port)
    try:
        m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{proxy.port}", source_system=255, source_component=190)
        hb = None
        while hb is None:
            m.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
        items = mission_items(40)
        assert robust_upload(m, items) == mav.MAV_MISSION_ACCEPTED
        back = download(m, timeout=40, retry=0.5)
        assert same_items(items, back)
        assert proxy.dropped > 10, (proxy.dropped, proxy.passed)
    finally:
        proxy.stop = True
        d.stop()
