#!/usr/bin/env python3
"""Benchmark of the real daemon over loopback with pymavlink (prints figures):
500-item mission upload and download [s], COMMAND_LONG → COMMAND_ACK round trip p50/p99 [ms].

    AKROD_BIN=target/release/akrod .venv/bin/python tests/e2e/bench_mission.py
"""
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from conftest import Daemon, download, mission_items, same_items, upload  # noqa: E402
from pymavlink import mavutil  # noqa: E402

mav = mavutil.mavlink


def main():
    with tempfile.TemporaryDirectory() as tmp:
        d = Daemon(Path(tmp) / "state", speedup=1).start()
        try:
            m = d.connect()
            items = mission_items(500)
            t0 = time.perf_counter()
            res = upload(m, items, timeout=60)
            t_up = time.perf_counter() - t0
            assert res == mav.MAV_MISSION_ACCEPTED, res
            t0 = time.perf_counter()
            back = download(m, timeout=60)
            t_down = time.perf_counter() - t0
            assert same_items(items, back)
            rtt = []
            for i in range(500):
                t0 = time.perf_counter()
                m.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
                while True:
                    a = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=2)
                    if a is None or a.command == mav.MAV_CMD_REQUEST_MESSAGE:
                        break
                if a is not None:
                    rtt.append((time.perf_counter() - t0) * 1e3)
            rtt.sort()
            p50 = statistics.median(rtt)
            p99 = rtt[int(0.99 * (len(rtt) - 1))]
            print(f"500-item upload:   {t_up:.3f} s")
            print(f"500-item download: {t_down:.3f} s")
            print(f"COMMAND_LONG->ACK: p50 {p50:.3f} ms, p99 {p99:.3f} ms ({len(rtt)} of 500 answered)")
        finally:
            d.stop()


if __name__ == "__main__":
    main()
