"""`akrod --sim --instances N`: N helicopters in one process, SITL's conventions (sysid 1..N,
homes 10 m apart east, a state dir each, listening ports +10 per instance or their own port 0),
all heard by one ground station at 1 Hz, each clock following the wall clock; one of them flies
while the others stay on the ground. (The 100-instance, 10-minute figures: bench_instances.py.)"""
import math
import time

import pytest
from pymavlink import mavutil

from conftest import command, gcs_connect, keepalive, ready_links, ready_ports, stop_process, wait_for
from fleet import FleetGcs, start_fleet

# Heartbeats per wall second, simulated/wall time within 2 %: alone under xdist (conftest.py at the top).
pytestmark = pytest.mark.serial

mav = mavutil.mavlink
N = 8


@pytest.mark.timeout(120)
def test_a_fleet_in_one_process_heard_by_one_gcs(tmp_path):
    gcs = FleetGcs()
    proc = start_fleet(N, tmp_path / "state", gcs.port)
    try:
        sysids = sorted(int(line.split("sysid ", 1)[1].split(",")[0]) for line in proc.ready)
        assert sysids == list(range(1, N + 1)), proc.ready
        for i in range(N):
            assert (tmp_path / "state" / str(i) / "logs").is_dir(), f"instance {i}: its own state dir"
        # Each instance's own udpin port (port 0: the kernel's), named in its ready line.
        ports = {int(l.split("sysid ", 1)[1].split(",")[0]): ready_ports(ready_links(l))[1] for l in proc.ready}
        assert len(set(ports.values())) == N, ports
        t0 = time.monotonic()
        time.sleep(15.0)
        t1 = time.monotonic()
        f = gcs.figures(t0 + 1.0, t1)
        print({s: (v["beats"], round(v["max_gap_s"] or 0, 3), round(v["sim_per_wall"] or 0, 4)) for s, v in sorted(f.items())},
              f"{gcs.datagrams / (t1 - t0):.0f} datagrams/s")
        assert sorted(f) == list(range(1, N + 1)), f"the GCS sees {sorted(f)}"
        for s, v in f.items():
            assert 12 <= v["beats"] <= 15, (s, v)
            assert v["max_gap_s"] < 1.5, (s, v)
            assert v["sim_per_wall"] is not None and abs(v["sim_per_wall"] - 1.0) < 0.02, (s, v)

        # Instance 2 (sysid 3) flies; instance 0 (sysid 1) stays on the ground, 20 m west of it.
        a = gcs_connect(ports[1], source_system=250)
        c = gcs_connect(ports[3], source_system=251)
        c.target_system = 3
        # (A GCS heartbeat all along: the GCS-loss failsafe of the flying instance watches it.)
        beat = keepalive(c)
        hb = wait_for(c, "HEARTBEAT", lambda h: h.get_srcSystem() == 3, timeout=5)
        assert hb is not None
        p1 = wait_for(a, "GLOBAL_POSITION_INT", lambda p: p.get_srcSystem() == 1, timeout=5)
        p3 = wait_for(c, "GLOBAL_POSITION_INT", lambda p: p.get_srcSystem() == 3, timeout=5)
        east_m = (p3.lon - p1.lon) * 1e-7 * math.radians(1) * 6378137.0 * math.cos(math.radians(p1.lat * 1e-7))
        north_m = (p3.lat - p1.lat) * 1e-7 * math.radians(1) * 6378137.0
        print(f"instance 2 is {east_m:.2f} m east, {north_m:.2f} m north of instance 0")
        assert abs(east_m - 20.0) < 3.0 and abs(north_m) < 3.0, (east_m, north_m)
        # Wait for the pre-arm checks (EKF settled), then GUIDED, arm, takeoff 15 m.
        end = time.time() + 40
        ack = None
        while time.time() < end:
            c.mav.command_long_send(3, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, 4, 0, 0, 0, 0, 0)
            c.mav.command_long_send(3, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
            ack = wait_for(c, "COMMAND_ACK", lambda k: k.command == mav.MAV_CMD_COMPONENT_ARM_DISARM, timeout=1)
            if ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED:
                break
            time.sleep(1)
        assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED, ack
        tk = command(c, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 15)
        assert tk is not None and tk.result == mav.MAV_RESULT_ACCEPTED, tk
        up = wait_for(c, "GLOBAL_POSITION_INT", lambda p: p.get_srcSystem() == 3 and p.relative_alt > 12000, timeout=40)
        assert up is not None, "instance 2 did not climb"
        ground = wait_for(a, "GLOBAL_POSITION_INT", lambda p: p.get_srcSystem() == 1, timeout=5)
        assert abs(ground.relative_alt) < 1000, "instance 0 stayed on the ground"
        assert proc.poll() is None
        beat.set()
    finally:
        stop_process(proc)
        gcs.close()
    assert proc.returncode == 0, proc.log[-5:]
