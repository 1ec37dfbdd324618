#!/usr/bin/env python3
"""Benchmark: N simulated helicopters in one akrod process (`--instances N`, real time), all
hovering, heard by one ground station. Prints, over the measured window: the systems the GCS
sees, heartbeats per system (min / max) and the largest gap, each instance's sim time against
the wall clock (worst ratio), the daemon's CPU use, and how many hover.

    AKROD_BIN=target/release/akrod .venv/bin/python tests/e2e/bench_instances.py [N [SECONDS]]

Defaults: 100 instances, 600 s of hover (issue 19's figure: every sim clock within 1 % of wall
time, heartbeats at 1 Hz from all 100)."""
import os
import struct
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fleet import FleetGcs, start_fleet  # noqa: E402
from conftest import stop_process  # noqa: E402
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

GLOBAL_POSITION_INT, COMMAND_ACK = 33, 77


class Commander(FleetGcs):
    """The fleet GCS that also commands: it learns each instance's address from what it
    hears, records COMMAND_ACK and the relative altitude."""

    def __init__(self):
        self.addr, self.acks, self.alt_m = {}, {}, {}
        super().__init__()
        self.mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)

    def frame(self, now, sysid, msgid, data, addr):
        super().frame(now, sysid, msgid, data, addr)
        self.addr[sysid] = addr
        if msgid == GLOBAL_POSITION_INT and len(data) >= 30:
            self.alt_m[sysid] = struct.unpack_from("<i", data, 10 + 16)[0] / 1000.0
        elif msgid == COMMAND_ACK and len(data) >= 13:
            cmd, result = struct.unpack_from("<HB", data, 10)
            self.acks[(sysid, cmd)] = result

    def command(self, sysid, cmd, *p):
        p = list(p) + [0.0] * (7 - len(p))
        m = mavlink.MAVLink_command_long_message(sysid, 1, cmd, 0, *p)
        self.sock.sendto(m.pack(self.mav), self.addr[sysid])


def cpu_s(pid):
    f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 600.0
    gcs = Commander()
    with tempfile.TemporaryDirectory() as tmp:
        proc = start_fleet(n, Path(tmp) / "state", gcs.port)
        try:
            t_start = time.monotonic()
            # Arm and take off every instance once its pre-arm checks pass (EKF settled).
            flying = set()
            end = time.monotonic() + 120
            while len(flying) < n and time.monotonic() < end:
                for s in sorted(set(gcs.addr) - flying):
                    if gcs.acks.get((s, 400)) == 0 and gcs.acks.get((s, 22)) == 0:
                        flying.add(s)
                        continue
                    gcs.command(s, 176, 1, 4)          # DO_SET_MODE GUIDED
                    gcs.command(s, 400, 1)             # arm
                    if gcs.acks.get((s, 400)) == 0:
                        gcs.command(s, 22, 0, 0, 0, 0, 0, 0, 10.0)   # takeoff 10 m
                time.sleep(1.0)
            t_air = time.monotonic()
            print(f"{len(flying)}/{n} armed and taking off after {t_air - t_start:.1f} s")
            time.sleep(20.0)   # climb to 10 m
            t0, c0 = time.monotonic(), cpu_s(proc.pid)
            gcs.clock.clear()
            time.sleep(seconds)
            t1, c1 = time.monotonic(), cpu_s(proc.pid)
            f = gcs.figures(t0 + 1.0, t1 - 1.0)
            hovering = sum(1 for s in f if gcs.alt_m.get(s, 0.0) > 8.0)
            beats = [v["beats"] for v in f.values()]
            gaps = [v["max_gap_s"] for v in f.values() if v["max_gap_s"] is not None]
            ratios = [v["sim_per_wall"] for v in f.values() if v["sim_per_wall"] is not None]
            worst = max(ratios, key=lambda r: abs(r - 1.0)) if ratios else float("nan")
            print(f"instances {n}, window {t1 - t0:.0f} s: the GCS sees {len(f)} systems, {hovering} hovering above 8 m")
            print(f"heartbeats per system {min(beats)}..{max(beats)} in {t1 - t0 - 2:.0f} s, largest gap {max(gaps):.3f} s")
            print(f"sim/wall per instance: worst {worst:.5f} ({abs(worst - 1) * 100:.3f} %), all within 1 %: {all(abs(r - 1) < 0.01 for r in ratios)}")
            print(f"akrod CPU {100 * (c1 - c0) / (t1 - t0):.0f} % of one core ({os.cpu_count()} cores), {gcs.datagrams / (t1 - t_start):.0f} datagrams/s to the GCS")
        finally:
            stop_process(proc)
            gcs.close()


if __name__ == "__main__":
    main()
