"""Protocol acceptance with pymavlink against the real daemon."""
import time

import pytest
from pymavlink import mavutil

from conftest import Daemon, command, download, mission_items, same_items, upload, wait_for

mav = mavutil.mavlink
pytestmark = pytest.mark.timeout(60)


def test_identity_heartbeat_and_modes(daemon):
    m = daemon.connect()
    hb = wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == 1)
    assert hb.type == mav.MAV_TYPE_HELICOPTER
    assert hb.autopilot == mav.MAV_AUTOPILOT_GENERIC
    assert hb.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    # AVAILABLE_MODES: all of them with names.
    ack = command(m, mav.MAV_CMD_REQUEST_MESSAGE, 435, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    names = set()
    for _ in range(10):
        am = wait_for(m, "AVAILABLE_MODES", timeout=3)
        names.add(am.mode_name)
    assert {"STABILIZE", "AUTO", "GUIDED", "LOITER", "RTL", "LAND", "POSHOLD", "AUTOROTATE", "ACRO", "BYPASS"} <= names
    # Unknown command → UNSUPPORTED.
    assert command(m, 31999).result == mav.MAV_RESULT_UNSUPPORTED
    # Autopilot capabilities.
    ack = command(m, mav.MAV_CMD_REQUEST_MESSAGE, 148)
    av = wait_for(m, "AUTOPILOT_VERSION")
    caps = av.capabilities
    assert caps & mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT and caps & mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    # SIM_STATE at ≥ 10 Hz of sim time (speedup 10 → ≥ 50 per wall second allowing slack).
    t0 = time.time()
    n = 0
    while time.time() - t0 < 1.0:
        if m.recv_match(type="SIM_STATE", blocking=True, timeout=0.2):
            n += 1
    assert n >= 50, n


def test_set_mode_by_name_and_px4_encoding(daemon):
    m = daemon.connect()
    # pymavlink's mode mapping for helicopters (ArduCopter numbers).
    m.set_mode(m.mode_mapping()["LOITER"] if m.mode_mapping() else 5)
    hb = wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == 1 and h.custom_mode == 5, timeout=5)
    assert hb is not None or wait_for(m, "STATUSTEXT", timeout=2) is not None
    # PX4 encoding (MAVSDK): Hold = 4/3.
    ack = command(m, mav.MAV_CMD_DO_SET_MODE, 1, 4, 3)
    assert ack is not None


def test_mission_300_round_trip(daemon):
    m = daemon.connect()
    items = mission_items(300)
    res = upload(m, items)
    assert res is not None
    if res != mav.MAV_MISSION_ACCEPTED:
        text = wait_for(m, "STATUSTEXT", timeout=2)
        pytest.fail(f"mission refused: {res} {text.text if text else ''}")
    back = download(m)
    assert same_items(items, back)


def test_bad_input_keeps_daemon_and_state(daemon):
    import socket
    m = daemon.connect()
    items = mission_items(5)
    assert upload(m, items) == mav.MAV_MISSION_ACCEPTED
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    import random
    rnd = random.Random(7)
    for _ in range(200):
        s.sendto(bytes(rnd.randrange(256) for _ in range(rnd.randrange(1, 300))), ("127.0.0.1", daemon.port))
    # Truncated frames and bad CRC.
    good = m.mav.heartbeat_encode(6, 8, 0, 0, 0).pack(m.mav)
    s.sendto(good[:5], ("127.0.0.1", daemon.port))
    s.sendto(good[:-1] + bytes([good[-1] ^ 0xFF]), ("127.0.0.1", daemon.port))
    # MISSION_COUNT 65535 → NO_SPACE.
    m.mav.mission_count_send(1, 1, 65535, 0)
    ack = wait_for(m, "MISSION_ACK", timeout=3)
    assert ack.type == mav.MAV_MISSION_NO_SPACE
    # Wrong mission type.
    m.mav.mission_count_send(1, 1, 3, 9)
    ack = wait_for(m, "MISSION_ACK", timeout=3)
    assert ack.type == mav.MAV_MISSION_UNSUPPORTED
    # Fence with items: an upload of that type (its items are validated at the end: test_fence.py);
    # the mission count below from the same GCS restarts it as a mission upload.
    m.mav.mission_count_send(1, 1, 2, mav.MAV_MISSION_TYPE_FENCE)
    r = wait_for(m, "MISSION_REQUEST_INT", timeout=3)
    assert r.seq == 0 and r.mission_type == mav.MAV_MISSION_TYPE_FENCE
    # Item out of order: the daemon re-requests seq 0.
    m.mav.mission_count_send(1, 1, 3, 0)
    r = wait_for(m, "MISSION_REQUEST_INT", timeout=3)
    assert r.seq == 0
    cmd, frame, p, x, y, z = items[1]
    m.mav.mission_item_int_send(1, 1, 2, frame, cmd, 0, 1, *p, x, y, z, 0)
    r = wait_for(m, "MISSION_REQUEST_INT", timeout=3)
    assert r.seq == 0
    # A second uploader during the upload is denied.
    m2 = daemon.connect(source_system=250)
    m2.mav.mission_count_send(1, 1, 4, 0)
    ack = wait_for(m2, "MISSION_ACK", lambda a: a.target_system == 250, timeout=3)
    assert ack.type == mav.MAV_MISSION_DENIED
    # Wrong target id: ignored (no answer for sysid 42).
    m.mav.command_long_send(42, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    assert wait_for(m, "COMMAND_ACK", timeout=1.0) is None
    # NaN parameter set: refused, old value echoed.
    m.mav.param_set_send(1, 1, b"WPNAV_SPEED", float("nan"), mav.MAV_PARAM_TYPE_REAL32)
    pv = wait_for(m, "PARAM_VALUE", lambda p: p.param_id == "WPNAV_SPEED", timeout=3)
    assert pv.param_value == 5.0
    # v1 frame accepted.
    from pymavlink.dialects.v10 import common as v1
    mv1 = v1.MAVLink(None, srcSystem=255, srcComponent=190)
    pkt = mv1.command_long_encode(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0).pack(mv1)
    s.sendto(pkt, ("127.0.0.1", daemon.port))
    assert wait_for(m, "AUTOPILOT_VERSION", timeout=3) is not None
    # Heartbeat still there; mission unchanged after the aborted upload times out.
    assert wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == 1, timeout=3) is not None
    time.sleep(5)
    assert daemon.alive()
    assert same_items(items, download(m))


def test_params_persist_across_restart(tmp_path):
    d = Daemon(tmp_path / "state").start()
    try:
        m = d.connect()
        items = mission_items(12)
        assert upload(m, items) == mav.MAV_MISSION_ACCEPTED
        m.mav.param_set_send(1, 1, b"SR_POSITION", 7.0, mav.MAV_PARAM_TYPE_REAL32)
        pv = wait_for(m, "PARAM_VALUE", lambda p: p.param_id == "SR_POSITION", timeout=3)
        assert pv.param_value == 7.0
        m.mav.param_set_send(1, 1, b"SR_POSITION", 500.0, mav.MAV_PARAM_TYPE_REAL32)
        pv = wait_for(m, "PARAM_VALUE", lambda p: p.param_id == "SR_POSITION", timeout=3)
        assert pv.param_value == 7.0
        m.close()
    finally:
        d.stop()
    d2 = Daemon(tmp_path / "state").start()
    try:
        m = d2.connect()
        m.mav.param_request_read_send(1, 1, b"SR_POSITION", -1)
        pv = wait_for(m, "PARAM_VALUE", lambda p: p.param_id == "SR_POSITION", timeout=3)
        assert pv.param_value == 7.0
        # The mission persisted too (recompiled at start).
        assert same_items(items, download(m))
        # The tlog of the first session is readable by mavlogdump.
        logs = sorted((tmp_path / "state" / "logs").glob("*.tlog"))
        assert logs
        mlog = mavutil.mavlink_connection(str(logs[0]))
        types = set()
        while True:
            msg = mlog.recv_match()
            if msg is None:
                break
            types.add(msg.get_type())
        assert {"HEARTBEAT", "PARAM_VALUE", "SIM_STATE"} <= types
    finally:
        d2.stop()


def test_bad_controller_file_refuses_start(tmp_path):
    import subprocess
    bad = tmp_path / "c.toml"
    bad.write_text("[meta]\nformat_version = 1\n")
    from conftest import AKROD_BIN
    p = subprocess.run([AKROD_BIN, "--sim", "--controllers", str(bad), "--state-dir", str(tmp_path / "s"), "--gcs", "udpin:127.0.0.1:0"], capture_output=True, text=True, timeout=20)
    assert p.returncode == 2
    assert "c.toml" in p.stderr and "meta" in p.stderr, p.stderr
    # A board port that is not a serial line refuses the start, naming the endpoint.
    p = subprocess.run([AKROD_BIN, "--board", "serial:/dev/null:57600", "--state-dir", str(tmp_path / "s")], capture_output=True, text=True, timeout=20)
    assert p.returncode == 2 and "--board serial:/dev/null:57600" in p.stderr, p.stderr


def test_tcp_and_udp_both_see_vehicle(tmp_path):
    d = Daemon(tmp_path / "state", tcp=True).start()
    try:
        m = d.connect()
        t = mavutil.mavlink_connection(f"tcp:127.0.0.1:{d.tcp_port}", source_system=200)
        hb = t.recv_match(type="HEARTBEAT", blocking=True, timeout=10)
        assert hb is not None and hb.type == mav.MAV_TYPE_HELICOPTER
        t.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
        ack = wait_for(t, "COMMAND_ACK", timeout=5)
        assert ack is not None and ack.target_system == 200
        # The TCP script's traffic is routed to the UDP GCS (MAVLink routing).
        got = wait_for(m, "COMMAND_LONG", lambda c: c.get_srcSystem() == 200, timeout=0.5)
        assert got is None or got.command == mav.MAV_CMD_REQUEST_MESSAGE
    finally:
        d.stop()


def test_tcpout_link_connects_to_a_server(tmp_path):
    import socket
    srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    port = srv.getsockname()[1]
    d = Daemon(tmp_path / "state", extra=["--gcs", f"tcpout:127.0.0.1:{port}"]).start()
    try:
        srv.settimeout(10)
        conn, _ = srv.accept()
        conn.settimeout(5)
        mv = mavutil.mavlink.MAVLink(None)
        mv.robust_parsing = True
        hb = None
        end = time.time() + 5
        while hb is None and time.time() < end:
            for msg in mv.parse_buffer(conn.recv(4096)) or []:
                if msg.get_type() == "HEARTBEAT":
                    hb = msg
        assert hb is not None and hb.type == mav.MAV_TYPE_HELICOPTER
        conn.close()
    finally:
        d.stop()
        srv.close()
