"""Nothing a link sends brings the helicopter down (issue 17), against the real daemon: the
out-of-range GUIDED traffic of the report is refused at the door naming the field, a stream of
random and extreme commands and setpoints in flight never disarms it, and LAND then lands it."""
import math
import random
import time

import pytest
from pymavlink import mavutil

from conftest import Daemon, command, keepalive, take_off, wait_for

mav = mavutil.mavlink
HOME = (47.397742, 8.545594, 488.0)


def airborne(tmp_path, alt=30.0, speedup=5.0):
    d = Daemon(tmp_path / "state", speedup=speedup).start()
    m = d.connect()
    m.keep = keepalive(m)
    take_off(m, alt, within_m=3.0, timeout=60 / speedup * 10, ready_timeout=30)
    return d, m


def command_int(m, cmd, frame, x, y, z=0.0, p=(0.0, 0.0, 0.0, 0.0)):
    m.mav.command_int_send(1, 1, frame, cmd, 0, 0, p[0], p[1], p[2], p[3], x, y, z)


def ack_and_text(m, cmd, timeout=5.0):
    """The COMMAND_ACK of `cmd` and the STATUSTEXT (chunks joined) that came with it: read until
    0.5 s after the ACK."""
    texts, end, ack = [], time.time() + timeout, None
    while time.time() < end:
        msg = m.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=0.2)
        if msg is not None and msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
        elif msg is not None and msg.command == cmd and ack is None:
            ack, end = msg, time.time() + 0.5
    return ack, "".join(texts)


def text_matching(m, needle, timeout=5.0):
    return wait_for(m, "STATUSTEXT", lambda t: needle in t.text, timeout=timeout)


def land_and_watch(m, timeout=120.0):
    """LAND; returns the relative altitude [m] the vehicle was at when it reported disarmed."""
    assert command(m, mav.MAV_CMD_NAV_LAND).result == mav.MAV_RESULT_ACCEPTED
    alt, end = None, time.time() + timeout
    while time.time() < end:
        msg = m.recv_match(type=["GLOBAL_POSITION_INT", "HEARTBEAT"], blocking=True, timeout=1)
        if msg is None:
            continue
        if msg.get_type() == "GLOBAL_POSITION_INT":
            alt = msg.relative_alt / 1000.0
        elif msg.get_srcSystem() == 1 and not msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED:
            return alt
    raise AssertionError(f"not landed after {timeout} s (at {alt} m)")


@pytest.mark.timeout(150)
def test_the_reported_guided_traffic_is_refused_naming_the_field(tmp_path):
    d, m = airborne(tmp_path)
    try:
        # COMMAND_INT NAV_LAND in frame 11 (terrain) at 90° latitude.
        command_int(m, mav.MAV_CMD_NAV_LAND, 11, 900000000, 85455940)
        ack, txt = ack_and_text(m, mav.MAV_CMD_NAV_LAND)
        assert ack.result == mav.MAV_RESULT_DENIED and "frame 11" in txt, txt
        # DO_REPOSITION at −123° latitude, and 5 km from home.
        command_int(m, mav.MAV_CMD_DO_REPOSITION, 6, -1230000000, 85455940, 30.0, (-1, 1, 0, math.nan))
        ack, txt = ack_and_text(m, mav.MAV_CMD_DO_REPOSITION)
        assert ack.result == mav.MAV_RESULT_DENIED and "latitude -123" in txt, txt
        command_int(m, mav.MAV_CMD_DO_REPOSITION, 6, int((HOME[0] + 0.045) * 1e7), int(HOME[1] * 1e7), 30.0, (-1, 1, 0, math.nan))
        ack, txt = ack_and_text(m, mav.MAV_CMD_DO_REPOSITION)
        assert ack.result == mav.MAV_RESULT_DENIED and "LIM_DIST_MAX" in txt, txt
        # DO_ORBIT with a radius of 1e9 m.
        command_int(m, mav.MAV_CMD_DO_ORBIT, 6, int(HOME[0] * 1e7), int(HOME[1] * 1e7), 30.0, (1e9, 2, 0, math.nan))
        ack, txt = ack_and_text(m, mav.MAV_CMD_DO_ORBIT)
        assert ack.result == mav.MAV_RESULT_DENIED and "radius" in txt, txt
        # Setpoints: −123° latitude; ±inf accelerations it is told to use.
        m.mav.set_position_target_global_int_send(0, 1, 1, 6, 0, -1230000000, 85455940, 30.0, 0, 0, 0, 0, 0, 0, 0, 0)
        assert text_matching(m, "latitude -123"), "no refusal text"
        m.mav.set_position_target_local_ned_send(0, 1, 1, 1, 0, 0.0, 0.0, -30.0, 0, 0, 0, math.inf, -math.inf, 0, 0, 0)
        assert text_matching(m, "afx inf"), "no refusal text"
        # Still flying where it was.
        g = wait_for(m, "GLOBAL_POSITION_INT", timeout=5)
        hb = wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == 1, timeout=5)
        assert hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED and g.relative_alt > 25000, (hb, g)
        alt = land_and_watch(m)
        assert alt is not None and alt < 0.5, f"disarmed at {alt} m"
    finally:
        m.keep.set()
        d.stop()
    assert d.proc.returncode in (0, -15), d.proc.returncode


def random_frame(m, r):
    """One random GUIDED message with random and extreme values (never the force-disarm)."""
    specials = [0.0, 1.0, -1.0, math.nan, math.inf, -math.inf, 1e9, -1e9, 90.0, -123.0, 52.0, 3.4e38]

    def f():
        return r.choice(specials) if r.random() < 0.5 else r.uniform(-1e4, 1e4)

    def i32():
        return r.choice([0, 900000000, -1230000000, 2**31 - 1, -2**31, int(HOME[0] * 1e7) + r.randint(-50000, 50000)])

    k = r.random()
    if k < 0.35:
        cmd = r.choice([16, 20, 21, 22, 34, 176, 178, 179, 192, 207, 224, 300, 400, 511, 512, 31010, 65000])
        p = [f() for _ in range(7)]
        if cmd == 400:
            p[1] = 0.0  # never the force-disarm magic
        if r.random() < 0.5:
            m.mav.command_long_send(1, 1, cmd, 0, *p)
        else:
            m.mav.command_int_send(1, 1, r.choice([0, 3, 5, 6, 10, 11, 1, 255]), cmd, 0, 0, *p[:4], i32(), i32(), p[6])
    elif k < 0.65:
        m.mav.set_position_target_global_int_send(0, 1, 1, r.choice([0, 3, 5, 6, 11, 12]), r.randint(0, 0xFFF), i32(), i32(), f(), *[f() for _ in range(8)])
    elif k < 0.9:
        m.mav.set_position_target_local_ned_send(0, 1, 1, r.choice([1, 7, 8, 9, 4, 21]), r.randint(0, 0xFFF), *[f() for _ in range(11)])
    else:
        m.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, r.choice([3, 4, 5, 6, 9, 16, 2, 7, math.nan]), 0, 0, 0, 0, 0)


@pytest.mark.timeout(150)
def test_in_flight_fuzz_of_commands_and_setpoints_never_disarms_in_the_air(tmp_path):
    d, m = airborne(tmp_path, alt=40.0)
    r = random.Random(17)
    sent, lowest, alt, landed, end = 0, 1e9, None, False, time.time() + 15.0
    try:
        while time.time() < end and not landed:
            random_frame(m, r)
            sent += 1
            while True:
                msg = m.recv_match(type=["HEARTBEAT", "GLOBAL_POSITION_INT"], blocking=False)
                if msg is None:
                    break
                if msg.get_type() == "GLOBAL_POSITION_INT":
                    alt = msg.relative_alt / 1000.0
                    lowest = min(lowest, alt)
                elif msg.get_srcSystem() == 1 and not msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED:
                    # Only on the skids (a fuzzed RTL or LAND may land it).
                    assert alt is not None and alt < 0.5, f"disarmed at {alt} m after {sent} frames"
                    landed = True
            time.sleep(0.01)
        print(f"{sent} fuzzed frames, lowest {lowest:.1f} m, landed by the fuzz: {landed}")
        assert d.alive()
        if not landed:
            # Back to GUIDED (the fuzz may have left it in any navigated mode), then LAND.
            command(m, mav.MAV_CMD_DO_SET_MODE, 1, 4)
            alt = land_and_watch(m)
            assert alt is not None and alt < 0.5, f"disarmed at {alt} m"
    finally:
        m.keep.set()
        d.stop()
