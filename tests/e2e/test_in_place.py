"""FLIP (31006) and FUNNEL (31007) over MAVLink (docs/akrod.md "Flip and funnel"): the Stanford
maneuvers as a GCS sends them, uploaded with MISSION_ITEM_INT and flown by the real daemon.

GIVEN `akrod --sim` (defaults: AKRO_GUIDE 0, the thesis's open loop) WHEN a mission takeoff 60 m →
back flip → front flip → funnel (10 m, 45°, one turn) → land is uploaded and started THEN every
item is reached, the truth turns upside down in each flip (body z up) and banks past 35° on a
circle of ≈ 10 m in the funnel, never below the 15 m aerobatic floor, and the helicopter lands
upright where the LAND item began (lat/lon 0: there) and disarms. A funnel beyond its bank
limit, a flip with a bad direction and a flip below its floor margin are refused at upload with
the reason in a STATUSTEXT."""
import math
import time

import pytest
from pymavlink import mavutil

from conftest import Daemon, command, keepalive, upload, wait_for, wait_ready_to_arm

mav = mavutil.mavlink
R = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
M = mav.MAV_FRAME_MISSION
N = float("nan")
HOME = (47.397742, 8.545594, 488.0)
FLIP, FUNNEL = 31006, 31007

MISSION = [
    (mav.MAV_CMD_NAV_TAKEOFF, R, [0, 0, 0, N], 0, 0, 60.0),
    (FLIP, M, [1, 0, 0, 0], 0, 0, 0.0),  # back flip (nose up first)
    (FLIP, M, [-1, 0, 0, 0], 0, 0, 0.0),  # front flip
    (FUNNEL, M, [10, 45, 1, 1], 0, 0, 0.0),  # 10 m, 45°, one turn clockwise, centre ahead
    (mav.MAV_CMD_NAV_LAND, R, [0, 0, 0, N], 0, 0, 0.0),
]


def ne_m(msg):
    return ((msg.lat - HOME[0]) * 111320.0, (msg.lon - HOME[1]) * 111320.0 * math.cos(math.radians(HOME[0])))


def body_z_up(msg):
    """The body z axis's NED down component (R33 of the attitude): < 0 when upside down."""
    return 1.0 - 2.0 * (msg.q2 ** 2 + msg.q3 ** 2)


@pytest.mark.timeout(90)
def test_flips_and_funnel_fly_over_mavlink(tmp_path):
    d = Daemon(tmp_path / "state", speedup=20).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        assert upload(m, MISSION) == mav.MAV_MISSION_ACCEPTED, m.upload_texts
        wait_ready_to_arm(m)
        assert command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 3).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_MISSION_START, 0, 0).result == mav.MAV_RESULT_ACCEPTED
        current, reached = 0, set()
        inverted_in = {}  # item seq -> SIM_STATE samples upside down while it is current
        funnel_ne, max_tilt_funnel = [], 0.0
        lowest_agl = 1e9
        land_from = None  # where the LAND item began: lat/lon 0 lands there (as ArduPilot)
        armed_seen, landed = False, False
        end = time.time() + 70
        while time.time() < end and not landed:
            msg = m.recv_match(type=["MISSION_CURRENT", "MISSION_ITEM_REACHED", "SIM_STATE", "HEARTBEAT"], blocking=True, timeout=1)
            if msg is None:
                continue
            t = msg.get_type()
            if t == "MISSION_CURRENT":
                current = msg.seq
            elif t == "MISSION_ITEM_REACHED":
                reached.add(msg.seq)
            elif t == "SIM_STATE":
                agl = msg.alt - HOME[2]
                if current == 4 and land_from is None:
                    land_from = ne_m(msg)
                if current in (1, 2, 3):
                    lowest_agl = min(lowest_agl, agl)
                if body_z_up(msg) < -0.5:
                    inverted_in[current] = inverted_in.get(current, 0) + 1
                if current == 3:
                    tilt = math.acos(max(-1.0, min(1.0, body_z_up(msg))))
                    max_tilt_funnel = max(max_tilt_funnel, tilt)
                    if tilt > math.radians(35):
                        funnel_ne.append(ne_m(msg))
            elif t == "HEARTBEAT" and msg.get_srcSystem() == 1:
                armed = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
                armed_seen |= armed
                landed = armed_seen and not armed
        stop.set()
        assert landed, f"not landed and disarmed; reached {sorted(reached)}, current {current}"
        assert reached == set(range(len(MISSION))), f"MISSION_ITEM_REACHED for {sorted(reached)}"
        # Upside down in both flips, never in the funnel or the legs.
        assert inverted_in.get(1, 0) > 0 and inverted_in.get(2, 0) > 0, inverted_in
        assert set(inverted_in) <= {1, 2}, inverted_in
        assert lowest_agl > 15.0, lowest_agl
        # The funnel: banked past 35° (planned 45°) on a circle of ≈ 10 m about its samples' centre.
        assert math.degrees(max_tilt_funnel) > 35.0, math.degrees(max_tilt_funnel)
        assert len(funnel_ne) > 20, len(funnel_ne)
        cn = sum(p[0] for p in funnel_ne) / len(funnel_ne)
        ce = sum(p[1] for p in funnel_ne) / len(funnel_ne)
        radii = [math.hypot(p[0] - cn, p[1] - ce) for p in funnel_ne]
        mean_r = sum(radii) / len(radii)
        print(f"lowest {lowest_agl:.1f} m AGL, inverted samples {inverted_in}, funnel tilt {math.degrees(max_tilt_funnel):.1f} deg, radius {mean_r:.2f} m ({min(radii):.2f}-{max(radii):.2f})")
        assert 6.0 < mean_r < 14.0, mean_r
        truth = wait_for(m, "SIM_STATE", timeout=3)
        dn, de = ne_m(truth)
        assert land_from is not None
        assert math.hypot(dn - land_from[0], de - land_from[1]) < 3.0, (dn, de, land_from)
        assert abs(truth.alt - HOME[2]) < 1.0
        assert abs(truth.roll) < 0.3 and abs(truth.pitch) < 0.3, (truth.roll, truth.pitch)
    finally:
        d.stop()


@pytest.mark.parametrize(
    "item, ack, text",
    [
        ((FUNNEL, M, [10, 65, 1, 1], 0, 0, 0.0), mav.MAV_MISSION_DENIED, "funnel bank 65"),
        ((FLIP, M, [2, 0, 0, 0], 0, 0, 0.0), mav.MAV_MISSION_INVALID_PARAM1, ""),
    ],
)
def test_bad_in_place_items_are_refused_with_the_reason(daemon, item, ack, text):
    m = daemon.connect()
    mission = [(mav.MAV_CMD_NAV_TAKEOFF, R, [0, 0, 0, N], 0, 0, 60.0), item]
    assert upload(m, mission) == ack, m.upload_texts
    said = "".join(m.upload_texts)
    assert "item 1" in said and text in said, m.upload_texts


def test_flip_below_its_floor_margin_is_refused(daemon):
    m = daemon.connect()
    mission = [(mav.MAV_CMD_NAV_TAKEOFF, R, [0, 0, 0, N], 0, 0, 20.0), (FLIP, M, [1, 0, 0, 0], 0, 0, 0.0)]
    assert upload(m, mission) == mav.MAV_MISSION_DENIED, m.upload_texts
    assert "raise the entry" in "".join(m.upload_texts), m.upload_texts
