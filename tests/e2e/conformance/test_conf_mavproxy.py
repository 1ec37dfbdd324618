"""Conformance: MAVProxy (the PyPI package in .venv, driven through its console) with ArduPilot's
own autotest mission files (relocated to our home, data/SOURCES.md): `wp load` (home line, alt 0,
lat/lon 0, DO_JUMP with repeats, splines, NAV_DELAY, DO_CHANGE_SPEED, RTL in frame 0), the `fence`
and `rally` modules, and `mode AUTO` in the air after `takeoff` (issue 13 classes 3–7). Truth from
SIM_STATE on a second link."""
import contextlib
import math

import pexpect
import pytest

from .conformance_rig import DATA, HOME, MAVPROXY, Rig, horiz_m, ne_m, offset, read_wpl

# MAVProxy's waits are wall time (30 s for a MISSION_ACK): alone under xdist (conftest.py at the top).
pytestmark = pytest.mark.serial

WP_TOL_M = 3.0
LAND_TOL_M = 3.0


def mavproxy(rig):
    c = pexpect.spawn(MAVPROXY, [f"--master=udpin:127.0.0.1:{rig.port}", "--nowait", "--default-modules=wp,param,mode,arm,cmdlong,misc,fence,rally",
                                 f"--state-basedir={rig.tmp / 'mp'}"], encoding="utf-8", timeout=20, cwd=str(rig.tmp))
    rig.children.append(c)  # rig.stop() ends it
    c.expect("online system 1")
    return c


def explain(rig, c=None):
    tail = (c.before[-1500:] if c is not None and isinstance(c.before, str) else "")
    return f"\nmavproxy: ...{tail}\ntruth: {rig.truth.summary()}"


def load(c, kind, path, mission_type):
    """`wp|fence|rally load FILE`; returns the MISSION_ACK result text MAVProxy printed."""
    c.sendline(f"{kind} load {path}")
    i = c.expect([rf"MISSION_ACK: TYPE_{mission_type}: ([A-Z_0-9]+)", pexpect.TIMEOUT], timeout=30)
    return c.match.group(1) if i == 0 else "no MISSION_ACK printed within 30 s"


def arm_when_ready(c, rig, mode):
    """What a MAVProxy user does: set the mode, `arm throttle`, again while the pre-arm checks refuse."""
    c.sendline(f"mode {mode}")
    c.expect(f"{mode}>", timeout=10)
    for _ in range(40):
        c.sendline("arm throttle")
        if rig.truth.wait(lambda: rig.truth.armed(), 0.7, wall=True):
            return True
    return False


def mission_visits(t, seq):
    """How often MISSION_CURRENT became seq."""
    return sum(1 for _, s in t.mission_current if s == seq)


def seq_window(t, seq, nth=0):
    """(t0, t1) of the nth time MISSION_CURRENT was seq."""
    out = []
    mc = t.mission_current
    for i, (tt, s) in enumerate(mc):
        if s == seq:
            out.append((tt, mc[i + 1][0] if i + 1 < len(mc) else t.t_s))
    return out[nth] if len(out) > nth else None


@contextlib.contextmanager
def flown_wpl(tmp_path, fname, timeout_s):
    """Rig + MAVProxy: `wp load` the file, `mode AUTO`, `arm throttle`, MISSION_START; waits until
    landed and disarmed and checks every NAV item with coordinates was passed; yields
    (rig, rows, final truth sample) for the scenario's own checks, then `exit`."""
    rig = Rig(tmp_path).start()
    try:
        c = mavproxy(rig)
        rows = read_wpl(DATA / fname)
        res = load(c, "wp", DATA / fname, "MISSION")
        assert res == "ACCEPTED", f"{fname}: wp load refused: {res}" + explain(rig, c)
        assert arm_when_ready(c, rig, "AUTO"), "arming refused throughout" + explain(rig, c)
        c.sendline("long MISSION_START 0 0")
        end = rig.truth.landed_disarmed(timeout_s=timeout_s)
        assert end is not None, "mission did not end landed and disarmed" + explain(rig, c)
        check_nav_items(rig, rows)
        yield rig, rows, end
        c.sendline("exit")
    finally:
        rig.stop()


def check_nav_items(rig, rows):
    """Every NAV item with coordinates is passed within WP_TOL_M (3-D when it gives an altitude)."""
    t = rig.truth
    for r in rows[1:]:
        seq, cmd, lat, lon, alt = r[0], r[3], r[8], r[9], r[10]
        if cmd in (16, 82) and (lat or lon):
            d = t.closest(lat, lon, alt_rel=alt if alt > 0 else None)
            assert d <= WP_TOL_M, f"item {seq} (cmd {cmd}): closest approach {d:.1f} m" + explain(rig)


@pytest.mark.timeout(200)
def test_wp_load_spline_mission_with_do_jump(tmp_path):
    """ArduCopter SplineWaypoint mission: home line, takeoff 10 m, splines (one at alt 0 = hold the
    current altitude, one at lat/lon 0 = the current position), DO_JUMP to 3 repeated 2 times,
    land at a point near home."""
    with flown_wpl(tmp_path, "ardupilot_copter_spline_mission.txt", 900) as (rig, rows, end):
        t = rig.truth
        assert mission_visits(t, 3) == 3, f"DO_JUMP 3 × 2 repeats: item 3 started {mission_visits(t, 3)} times, want 3" + explain(rig)
        # item 5 has alt 0: ArduPilot holds the current altitude (item 4's 20 m).
        s5 = min(t.since(), key=lambda s: horiz_m(rows[5][8:10], s[1:3]))
        assert abs(t.rel_alt(s5) - 20.0) <= 3.0, f"item 5 (alt 0) flown at {t.rel_alt(s5):.1f} m, want the current 20 m" + explain(rig)
        land = rows[13][8:10]
        assert horiz_m(land, end[1:3]) <= LAND_TOL_M, f"landed {horiz_m(land, end[1:3]):.1f} m from the LAND point" + explain(rig)


@pytest.mark.timeout(150)
def test_wp_load_nav_delay_then_rtl(tmp_path):
    """ArduCopter NavDelay mission: takeoff with coordinates, a waypoint, NAV_DELAY 60 s (frame 0),
    RTL (frame 0): holds at the waypoint ≥ 57 s, returns and lands at home."""
    with flown_wpl(tmp_path, "ardupilot_copter_nav_delay.txt", 400) as (rig, rows, end):
        t = rig.truth
        w = seq_window(t, 3)
        assert w is not None and w[1] - w[0] >= 57.0, f"NAV_DELAY 60 s lasted {None if w is None else round(w[1] - w[0], 1)} s" + explain(rig)
        # Truth against the waypoint: the daemon holds its GPS-based estimate, whose error is the
        # simulated GPS bias (NOTES §1: Gauss-Markov σ 0.7 m per axis, τ 120 s), so the suite's
        # WP_TOL_M for a true position applies, not a tighter bound.
        held = [s for s in t.since(w[0] + 5, w[1]) if horiz_m(rows[2][8:10], s[1:3]) > WP_TOL_M]
        worst = max((horiz_m(rows[2][8:10], s[1:3]) for s in t.since(w[0] + 5, w[1])), default=0.0)
        print(f"NAV_DELAY: {w[1] - w[0]:.1f} s, farthest {worst:.2f} m from the waypoint")
        assert not held, f"drifted > {WP_TOL_M} m from the waypoint during NAV_DELAY (farthest {worst:.1f} m)" + explain(rig)
        assert horiz_m(t.origin[1:3], end[1:3]) <= LAND_TOL_M, "RTL did not land at home" + explain(rig)


@pytest.mark.timeout(200)
def test_wp_load_do_change_speed_long_legs(tmp_path):
    """ArduCopter DO_CHANGE_SPEED mission: 4 m/s, then 15, 10 and 16 m/s on legs of 250–470 m;
    each speed is reached (± 10 %) on its leg (class 7); RTL home."""
    with flown_wpl(tmp_path, "ardupilot_copter_do_change_speed.txt", 900) as (rig, rows, end):
        t = rig.truth
        for seq, prev, speed in ((5, 3, 15.0), (7, 5, 10.0), (9, 7, 16.0)):
            # The file's waypoints have p4 = 0: akro holds that heading (north) along the leg
            # (NOTES §3, docs/akrod.md; ArduPilot ignores p4), so the leg is flown with sideslip
            # at most at the envelope's speed for it (fwd 35, side 10, back 10 m/s, the ellipse
            # of akro_traj::Envelope::speed_limit_m_s): the leg to item 9 (track −106°) is
            # flown backwards-sideways, 10 m/s.
            n, e = ne_m(rows[prev][8], rows[prev][9], rows[seq][8], rows[seq][9])
            beta = math.atan2(e, n)
            along = 35.0 if math.cos(beta) >= 0 else 10.0
            limit = 1.0 / math.hypot(math.cos(beta) / along, math.sin(beta) / 10.0)
            want = min(speed, limit)
            w = seq_window(t, seq)
            assert w is not None, f"item {seq} never current" + explain(rig)
            top = max(t.speed_h(s) for s in t.since(*w))
            print(f"leg to item {seq}: DO_CHANGE_SPEED {speed} m/s, sideslip {math.degrees(beta):.0f}° limit {limit:.1f} m/s, top {top:.2f} m/s")
            assert 0.9 * want <= top <= 1.1 * want, f"leg to item {seq}: top speed {top:.1f} m/s, want {want:.1f} (DO_CHANGE_SPEED {speed} m/s)" + explain(rig)
        assert horiz_m(t.origin[1:3], end[1:3]) <= LAND_TOL_M, "RTL did not land at home" + explain(rig)


@pytest.mark.timeout(200)
def test_wp_load_copter_mission_alt0_latlon0_loiter_jump(tmp_path):
    """ArduCopter GCSFailsafeOptions mission: alt 0 (hold altitude), CONDITION_YAW, LOITER_TIME at
    lat/lon 0 (current position), hold time 1 s, DO_JUMP to 8 once, lat/lon/alt 0 waypoint, RTL."""
    with flown_wpl(tmp_path, "ardupilot_copter_mission_gcs_failsafe.txt", 900) as (rig, rows, end):
        t = rig.truth
        s2 = min(t.since(), key=lambda s: horiz_m(rows[2][8:10], s[1:3]))
        assert abs(t.rel_alt(s2) - 20.0) <= 3.0, f"item 2 (alt 0) flown at {t.rel_alt(s2):.1f} m, want the takeoff's 20 m" + explain(rig)
        w = seq_window(t, 4)
        assert w is not None and w[1] - w[0] >= 5.0, "LOITER_TIME 5 s not held" + explain(rig)
        assert all(horiz_m(rows[2][8:10], s[1:3]) <= 3.0 for s in t.since(*w)), "LOITER_TIME at lat/lon 0 left the current position" + explain(rig)
        assert mission_visits(t, 8) == 2, f"DO_JUMP 8 × 1: item 8 started {mission_visits(t, 8)} times, want 2" + explain(rig)
        assert horiz_m(t.origin[1:3], end[1:3]) <= LAND_TOL_M, "RTL did not land at home" + explain(rig)


def takeoff_guided(rig, c, alt):
    assert arm_when_ready(c, rig, "GUIDED"), "arming refused throughout" + explain(rig, c)
    c.sendline(f"takeoff {alt}")
    ok = rig.truth.wait(lambda: rig.truth.samples and rig.truth.rel_alt(rig.truth.samples[-1]) >= alt - 1.5, 60)
    assert ok, f"takeoff {alt} not reached" + explain(rig, c)


AUTO_WPL = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t{h0:.7f}\t{h1:.7f}\t488.000000\t1
1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t20.000000\t1
2\t0\t3\t16\t0\t0\t0\t0\t{a0:.7f}\t{a1:.7f}\t20.000000\t1
3\t0\t3\t16\t0\t0\t0\t0\t{b0:.7f}\t{b1:.7f}\t25.000000\t1
4\t0\t3\t20\t0\t0\t0\t0\t0\t0\t0\t1
"""


@pytest.mark.timeout(150)
def test_mode_auto_in_the_air_after_takeoff(tmp_path):
    """The everyday workflow: mission uploaded on the ground, `mode GUIDED`, `arm throttle`,
    `takeoff 20`, then `mode AUTO` in the air: the satisfied takeoff item is skipped (no climb, no
    descent), the waypoints are flown from where it hovers, RTL lands at home (class 6)."""
    a = offset(HOME[0], HOME[1], 50.0, 0.0)
    b = offset(HOME[0], HOME[1], 50.0, 50.0)
    (tmp_path / "auto.txt").write_text(AUTO_WPL.format(h0=HOME[0], h1=HOME[1], a0=a[0], a1=a[1], b0=b[0], b1=b[1]))
    rig = Rig(tmp_path).start()
    try:
        c = mavproxy(rig)
        res = load(c, "wp", "auto.txt", "MISSION")
        assert res == "ACCEPTED", f"wp load refused: {res}" + explain(rig, c)
        takeoff_guided(rig, c, 20)
        t = rig.truth
        t.wait_sim(3.0)
        t_auto = t.t_s
        c.sendline("mode AUTO")
        i = c.expect(["AUTO>", "Mode change to AUTO failed", pexpect.TIMEOUT], timeout=10)
        assert i == 0, "mode AUTO refused in the air" + explain(rig, c)
        end = t.landed_disarmed(timeout_s=400)
        assert end is not None, "mission did not end landed and disarmed" + explain(rig, c)
        for p, alt in ((a, 20.0), (b, 25.0)):
            d = t.closest(p[0], p[1], t0=t_auto, alt_rel=alt)
            assert d <= WP_TOL_M, f"waypoint {p}: closest approach {d:.1f} m after AUTO" + explain(rig)
        first = [s for s in t.since(t_auto) if horiz_m(a, s[1:3]) > WP_TOL_M]
        first = first[: next((i for i, s in enumerate(first) if horiz_m(a, s[1:3]) < 5.0), len(first))]
        alts = [t.rel_alt(s) for s in first]
        assert alts and 17.0 <= min(alts) and max(alts) <= 23.0, f"to the first waypoint between {min(alts, default=0):.1f} and {max(alts, default=0):.1f} m (takeoff item not skipped?)" + explain(rig)
        assert horiz_m(t.origin[1:3], end[1:3]) <= LAND_TOL_M, "RTL did not land at home" + explain(rig)
        c.sendline("exit")
    finally:
        rig.stop()


@pytest.mark.timeout(150)
def test_fence_module_load_list_and_breach(tmp_path):
    """`fence load` of ArduPilot's CMAC fence (old lat/lon format: return point + polygon, relocated:
    its east edge ≈ 60 m east of home), `fence list` gets it back, `fence enable`; a GUIDED flight
    150 m east breaches it ⇒ RTL before 15 m past the edge, lands at home (class 5)."""
    rig = Rig(tmp_path).start()
    try:
        c = mavproxy(rig)
        res = load(c, "fence", DATA / "ardupilot_cmac_fence.txt", "FENCE")
        assert res == "ACCEPTED", f"fence load refused: {res}" + explain(rig, c)
        c.sendline("fence list")
        c.expect(r"Saved (\d+) fence items", timeout=20)
        n = int(c.match.group(1))
        # MAVProxy turns the old format into a FENCE_RETURN_POINT and 4 polygon vertices.
        assert n == 5, f"fence list: {n} items back, want the 5 sent" + explain(rig, c)
        c.sendline("fence enable")
        c.expect(r"DO_FENCE_ENABLE: ([A-Z_]+)", timeout=10)
        assert c.match.group(1) == "ACCEPTED", f"fence enable: {c.match.group(1)}" + explain(rig, c)
        takeoff_guided(rig, c, 15)
        out = offset(HOME[0], HOME[1], 0.0, 150.0)
        c.sendline(f"guided {out[0]:.7f} {out[1]:.7f} 15")
        t = rig.truth
        end = t.landed_disarmed(timeout_s=300)
        assert end is not None, "not landed and disarmed after the breach" + explain(rig, c)
        edge_e = 59.8
        far = max(ne_m(HOME[0], HOME[1], s[1], s[2])[1] for s in t.since())
        assert edge_e - 10.0 <= far <= edge_e + 15.0, f"east excursion {far:.1f} m, the fence edge is at ≈ {edge_e} m" + explain(rig)
        assert any(m == 6 for _, m, _ in t.modes), "no RTL after the breach" + explain(rig)
        assert t.text_matching("fence") is not None, "no STATUSTEXT about the fence" + explain(rig)
        assert horiz_m(t.origin[1:3], end[1:3]) <= LAND_TOL_M, "did not land at home" + explain(rig)
        c.sendline("exit")
    finally:
        rig.stop()


RALLY_WPL = """QGC WPL 110
0\t0\t3\t5100\t0\t0\t0\t0\t{r0:.7f}\t{r1:.7f}\t30.000000\t1
1\t0\t3\t5100\t0\t0\t0\t0\t{s0:.7f}\t{s1:.7f}\t30.000000\t1
"""


@pytest.mark.timeout(150)
def test_rally_module_load_list_and_rtl_to_nearest(tmp_path):
    """`rally load` of two rally points (80 m north, 80 m east), `rally list` gets both back and
    they persist across a restart; after a GUIDED flight 60 m east, `mode RTL` goes to the nearest
    rally point (the east one) and lands there (ArduPilot Copter RTL with rally points, class 5)."""
    r = offset(HOME[0], HOME[1], 80.0, 0.0)
    s = offset(HOME[0], HOME[1], 0.0, 80.0)
    (tmp_path / "rally.txt").write_text(RALLY_WPL.format(r0=r[0], r1=r[1], s0=s[0], s1=s[1]))
    rig = Rig(tmp_path).start()
    try:
        c = mavproxy(rig)
        res = load(c, "rally", "rally.txt", "RALLY")
        assert res == "ACCEPTED", f"rally load refused: {res}" + explain(rig, c)
        c.sendline("exit")
        c.close()
        rig.stop()
        rig = Rig(tmp_path).start()  # the same --state-dir: rally points persist
        c = mavproxy(rig)
        c.sendline("rally list")
        c.expect(r"Saved (\d+) rally items", timeout=20)
        assert int(c.match.group(1)) == 2, f"rally list after restart: {c.match.group(1)} points" + explain(rig, c)
        takeoff_guided(rig, c, 15)
        g = offset(HOME[0], HOME[1], 0.0, 60.0)
        c.sendline(f"guided {g[0]:.7f} {g[1]:.7f} 15")
        t = rig.truth
        assert t.wait(lambda: horiz_m(g, t.samples[-1][1:3]) < 3.0, 60), "guided target not reached" + explain(rig, c)
        c.sendline("mode RTL")
        end = t.landed_disarmed(timeout_s=300)
        assert end is not None, "RTL did not land" + explain(rig, c)
        d = horiz_m(s, end[1:3])
        assert d <= LAND_TOL_M, f"RTL landed {d:.1f} m from the nearest rally point ({horiz_m(t.origin[1:3], end[1:3]):.1f} m from home)" + explain(rig)
        c.sendline("exit")
    finally:
        rig.stop()
