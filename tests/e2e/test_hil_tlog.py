"""Plant-link traffic in the tlog (`akrod --board`, parameter LOG_HIL, docs/akrod.md): the
HIL_SENSOR / HIL_GPS / HIL_STATE_QUATERNION frames received and the HIL_ACTUATOR_CONTROLS sent
are written to the session's tlog with the wall time stamp of every record, one reply per sensor
frame; LOG_HIL 0 leaves them out; tools/flightplot still reads the log."""
import subprocess
import sys
from pathlib import Path

from pymavlink import mavutil

from conftest import AKROD_BIN, REPO
from test_board import HOME, start_plant
from conftest import stop_process as stop

DURATION_S = 45.0


def wpl(path, alt=10.0):
    lat = HOME[0] + 30.0 / 111320.0
    rows = [
        (0, 3, 22, 0, 0, alt),
        (1, 3, 16, lat, HOME[1], alt),
        (2, 3, 21, 0, 0, 0.0),
    ]
    lines = ["QGC WPL 110"] + [f"{s}\t0\t{f}\t{c}\t0\t0\t0\tNaN\t{x:.7f}\t{y:.7f}\t{z}\t1" for s, f, c, x, y, z in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def fly(tmp_path, log_hil):
    state = tmp_path / f"state{log_hil}"
    state.mkdir()
    if log_hil is not None:
        (state / "params.toml").write_text(f"LOG_HIL = {log_hil}\n")
    plant, port = start_plant(speedup=0)
    try:
        r = subprocess.run([AKROD_BIN, "--board", f"tcp:127.0.0.1:{port}", "--gcs", "udpout:127.0.0.1:9", "--seed", "5",
                            "--state-dir", str(state), "--mission", str(wpl(tmp_path / "m.waypoints")), "--arm-at", "20",
                            "--duration", str(DURATION_S)], capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
    finally:
        stop(plant)
    (tlog,) = (state / "logs").glob("*.tlog")
    return tlog


def count(tlog):
    log = mavutil.mavlink_connection(str(tlog))
    n, sensor_t, reply_t, stamps = {}, [], [], []
    while True:
        msg = log.recv_match()
        if msg is None:
            break
        t = msg.get_type()
        n[t] = n.get(t, 0) + 1
        stamps.append(msg._timestamp)
        if t == "HIL_SENSOR":
            sensor_t.append(msg.time_usec)
        elif t == "HIL_ACTUATOR_CONTROLS":
            reply_t.append(msg.time_usec)
    return n, sensor_t, reply_t, stamps


def test_board_tlog_holds_one_actuator_reply_per_sensor_frame(tmp_path):
    tlog = fly(tmp_path, None)  # LOG_HIL default 1
    n, sensor_t, reply_t, stamps = count(tlog)
    size = tlog.stat().st_size
    print(f"tlog {size / 1e3:.0f} kB for {DURATION_S:.0f} s: {n.get('HIL_SENSOR')} HIL_SENSOR, {n.get('HIL_GPS')} HIL_GPS, "
          f"{n.get('HIL_STATE_QUATERNION')} HIL_STATE_QUATERNION, {n.get('HIL_ACTUATOR_CONTROLS')} HIL_ACTUATOR_CONTROLS")
    # 50 Hz for 40 s of sensor time (the last frame stops the daemon before its reply is logged
    # at most).
    assert abs(len(sensor_t) - DURATION_S * 50) <= 2, len(sensor_t)
    assert len(reply_t) == len(sensor_t), (len(reply_t), len(sensor_t))
    # Each reply carries the time of the frame it answers, in order.
    assert reply_t == sensor_t
    assert 40 <= n.get("HIL_GPS", 0) <= 46, n.get("HIL_GPS")
    assert n.get("HIL_STATE_QUATERNION", 0) >= len(sensor_t) - 2
    # Wall time stamps never go backwards.
    assert all(b >= a for a, b in zip(stamps, stamps[1:]))
    # The plant's heartbeats are not in the log (the plant has sysid 1 like the vehicle).
    # tools/flightplot still reads it.
    sys.path.insert(0, str(REPO / "tools"))
    from flightplot.tlog import read_tlog
    flight = read_tlog(tlog)
    assert flight.has("LOCAL_POSITION_NED") and flight.has("ATTITUDE")

    off = fly(tmp_path, 0)
    n0, *_ = count(off)
    print(f"LOG_HIL 0: tlog {off.stat().st_size / 1e3:.0f} kB")
    assert not {"HIL_SENSOR", "HIL_GPS", "HIL_STATE_QUATERNION", "HIL_ACTUATOR_CONTROLS"} & set(n0), n0
    assert n0.get("ATTITUDE", 0) > 0
