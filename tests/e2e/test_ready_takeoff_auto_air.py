"""Issue 13 (classes 1, 2, 3, 6) on the wire, pymavlink against the real daemon:
- health honesty: at the first instant a client's "ready" signal comes (SYS_STATUS GPS health =
  MAVSDK's is_global_position_ok, the first HOME_POSITION = is_home_position_ok, the
  PREARM_CHECK bit = is_armable) an arm succeeds;
- a takeoff below the 3 m floor (MAVSDK's 2.5 m as AMSL) climbs to 3 m, ACCEPTED + STATUSTEXT;
- RTL in MAV_FRAME_MISSION is accepted and flown; a waypoint without a position frame is refused
  naming the item, the previous mission kept;
- AUTO from the air after a GUIDED takeoff, MISSION_SET_CURRENT in flight, AUTO after LOITER."""
import math
import time

import pytest
from pymavlink import mavutil

from conftest import Daemon, command, download, keepalive, same_items, upload, wait_for

mav = mavutil.mavlink
R = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
M = mav.MAV_FRAME_MISSION
N = float("nan")
HOME = (47.397742, 8.545594, 488.0)
AUTO, GUIDED, LOITER = 3, 4, 5


def ll(dn, de):
    return int((HOME[0] + dn / 111320.0) * 1e7), int((HOME[1] + de / (111320.0 * math.cos(math.radians(HOME[0])))) * 1e7)


def ned(msg):
    """SIM_STATE truth → (north, east, height) about home [m]."""
    return ((msg.lat - HOME[0]) * 111320.0, (msg.lon - HOME[1]) * 111320.0 * math.cos(math.radians(HOME[0])), msg.alt - HOME[2])


def set_mode(m, mode):
    return command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode)


def texts_until(m, pred, timeout):
    """STATUSTEXTs until one matches; returns (match or None, all seen)."""
    seen = []
    end = time.time() + timeout
    while time.time() < end:
        t = m.recv_match(type="STATUSTEXT", blocking=True, timeout=max(0.01, end - time.time()))
        if t is None:
            continue
        seen.append(t.text)
        if pred(t.text):
            return t.text, seen
    return None, seen


def ready(m, timeout=30):
    assert wait_for(m, "SYS_STATUS", lambda s: s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout=timeout), "never ready to arm"


def gps_ok(s):
    g = mav.MAV_SYS_STATUS_SENSOR_GPS
    return bool(s.onboard_control_sensors_present & g) and bool(s.onboard_control_sensors_health & g)


@pytest.mark.timeout(60)
@pytest.mark.parametrize("signal", ["gps_health", "home_position", "prearm_check"])
def test_arm_succeeds_at_the_first_ready_signal(tmp_path, signal):
    # Real time: the EKF settles over seconds, the signals are watched as a client sees them.
    d = Daemon(tmp_path / "state", speedup=1).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        t0 = time.time()
        early_home = command(m, mav.MAV_CMD_GET_HOME_POSITION)
        homes_before = 0
        fired = None
        end = time.time() + 40
        while time.time() < end and fired is None:
            msg = m.recv_match(type=["SYS_STATUS", "HOME_POSITION"], blocking=True, timeout=1)
            if msg is None:
                continue
            t = msg.get_type()
            if signal == "home_position" and t == "HOME_POSITION":
                fired = msg
            elif signal == "gps_health" and t == "SYS_STATUS" and gps_ok(msg):
                fired = msg
            elif signal == "prearm_check" and t == "SYS_STATUS" and msg.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK:
                fired = msg
            homes_before += t == "HOME_POSITION"
        assert fired is not None, f"{signal} never said ready"
        ack = command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        t_ready = time.time() - t0
        print(f"{signal}: ready after {t_ready:.1f} s; arm → {ack.result if ack else None}; GET_HOME_POSITION at start → {early_home.result if early_home else None}")
        assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED, f"arm at the first {signal}: {ack}"
        if t_ready > 2.0:
            # Asked before the EKF settled: FAILED (as ArduPilot), no HOME_POSITION before then.
            assert early_home is not None and early_home.result == mav.MAV_RESULT_FAILED, early_home
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == mav.MAV_RESULT_ACCEPTED
        stop.set()
    finally:
        d.stop()


@pytest.mark.timeout(60)
def test_takeoff_below_the_floor_climbs_to_it(tmp_path):
    d = Daemon(tmp_path / "state").start()
    try:
        m = d.connect()
        stop = keepalive(m)
        ready(m)
        assert set_mode(m, GUIDED).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        # MAVSDK's action.takeoff(): its default 2.5 m, sent as AMSL (PX4 semantics).
        ack = command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, N, N, N, HOME[2] + 2.5)
        assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED, ack
        text, seen = texts_until(m, lambda t: "below the minimum" in t, 5)
        assert text is not None and "2.5 m" in text and "3.0 m" in text, seen
        top, end = 0.0, time.time() + 6
        while time.time() < end:
            s = wait_for(m, "SIM_STATE", timeout=1)
            if s is not None:
                top = max(top, ned(s)[2])
        print(f"takeoff 2.5 m AMSL-style: '{text}', highest {top:.2f} m")
        assert 2.6 < top < 3.6, top
        # The same as COMMAND_LONG p7 above home (ArduPilot convention) is accepted the same way.
        ack = command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, N, N, N, 2.0)
        assert ack.result == mav.MAV_RESULT_ACCEPTED
        stop.set()
    finally:
        d.stop()


# Takeoff 10 m, 40 m north, RTL exactly as MAVSDK/QGC send it (MAV_FRAME_MISSION, zeros).
RTL_MISSION = [
    (mav.MAV_CMD_NAV_TAKEOFF, R, [0, 0, 0, N], 0, 0, 10.0),
    (mav.MAV_CMD_NAV_WAYPOINT, R, [0, 0, 0, N], *ll(40, 0), 10.0),
    (mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, M, [0, 0, 0, 0], 0, 0, 0.0),
]


@pytest.mark.timeout(90)
def test_rtl_item_in_mission_frame_is_flown(tmp_path):
    d = Daemon(tmp_path / "state", speedup=20).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        assert upload(m, RTL_MISSION) == mav.MAV_MISSION_ACCEPTED, m.upload_texts
        # A waypoint without a position frame is refused naming the item; the RTL mission stays.
        bad = [RTL_MISSION[0], (mav.MAV_CMD_NAV_WAYPOINT, M, [0, 0, 0, N], *ll(40, 0), 10.0)]
        assert upload(m, bad) == mav.MAV_MISSION_UNSUPPORTED_FRAME
        assert any("item 1" in t and "frame 2" in t for t in m.upload_texts), m.upload_texts
        assert same_items(RTL_MISSION, download(m))
        ready(m)
        assert set_mode(m, AUTO).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_MISSION_START, 0, 0).result == mav.MAV_RESULT_ACCEPTED
        reached, far, armed_seen, landed = [], 0.0, False, False
        end = time.time() + 60
        while time.time() < end and not landed:
            msg = m.recv_match(type=["MISSION_ITEM_REACHED", "SIM_STATE", "HEARTBEAT"], blocking=True, timeout=1)
            if msg is None:
                continue
            t = msg.get_type()
            if t == "MISSION_ITEM_REACHED" and msg.seq not in reached:
                reached.append(msg.seq)
            elif t == "SIM_STATE":
                far = max(far, ned(msg)[0])
            elif t == "HEARTBEAT" and msg.get_srcSystem() == 1:
                armed = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
                armed_seen |= armed
                landed = armed_seen and not armed
        s = wait_for(m, "SIM_STATE", timeout=3)
        n, e, h = ned(s)
        print(f"RTL mission: reached {reached}, farthest {far:.1f} m north, landed at ({n:.2f}, {e:.2f}) m, height {h:.2f} m")
        assert landed, reached
        assert reached == [0, 1, 2], reached
        assert far > 38.0
        assert math.hypot(n, e) < 3.0 and abs(h) < 1.0
        stop.set()
    finally:
        d.stop()


# Uploaded on the ground: takeoff 10 m, a 40 m square, back home.
SQUARE = [
    (mav.MAV_CMD_NAV_TAKEOFF, R, [0, 0, 0, N], 0, 0, 10.0),
    (mav.MAV_CMD_NAV_WAYPOINT, R, [0, 0, 0, N], *ll(40, 0), 10.0),
    (mav.MAV_CMD_NAV_WAYPOINT, R, [0, 0, 0, N], *ll(40, 40), 10.0),
    (mav.MAV_CMD_NAV_WAYPOINT, R, [0, 0, 0, N], *ll(0, 40), 10.0),
    (mav.MAV_CMD_NAV_WAYPOINT, R, [0, 0, 0, N], *ll(0, 0), 10.0),
]


@pytest.mark.timeout(120)
def test_auto_from_the_air_set_current_and_resume(tmp_path):
    d = Daemon(tmp_path / "state").start()
    try:
        m = d.connect()
        stop = keepalive(m)
        assert upload(m, SQUARE) == mav.MAV_MISSION_ACCEPTED, m.upload_texts
        ready(m)
        assert set_mode(m, GUIDED).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, N, N, N, 10.0).result == mav.MAV_RESULT_ACCEPTED
        assert wait_for(m, "GLOBAL_POSITION_INT", lambda g: g.relative_alt > 9700, timeout=20)
        time.sleep(0.5)
        # AUTO in the air: the takeoff item is already done, the mission goes on from here.
        ack = set_mode(m, AUTO)
        assert ack.result == mav.MAV_RESULT_ACCEPTED, texts_until(m, lambda t: True, 1)
        assert wait_for(m, "MISSION_ITEM_REACHED", lambda r: r.seq == 0, timeout=3), "takeoff item not reached at once"
        assert wait_for(m, "MISSION_ITEM_REACHED", lambda r: r.seq == 1, timeout=30)
        # On the leg to item 2: jump to item 3 (MISSION_SET_CURRENT).
        time.sleep(0.5)
        m.mav.mission_set_current_send(1, 1, 3)
        assert wait_for(m, "MISSION_CURRENT", lambda c: c.seq == 3, timeout=3), "MISSION_CURRENT does not show the jump"
        # A jump to an item that does not exist: FAILED (ArduPilot) with the reason; the mission goes on.
        ack = command(m, mav.MAV_CMD_DO_SET_MISSION_CURRENT, 9)
        assert ack.result == mav.MAV_RESULT_FAILED, ack
        text, seen = texts_until(m, lambda t: "item 9" in t, 3)
        assert text is not None, seen
        # LOITER on the way to item 3 (≈ 3 s later at --speedup 10), then AUTO resumes at item 3.
        time.sleep(0.3)
        assert set_mode(m, LOITER).result == mav.MAV_RESULT_ACCEPTED
        time.sleep(0.3)
        cur = wait_for(m, "MISSION_CURRENT", timeout=3)
        assert cur is not None and cur.seq == 3, cur
        assert set_mode(m, AUTO).result == mav.MAV_RESULT_ACCEPTED
        assert wait_for(m, "MISSION_CURRENT", lambda c: c.seq == 3, timeout=3)
        reached = []
        end = time.time() + 40
        while time.time() < end and 4 not in reached:
            r = m.recv_match(type="MISSION_ITEM_REACHED", blocking=True, timeout=1)
            if r is not None and r.seq not in reached:
                reached.append(r.seq)
        s = wait_for(m, "SIM_STATE", timeout=3)
        n, e, h = ned(s)
        print(f"AUTO in the air: after the jump reached {reached}; end at ({n:.2f}, {e:.2f}, {h:.2f}) m")
        assert reached == [3, 4], reached
        assert math.hypot(n, e) < 3.0 and abs(h - 10.0) < 1.5
        stop.set()
    finally:
        d.stop()
