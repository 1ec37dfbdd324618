#!/usr/bin/env python3
"""Record the reference tlog of the flightplot tests with the real daemon (--speedup 0).

    AKROD_BIN=target/release/akrod .venv/bin/python tools/flightplot/tests/make_tlog.py OUT.tlog

Flies takeoff, a waypoint 120 m north, a LOOP, an AILERON_ROLL, back home and lands; the daemon's
own tlog of that session is copied to OUT.tlog."""
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "tests" / "e2e"))
from conftest import Daemon, keepalive, upload  # noqa: E402
from pymavlink import mavutil  # noqa: E402

LAT0, LON0 = 47.397742, 8.545594


def ll(n, e):
    return (int((LAT0 + n / 111320) * 1e7), int((LON0 + e / (111320 * math.cos(math.radians(LAT0)))) * 1e7))


def record(out, timeout_s=280.0):
    mav, rel, mis, nan = mavutil.mavlink, 6, 2, float("nan")
    items = [(22, rel, [0, 0, 0, nan], 0, 0, 80.0), (16, rel, [0, 0, 0, nan], *ll(120, 0), 80.0),
             (31000, mis, [0, 1, 0, 0], 0, 0, 0.0), (31001, mis, [0, 1, 1, 0], 0, 0, 0.0),
             (16, rel, [0, 0, 0, nan], *ll(0, 0), 80.0), (21, rel, [0, 0, 0, nan], 0, 0, 0.0)]
    with tempfile.TemporaryDirectory() as tmp:
        d = Daemon(Path(tmp) / "state", speedup=0).start()
        try:
            m = d.connect()
            stop = keepalive(m)
            ack = upload(m, items)
            assert ack == 0, f"mission refused: {ack} {getattr(m, 'upload_texts', [])}"
            m.set_mode("AUTO")
            time.sleep(1.0)
            m.arducopter_arm()
            m.mav.command_long_send(1, 1, mav.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0)
            end, landed = time.time() + timeout_s, False
            while time.time() < end and not landed:
                e = m.recv_match(type=["MISSION_ITEM_REACHED", "HEARTBEAT", "STATUSTEXT"], blocking=True, timeout=1.0)
                if e is None:
                    continue
                if e.get_type() == "MISSION_ITEM_REACHED":
                    print("reached", e.seq)
                elif e.get_type() == "STATUSTEXT":
                    print("text", e.text)
                if e.get_type() == "MISSION_ITEM_REACHED" and e.seq == len(items) - 1:
                    landed = True
            stop.set()   # stop at touchdown: at --speedup 0 every wall second is minutes of sim time
        finally:
            d.stop()
        logs = sorted((Path(tmp) / "state" / "logs").glob("*.tlog"))
        assert logs, "daemon wrote no tlog"
        shutil.copy(logs[-1], out)
    return landed


if __name__ == "__main__":
    print("landed" if record(sys.argv[1]) else "timeout before landing")
