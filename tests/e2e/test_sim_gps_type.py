"""SIM_GPS_TYPE selects the simulated GPS receiver class at once in `akrod --sim` (docs/akrod.md
"Simulated GPS receiver classes").

GIVEN akrod --sim on the ground reporting a 3D fix WHEN a GCS sets SIM_GPS_TYPE 2 (rtk_fixed)
THEN the PARAM_VALUE echoes 2 without a restart notice, GPS_RAW_INT then says RTK fixed
(fix_type 6) with h_acc at the centimetre level and a new fix in every 2 Hz GPS_RAW_INT (the EKF's use of the fix
type is tested in closed loop, tests/tests/rtk.rs); a value outside 0..2 is refused and changes nothing;
SIM_GPS_TYPE 0 brings the 3D fix back."""
import time

from pymavlink import mavutil

from conftest import Daemon, keepalive, set_param, wait_for

mav = mavutil.mavlink
SPEEDUP = 5


def distinct_fixes_per_s(m, secs):
    """Distinct GPS_RAW_INT positions per simulated second (GPS_RAW_INT repeats the last fix)."""
    seen, last, t0, t1 = 0, None, None, None
    end = time.time() + secs / SPEEDUP * 3 + 5
    while time.time() < end:
        g = wait_for(m, "GPS_RAW_INT", timeout=2)
        if g is None:
            continue
        t0 = g.time_usec if t0 is None else t0
        t1 = g.time_usec
        if (g.lat, g.lon, g.alt) != last:
            last = (g.lat, g.lon, g.alt)
            seen += 1
        if t1 - t0 >= secs * 1e6:
            break
    return seen / max((t1 - t0) * 1e-6, 1e-6)


def test_sim_gps_type_rtk_fixed_over_mavlink(tmp_path):
    d = Daemon(tmp_path / "state", speedup=SPEEDUP).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        g = wait_for(m, "GPS_RAW_INT", lambda g: g.fix_type == 3, timeout=20)
        assert g is not None and 800 < g.h_acc < 2000, g
        pv = set_param(m, "SIM_GPS_TYPE", 2, mav.MAV_PARAM_TYPE_INT32)
        assert pv is not None and pv.param_value == 2.0, pv
        assert wait_for(m, "STATUSTEXT", lambda t: "restart" in t.text, timeout=1) is None, "applies at once"
        g = wait_for(m, "GPS_RAW_INT", lambda g: g.fix_type == mav.GPS_FIX_TYPE_RTK_FIXED, timeout=10)
        assert g is not None, "no RTK fixed in GPS_RAW_INT"
        assert (g.h_acc, g.v_acc, g.vel_acc) == (18, 30, 20), g  # hypot(15, 10) mm, 30 mm, 20 mm/s at nominal DOP
        rate = distinct_fixes_per_s(m, 10)
        print(f"RTK fixed: h_acc {g.h_acc} mm, v_acc {g.v_acc} mm, {rate:.1f} distinct fixes/s")
        # GPS_RAW_INT streams at 2 Hz: with the 5 Hz receiver every message carries a new fix
        # (the 1 Hz 3D receiver gives at most 1 a second).
        assert 1.6 < rate <= 2.5, rate
        # Out of range: refused, the receiver stays RTK fixed.
        pv = set_param(m, "SIM_GPS_TYPE", 3, mav.MAV_PARAM_TYPE_INT32)
        assert pv is not None and pv.param_value == 2.0, pv
        assert wait_for(m, "GPS_RAW_INT", timeout=3).fix_type == mav.GPS_FIX_TYPE_RTK_FIXED
        pv = set_param(m, "SIM_GPS_TYPE", 0, mav.MAV_PARAM_TYPE_INT32)
        assert pv is not None and pv.param_value == 0.0, pv
        g = wait_for(m, "GPS_RAW_INT", lambda g: g.fix_type == 3, timeout=10)
        assert g is not None and g.h_acc > 800, g
        assert d.alive()
        stop.set()
    finally:
        d.stop()


def test_board_with_rtk_plant_reports_rtk_fixed(tmp_path):
    """The HIL path: `sim-plant --gps-type rtk_fixed` sends HIL_GPS fix_type 6; akrod --board
    reports it in GPS_RAW_INT with the same accuracy fields as the embedded plant (they come
    from the fix type and DOP only, which HIL_GPS carries)."""
    import subprocess
    from test_board import SIM_PLANT_BIN, drain, start_daemon
    from conftest import stop_process as stop

    proc = subprocess.Popen([SIM_PLANT_BIN, "--tcp", "127.0.0.1:0", "--seed", "5", "--speedup", "5", "--stats-period", "0",
                             "--gps-type", "rtk_fixed"], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    line = proc.stderr.readline()
    assert "listening on" in line, f"sim-plant did not start: {line!r} rc={proc.poll()}"
    drain(proc)
    port = int(line.split("listening on", 1)[1].split()[1].rsplit(":", 1)[1])
    daemon = None
    try:
        daemon, m = start_daemon(port, tmp_path / "state")
        g = wait_for(m, "GPS_RAW_INT", lambda g: g.fix_type == mav.GPS_FIX_TYPE_RTK_FIXED, timeout=20)
        assert g is not None, "no RTK fixed over HIL"
        print(f"HIL RTK fixed: h_acc {g.h_acc} mm, v_acc {g.v_acc} mm, eph {g.eph}")
        assert (g.h_acc, g.v_acc, g.vel_acc) == (18, 30, 20), g
    finally:
        if daemon is not None:
            stop(daemon)
        stop(proc)


def test_sim_plant_refuses_an_unknown_gps_type():
    import subprocess
    from test_board import SIM_PLANT_BIN

    r = subprocess.run([SIM_PLANT_BIN, "--tcp", "127.0.0.1:0", "--gps-type", "rtk"], capture_output=True, text=True, timeout=10)
    assert r.returncode != 0 and "--gps-type rtk" in r.stderr, r.stderr
