"""Identification flights against the real akrod binary (thesis 5.2, docs/akrod.md "Identification").

GIVEN the simulated helicopter in position hold at 20 m WHEN AKRO_IDENT (MAV_CMD_USER_1, 31010)
starts the sweep on each channel in turn THEN it is acknowledged, announced and finished by
STATUSTEXT, the helicopter stays near the hold point, and the tlog holds ACTUATOR_CONTROL_TARGET,
HIGHRES_IMU, ATTITUDE_QUATERNION and LOCAL_POSITION_NED at every 50 Hz control tick of the sweep
(tlog only: the ground station never sees them). The reference path R* streams as
POSITION_TARGET_LOCAL_NED / ATTITUDE_TARGET while flown, not on the ground. Refusals: on the ground, with bad parameters,
while a sweep runs. `--plant-airframe` / `sim-plant --airframe` refuse a bad file naming the key.
"""
import math
import os
import subprocess
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from conftest import AKROD_BIN, REPO, Daemon, command, keepalive, set_param, wait_for

mav = mavutil.mavlink
AKRO_IDENT = 31010
CHANNELS = {1: "d_lat", 2: "d_lon", 3: "d_col", 4: "d_yaw"}
T1_S = 2.0
# Simulated/wall time: fast, yet slow enough that pymavlink keeps up with the telemetry on a
# loaded machine (at 25x a lost UDP datagram can be an ACK).
SPEEDUP = 10
SIM_PLANT_BIN = os.environ.get("SIM_PLANT_BIN", str(Path(AKROD_BIN).parent / "sim-plant"))


def texts_until(m, pred, timeout, on_msg=None, types=()):
    """STATUSTEXTs until one satisfies `pred` (returned, with all seen); other `types` go to on_msg."""
    seen = []
    end = time.time() + timeout
    while time.time() < end:
        msg = m.recv_match(type=["STATUSTEXT", *types], blocking=True, timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() != "STATUSTEXT":
            on_msg(msg)
            continue
        seen.append(msg.text)
        if pred(msg.text):
            return msg.text, seen
    return None, seen


def ident(m, start, axis=0, amp=0.0):
    m.mav.command_long_send(1, 1, AKRO_IDENT, 0, start, axis, amp, 0, 0, 0, 0)
    return wait_for(m, "COMMAND_ACK", lambda a: a.command == AKRO_IDENT, 5)


def refused(m, start, axis=0, amp=0.0):
    """ACK result and the STATUSTEXT reason of a refused AKRO_IDENT."""
    ack = ident(m, start, axis, amp)
    t = wait_for(m, "STATUSTEXT", lambda s: s.text.startswith("ident") or "identification" in s.text, 3)
    return ack.result, (t.text if t else None)


def read_tlog(path):
    # The default dialect (ardupilotmega, includes common): naming one would switch pymavlink's
    # global dialect for every later test.
    log = mavutil.mavlink_connection(str(path))
    out = []
    while True:
        msg = log.recv_match(type=["ACTUATOR_CONTROL_TARGET", "HIGHRES_IMU", "ATTITUDE_QUATERNION", "LOCAL_POSITION_NED"])
        if msg is None:
            return out
        out.append(msg)


def command_retry(m, cmd, *params, tries=3):
    """An idempotent command, re-sent when its ACK is lost (a loaded machine drops UDP)."""
    for _ in range(tries):
        ack = command(m, cmd, *params, timeout=3.0)
        if ack is not None:
            return ack
    raise AssertionError(f"no COMMAND_ACK for {cmd} after {tries} tries")


def reference_path_streams(m):
    """R* in position hold at 20 m: POSITION_TARGET_LOCAL_NED at the hold point with zero velocity,
    ATTITUDE_TARGET near level with hover collective; rates settable by SET_MESSAGE_INTERVAL."""
    p = wait_for(m, "POSITION_TARGET_LOCAL_NED", timeout=3)
    assert p is not None and abs(p.z + 20.0) < 0.5 and math.hypot(p.vx, p.vy) < 0.05, p
    assert p.type_mask == 64 | 128 | 256 | 1024 | 2048 and p.coordinate_frame == mav.MAV_FRAME_LOCAL_NED
    a = wait_for(m, "ATTITUDE_TARGET", timeout=3)
    w, x, y, z = a.q
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, 1 - 2 * (x * x + y * y)))))
    assert a is not None and tilt < 10.0 and 0.2 < a.thrust < 0.5 and a.type_mask == 0, (a, tilt)
    for msgid, name, us in ((85, "POSITION_TARGET_LOCAL_NED", 100_000), (83, "ATTITUDE_TARGET", 50_000)):
        assert command_retry(m, mav.MAV_CMD_SET_MESSAGE_INTERVAL, msgid, us).result == mav.MAV_RESULT_ACCEPTED
        wait_for(m, name, timeout=1)
        ts = [wait_for(m, name, timeout=2).time_boot_ms for _ in range(15)]
        # Mean spacing on the vehicle clock (the 20 ms control ticks quantise single gaps).
        dt = (ts[-1] - ts[0]) / (len(ts) - 1)
        assert abs(dt - us / 1000) < 0.1 * us / 1000, f"{name}: {dt:.1f} ms between messages, asked {us // 1000}"
        assert command_retry(m, mav.MAV_CMD_SET_MESSAGE_INTERVAL, msgid, 0).result == mav.MAV_RESULT_ACCEPTED


def ned_m(truth, ref):
    dn = (truth.lat - ref.lat) * 111320.0
    de = (truth.lon - ref.lon) * 111320.0 * math.cos(math.radians(ref.lat))
    return math.sqrt(dn * dn + de * de + (truth.alt - ref.alt) ** 2)


@pytest.mark.timeout(90)
def test_sweep_on_each_channel_in_position_hold(tmp_path):
    d = Daemon(tmp_path / "state", speedup=SPEEDUP).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        # Refusals on the ground, and parameter range checks.
        code, why = refused(m, 1)
        assert code == mav.MAV_RESULT_DENIED and "disarmed" in why, (code, why)
        assert abs(set_param(m, "ID_T1", T1_S).param_value - T1_S) < 1e-6
        assert abs(set_param(m, "ID_AMP", 0.5).param_value - 0.05) < 1e-6, "0.5 is outside [0.001, 0.3]: old value kept"
        code, why = refused(m, 1, axis=7)
        assert code == mav.MAV_RESULT_DENIED and "axis 7" in why, (code, why)
        # Take off to 20 m, then position hold.
        assert wait_for(m, "SYS_STATUS", lambda s: s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout=20)
        # No trajectory on the ground: no reference path in the telemetry.
        assert wait_for(m, ["POSITION_TARGET_LOCAL_NED", "ATTITUDE_TARGET"], timeout=0.5) is None
        m.set_mode(4)
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        code, why = refused(m, 1)
        assert code == mav.MAV_RESULT_DENIED and "on the ground" in why, (code, why)
        assert command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 20.0).result == mav.MAV_RESULT_ACCEPTED
        assert wait_for(m, "LOCAL_POSITION_NED", lambda p: p.z < -19.7 and abs(p.vz) < 0.2, timeout=30), "no hover at 20 m"
        m.set_mode(5)
        assert wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == 1 and h.custom_mode == 5, timeout=5)
        time.sleep(0.2)
        hold = wait_for(m, "SIM_STATE", timeout=3)
        reference_path_streams(m)
        print(f"hold point {hold.lat:.7f} {hold.lon:.7f} {hold.alt:.2f} m")
        # A bad amplitude override is the core's refusal (FAILED, naming it).
        code, why = refused(m, 1, amp=0.5)
        assert code == mav.MAV_RESULT_FAILED and "amplitude" in why, (code, why)
        max_dev = {}
        for axis, name in CHANNELS.items():
            dev = [0.0]

            def track(msg):
                dev[0] = max(dev[0], ned_m(msg, hold))

            assert ident(m, 1, axis).result == mav.MAV_RESULT_ACCEPTED
            t, seen = texts_until(m, lambda s: s.startswith("ident: start"), 5)
            assert t and t.startswith(f"ident: start {name} A 0.050 w 2.0-60.0 t1 2.0"), seen
            if axis == 1:
                code, why = refused(m, 1, axis=2)
                assert code == mav.MAV_RESULT_DENIED and "running" in why, (code, why)
            t, seen = texts_until(m, lambda s: s.startswith("ident: done") or s.startswith("ident: aborted"), 15, track, ["SIM_STATE"])
            assert t == f"ident: done {name}", seen
            max_dev[axis] = dev[0]
            print(f"axis {axis} ({name}): largest distance from the hold point {dev[0]:.2f} m")
        assert "ACTUATOR_CONTROL_TARGET" not in m.messages, "the identification records are for the tlog only"
        stop.set()
    finally:
        d.stop()
    assert all(v < 3.0 for v in max_dev.values()), max_dev

    tlogs = list((tmp_path / "state" / "logs").glob("*.tlog"))
    assert len(tlogs) == 1
    msgs = read_tlog(tlogs[0])
    act = [a for a in msgs if a.get_type() == "ACTUATOR_CONTROL_TARGET"]
    by_time = {}
    for x in msgs:
        t_us = x.time_usec if hasattr(x, "time_usec") else x.time_boot_ms * 1000
        by_time.setdefault(t_us, set()).add(x.get_type())
    for axis, name in CHANNELS.items():
        seg = [a for a in act if round(a.controls[5]) == axis]
        n_expected = round(2 * T1_S / 0.02)
        assert abs(len(seg) - n_expected) <= 1, f"{name}: {len(seg)} records, expected {n_expected}"
        dts = {b.time_usec - a.time_usec for a, b in zip(seg, seg[1:])}
        assert dts == {20000}, f"{name}: record spacing {sorted(dts)[:5]} µs (50 Hz = 20000)"
        du = [a.controls[4] for a in seg]
        assert sum(1 for x in du if x != 0.0) >= len(du) - 2, f"{name}: Δu zero too often"
        assert 0.045 < max(abs(x) for x in du) <= 0.05 + 1e-6
        # Every control tick of the sweep has its sensor and estimate records.
        for a in seg:
            assert by_time[a.time_usec] >= {"HIGHRES_IMU", "ATTITUDE_QUATERNION", "LOCAL_POSITION_NED"}, (name, a.time_usec)
        # The servo of the chosen channel carries the sweep: its tick-to-tick changes follow Δu's.
        s = [a.controls[axis - 1] for a in seg]
        ds = [b - a for a, b in zip(s, s[1:])]
        dd = [b - a for a, b in zip(du, du[1:])]
        num = sum(x * y for x, y in zip(ds, dd))
        corr = num / math.sqrt(sum(x * x for x in ds) * sum(y * y for y in dd))
        print(f"{name}: {len(seg)} records, servo vs Δu increment correlation {corr:.2f}")
        assert corr > 0.5, f"{name}: servo vs Δu increments correlate {corr:.2f}"
    assert all(round(a.controls[5]) in CHANNELS or (a.controls[5] == 0 and a.controls[4] == 0) for a in act)


@pytest.mark.timeout(30)
def test_log_ident_records_every_tick_without_a_sweep(tmp_path):
    d = Daemon(tmp_path / "state", speedup=SPEEDUP).start()
    try:
        m = d.connect()
        assert set_param(m, "LOG_IDENT", 1).param_value == 1
        hb = [0]
        end = time.time() + 2.0
        while time.time() < end:
            if m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5):
                hb[0] += 1
        assert set_param(m, "LOG_IDENT", 0).param_value == 0
    finally:
        d.stop()
    msgs = read_tlog(next((tmp_path / "state" / "logs").glob("*.tlog")))
    act = [a for a in msgs if a.get_type() == "ACTUATOR_CONTROL_TARGET"]
    assert len(act) > 500, len(act)
    assert {b.time_usec - a.time_usec for a, b in zip(act, act[1:])} == {20000}
    assert all(a.controls[4] == 0 and a.controls[5] == 0 for a in act)
    imu = [x for x in msgs if x.get_type() == "HIGHRES_IMU"]
    assert len(imu) >= len(act)
    # Raw IMU at rest: the accelerometers read about −g on z.
    assert all(abs(x.zacc + 9.81) < 1.0 for x in imu[-50:]), [x.zacc for x in imu[-5:]]


def perturbed(tmp_path, old, new):
    text = (REPO / "params" / "akroheli.toml").read_text()
    assert old in text
    p = tmp_path / "airframe.toml"
    p.write_text(text.replace(old, new))
    return p


def test_plant_airframe_is_loaded_and_bad_files_are_named(tmp_path):
    bad = perturbed(tmp_path, "value = 6.75,", "value = 600.0,")
    r = subprocess.run([AKROD_BIN, "--sim", "--state-dir", str(tmp_path / "s"), "--plant-airframe", str(bad)], capture_output=True, text=True, timeout=20)
    assert r.returncode == 2 and "airframe.toml" in r.stderr and "body.mass_kg" in r.stderr, r.stderr
    r = subprocess.run([AKROD_BIN, "--sim", "--state-dir", str(tmp_path / "s"), "--plant-airframe", str(tmp_path / "none.toml")], capture_output=True, text=True, timeout=20)
    assert r.returncode == 2 and "none.toml" in r.stderr, r.stderr
    r = subprocess.run([SIM_PLANT_BIN, "--tcp", "127.0.0.1:0", "--airframe", str(bad), "--duration", "1"], capture_output=True, text=True, timeout=20)
    assert r.returncode == 2 and "body.mass_kg" in r.stderr, r.stderr
    # A valid perturbed airframe (mass +30 %) starts.
    good = perturbed(tmp_path, "value = 6.75,", "value = 8.775,")
    d = Daemon(tmp_path / "state", extra=["--plant-airframe", str(good)]).start()
    try:
        assert d.connect() is not None
    finally:
        d.stop()
