"""A fleet of simulated helicopters in one akrod process (`--instances N`) and one ground station
that hears them all: what the e2e test and the benchmark measure.

The ground station is a plain UDP socket on a port it bound itself (akrod's `udpout` of every
instance goes there, as SITL's instances go to one MAVProxy/QGC). With 100 instances that is
thousands of datagrams a second, so only the MAVLink 2 header and the two fields needed are read
(no pymavlink decode): HEARTBEAT per system, and ATTITUDE.time_boot_ms (the instance's sim
clock) against the wall clock of arrival."""
import socket
import struct
import subprocess
import threading
import time

from conftest import AKROD_BIN

HEARTBEAT, ATTITUDE = 0, 30


class FleetGcs:
    """Counts per system id: heartbeat arrival times, (wall, sim) pairs from ATTITUDE."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 * 1024 * 1024)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.sock.settimeout(0.2)
        self.beats = {}
        self.clock = {}
        self.datagrams = 0
        self.running = True
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while self.running:
            try:
                data, addr = self.sock.recvfrom(65536)
            except socket.timeout:
                continue
            except OSError:
                return
            now = time.monotonic()
            self.datagrams += 1
            # MAVLink 2: 0xFD len incompat compat seq sysid compid msgid[3] payload...
            if len(data) < 10 or data[0] != 0xFD:
                continue
            self.frame(now, data[5], data[7] | data[8] << 8 | data[9] << 16, data, addr)

    def frame(self, now, sysid, msgid, data, addr):
        """One MAVLink 2 frame heard at `now` (a subclass reads more of them)."""
        if msgid == HEARTBEAT:
            self.beats.setdefault(sysid, []).append(now)
        elif msgid == ATTITUDE and len(data) >= 14:
            boot_ms = struct.unpack_from("<I", data, 10)[0]
            c = self.clock.setdefault(sysid, [None, None])
            if c[0] is None:
                c[0] = (now, boot_ms)
            c[1] = (now, boot_ms)

    def close(self):
        self.running = False
        self.sock.close()
        self.thread.join(timeout=2)

    def figures(self, t0, t1):
        """Per system: heartbeats in [t0, t1], largest gap [s], sim/wall clock ratio."""
        out = {}
        for sysid, beats in self.beats.items():
            b = [t for t in beats if t0 <= t <= t1]
            gaps = [y - x for x, y in zip(b, b[1:])]
            c = self.clock.get(sysid)
            ratio = None
            if c and c[0] and c[1] and c[1][0] > c[0][0]:
                ratio = (c[1][1] - c[0][1]) / 1000.0 / (c[1][0] - c[0][0])
            out[sysid] = {"beats": len(b), "max_gap_s": max(gaps) if gaps else None, "sim_per_wall": ratio}
        return out


def start_fleet(n, state_dir, gcs_port, extra=()):
    """akrod --instances n, every instance to the GCS's port; returns the process after the n
    ready lines (their bound links in `proc.ready`), its stderr then drained."""
    args = [AKROD_BIN, "--sim", "--instances", str(n), "--gcs", f"udpout:127.0.0.1:{gcs_port}", "--gcs", "udpin:127.0.0.1:0",
            "--state-dir", str(state_dir), *extra]
    proc = subprocess.Popen(args, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    ready = []
    end = time.time() + 60
    while len(ready) < n and time.time() < end:
        line = proc.stderr.readline()
        if not line:
            break
        if "sim ready" in line:
            ready.append(line)
    assert len(ready) == n, f"{len(ready)} of {n} instances ready; rc={proc.poll()}"
    proc.ready = ready
    proc.log = []
    threading.Thread(target=lambda: [proc.log.append(x) for x in proc.stderr], daemon=True).start()
    return proc
