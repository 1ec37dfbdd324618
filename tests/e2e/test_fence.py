"""Geofence and rally points against the real daemon (pymavlink): upload/download/clear of the
FENCE and RALLY mission types, refusals that keep the previous lists, persistence across a
restart, and a breach in flight reported in SYS_STATUS, FENCE_STATUS and STATUSTEXT, with RTL
landing at the nearest rally point (truth from SIM_STATE)."""
import math
import time

import pytest
from pymavlink import mavutil

from conftest import Daemon, command, keepalive, upload, wait_for

mav = mavutil.mavlink
FENCE = mav.MAV_MISSION_TYPE_FENCE
RALLY = mav.MAV_MISSION_TYPE_RALLY
G = mav.MAV_FRAME_GLOBAL
R = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT
HOME = (47.397742, 8.545594, 488.0)
M_PER_DEG_LAT = 111320.0
M_PER_DEG_LON = 111320.0 * math.cos(math.radians(HOME[0]))


def ll(dn, de):
    return int(round((HOME[0] + dn / M_PER_DEG_LAT) * 1e7)), int(round((HOME[1] + de / M_PER_DEG_LON) * 1e7))


def ne(truth):
    """SIM_STATE → (north, east) of home [m] (the int fields: the float ones are f32, ±0.4 m)."""
    return (truth.lat_int / 1e7 - HOME[0]) * M_PER_DEG_LAT, (truth.lon_int / 1e7 - HOME[1]) * M_PER_DEG_LON


def polygon(half_m, cmd=mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, count=4):
    corners = [(-half_m, -half_m), (half_m, -half_m), (half_m, half_m), (-half_m, half_m)]
    return [(cmd, G, [count, 0, 0, 0], *ll(n, e), 0.0) for n, e in corners]


# An inclusion square ±60 m about home and an exclusion circle of 8 m 40 m north.
GOOD_FENCE = polygon(60.0) + [(mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, G, [8.0, 0, 0, 0], *ll(40, 0), 0.0)]
# Rally points: one 30 m north-east of home, one far west.
RALLY_POINTS = [(mav.MAV_CMD_NAV_RALLY_POINT, R, [0, 0, 0, 0], *ll(30, 30), 15.0), (mav.MAV_CMD_NAV_RALLY_POINT, R, [0, 0, 0, 0], *ll(0, -55), 15.0)]


def download_type(m, mission_type, timeout=20.0):
    m.mav.mission_request_list_send(1, 1, mission_type)
    c = wait_for(m, "MISSION_COUNT", lambda c: c.mission_type == mission_type, timeout=3)
    assert c is not None, "no MISSION_COUNT"
    out = []
    end = time.time() + timeout
    for seq in range(c.count):
        it = None
        while it is None and time.time() < end:
            m.mav.mission_request_int_send(1, 1, seq, mission_type)
            it = wait_for(m, "MISSION_ITEM_INT", lambda i: i.seq == seq and i.mission_type == mission_type, timeout=1)
        assert it is not None, f"item {seq} never came"
        out.append((it.command, it.frame, [it.param1, it.param2, it.param3, it.param4], it.x, it.y, it.z))
    m.mav.mission_ack_send(1, 1, 0, mission_type)
    return out


def same(a, b):
    return [(x[0], x[2][0], x[3], x[4], round(x[5], 3)) for x in a] == [(y[0], y[2][0], y[3], y[4], round(y[5], 3)) for y in b]


@pytest.mark.timeout(90)
def test_fence_rally_upload_download_refuse_clear_persist(tmp_path):
    d = Daemon(tmp_path / "state").start()
    try:
        m = d.connect()
        assert upload(m, GOOD_FENCE, mission_type=FENCE) == mav.MAV_MISSION_ACCEPTED, m.upload_texts
        assert upload(m, RALLY_POINTS, mission_type=RALLY) == mav.MAV_MISSION_ACCEPTED, m.upload_texts
        assert same(download_type(m, FENCE), GOOD_FENCE)
        assert same(download_type(m, RALLY), RALLY_POINTS)
        # Refusals name the item and keep the previous fence (and leave the mission alone).
        bad_count = polygon(60.0)[:3] + [(mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, G, [3, 0, 0, 0], *ll(0, 0), 0.0)]
        r = upload(m, bad_count, mission_type=FENCE)
        assert r == mav.MAV_MISSION_INVALID, r
        assert any("fence item" in t for t in m.upload_texts), m.upload_texts
        bow = polygon(60.0)
        bow[1], bow[2] = bow[2], bow[1]
        assert upload(m, bow, mission_type=FENCE) == mav.MAV_MISSION_INVALID
        assert any("self-intersecting" in t for t in m.upload_texts), m.upload_texts
        r = upload(m, [(mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, G, [-1, 0, 0, 0], *ll(0, 0), 0.0)], mission_type=FENCE)
        assert r == mav.MAV_MISSION_INVALID_PARAM1, r
        r = upload(m, [(mav.MAV_CMD_NAV_WAYPOINT, G, [0, 0, 0, 0], *ll(0, 0), 0.0)], mission_type=RALLY)
        assert r == mav.MAV_MISSION_UNSUPPORTED, r
        assert any("rally item 0" in t for t in m.upload_texts), m.upload_texts
        assert same(download_type(m, FENCE), GOOD_FENCE)
        assert same(download_type(m, RALLY), RALLY_POINTS)
        assert download_type(m, 0) == []
        # FENCE_ACTION outside ArduPilot's implemented 0..2: refused.
        m.mav.param_set_send(1, 1, b"FENCE_ACTION", 4, mav.MAV_PARAM_TYPE_INT32)
        pv = wait_for(m, "PARAM_VALUE", lambda p: p.param_id == "FENCE_ACTION", timeout=5)
        assert pv is not None and pv.param_value == 1.0, pv
    finally:
        d.stop()
    # Restart: both lists are back; clearing the rally points leaves the fence.
    d.start()
    try:
        m = d.connect()
        assert same(download_type(m, FENCE), GOOD_FENCE)
        assert same(download_type(m, RALLY), RALLY_POINTS)
        m.mav.mission_clear_all_send(1, 1, RALLY)
        a = wait_for(m, "MISSION_ACK", lambda a: a.mission_type == RALLY, timeout=5)
        assert a is not None and a.type == mav.MAV_MISSION_ACCEPTED
        assert download_type(m, RALLY) == []
        assert same(download_type(m, FENCE), GOOD_FENCE)
        m.mav.mission_clear_all_send(1, 1, mav.MAV_MISSION_TYPE_ALL)
        a = wait_for(m, "MISSION_ACK", lambda a: a.mission_type == mav.MAV_MISSION_TYPE_ALL, timeout=5)
        assert a is not None and a.type == mav.MAV_MISSION_ACCEPTED
        assert download_type(m, FENCE) == []
    finally:
        d.stop()
    # A corrupt fence file: the daemon names the file and the line, keeps it aside, still starts,
    # no fence.
    (tmp_path / "state" / "fence.waypoints").write_text("QGC WPL 110\n0 0 0 5001 3 0 0 0 1 2\n")
    d.start()
    try:
        lines = d.proc.before_ready
        assert any("fence.waypoints damaged: line 2: expected 12 fields; kept as fence.waypoints.corrupt-" in l for l in lines), lines
        assert list((tmp_path / "state").glob("fence.waypoints.corrupt-*"))
        m = d.connect()
        assert download_type(m, FENCE) == []
    finally:
        d.stop()


@pytest.mark.timeout(120)
def test_breach_reported_and_rtl_lands_at_the_nearest_rally_point(tmp_path):
    d = Daemon(tmp_path / "state", speedup=10).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        assert upload(m, polygon(40.0), mission_type=FENCE) == mav.MAV_MISSION_ACCEPTED, m.upload_texts
        assert upload(m, RALLY_POINTS, mission_type=RALLY) == mav.MAV_MISSION_ACCEPTED
        # Before enabling: SYS_STATUS geofence present, not enabled, healthy; no FENCE_STATUS.
        s = wait_for(m, "SYS_STATUS", timeout=5)
        assert s.onboard_control_sensors_present & mav.MAV_SYS_STATUS_GEOFENCE
        assert not s.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_GEOFENCE
        assert command(m, mav.MAV_CMD_DO_FENCE_ENABLE, 2).result == mav.MAV_RESULT_DENIED
        assert command(m, mav.MAV_CMD_DO_FENCE_ENABLE, 1).result == mav.MAV_RESULT_ACCEPTED
        fs = wait_for(m, "FENCE_STATUS", timeout=5)
        assert fs is not None and fs.breach_status == 0 and fs.breach_count == 0
        s = wait_for(m, "SYS_STATUS", lambda s: s.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_GEOFENCE, timeout=5)
        assert s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_GEOFENCE
        # Arm in GUIDED, take off, fly 90 m east (beyond the fence at 40 m).
        assert wait_for(m, "SYS_STATUS", lambda s: s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout=30)
        m.set_mode(4)
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10).result == mav.MAV_RESULT_ACCEPTED
        assert wait_for(m, "SIM_STATE", lambda t: t.alt - HOME[2] > 9.0, timeout=30)
        lat, lon = ll(0, 90)
        assert command(m, mav.MAV_CMD_DO_REPOSITION, -1, 0, 0, float("nan"), lat / 1e7, lon / 1e7, HOME[2] + 10).result == mav.MAV_RESULT_ACCEPTED
        t = wait_for(m, "STATUSTEXT", lambda t: "fence breach" in t.text, timeout=30)
        assert t is not None and t.text.startswith("fence breach, RTL: inclusion polygon 0"), t and t.text
        assert wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == 1 and h.custom_mode == 6, timeout=5), "not in RTL"
        fs = wait_for(m, "FENCE_STATUS", lambda f: f.breach_status == 1, timeout=5)
        assert fs is not None and fs.breach_count == 1 and fs.breach_type == mav.FENCE_BREACH_BOUNDARY and fs.breach_time > 0
        s = wait_for(m, "SYS_STATUS", timeout=5)
        assert not s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_GEOFENCE
        # RTL: the nearest of home and the rally points is the one 30 m N, 30 m E.
        east_max, last = 0.0, None
        end = time.time() + 60
        while time.time() < end:
            msg = m.recv_match(type=["SIM_STATE", "HEARTBEAT"], blocking=True, timeout=1)
            if msg is None:
                continue
            if msg.get_type() == "SIM_STATE":
                last = msg
                east_max = max(east_max, ne(msg)[1])
            elif msg.get_srcSystem() == 1 and not msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED:
                break
        else:
            pytest.fail("not disarmed after the RTL")
        last = wait_for(m, "SIM_STATE", timeout=3) or last
        n, e = ne(last)
        print(f"breach: at most {east_max - 40.0:.2f} m past the fence; landed at N {n:.1f} E {e:.1f}")
        assert east_max - 40.0 < 8.0, east_max
        assert math.hypot(n - 30.0, e - 30.0) < 3.0, (n, e)
        assert last.alt - HOME[2] < 0.5
        fs = wait_for(m, "FENCE_STATUS", timeout=5)
        assert fs.breach_status == 0 and fs.breach_count == 1
        stop.set()
    finally:
        d.stop()
