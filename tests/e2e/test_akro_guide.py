"""AKRO_GUIDE (issue 16: guidance through the aerobatic maneuvers): the parameter reaches the flight
core at once and the compiler plans the maneuvers with the floor margin of the mode. A hammerhead
from hover at 60 m is refused open loop (AKRO_GUIDE 0: 10 m + 40 % of its span) and accepted with
the reference tracked (AKRO_GUIDE 1: 1.5 x the measured worst loss)."""
from pymavlink import mavutil

from conftest import set_param, upload, wait_for

mav = mavutil.mavlink
R = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
NAN = float("nan")
MISSION = [
    (mav.MAV_CMD_NAV_TAKEOFF, R, [0, 0, 0, NAN], 0, 0, 60.0),
    (31002, mav.MAV_FRAME_MISSION, [0, 1, 0, 0], 0, 0, 0.0),  # HAMMERHEAD right, from hover
]


def test_akro_guide_sets_the_aerobatic_margin(daemon):
    m = daemon.connect()
    m.mav.param_request_read_send(1, 1, b"AKRO_GUIDE", -1)
    pv = wait_for(m, "PARAM_VALUE", lambda p: p.param_id == "AKRO_GUIDE", timeout=5)
    assert pv is not None and pv.param_value == 0, pv
    assert upload(m, MISSION) == mav.MAV_MISSION_DENIED
    assert any("raise the entry" in t for t in m.upload_texts), m.upload_texts
    pv = set_param(m, "AKRO_GUIDE", 1, mav.MAV_PARAM_TYPE_INT32)
    assert pv is not None and pv.param_value == 1, pv
    assert upload(m, MISSION) == mav.MAV_MISSION_ACCEPTED, m.upload_texts
    # Out of range: the old value is echoed.
    pv = set_param(m, "AKRO_GUIDE", 2, mav.MAV_PARAM_TYPE_INT32)
    assert pv is not None and pv.param_value == 1, pv
