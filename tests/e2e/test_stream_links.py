"""Message intervals are per link, and no link can silence or flood HEARTBEAT (issue 17, item 3).

Two ground stations on two UDP ports of one akrod: A tries HEARTBEAT off and at 1 µs (DENIED, with
the reason in a STATUSTEXT), turns ATTITUDE off and stops every REQUEST_DATA_STREAM group; B asks
for ATTITUDE at 20 Hz. Then, counted on the vehicle clock (time_boot_ms, speedup 10): HEARTBEAT at
1 Hz ± 10 % on both links, no ATTITUDE on A, B's ATTITUDE at its 20 Hz."""
import time

import pytest
from pymavlink import mavutil

from conftest import Daemon, command, wait_for

mav = mavutil.mavlink


def status_texts(m, seconds):
    end, texts = time.time() + seconds, []
    while time.time() < end:
        t = m.recv_match(type="STATUSTEXT", blocking=True, timeout=0.1)
        if t is not None:
            texts.append(t.text)
    return texts


def count_on_vehicle_clock(links, wall_s):
    """Per link: message counts and the span of time_boot_ms seen [s], over `wall_s` of wall time."""
    stats = [{"n": {}, "t0": None, "t1": None} for _ in links]
    end = time.time() + wall_s
    while time.time() < end:
        idle = True
        for m, st in zip(links, stats):
            msg = m.recv_match(blocking=False)
            if msg is None:
                continue
            idle = False
            name = msg.get_type()
            st["n"][name] = st["n"].get(name, 0) + 1
            t = getattr(msg, "time_boot_ms", None)
            if t is not None:
                st["t0"] = t if st["t0"] is None else min(st["t0"], t)
                st["t1"] = t if st["t1"] is None else max(st["t1"], t)
        if idle:
            time.sleep(0.001)
    return [(st["n"], (st["t1"] - st["t0"]) / 1000.0) for st in stats]


@pytest.mark.timeout(60)
def test_heartbeat_fixed_and_intervals_per_link(tmp_path):
    d = Daemon(tmp_path / "state", extra=["--gcs", "udpin:127.0.0.1:0"], speedup=10).start()
    port_b = d.link_ports[1]
    try:
        a = d.connect(source_system=255)
        b = d.connect(source_system=254, port=port_b)
        for us in (-1, 1):
            ack = command(a, mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_HEARTBEAT, us)
            assert ack is not None and ack.result == mav.MAV_RESULT_DENIED, (us, ack)
        assert any("HEARTBEAT is always sent at 1 Hz" in t for t in status_texts(a, 0.5))
        ack = command(a, mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE, -2)
        assert ack.result == mav.MAV_RESULT_DENIED, "intervals below -1 are invalid"
        assert command(a, mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE, -1).result == mav.MAV_RESULT_ACCEPTED
        a.mav.request_data_stream_send(1, 1, mav.MAV_DATA_STREAM_ALL, 0, 0)
        assert command(b, mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE, 50_000).result == mav.MAV_RESULT_ACCEPTED
        # What was queued before the requests took effect goes first.
        count_on_vehicle_clock([a, b], 0.3)
        (na, span_a), (nb, span_b) = count_on_vehicle_clock([a, b], 4.0)
        hz = lambda n, name, span: n.get(name, 0) / span
        print(f"vehicle time A {span_a:.1f} s, B {span_b:.1f} s; HEARTBEAT A {hz(na, 'HEARTBEAT', span_a):.3f} Hz, "
              f"B {hz(nb, 'HEARTBEAT', span_b):.3f} Hz; ATTITUDE A {na.get('ATTITUDE', 0)}, B {hz(nb, 'ATTITUDE', span_b):.2f} Hz; "
              f"GLOBAL_POSITION_INT A {na.get('GLOBAL_POSITION_INT', 0)}, B {hz(nb, 'GLOBAL_POSITION_INT', span_b):.2f} Hz")
        assert span_a > 20 and span_b > 20, (span_a, span_b)
        for n, span in ((na, span_a), (nb, span_b)):
            assert abs(hz(n, "HEARTBEAT", span) - 1.0) <= 0.1, (n, span)
        assert na.get("ATTITUDE", 0) == 0 and na.get("GLOBAL_POSITION_INT", 0) == 0, na
        assert abs(hz(nb, "ATTITUDE", span_b) - 20.0) <= 2.0, nb
        # B keeps the SR_* default of the groups A stopped (SR_POSITION 4 Hz).
        assert abs(hz(nb, "GLOBAL_POSITION_INT", span_b) - 4.0) <= 0.5, nb
        assert d.alive()
    finally:
        d.stop()
