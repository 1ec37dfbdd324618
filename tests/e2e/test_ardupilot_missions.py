"""ArduPilot's own autotest missions (tests/data/ardupilot/, public data, see the README there)
against the real akrod: MAVProxy `wp load` accepts each unchanged; the spline mission with its
DO_JUMP flies with MISSION_ITEM_REACHED naming the real items on every pass; DO_ORBIT as a
command (what MAVSDK's action.do_orbit sends) is accepted, bad parameters refused with a
STATUSTEXT."""
import math
import sys
import time
from pathlib import Path

import pexpect
import pytest
from pymavlink import mavutil

from conftest import AKROD_BIN, Daemon, command, free_port, keepalive, start_akrod, upload, wait_for

mav = mavutil.mavlink
DATA = Path(__file__).resolve().parents[1] / "data" / "ardupilot"
FILES = ["copter_spline_mission.txt", "copter_nav_delay.txt", "copter_loiterturns_mission.txt", "copter_mission_CHIAI.txt"]
MAVPROXY = str(Path(sys.executable).parent / "mavproxy.py")


def wpl_items(name):
    """(command, frame, params, x, y, z) per line of a QGC WPL 110 file."""
    out = []
    for line in (DATA / name).read_text().splitlines()[1:]:
        f = line.split("\t")
        p = [float(v) for v in f[4:8]]
        out.append((int(f[3]), int(f[2]), p, int(round(float(f[8]) * 1e7)), int(round(float(f[9]) * 1e7)), float(f[10])))
    return out


def home_of(name):
    _, _, _, x, y, z = wpl_items(name)[0]
    return f"{x / 1e7},{y / 1e7},{z}"


@pytest.mark.serial  # MAVProxy's waits are wall time: alone under xdist (conftest.py at the top)
@pytest.mark.timeout(120)
def test_mavproxy_wp_load_accepts_the_autotest_files(tmp_path):
    for name in FILES:
        port = free_port()
        d = start_akrod([AKROD_BIN, "--sim", "--gcs", f"udpout:127.0.0.1:{port}", "--speedup", "10", "--home", home_of(name),
                         "--state-dir", str(tmp_path / name / "state")])
        try:
            c = pexpect.spawn(MAVPROXY, [f"--master=udpin:127.0.0.1:{port}", "--nowait", "--default-modules=wp",
                                         f"--state-basedir={tmp_path / name / 'mp'}"], encoding="utf-8", timeout=20, cwd=str(DATA))
            c.expect("online system 1")
            c.sendline(f"wp load {name}")
            c.expect(r"Sent all \d+ waypoints")
            i = c.expect(["MISSION_ACK: TYPE_MISSION: ACCEPTED", "MISSION_ACK: TYPE_MISSION: [A-Z_0-9]+"], timeout=10)
            assert i == 0, (name, c.after, c.before[-500:])
            c.sendline("exit")
            # MAVProxy may take its time to exit on a loaded machine.
            c.close(force=True)
        finally:
            d.terminate()
            d.wait(timeout=10)


@pytest.mark.timeout(200)
def test_spline_mission_flies_its_jumps_with_the_real_items(tmp_path):
    name = "copter_spline_mission.txt"
    d = Daemon(tmp_path / "state", extra=["--home", home_of(name)], speedup=20).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        items = wpl_items(name)
        assert upload(m, items) == mav.MAV_MISSION_ACCEPTED, m.upload_texts
        m.set_mode(3)  # AUTO (ArduCopter numbering)
        assert wait_for(m, "SYS_STATUS", lambda s: s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout=20)
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_MISSION_START, 0, 0).result == mav.MAV_RESULT_ACCEPTED
        reached, armed_seen, landed = [], False, False
        end = time.time() + 180
        while time.time() < end and not landed:
            msg = m.recv_match(type=["MISSION_ITEM_REACHED", "HEARTBEAT"], blocking=True, timeout=1)
            if msg is None:
                continue
            if msg.get_type() == "MISSION_ITEM_REACHED":
                if not reached or reached[-1] != msg.seq:
                    reached.append(msg.seq)
            elif msg.get_srcSystem() == 1:
                armed = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
                armed_seen |= armed
                landed = armed_seen and not armed
        stop.set()
        print("spline mission reached", reached)
        # DO_JUMP 7 → 3, two repeats: 3..6 three times; the jump itself is no reached item.
        loop = [3, 4, 5, 6]
        assert reached == [1, 2] + loop * 3 + [8, 9, 10, 11, 12, 13], reached
        assert landed
    finally:
        d.stop()


@pytest.mark.timeout(90)
def test_do_orbit_command(tmp_path):
    d = Daemon(tmp_path / "state", speedup=10).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        assert wait_for(m, "SYS_STATUS", lambda s: s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout=20)
        home = wait_for(m, "HOME_POSITION", timeout=10) or None
        # On the ground: denied with a reason.
        a = command(m, mav.MAV_CMD_DO_ORBIT, 15, 5, 0, 2 * math.pi, float("nan"), float("nan"), float("nan"))
        assert a.result == mav.MAV_RESULT_DENIED, a
        m.set_mode(4)  # GUIDED
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 15).result == mav.MAV_RESULT_ACCEPTED
        assert wait_for(m, "GLOBAL_POSITION_INT", lambda g: g.relative_alt > 9000, timeout=40)
        time.sleep(1.0)
        g = wait_for(m, "GLOBAL_POSITION_INT")
        lat0, lon0 = g.lat / 1e7, g.lon / 1e7
        center = (lat0 + 30.0 / 111320.0, lon0)
        # Bad radius → FAILED, RC-controlled yaw → DENIED, each with a STATUSTEXT.
        a = command(m, mav.MAV_CMD_DO_ORBIT, 1, 5, 0, 2 * math.pi, center[0], center[1], float("nan"))
        assert a.result == mav.MAV_RESULT_FAILED, a
        assert wait_for(m, "STATUSTEXT", lambda t: "orbit" in t.text and "radius" in t.text, timeout=3)
        a = command(m, mav.MAV_CMD_DO_ORBIT, 15, 5, 4, 2 * math.pi, center[0], center[1], float("nan"))
        assert a.result == mav.MAV_RESULT_DENIED, a
        assert wait_for(m, "STATUSTEXT", lambda t: "yaw behaviour" in t.text, timeout=3)
        # One circle of 15 m about the point 30 m north, nose to the centre, at 5 m/s.
        a = command(m, mav.MAV_CMD_DO_ORBIT, 15, 5, 0, 2 * math.pi, center[0], center[1], float("nan"))
        assert a.result == mav.MAV_RESULT_ACCEPTED, a
        dist = []
        end = time.time() + 40
        while time.time() < end:
            g = wait_for(m, "GLOBAL_POSITION_INT", timeout=2)
            if g is None:
                continue
            dn = (g.lat / 1e7 - center[0]) * 111320.0
            de = (g.lon / 1e7 - center[1]) * 111320.0 * math.cos(math.radians(center[0]))
            dist.append(math.hypot(dn, de))
            if len(dist) > 20 and abs(dist[-1] - 15.0) < 1.0 and max(g.vx, g.vy, key=abs) == 0:
                break
        on_circle = [x for x in dist if abs(x - 15.0) < 1.5]
        print(f"DO_ORBIT: {len(on_circle)} of {len(dist)} position reports within 1.5 m of the 15 m circle")
        assert len(on_circle) > 0.5 * len(dist), dist
        stop.set()
    finally:
        d.stop()
