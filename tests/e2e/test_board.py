"""`akrod --board`: the daemon flies the separate `sim-plant` process over the MAVLink HIL link
(docs/hil.md), lockstep over TCP loopback; a killed plant is reported as a failsafe.

Binaries: $AKROD_BIN and $SIM_PLANT_BIN (default <repo>/target/release/{akrod,sim-plant})."""
import os
import subprocess
import threading
import time

import pytest
from pymavlink import mavutil

from conftest import AKROD_BIN, REPO, command, keepalive, ready_links, ready_ports, stop_process, upload, wait_for

SIM_PLANT_BIN = os.environ.get("SIM_PLANT_BIN", str(REPO / "target" / "release" / "sim-plant"))
HOME = (47.397742, 8.545594)


def drain(proc):
    proc.log = []
    threading.Thread(target=lambda: [proc.log.append(l) for l in proc.stderr], daemon=True).start()


def start_plant(speedup, kind="tcp", port=0):
    """sim-plant listening on loopback (port 0: a free one); returns (proc, port)."""
    proc = subprocess.Popen([SIM_PLANT_BIN, f"--{kind}", f"127.0.0.1:{port}", "--seed", "5", "--speedup", str(speedup), "--stats-period", "0"],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    line = proc.stderr.readline()
    assert "listening on" in line, f"sim-plant did not start: {line!r} rc={proc.poll()}"
    addr = line.split("listening on", 1)[1].split()[1]
    drain(proc)
    return proc, int(addr.rsplit(":", 1)[1])


def start_daemon(plant_port, state_dir, kind="tcp"):
    proc = subprocess.Popen([AKROD_BIN, "--board", f"{kind}:127.0.0.1:{plant_port}", "--gcs", "udpin:127.0.0.1:0",
                             "--speedup", "0", "--seed", "5", "--state-dir", str(state_dir)],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    line = proc.stderr.readline()
    assert "board ready" in line, f"akrod did not start: {line!r} rc={proc.poll()}"
    drain(proc)
    gcs_port = ready_ports(ready_links(line))[0]
    m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{gcs_port}", source_system=255, source_component=190)
    m.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert m.recv_match(type="HEARTBEAT", blocking=True, timeout=10) is not None, "no heartbeat"
    m.target_system, m.target_component = 1, 1
    return proc, m


def short_mission(alt=10.0):
    mav = mavutil.mavlink
    f = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    lat = HOME[0] + 30.0 / 111320.0
    return [
        (mav.MAV_CMD_NAV_TAKEOFF, f, [0, 0, 0, float("nan")], 0, 0, alt),
        (mav.MAV_CMD_NAV_WAYPOINT, f, [0, 0, 0, float("nan")], int(lat * 1e7), int(HOME[1] * 1e7), alt),
        (mav.MAV_CMD_NAV_LAND, f, [0, 0, 0, float("nan")], 0, 0, 0.0),
    ]


def arm_and_start(m):
    mav = mavutil.mavlink
    # Wait for the EKF to settle on the plant's frames (the flight core refuses to arm before).
    end = time.time() + 30
    ok = False
    while time.time() < end and not ok:
        m.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        a = wait_for(m, "COMMAND_ACK", lambda a: a.command == mav.MAV_CMD_COMPONENT_ARM_DISARM, 2.0)
        ok = a is not None and a.result == mav.MAV_RESULT_ACCEPTED
        if not ok:
            time.sleep(0.5)
    assert ok, "arming refused"
    m.mav.command_long_send(1, 1, mav.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0)
    a = wait_for(m, "COMMAND_ACK", lambda a: a.command == mav.MAV_CMD_MISSION_START, 5.0)
    assert a is not None and a.result == mav.MAV_RESULT_ACCEPTED, a


@pytest.mark.parametrize("kind", ["tcp", "udp"])
def test_board_flies_mission_over_hil(tmp_path, kind):
    mav = mavutil.mavlink
    plant, port = start_plant(speedup=20, kind=kind)
    daemon, m = start_daemon(port, tmp_path / "state", kind=kind)
    stop_ka = keepalive(m)
    try:
        assert upload(m, short_mission()) == mav.MAV_MISSION_ACCEPTED
        arm_and_start(m)
        end = time.time() + 60
        armed_seen, landed_disarmed, max_alt, reached, sim_state = False, False, 0.0, set(), 0
        while time.time() < end and not landed_disarmed:
            msg = m.recv_match(type=["HEARTBEAT", "GLOBAL_POSITION_INT", "MISSION_ITEM_REACHED", "SIM_STATE", "EXTENDED_SYS_STATE"], blocking=True, timeout=1.0)
            if msg is None:
                continue
            t = msg.get_type()
            if t == "GLOBAL_POSITION_INT":
                max_alt = max(max_alt, msg.relative_alt / 1000.0)
            elif t == "MISSION_ITEM_REACHED":
                reached.add(msg.seq)
            elif t == "SIM_STATE":
                sim_state += 1
            elif t == "HEARTBEAT" and msg.get_srcSystem() == 1:
                armed = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
                armed_seen |= armed
                if armed_seen and not armed:
                    ext = wait_for(m, "EXTENDED_SYS_STATE", timeout=3.0)
                    landed_disarmed = ext is not None and ext.landed_state == mav.MAV_LANDED_STATE_ON_GROUND
        print(f"{kind}: max alt {max_alt:.2f} m, reached {sorted(reached)}, {sim_state} SIM_STATE")
        assert landed_disarmed, f"not landed+disarmed; reached {sorted(reached)}, max alt {max_alt:.1f} m"
        assert 8.0 < max_alt < 13.0, max_alt
        assert {0, 1, 2} <= reached, reached
        assert sim_state > 0, "no SIM_STATE from the plant's truth"
        st = wait_for(m, "SYS_STATUS", timeout=3.0)
        assert st is not None and st.errors_comm == 0 and st.drop_rate_comm == 0, st
        assert daemon.poll() is None and plant.poll() is None
    finally:
        stop_ka.set()
        stop_process(daemon)
        stop_process(plant)


@pytest.mark.serial  # the loss reported within 0.2 s wall: alone under xdist (conftest.py at the top)
def test_board_reports_killed_plant_and_keeps_heartbeat(tmp_path):
    mav = mavutil.mavlink
    plant, port = start_plant(speedup=5)
    daemon, m = start_daemon(port, tmp_path / "state")
    stop_ka = keepalive(m)
    try:
        assert upload(m, short_mission(alt=15.0)) == mav.MAV_MISSION_ACCEPTED
        arm_and_start(m)
        up = wait_for(m, "GLOBAL_POSITION_INT", lambda p: p.relative_alt > 3000, timeout=30)
        assert up is not None, "did not climb"
        plant.kill()
        killed = time.time()
        plant.wait()
        lost = wait_for(m, "STATUSTEXT", lambda s: "plant link lost" in s.text, timeout=5)
        delay = time.time() - killed
        assert lost is not None, "no loss reported"
        assert lost.severity <= mav.MAV_SEVERITY_CRITICAL
        print(f"loss reported {delay * 1000:.0f} ms after the kill")
        assert delay < 0.2, f"loss reported after {delay:.3f} s"
        # The daemon lives on and keeps its heartbeat (≈ 1 Hz) without a plant.
        t0 = time.time()
        beats = 0
        while time.time() - t0 < 2.5:
            hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if hb is not None and hb.get_srcSystem() == 1:
                beats += 1
        assert beats >= 2, beats
        assert daemon.poll() is None
        # The flight core knows: its failsafe flag shows in HEARTBEAT/SYS_STATUS, arming is refused.
        S = mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_PREARM_CHECK
        st = wait_for(m, "SYS_STATUS", timeout=3)
        assert st is not None and st.onboard_control_sensors_health & S == 0, st
        hb = wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == 1, timeout=3)
        assert hb is not None and hb.system_status == mav.MAV_STATE_CRITICAL, hb
        # (landed later in this test: disarm first, the plant being gone the core cannot land)
        command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)
        a = command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert a is not None and a.result == mav.MAV_RESULT_DENIED, a
        refused = wait_for(m, "STATUSTEXT", lambda s: "plant link lost" in s.text and "PreArm" in s.text, timeout=3)
        assert refused is not None, "no pre-arm reason"
        # A new plant on the same port: the daemon reconnects by itself (TCP retry every 1 s) and
        # starts over with a fresh core on the ground, disarmed, the mission kept.
        plant, port2 = start_plant(speedup=5, port=port)
        assert port2 == port
        back = wait_for(m, "STATUSTEXT", lambda s: "plant restarted" in s.text, timeout=5)
        assert back is not None, "reconnect not reported"
        hb = wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == 1 and not h.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED, timeout=3)
        assert hb is not None, "not disarmed after the plant restart"
        st = wait_for(m, "SYS_STATUS", lambda st: st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS, timeout=5)
        assert st is not None, "plant-link failsafe not cleared after the reconnect"
        arm_and_start(m)
        up = wait_for(m, "GLOBAL_POSITION_INT", lambda p: p.relative_alt > 3000, timeout=30)
        assert up is not None, "did not fly again after the reconnect"
    finally:
        stop_ka.set()
        stop_process(daemon)
        stop_process(plant)
