"""SIM_* sensor-noise parameters apply at once in `akrod --sim` (docs/params.md).

GIVEN the simulated helicopter hovering at 10 m WHEN a GCS sets SIM_GPS_NOISE 5 THEN the
PARAM_VALUE echoes 5 without a restart notice and the scatter of GPS_RAW_INT grows from the
0.8 m of the airframe file to about 5 m from the next fix on (the EKF keeps its start tuning)."""
import math
import time

from conftest import Daemon, keepalive, set_param, take_off, wait_for

SPEEDUP = 10
FIXES = 60  # 1 Hz GPS: 60 s of simulated time per half


def fixes(m, n, timeout):
    """n distinct GPS fixes, north [m]. GPS_RAW_INT (2 Hz, stamped with the sensor frame time)
    repeats the last 1 Hz fix: a new fix is one whose position changed."""
    out, last = [], None
    end = time.time() + timeout
    while len(out) < n and time.time() < end:
        g = wait_for(m, "GPS_RAW_INT", timeout=2)
        if g is not None and (g.lat, g.lon, g.alt) != last:
            last = (g.lat, g.lon, g.alt)
            out.append(g.lat * 1e-7 * 111_195.0)
    assert len(out) == n, f"{len(out)} fixes of {n}"
    return out


def white_sigma(x):
    """σ of first differences / √2: the white noise, free of the slow Gauss-Markov bias."""
    d = [b - a for a, b in zip(x, x[1:])]
    mu = sum(d) / len(d)
    return math.sqrt(sum((v - mu) ** 2 for v in d) / (len(d) - 1)) / math.sqrt(2)


def test_sim_gps_noise_in_flight_scatters_gps_raw_int(tmp_path):
    d = Daemon(tmp_path / "state", speedup=SPEEDUP).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        take_off(m, 10.0, within_m=0.3, settled=True)
        before = fixes(m, FIXES, timeout=FIXES / SPEEDUP * 3 + 5)
        pv = set_param(m, "SIM_GPS_NOISE", 5.0)
        assert pv is not None and pv.param_value == 5.0, pv
        assert wait_for(m, "STATUSTEXT", lambda t: "restart" in t.text, timeout=1) is None, "applies at once"
        fixes(m, 2, timeout=5)  # the fix computed before the change may still be in the receiver
        after = fixes(m, FIXES, timeout=FIXES / SPEEDUP * 3 + 5)
        s0, s1 = white_sigma(before), white_sigma(after)
        alt = wait_for(m, "LOCAL_POSITION_NED", timeout=3)
        print(f"GPS_RAW_INT north white sigma: {s0:.2f} m before, {s1:.2f} m after SIM_GPS_NOISE 5 "
              f"({FIXES} fixes each); EKF altitude {-alt.z:.2f} m")
        assert 0.5 < s0 < 1.2, s0
        assert 3.8 < s1 < 6.5, s1
        assert d.alive()
        stop.set()
    finally:
        d.stop()
