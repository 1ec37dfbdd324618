"""CTL_RATE_HZ (issue 7: the controller rate as a parameter): PARAM_SET is answered with
PARAM_VALUE and "takes effect after a restart" (only 50, 100, 200 accepted); restarted on the same
state dir, akrod flies the 100 Hz controllers (HIGHRES_IMU requested at 100 Hz comes every 10 ms
of sensor time: one core step each) and hovers; with --board a plant at another sensor rate is
reported."""
import math
import socket
import subprocess
import time

from pymavlink import mavutil

from conftest import Daemon, command, keepalive, set_param, wait_for
from test_board import start_plant, drain
from conftest import stop_process as stop
from conftest import AKROD_BIN, UNHEARD, free_port, ready_links, ready_ports

mav = mavutil.mavlink


def set_ctl_rate(tmp_path, rate):
    d = Daemon(tmp_path / "state", speedup=10).start()
    try:
        m = d.connect()
        pv = set_param(m, "CTL_RATE_HZ", rate, mav.MAV_PARAM_TYPE_INT32)
        assert pv is not None and pv.param_value == rate, pv
        t = wait_for(m, "STATUSTEXT", lambda s: "CTL_RATE_HZ takes effect after a restart" in s.text, timeout=3)
        assert t is not None, "no restart notice"
        pv = set_param(m, "CTL_RATE_HZ", 75, mav.MAV_PARAM_TYPE_INT32)
        assert pv is not None and pv.param_value == rate, "75 Hz is no shipped rate: old value echoed"
        time.sleep(0.3)   # persisted by the vehicle task
    finally:
        d.stop()


def test_ctl_rate_100_after_restart_hovers(tmp_path):
    set_ctl_rate(tmp_path, 100)
    d = Daemon(tmp_path / "state", speedup=10).start()
    try:
        m = d.connect()
        stop_ka = keepalive(m)
        pv = None
        while pv is None:
            m.mav.param_request_read_send(1, 1, b"CTL_RATE_HZ", -1)
            pv = wait_for(m, "PARAM_VALUE", lambda p: p.param_id == "CTL_RATE_HZ", timeout=2)
        assert pv.param_value == 100, pv
        # HIGHRES_IMU at 100 Hz: streams are due on core steps, so 10 ms apart only at 100 Hz.
        assert command(m, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 105, 10000).result == mav.MAV_RESULT_ACCEPTED
        stamps = []
        while len(stamps) < 50:
            msg = wait_for(m, "HIGHRES_IMU", timeout=5)
            assert msg is not None
            stamps.append(msg.time_usec)
        deltas = {b - a for a, b in zip(stamps, stamps[1:])}
        assert deltas == {10000}, sorted(deltas)
        assert wait_for(m, "SYS_STATUS", lambda s: s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout=30)
        m.set_mode(4)   # GUIDED
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        assert command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10).result == mav.MAV_RESULT_ACCEPTED
        assert wait_for(m, "GLOBAL_POSITION_INT", lambda p: p.relative_alt > 9500, timeout=30), "did not climb to 10 m"
        # 20 s of hover (simulated: 2 s of wall time at speedup 10) after 5 s of settling.
        t_end, samples = None, []
        while True:
            msg = wait_for(m, "GLOBAL_POSITION_INT", timeout=5)
            assert msg is not None
            t = msg.time_boot_ms / 1000.0
            t_end = t_end or t + 25.0
            if t > t_end:
                break
            if t > t_end - 20.0:
                samples.append((msg.lat * 1e-7, msg.lon * 1e-7, msg.relative_alt / 1000.0))
        n = len(samples)
        mean = [sum(s[i] for s in samples) / n for i in range(3)]
        dn = [(s[0] - mean[0]) * 111320.0 for s in samples]
        de = [(s[1] - mean[1]) * 111320.0 * math.cos(math.radians(mean[0])) for s in samples]
        rms_h = math.sqrt(sum(a * a + b * b for a, b in zip(dn, de)) / n)
        print(f"100 Hz hover: {n} samples, mean alt {mean[2]:.2f} m, horizontal RMS about the mean {rms_h:.3f} m")
        assert abs(mean[2] - 10.0) < 0.5 and rms_h < 1.0, (mean, rms_h)
        stop_ka.set()
    finally:
        d.stop()


def test_board_reports_a_plant_at_another_rate(tmp_path):
    set_ctl_rate(tmp_path, 200)
    port = free_port(socket.SOCK_STREAM)  # sim-plant listens there, after akrod started
    # The daemon first (it retries the plant every 1 s), so that the GCS hears the report.
    daemon = subprocess.Popen([AKROD_BIN, "--board", f"tcp:127.0.0.1:{port}", "--gcs", "udpin:127.0.0.1:0", "--state-dir", str(tmp_path / "state")],
                              stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    plant = None
    try:
        line = daemon.stderr.readline()
        assert "board ready" in line and "control 200 Hz" in line, line
        drain(daemon)
        gcs_port = ready_ports(ready_links(line))[0]
        m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{gcs_port}", source_system=255, source_component=190)
        m.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert m.recv_match(type="HEARTBEAT", blocking=True, timeout=10) is not None
        plant, _ = start_plant(speedup=5, port=port)
        texts = []
        end = time.time() + 8
        while time.time() < end:
            t = m.recv_match(type="STATUSTEXT", blocking=True, timeout=0.5)
            if t is not None:
                texts.append(t.text)
        joined = "".join(texts)   # (STATUSTEXT carries 50 characters a chunk)
        want = "plant sensor period 20.0 ms (50 Hz) does not match the control rate 200 Hz (CTL_RATE_HZ)"
        print(texts)
        assert want in joined, texts
        assert joined.count("does not match") == 1, "reported once per plant session"
    finally:
        stop(daemon)
        if plant is not None:
            stop(plant)


def test_100_hz_over_tcp_is_bit_identical_to_embedded(tmp_path):
    """CTL_RATE_HZ 100 with `sim-plant --imu-rate 100`: the hover (takeoff 10 m, loiter, land)
    flown by the deterministic start gives the embedded run's truth bit for bit, 100 frames per
    simulated second (the embedded plant's IMU follows CTL_RATE_HZ)."""
    import test_deterministic as det
    from test_free_run import HOVER_WPL
    mission = tmp_path / "hover.waypoints"
    mission.write_text(HOVER_WPL)
    for name in ("s_emb", "s_tcp"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "params.toml").write_text("CTL_RATE_HZ = 100\n")
    args = lambda name, plant: [AKROD_BIN, *plant, "--gcs", UNHEARD, "--speedup", "0", "--seed", "5",
                                "--state-dir", str(tmp_path / name), "--mission", str(mission), "--arm-at", "15", "--duration", "60"]
    emb = tmp_path / "emb.csv"
    r = subprocess.run(args("s_emb", ["--sim"]) + ["--truth-csv", str(emb)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "control 100 Hz" in r.stderr, r.stderr
    hil = tmp_path / "hil.csv"
    plant = subprocess.Popen([det.SIM_PLANT_BIN, "--tcp", "127.0.0.1:0", "--imu-rate", "100", "--seed", "5", "--speedup", "0", "--stats-period", "0",
                              "--duration", "60", "--truth-csv", str(hil)], stderr=subprocess.PIPE, text=True)
    try:
        line = plant.stderr.readline()
        assert "imu 100 Hz" in line, line
        port = line.split("listening on", 1)[1].split()[1].rsplit(":", 1)[1]
        r = subprocess.run(args("s_tcp", ["--board", f"tcp:127.0.0.1:{port}"]), capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        assert plant.wait(timeout=30) == 0
    finally:
        if plant.poll() is None:
            plant.kill()
            plant.wait()
    a, b = emb.read_text().splitlines(), hil.read_text().splitlines()
    assert len(a) == len(b) == 60 * 100 + 1, (len(a), len(b))
    d = det.first_difference(a, b)
    assert d is None, f"truth differs from line {d}: {a[d]!r} vs {b[d]!r}"
    alt = [-float(l.split(",")[3]) for l in a[1:]]
    assert max(alt) > 9.5 and a[-1].endswith(",1"), (max(alt), a[-1])   # climbed, landed
