"""MAVProxy (from PyPI, in .venv) in a scripted session: wp load of a QGC WPL file (with its home
line), mode AUTO, arm throttle, the mission flies; param show / param set persist across a restart."""
import os
import subprocess
import sys
import time
from pathlib import Path

import pexpect
import pytest

from conftest import AKROD_BIN, free_port, start_akrod

# MAVProxy's waits are wall time: alone under xdist (conftest.py at the top).
pytestmark = pytest.mark.serial

MAVPROXY = str(Path(sys.executable).parent / "mavproxy.py")

WPL = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488.000000\t1
1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t40.000000\t1
2\t0\t3\t16\t0\t0\t0\t0\t47.399542\t8.545594\t40.000000\t1
3\t0\t3\t16\t0\t0\t0\t0\t47.399542\t8.548294\t40.000000\t1
4\t0\t3\t21\t0\t0\t0\t0\t47.399542\t8.548294\t0.000000\t1
"""


def start(tmp_path, port):
    return start_akrod([AKROD_BIN, "--sim", "--gcs", f"udpout:127.0.0.1:{port}", "--speedup", "10", "--state-dir", str(tmp_path / "state")])


def mavproxy(tmp_path, port, modules="wp,param,mode,arm,cmdlong,misc"):
    c = pexpect.spawn(MAVPROXY, [f"--master=udpin:127.0.0.1:{port}", "--nowait", f"--default-modules={modules}",
                                 f"--state-basedir={tmp_path / 'mp'}"], encoding="utf-8", timeout=20, cwd=str(tmp_path))
    c.expect("online system 1")
    return c


@pytest.mark.timeout(60)
def test_mavproxy_session(tmp_path):
    (tmp_path / "show.txt").write_text(WPL)
    port = free_port()
    d = start(tmp_path, port)
    try:
        c = mavproxy(tmp_path, port)
        c.sendline("wp load show.txt")
        c.expect("Sent all 5 waypoints")
        i = c.expect(["MISSION_ACK: TYPE_MISSION: ACCEPTED", "MISSION_ACK: TYPE_MISSION: [A-Z_]+"], timeout=10)
        assert i == 0, c.after
        c.expect(r"Received \d+ parameters", timeout=20)
        c.sendline("param set SR_POSITION 6")
        time.sleep(1)
        c.sendline("param show SR_POSITION")
        c.expect(r"SR_POSITION\s{2,}6", timeout=10)
        # Arming is refused until the EKF has aligned (≈ 1 s wall at --speedup 10): the loop retries.
        c.sendline("mode AUTO")
        c.expect("AUTO>", timeout=10)
        for _ in range(10):
            c.sendline("arm throttle")
            if c.expect(["ARMED", "COMPONENT_ARM_DISARM: (DENIED|TEMPORARILY_REJECTED)"], timeout=10) == 0:
                break
            time.sleep(1)
        c.sendline("long MISSION_START 0 0")
        c.expect("MISSION_START: ACCEPTED", timeout=10)
        # The mission flies: MAVProxy prints each new MISSION_CURRENT ("waypoint N"), then the landing.
        c.expect(r"waypoint 3", timeout=30)
        c.expect(r"waypoint 4", timeout=30)
        c.expect("DISARMED", timeout=30)
        c.sendline("exit")
        c.close()
    finally:
        d.terminate()
        d.wait(timeout=10)
    # Restart: the parameter persisted.
    d = start(tmp_path, port)
    try:
        c = mavproxy(tmp_path, port)
        c.expect(r"Received \d+ parameters", timeout=20)
        c.sendline("param show SR_POSITION")
        c.expect(r"SR_POSITION\s{2,}6", timeout=15)
        c.sendline("exit")
        c.close()
    finally:
        d.terminate()
        d.wait(timeout=10)
