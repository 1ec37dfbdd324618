"""The flying acceptance: the show mission flown by the real daemon, watched through pymavlink."""
import math
import time

import pytest
from pymavlink import mavutil

from conftest import Daemon, command, keepalive, upload, wait_for

mav = mavutil.mavlink
R = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
M = mav.MAV_FRAME_MISSION
N = float("nan")
HOME = (47.397742, 8.545594, 488.0)


def ll(dn, de):
    return int((HOME[0] + dn / 111320.0) * 1e7), int((HOME[1] + de / (111320.0 * math.cos(math.radians(HOME[0])))) * 1e7)


SHOW = [
    (mav.MAV_CMD_NAV_TAKEOFF, R, [0, 0, 0, N], 0, 0, 110.0),
    (mav.MAV_CMD_NAV_WAYPOINT, R, [0, 0, 0, N], *ll(200, 0), 110.0),
    (31000, M, [0, 1, 0, 0], 0, 0, 0.0),  # LOOP
    (31001, M, [0, 1, 1, 0], 0, 0, 0.0),  # AILERON_ROLL right
    (31002, M, [0, 1, 0, 0], 0, 0, 0.0),  # HAMMERHEAD right
    (mav.MAV_CMD_NAV_WAYPOINT, R, [0, 0, 0, N], *ll(0, 0), 110.0),
    (mav.MAV_CMD_NAV_LAND, R, [0, 0, 0, N], 0, 0, 0.0),
]


@pytest.mark.timeout(60)
def test_show_mission_flies_and_lands(tmp_path):
    d = Daemon(tmp_path / "state", speedup=20).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        assert upload(m, SHOW) == mav.MAV_MISSION_ACCEPTED, m.upload_texts
        m.set_mode(m.mode_mapping().get("AUTO", 3) if m.mode_mapping() else 3)
        assert wait_for(m, "SYS_STATUS", lambda s: s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout=20)
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_MISSION_START, 0, 0).result == mav.MAV_RESULT_ACCEPTED
        reached, min_alt_in_air, truth = set(), 1e9, None
        disarmed_landed = False
        end = time.time() + 45
        armed_seen = False
        while time.time() < end and not disarmed_landed:
            msg = m.recv_match(type=["MISSION_ITEM_REACHED", "SIM_STATE", "HEARTBEAT", "EXTENDED_SYS_STATE"], blocking=True, timeout=1)
            if msg is None:
                continue
            t = msg.get_type()
            if t == "MISSION_ITEM_REACHED":
                reached.add(msg.seq)
            elif t == "SIM_STATE":
                truth = msg
            elif t == "HEARTBEAT" and msg.get_srcSystem() == 1:
                armed = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
                armed_seen |= armed
                if armed_seen and not armed:
                    ext = wait_for(m, "EXTENDED_SYS_STATE", timeout=3)
                    disarmed_landed = ext is not None and ext.landed_state == mav.MAV_LANDED_STATE_ON_GROUND
        stop.set()
        assert disarmed_landed, f"not landed and disarmed; reached {sorted(reached)}"
        assert reached == set(range(len(SHOW))), f"MISSION_ITEM_REACHED for {sorted(reached)}"
        truth = wait_for(m, "SIM_STATE", timeout=3)
        # Touchdown at the land point (home), upright, on the ground.
        dn = (truth.lat - HOME[0]) * 111320.0
        de = (truth.lon - HOME[1]) * 111320.0 * math.cos(math.radians(HOME[0]))
        assert math.hypot(dn, de) < 5.0, (dn, de)
        assert abs(truth.alt - HOME[2]) < 1.0
        assert abs(truth.roll) < 0.3 and abs(truth.pitch) < 0.3, (truth.roll, truth.pitch)
    finally:
        d.stop()
