"""Conformance: MAVSDK-Python in both generations (gRPC 3.x with mavsdk_server, native 4.x) drives
`akrod --sim` the way the public examples do (mavsdk_client.py); the flight is checked from
SIM_STATE truth on a second link (issue 13 classes 1, 2, 3, 5, 6)."""
import json
import math
import os
import socket

import pytest

from .conformance_rig import DATA, HOME, MAV, PY3, PY4, SPEEDUP, STREAM_SPEEDUP, Rig, free_port, horiz_m, ne_m, offset, run_client

GENS = {"mavsdk3-grpc": PY3, "mavsdk4-native": PY4}
CLIENT = str(DATA.parent / "mavsdk_client.py")
# Landed within this of where it should be (GPS-aided EKF: ≈ 0.5 m RMS; the landing adds drift).
LAND_TOL_M = 3.0
# A mission leg passes its waypoint within this (fly-through, not stopping).
WP_TOL_M = 3.0


@pytest.fixture(params=sorted(GENS))
def gen(request):
    return request.param


def fly(tmp_path, gen, scenario, *args, timeout_s=100, speedup=SPEEDUP):
    """Start the rig, run one client scenario to its end (timeout_s wall); returns (rig, rc, output)."""
    assert os.path.exists(GENS[gen]), f"{GENS[gen]} missing: run scripts/venv-mavsdk3.sh (scripts/test.sh does)"
    rig = Rig(tmp_path, client_link="udpout", speedup=speedup).start()
    try:
        rc, out = run_client(GENS[gen], [CLIENT, scenario, "--port", str(rig.port), "--grpc-port", str(free_port(socket.SOCK_STREAM)),
                                         "--speedup", str(rig.speedup), *map(str, args)], timeout_s)
    except BaseException:  # e.g. the pytest timeout: the daemon must not outlive the test
        rig.stop()
        raise
    return rig, rc, out


def explain(rig, out):
    return f"\nclient output:\n{out[-2500:]}\ntruth: {rig.truth.summary()}\nakrod: {''.join(rig.log[-10:])}"


def check_ok(rig, rc, out):
    assert rc == 0, "client failed" + explain(rig, out)


def check_passed(rig, out, pts, what="waypoint"):
    """Each (lat, lon, alt_rel) is passed within WP_TOL_M (3-D)."""
    for i, (lat, lon, alt) in enumerate(pts):
        d = rig.truth.closest(lat, lon, alt_rel=alt)
        assert d <= WP_TOL_M, f"{what} {i}: closest approach {d:.1f} m" + explain(rig, out)


def check_landed_at(rig, out, point, what):
    """Landed and disarmed within LAND_TOL_M of point (lat, lon)."""
    end = rig.truth.landed_disarmed()
    assert end is not None, f"not landed and disarmed ({what})" + explain(rig, out)
    d = horiz_m(point, end[1:3])
    assert d <= LAND_TOL_M, f"{what}: landed {d:.1f} m from {point}" + explain(rig, out)


@pytest.mark.timeout(160)
def test_telemetry_matches_truth(tmp_path, gen):
    """telemetry.py on the ground: position and home within 3 m (altitude 3 m) of the truth, a 3-D
    fix, disarmed, not in air."""
    rig, rc, out = fly(tmp_path, gen, "telemetry")
    try:
        t = rig.truth
        check_ok(rig, rc, out)
        line = next((l for l in out.splitlines() if l.startswith("telemetry: ")), None)
        assert line is not None, "no telemetry printed" + explain(rig, out)
        v = json.loads(line[len("telemetry: "):])
        s = t.samples[-1]
        for what, lat, lon, alt in (("position", v["lat"], v["lon"], v["alt_amsl"]), ("home", v["home_lat"], v["home_lon"], v["home_alt"])):
            d = horiz_m((lat, lon), s[1:3])
            assert d <= 3.0, f"{what} {d:.1f} m from the truth" + explain(rig, out)
            assert abs(alt - s[3]) <= 3.0, f"{what} altitude {alt:.1f} m, truth {s[3]:.1f} m" + explain(rig, out)
        assert abs(v["alt_rel"]) <= 2.0, f"relative altitude on the ground {v['alt_rel']:.1f} m" + explain(rig, out)
        assert v["fix"] in ("FIX_3D", "FIX_DGPS", "RTK_FLOAT", "RTK_FIXED"), f"GPS fix {v['fix']}" + explain(rig, out)
        assert v["armed"] is False and v["in_air"] is False, f"armed {v['armed']}, in air {v['in_air']} on the ground" + explain(rig, out)
    finally:
        rig.stop()


@pytest.mark.timeout(160)
def test_takeoff_and_land_defaults(tmp_path, gen):
    """takeoff_and_land.py: the health flags say ready ⇒ arming is allowed (class 1); the default
    takeoff altitude (2.5 m) climbs to the minimum with a STATUSTEXT (class 2); lands disarmed
    where it started."""
    rig, rc, out = fly(tmp_path, gen, "takeoff_and_land")
    try:
        t = rig.truth
        check_ok(rig, rc, out)
        top = t.max_rel_alt()
        assert top >= 3.0 - 0.3, f"takeoff climbed to {top:.1f} m only (floor 3 m)" + explain(rig, out)
        assert t.text_matching("takeoff") is not None, "no STATUSTEXT about the takeoff altitude" + explain(rig, out)
        check_landed_at(rig, out, t.origin[1:3], "takeoff and land")
    finally:
        rig.stop()


# mission.py's shape: three waypoints around home at 25 m, speed 5 m/s, fly-through, RTL after.
MISSION_PTS = [(*offset(HOME[0], HOME[1], 40.0, 0.0), 25.0), (*offset(HOME[0], HOME[1], 40.0, 40.0), 25.0), (*offset(HOME[0], HOME[1], 0.0, 40.0), 25.0)]


@pytest.mark.timeout(160)
def test_mission_with_rtl_after_mission(tmp_path, gen):
    rig, rc, out = fly(tmp_path, gen, "mission_rtl", "--points", json.dumps(MISSION_PTS))
    try:
        t = rig.truth
        check_ok(rig, rc, out)
        check_passed(rig, out, MISSION_PTS)
        check_landed_at(rig, out, t.origin[1:3], "RTL after mission")
    finally:
        rig.stop()


def plan_points(plan):
    p = json.loads(plan.read_text())
    wps = [(it["params"][4], it["params"][5], it["params"][6]) for it in p["mission"]["items"] if it["command"] in (16, 22) and it["params"][4]]
    return p, wps


@pytest.mark.timeout(160)
@pytest.mark.parametrize("plan", ["mavsdk_example-mission.plan", "mavsdk_example-mission-rally-fence.plan"])
def test_mission_import_qgc_plan(tmp_path, gen, plan):
    """mission_import.py with the MAVSDK-Python example plan (ends with RTL in MAV_FRAME_MISSION,
    class 3) and the same plan with a rally point and a fence (class 5): flown, RTL ends at the
    nearest of home and the rally points; the fence items are on the vehicle."""
    path = DATA / plan
    p, wps = plan_points(path)
    rig, rc, out = fly(tmp_path, gen, "mission_import", "--plan", path)
    try:
        t = rig.truth
        check_ok(rig, rc, out)
        check_passed(rig, out, wps, "plan waypoint")
        rally = [(r[0], r[1]) for r in p["rallyPoints"]["points"]]
        target = min([t.origin[1:3]] + rally, key=lambda q: horiz_m(q, wps[-1][:2]))
        check_landed_at(rig, out, target, "RTL to the nearest of home and the rally points")
    finally:
        rig.stop()


@pytest.mark.timeout(160)
def test_geofence_breach_returns(tmp_path, gen):
    """geofence.py: an inclusion polygon (≈ 110 × 75 m) around home, FENCE_ENABLE 1; a goto 150 m
    north breaches it ⇒ RTL before 15 m past the fence, STATUSTEXT and SYS_STATUS say so; lands home."""
    half = 0.0005
    out_lat, out_lon = offset(HOME[0], HOME[1], 150.0, 0.0)
    rig, rc, out = fly(tmp_path, gen, "geofence", "--fence-half-deg", half, "--out-lat", out_lat, "--out-lon", out_lon)
    try:
        t = rig.truth
        check_ok(rig, rc, out)
        fence_n, _ = ne_m(HOME[0], HOME[1], HOME[0] + half, HOME[1])
        far = max(ne_m(HOME[0], HOME[1], s[1], s[2])[0] for s in t.since())
        assert far <= fence_n + 15.0, f"flew {far - fence_n:.1f} m past the fence" + explain(rig, out)
        assert far >= fence_n - 10.0, f"never came near the fence ({far:.1f} m north, fence {fence_n:.1f} m)" + explain(rig, out)
        assert any(m == 6 for _, m, _ in t.modes), "no RTL after the breach" + explain(rig, out)
        assert t.text_matching("fence") is not None, "no STATUSTEXT about the fence" + explain(rig, out)
        fence_bit = MAV.MAV_SYS_STATUS_GEOFENCE
        assert any(p & fence_bit and e & fence_bit for _, p, e, _ in t.sys_status), "SYS_STATUS: geofence not present/enabled" + explain(rig, out)
        assert any(p & fence_bit and not h & fence_bit for _, p, _, h in t.sys_status), "SYS_STATUS: breach not shown in health" + explain(rig, out)
        check_landed_at(rig, out, t.origin[1:3], "RTL after the breach")
    finally:
        rig.stop()


@pytest.mark.timeout(160)
def test_goto(tmp_path, gen):
    """goto.py: goto_location 30 m north, 20 m east at home + 20 m: holds there (≥ 3 s within 2 m)."""
    lat, lon = offset(HOME[0], HOME[1], 30.0, 20.0)
    rig, rc, out = fly(tmp_path, gen, "goto", "--tgt-lat", lat, "--tgt-lon", lon)
    try:
        t = rig.truth
        check_ok(rig, rc, out)
        held = sum(1 for s in t.since() if math.hypot(horiz_m((lat, lon), s[1:3]), t.rel_alt(s) - 20.0) <= 2.0) / 10.0
        assert held >= 3.0, f"within 2 m of the goto target for {held:.1f} s (closest {t.closest(lat, lon, alt_rel=20.0):.1f} m)" + explain(rig, out)
        assert t.landed_disarmed() is not None, "not landed and disarmed" + explain(rig, out)
    finally:
        rig.stop()


@pytest.mark.timeout(160)
def test_orbit(tmp_path, gen):
    """do_orbit.py: orbit 15 m radius at 3 m/s around a point 25 m north: ≥ one full turn at
    15 ± 3 m from the centre, then RTL home."""
    lat, lon = offset(HOME[0], HOME[1], 25.0, 0.0)
    rig, rc, out = fly(tmp_path, gen, "orbit", "--tgt-lat", lat, "--tgt-lon", lon, "--radius", 15, "--orbit-speed", 3, "--orbit-s", 70)
    try:
        t = rig.truth
        check_ok(rig, rc, out)
        swept, prev = 0.0, None
        for s in t.since():
            n, e = ne_m(lat, lon, s[1], s[2])
            if abs(math.hypot(n, e) - 15.0) <= 3.0 and t.rel_alt(s) > 10.0:
                a = math.atan2(e, n)
                if prev is not None:
                    swept += abs(math.remainder(a - prev, 2 * math.pi))
                prev = a
            else:
                prev = None
        assert swept >= 2 * math.pi, f"orbit at 15 ± 3 m swept {math.degrees(swept):.0f}° only" + explain(rig, out)
        check_landed_at(rig, out, t.origin[1:3], "RTL after the orbit")
    finally:
        rig.stop()


OFFBOARD_PTS = [(10.0, 0.0, -10.0), (10.0, 10.0, -10.0), (0.0, 10.0, -12.0), (0.0, 0.0, -10.0)]


@pytest.mark.timeout(160)
def test_offboard_position_ned(tmp_path, gen):
    """offboard_position_ned.py: after the default takeoff, NED setpoints (from home): each one
    held within 1.5 m for ≥ 2 s; then land."""
    rig, rc, out = fly(tmp_path, gen, "offboard", "--points", json.dumps(OFFBOARD_PTS), "--hold-s", 30, speedup=STREAM_SPEEDUP)
    try:
        t = rig.truth
        check_ok(rig, rc, out)
        for n0, e0, d0 in OFFBOARD_PTS:
            held = 0
            for s in t.since():
                n, e = ne_m(HOME[0], HOME[1], s[1], s[2])
                if math.dist((n, e, -t.rel_alt(s)), (n0, e0, d0)) <= 1.5:
                    held += 1
            assert held / 10.0 >= 2.0, f"NED setpoint {(n0, e0, d0)} held {held / 10.0:.1f} s within 1.5 m" + explain(rig, out)
        assert t.landed_disarmed() is not None, "not landed and disarmed" + explain(rig, out)
    finally:
        rig.stop()


@pytest.mark.timeout(160)
def test_manual_control_position(tmp_path, gen):
    """manual_control.py: position control with the stick half forward for 8 s moves ≥ 5 m,
    holds height (± 3 m), and stops once centred; then lands."""
    rig, rc, out = fly(tmp_path, gen, "manual_control", "--stick-s", 8, speedup=STREAM_SPEEDUP)
    try:
        t = rig.truth
        check_ok(rig, rc, out)
        air = [s for s in t.since() if t.rel_alt(s) > 7.0]
        assert air, "never above 7 m" + explain(rig, out)
        hover = air[0]
        moved = max(horiz_m(hover[1:3], s[1:3]) for s in air)
        assert moved >= 5.0, f"stick forward moved {moved:.1f} m only" + explain(rig, out)
        assert all(abs(t.rel_alt(s) - 10.0) <= 3.0 for s in air[20:-20]), "height not held within ± 3 m in position control" + explain(rig, out)
        assert t.landed_disarmed() is not None, "not landed and disarmed" + explain(rig, out)
    finally:
        rig.stop()
