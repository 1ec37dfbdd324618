"""WIND_COV carries the core's wind estimate (docs/akrod.md "Position hold figures").

GIVEN akrod --board flying sim-plant with a steady 8 m/s wind from the east (`--wind 0,-8,0`)
WHEN it hovers at 10 m for a minute THEN WIND_COV says about 8 m/s towards the west; on the
ground before takeoff it says unknown (NaN)."""
import math
import subprocess

from conftest import keepalive, take_off, wait_for
from test_board import SIM_PLANT_BIN, drain, start_daemon
from conftest import stop_process as stop


def test_wind_cov_over_hil_in_steady_wind(tmp_path):
    proc = subprocess.Popen([SIM_PLANT_BIN, "--tcp", "127.0.0.1:0", "--seed", "5", "--speedup", "20", "--stats-period", "0",
                             "--wind", "0,-8,0"], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    line = proc.stderr.readline()
    assert "listening on" in line, f"sim-plant did not start: {line!r} rc={proc.poll()}"
    drain(proc)
    port = int(line.split("listening on", 1)[1].split()[1].rsplit(":", 1)[1])
    daemon = None
    try:
        daemon, m = start_daemon(port, tmp_path / "state")
        stop_ka = keepalive(m)
        w = wait_for(m, "WIND_COV", timeout=10)
        assert w is not None and math.isnan(w.wind_x), w
        take_off(m, 10.0, timeout=40, ready_timeout=30)
        # A minute of hover (vehicle time), then the estimate.
        t0 = wait_for(m, "SYSTEM_TIME", timeout=5).time_boot_ms
        assert wait_for(m, "SYSTEM_TIME", lambda s: s.time_boot_ms > t0 + 60_000, timeout=60), "hover did not last"
        w = wait_for(m, "WIND_COV", timeout=5)
        print(f"WIND_COV after 60 s of hover: N {w.wind_x:.2f} E {w.wind_y:.2f} m/s, 1σ {w.var_horiz:.2f} m/s")
        assert abs(w.wind_x) < 2.0 and -10.5 < w.wind_y < -6.0, w
        assert w.var_horiz >= 0.0 and math.isnan(w.wind_z)
        stop_ka.set()
    finally:
        if daemon is not None:
            stop(daemon)
        stop(proc)
