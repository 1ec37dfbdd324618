"""Rotor speed control over MAVLink (H_RSC_*, docs/akrod.md "Rotor speed").

GIVEN `akrod --sim` started with H_RSC_MODE 2 (set point to the simulated governor, from the
state directory's params.toml) and H_RSC_RUNUP_TIME set to 4 s by PARAM_SET WHEN a GCS arms in
GUIDED THEN RAW_RPM ramps from 0 to the nominal 1650 rpm, a NAV_TAKEOFF during the run-up is
TEMPORARILY_REJECTED with a STATUSTEXT naming the seconds left, "Rotor run-up complete" is
announced and the takeoff is then accepted; after landing the core disarms and the rotor spools
down (RAW_RPM falls)."""
import sys
import time

from pymavlink import mavutil

from conftest import REPO, Daemon, command, keepalive, set_param, take_off, wait_for, wait_ready_to_arm

sys.path.insert(0, str(REPO))

mav = mavutil.mavlink
NOMINAL_RPM = 1650.0


def set_int_param(m, name, value):
    pv = set_param(m, name, value, mav.MAV_PARAM_TYPE_INT32)
    assert pv is not None and pv.param_value == value, (name, pv)


def rpm(m, timeout=3.0):
    r = wait_for(m, "RAW_RPM", timeout=timeout)
    assert r is not None, "no RAW_RPM"
    return r.frequency


def test_spool_up_refuses_takeoff_until_run_up_then_spools_down(tmp_path):
    state = tmp_path / "state"
    state.mkdir()
    (state / "params.toml").write_text("H_RSC_MODE = 2\n")
    d = Daemon(state, speedup=10.0).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        set_int_param(m, "H_RSC_RUNUP_TIME", 4)
        wait_ready_to_arm(m)
        # Disarmed with the motor output at idle (0 %): the rotor stands.
        assert rpm(m) < 0.05 * NOMINAL_RPM
        m.set_mode(4)
        t_arm = time.time()
        assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        ack = command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5.0)
        assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED, ack
        txt = wait_for(m, "STATUSTEXT", lambda t: "Takeoff refused: rotor run-up" in t.text, timeout=3)
        assert txt is not None and " s left" in txt.text, txt
        # RPM rises over the run-up (simulated 4 s = 0.4 s at --speedup 10).
        seen = [rpm(m)]
        done = None
        end = time.time() + 5
        while time.time() < end and done is None:
            msg = m.recv_match(type=["RAW_RPM", "STATUSTEXT"], blocking=True, timeout=1)
            if msg is None:
                continue
            if msg.get_type() == "RAW_RPM":
                seen.append(msg.frequency)
            elif "Rotor run-up complete" in msg.text:
                done = time.time()
        assert done is not None, f"no run-up complete; RPM {seen[-5:]}"
        print(f"run-up: RAW_RPM {[round(x) for x in seen]}; complete {done - t_arm:.2f} s wall after arming")
        assert min(seen) < 0.5 * NOMINAL_RPM < max(seen), seen
        assert abs(rpm(m) - NOMINAL_RPM) < 0.03 * NOMINAL_RPM
        assert command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5.0).result == mav.MAV_RESULT_ACCEPTED
        assert wait_for(m, "LOCAL_POSITION_NED", lambda p: p.z < -4.7, timeout=10), "no climb to 5 m"
        flying = rpm(m)
        m.set_mode(9)  # LAND
        assert wait_for(m, "HEARTBEAT", lambda h: not h.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED, timeout=15), "not disarmed after landing"
        first = rpm(m)
        # Telemetry queues up in the socket: wait for a reading that shows the spool-down.
        t_disarm = time.time()
        slow = wait_for(m, "RAW_RPM", lambda r: r.frequency < 0.6 * NOMINAL_RPM, timeout=5)
        print(f"in flight {flying:.0f} rpm; after landing (disarmed) {first:.0f} rpm, "
              f"{slow.frequency if slow else float('nan'):.0f} rpm {time.time() - t_disarm:.1f} s wall later")
        assert abs(flying - NOMINAL_RPM) < 0.05 * NOMINAL_RPM
        assert slow is not None, "the rotor does not spool down after the disarm"
        stop.set()
    finally:
        d.stop()
    # flightplot's rotor figure from the session's tlog (RAW_RPM, δcol, h, speeds); the whole
    # report (`python -m tools.flightplot`) adds it when the log has RAW_RPM.
    from tools.flightplot.figures import OPTIONAL_FIGURES, fig_rotor  # noqa: E402 (REPO on sys.path)
    from tools.flightplot.tlog import read_tlog  # noqa: E402
    logs = sorted((state / "logs").glob("*.tlog"))
    assert logs, "no tlog"
    flight = read_tlog(logs[-1])
    assert [f[0] for f in OPTIONAL_FIGURES if f[4](flight)] == ["rotor"]
    fig = fig_rotor(flight)
    assert len(fig.axes) == 4
    fig.savefig(tmp_path / "rotor.png", dpi=80)
    assert (tmp_path / "rotor.png").stat().st_size > 10_000
    rpm_log = flight.get("RAW_RPM")["frequency"]
    assert rpm_log.min() < 0.1 * NOMINAL_RPM and rpm_log.max() > 0.95 * NOMINAL_RPM


def test_sim_engine_fail_in_hover_decays_the_rotor_speed(tmp_path):
    """GIVEN the default H_RSC_MODE 0 (the takeoff is accepted at once: no run-up) and a hover at
    10 m WHEN a GCS sets SIM_ENGINE_FAIL 1 THEN RAW_RPM falls below 85 % of nominal within
    seconds (simulated); the autorotation that follows is `test_autorotation.py`'s."""
    d = Daemon(tmp_path / "state", speedup=10.0).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        take_off(m, 10.0, timeout=15)
        assert abs(rpm(m) - NOMINAL_RPM) < 0.02 * NOMINAL_RPM
        set_int_param(m, "SIM_ENGINE_FAIL", 1)
        t0 = time.time()
        low = wait_for(m, "RAW_RPM", lambda r: r.frequency < 0.85 * NOMINAL_RPM, timeout=3)
        assert low is not None, "the rotor speed does not decay after the engine failure"
        print(f"SIM_ENGINE_FAIL 1 in hover: RAW_RPM {low.frequency:.0f} after {time.time() - t0:.2f} s wall")
        stop.set()
    finally:
        d.stop()
