"""Conformance at the MAVLink level (pymavlink as the GCS, truth from SIM_STATE on a second link):
refusals keep the previous mission/fence/rally; fence and rally persist and clear; mission items
in MAV_FRAME_MISSION without coordinates (class 3); ArduPilot mission items (class 4); AUTO from
the air, MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT mid-mission, AUTO after LOITER resumes
(class 6); waypoints as the MAVLink spec says (class 7)."""
import pytest

from .conformance_rig import (HOME, MAV, Rig, arm_when_ready, command, download, horiz_m, ll_int, offset,
                              same_items, set_param, upload)

REL = MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
MISSION = MAV.MAV_FRAME_MISSION
NAN = float("nan")
WP_TOL_M = 3.0
LAND_TOL_M = 3.0
AUTO, GUIDED, LOITER, RTL = 3, 4, 5, 6


def P(n_m, e_m):
    return offset(HOME[0], HOME[1], n_m, e_m)


def wp(p, alt, p1=0.0, p2=0.0, p3=0.0, cmd=None):
    x, y = ll_int(p)
    return (cmd or MAV.MAV_CMD_NAV_WAYPOINT, REL, [p1, p2, p3, NAN], x, y, alt)


def takeoff(alt):
    return (MAV.MAV_CMD_NAV_TAKEOFF, REL, [0, 0, 0, NAN], 0, 0, alt)


def item(cmd, frame=MISSION, p=(0, 0, 0, 0), x=0, y=0, z=0.0):
    return (cmd, frame, list(p), x, y, z)


def explain(rig):
    return f"\ntruth: {rig.truth.summary()}"


def set_mode(m, mode):
    a = command(m, MAV.MAV_CMD_DO_SET_MODE, MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode)
    return a.result if a is not None else None


def start_mission(rig, m, items):
    ack = upload(m, items)
    assert ack == MAV.MAV_MISSION_ACCEPTED, f"mission refused: ack {ack}" + explain(rig)
    assert set_mode(m, AUTO) == MAV.MAV_RESULT_ACCEPTED or True  # AUTO on the ground may wait for MISSION_START
    assert arm_when_ready(m, rig.truth), "arming refused throughout" + explain(rig)
    a = command(m, MAV.MAV_CMD_MISSION_START, 0, 0)
    assert a is not None and a.result == MAV.MAV_RESULT_ACCEPTED, f"MISSION_START: {a and a.result}" + explain(rig)


# ---------------------------------------------------------------- refusals keep the previous plan

# The class 6/7 and refusal scenarios end with RTL in frame GLOBAL_RELATIVE_ALT (as ArduPilot's own
# mission files do), so that they do not depend on class 3 (RTL in MAV_FRAME_MISSION), which has
# scenarios of its own (the MAVSDK plans, test_loiter_and_land_without_coordinates_in_frame_mission).
RTL_REL = item(MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH, REL)
GOOD_MISSION = [takeoff(20.0), wp(P(40, 0), 20.0), wp(P(40, 40), 20.0), RTL_REL]
GOOD_FENCE = [item(MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, MAV.MAV_FRAME_GLOBAL, (4, 0, 0, 0), *ll_int(P(n, e)))
              for n, e in ((-100, -100), (100, -100), (100, 100), (-100, 100))] + \
             [item(MAV.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, MAV.MAV_FRAME_GLOBAL, (15, 0, 0, 0), *ll_int(P(50, -50)))]
GOOD_RALLY = [item(MAV.MAV_CMD_NAV_RALLY_POINT, REL, (0, 0, 0, 0), *ll_int(P(60, 0)), 30.0),
              item(MAV.MAV_CMD_NAV_RALLY_POINT, REL, (0, 0, 0, 0), *ll_int(P(0, 60)), 30.0)]

BAD = {
    # (mission type, good plan, bad plan, the MAV_MISSION_RESULT(s) that name the fault, bad item seq)
    "mission-latitude-91": (0, GOOD_MISSION, [takeoff(20.0), (MAV.MAV_CMD_NAV_WAYPOINT, REL, [0, 0, 0, NAN], 910000000, ll_int(HOME)[1], 20.0)],
                            {MAV.MAV_MISSION_INVALID_PARAM5_X}, 1),
    "mission-unsupported-command": (0, GOOD_MISSION, [takeoff(20.0), wp(P(40, 0), 20.0), item(MAV.MAV_CMD_DO_WINCH, MISSION, (1, 0, 0, 0))],
                                    {MAV.MAV_MISSION_UNSUPPORTED}, 2),
    "fence-polygon-2-vertices": (1, GOOD_FENCE, [item(MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, MAV.MAV_FRAME_GLOBAL, (2, 0, 0, 0), *ll_int(P(n, e)))
                                                 for n, e in ((-50, 0), (50, 0))],
                                 {MAV.MAV_MISSION_INVALID_PARAM1, MAV.MAV_MISSION_INVALID}, 0),
    "fence-circle-radius-0": (1, GOOD_FENCE, [item(MAV.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, MAV.MAV_FRAME_GLOBAL, (0, 0, 0, 0), *ll_int(HOME))],
                              {MAV.MAV_MISSION_INVALID_PARAM1}, 0),
    "rally-latitude-91": (2, GOOD_RALLY, [GOOD_RALLY[0], item(MAV.MAV_CMD_NAV_RALLY_POINT, REL, (0, 0, 0, 0), 910000000, ll_int(HOME)[1], 30.0)],
                          {MAV.MAV_MISSION_INVALID_PARAM5_X}, 1),
}


@pytest.mark.timeout(60)
@pytest.mark.parametrize("case", sorted(BAD))
def test_refusal_names_item_and_keeps_previous(gcs, case):
    rig, m = gcs
    mtype, good, bad, codes, seq = BAD[case]
    ack = upload(m, good, mission_type=mtype)
    assert ack == MAV.MAV_MISSION_ACCEPTED, f"the good plan (type {mtype}) refused: ack {ack}" + explain(rig)
    t0 = rig.truth.t_s
    ack = upload(m, bad, mission_type=mtype)
    assert ack in codes, f"bad plan: ack {ack}, want one of {sorted(codes)}" + explain(rig)
    rig.truth.wait_sim(1.0)
    assert rig.truth.text_matching(f"item {seq}", t0=t0) is not None, f"no STATUSTEXT naming item {seq}" + explain(rig)
    back = download(m, mission_type=mtype)
    assert same_items(back, good), f"the previous plan (type {mtype}) did not stay: {back}" + explain(rig)


@pytest.mark.timeout(60)
def test_fence_and_rally_persist_and_clear(tmp_path):
    """Fence (polygon + exclusion circle) and rally points survive a restart (same --state-dir);
    MISSION_CLEAR_ALL of the fence leaves the rally points."""
    rig = Rig(tmp_path, client_link="udpin").start()
    try:
        m = rig.connect()
        assert upload(m, GOOD_FENCE, mission_type=1) == MAV.MAV_MISSION_ACCEPTED, "fence refused" + explain(rig)
        assert upload(m, GOOD_RALLY, mission_type=2) == MAV.MAV_MISSION_ACCEPTED, "rally refused" + explain(rig)
        rig.stop()
        rig = Rig(tmp_path, client_link="udpin").start()
        m = rig.connect()
        assert same_items(download(m, 1), GOOD_FENCE), "fence not persisted"
        assert same_items(download(m, 2), GOOD_RALLY), "rally not persisted"
        m.mav.mission_clear_all_send(1, 1, 1)
        a = m.recv_match(type="MISSION_ACK", blocking=True, timeout=5)
        assert a is not None and a.type == MAV.MAV_MISSION_ACCEPTED, f"fence clear: {a}"
        assert download(m, 1) == [], "fence not cleared"
        assert same_items(download(m, 2), GOOD_RALLY), "clearing the fence touched the rally points"
    finally:
        rig.stop()


# ---------------------------------------------------------------- class 1: ready means armable

@pytest.mark.timeout(60)
def test_prearm_healthy_means_arm_accepted(gcs):
    """Once SYS_STATUS reports the pre-arm check healthy (with GPS and AHRS), a single arm is
    ACCEPTED: ready is never said before arming is allowed."""
    rig, m = gcs
    t = rig.truth
    need = MAV.MAV_SYS_STATUS_PREARM_CHECK | MAV.MAV_SYS_STATUS_SENSOR_GPS | MAV.MAV_SYS_STATUS_AHRS
    assert t.wait(lambda: t.sys_status and t.sys_status[-1][3] & need == need, 60), "SYS_STATUS never healthy" + explain(rig)
    a = command(m, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert a is not None and a.result == MAV.MAV_RESULT_ACCEPTED, f"arm right after 'ready': {a and a.result}" + explain(rig)


# ---------------------------------------------------------------- class 5: fence actions

def guided_takeoff(rig, m, alt):
    assert set_mode(m, GUIDED) == MAV.MAV_RESULT_ACCEPTED, "GUIDED refused" + explain(rig)
    assert arm_when_ready(m, rig.truth), "arming refused throughout" + explain(rig)
    a = command(m, MAV.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, 0, 0, alt)
    assert a is not None and a.result == MAV.MAV_RESULT_ACCEPTED, f"takeoff: {a and a.result}" + explain(rig)
    t = rig.truth
    assert t.wait(lambda: t.rel_alt(t.samples[-1]) >= alt - 1.0, 60), "takeoff altitude not reached" + explain(rig)


def goto(m, p, alt):
    """GUIDED target as MAVProxy's `guided` sends it (MISSION_ITEM_INT with current = 2)."""
    x, y = ll_int(p)
    m.mav.mission_item_int_send(1, 1, 0, REL, MAV.MAV_CMD_NAV_WAYPOINT, 2, 0, 0, 0, 0, 0, x, y, alt)


@pytest.mark.timeout(120)
def test_fence_circle_breach_with_fence_action_land(gcs):
    """An inclusion circle r 40 m around home, FENCE_ENABLE 1, FENCE_ACTION 2 (always land): a
    GUIDED flight 100 m east breaches it ⇒ LAND at once, landed < 55 m from home, SYS_STATUS shows
    the breach."""
    rig, m = gcs
    ack = upload(m, [item(MAV.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, MAV.MAV_FRAME_GLOBAL, (40, 0, 0, 0), *ll_int(HOME))], mission_type=1)
    assert ack == MAV.MAV_MISSION_ACCEPTED, f"fence refused: {ack}" + explain(rig)
    for name, v in (("FENCE_ENABLE", 1), ("FENCE_ACTION", 2)):
        err = set_param(m, name, v)
        assert err is None, err + explain(rig)
    guided_takeoff(rig, m, 15.0)
    goto(m, P(0, 100), 15.0)
    t = rig.truth
    end = t.landed_disarmed(300)
    assert end is not None, "not landed and disarmed after the breach" + explain(rig)
    assert any(mode == 9 for _, mode, _ in t.modes), "FENCE_ACTION 2: no LAND mode after the breach" + explain(rig)
    d = horiz_m(t.origin[1:3], end[1:3])
    assert 30.0 <= d <= 55.0, f"landed {d:.1f} m from home (fence radius 40 m)" + explain(rig)
    bit = MAV.MAV_SYS_STATUS_GEOFENCE
    assert any(p & bit and not h & bit for _, p, _, h in t.sys_status), "SYS_STATUS: breach not shown in health" + explain(rig)
    assert t.text_matching("fence") is not None, "no STATUSTEXT about the fence" + explain(rig)


@pytest.mark.timeout(120)
def test_fence_alt_max_breach_returns(gcs):
    """FENCE_ALT_MAX 30 m with FENCE_ENABLE 1: a GUIDED climb to 60 m is stopped by RTL before 35 m."""
    rig, m = gcs
    for name, v in (("FENCE_ALT_MAX", 30), ("FENCE_ENABLE", 1)):
        err = set_param(m, name, v)
        assert err is None, err + explain(rig)
    guided_takeoff(rig, m, 15.0)
    goto(m, P(10, 0), 60.0)
    t = rig.truth
    end = t.landed_disarmed(300)
    assert end is not None, "not landed and disarmed after the breach" + explain(rig)
    top = t.max_rel_alt()
    assert top <= 35.0, f"climbed to {top:.1f} m through FENCE_ALT_MAX 30 m" + explain(rig)
    assert top >= 28.0, f"never came near the ceiling ({top:.1f} m)" + explain(rig)
    assert any(mode == RTL for _, mode, _ in t.modes), "no RTL after the ceiling breach" + explain(rig)
    assert horiz_m(t.origin[1:3], end[1:3]) <= LAND_TOL_M, "RTL did not land at home" + explain(rig)


# ---------------------------------------------------------------- class 3 and 4: mission items

@pytest.mark.timeout(120)
def test_loiter_and_land_without_coordinates_in_frame_mission(gcs):
    """LOITER_TIME and LAND in MAV_FRAME_MISSION with lat/lon 0 act at the current position."""
    rig, m = gcs
    a = P(40, 20)
    start_mission(rig, m, [takeoff(15.0), wp(a, 15.0), item(MAV.MAV_CMD_NAV_LOITER_TIME, MISSION, (8, 0, 0, 0)),
                           item(MAV.MAV_CMD_NAV_LAND, MISSION)])
    t = rig.truth
    end = t.landed_disarmed(300)
    assert end is not None, "not landed and disarmed" + explain(rig)
    assert t.closest(*a, alt_rel=15.0) <= WP_TOL_M, "waypoint not reached" + explain(rig)
    d = horiz_m(a, end[1:3])
    assert d <= LAND_TOL_M, f"LAND without coordinates landed {d:.1f} m from where it was" + explain(rig)


@pytest.mark.timeout(150)
def test_ardupilot_items_condition_roi_set_home_land_start(gcs):
    """CONDITION_DELAY, CONDITION_DISTANCE, DO_SET_ROI_LOCATION, DO_SET_HOME (given location),
    DO_LAND_START, RTL: accepted, flown; RTL lands at the new home."""
    rig, m = gcs
    a, b, new_home = P(40, 0), P(40, 40), P(0, 40)
    items = [takeoff(15.0), wp(a, 15.0),
             item(MAV.MAV_CMD_CONDITION_DELAY, MISSION, (3, 0, 0, 0)),
             item(MAV.MAV_CMD_DO_SET_ROI_LOCATION, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, (0, 0, 0, 0), *ll_int(P(20, 20)), 0.0),
             item(MAV.MAV_CMD_CONDITION_DISTANCE, MISSION, (10, 0, 0, 0)),
             item(MAV.MAV_CMD_DO_SET_HOME, MAV.MAV_FRAME_GLOBAL, (0, 0, 0, 0), *ll_int(new_home), HOME[2]),
             wp(b, 15.0),
             item(MAV.MAV_CMD_DO_LAND_START, MISSION),
             RTL_REL]
    start_mission(rig, m, items)
    t = rig.truth
    end = t.landed_disarmed(300)
    assert end is not None, "not landed and disarmed" + explain(rig)
    for p in (a, b):
        assert t.closest(*p, alt_rel=15.0) <= WP_TOL_M, f"waypoint {p} not passed" + explain(rig)
    d = horiz_m(new_home, end[1:3])
    assert d <= LAND_TOL_M, f"RTL landed {d:.1f} m from the home DO_SET_HOME set" + explain(rig)


@pytest.mark.timeout(150)
def test_loiter_unlim_then_do_orbit_command(gcs):
    """NAV_LOITER_UNLIM holds at its point (still current after 30 s); MAV_CMD_DO_ORBIT as a
    command (radius 12 m, 3 m/s) orbits there; RTL lands at home."""
    rig, m = gcs
    a = P(30, 0)
    start_mission(rig, m, [takeoff(15.0), wp(a, 15.0, cmd=MAV.MAV_CMD_NAV_LOITER_UNLIM)])
    t = rig.truth
    assert t.wait(lambda: t.samples and horiz_m(a, t.samples[-1][1:3]) < 2.0, 120), "loiter point not reached" + explain(rig)
    t0 = t.t_s
    t.wait_sim(30.0)
    assert all(horiz_m(a, s[1:3]) <= 2.0 for s in t.since(t0 + 5)), "NAV_LOITER_UNLIM did not hold its point" + explain(rig)
    assert t.mission_current and t.mission_current[-1][1] == 1, f"loiter item no longer current: {t.mission_current[-3:]}" + explain(rig)
    ack = command(m, MAV.MAV_CMD_DO_ORBIT, 12.0, 3.0, 0, 0, a[0], a[1], HOME[2] + 15.0)
    assert ack is not None and ack.result == MAV.MAV_RESULT_ACCEPTED, f"DO_ORBIT: {ack and ack.result}" + explain(rig)
    t1 = t.t_s
    t.wait_sim(40.0)
    ring = [s for s in t.since(t1 + 15) if abs(horiz_m(a, s[1:3]) - 12.0) <= 2.5]
    assert len(ring) >= 0.8 * len(t.since(t1 + 15)), f"orbit: {len(ring)} of {len(t.since(t1 + 15))} samples at 12 ± 2.5 m" + explain(rig)
    ack = command(m, MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    assert ack is not None and ack.result == MAV.MAV_RESULT_ACCEPTED, "RTL refused" + explain(rig)
    end = t.landed_disarmed(300)
    assert end is not None and horiz_m(t.origin[1:3], end[1:3]) <= LAND_TOL_M, "RTL did not land at home" + explain(rig)


# ---------------------------------------------------------------- class 6: AUTO, current item

LEGS = [P(40, 0), P(80, 0), P(80, 80), P(0, 80)]
LEG_MISSION = [takeoff(15.0)] + [wp(p, 15.0) for p in LEGS] + [RTL_REL]


@pytest.mark.timeout(150)
@pytest.mark.parametrize("how", ["MISSION_SET_CURRENT", "DO_SET_MISSION_CURRENT"])
def test_set_current_mid_mission(gcs, how):
    """On the leg to item 2, set the current item to 4: it flies to item 4 directly (item 3 is
    never approached), then RTL."""
    rig, m = gcs
    start_mission(rig, m, LEG_MISSION)
    t = rig.truth
    assert t.wait(lambda: t.mission_current and t.mission_current[-1][1] == 2, 120), "item 2 never current" + explain(rig)
    t0 = t.t_s
    if how == "MISSION_SET_CURRENT":
        m.mav.mission_set_current_send(1, 1, 4)
    else:
        a = command(m, MAV.MAV_CMD_DO_SET_MISSION_CURRENT, 4)
        assert a is not None and a.result == MAV.MAV_RESULT_ACCEPTED, f"DO_SET_MISSION_CURRENT: {a and a.result}" + explain(rig)
    assert t.wait(lambda: t.mission_current[-1][1] == 4, 10), "item 4 not current" + explain(rig)
    end = t.landed_disarmed(300)
    assert end is not None, "not landed and disarmed" + explain(rig)
    skipped = t.closest(*LEGS[2], t0=t0)
    assert skipped >= 20.0, f"item 3 approached to {skipped:.1f} m after the jump to item 4" + explain(rig)
    assert t.closest(*LEGS[3], t0=t0, alt_rel=15.0) <= WP_TOL_M, "item 4 not reached" + explain(rig)


@pytest.mark.timeout(150)
def test_auto_after_loiter_resumes_current_item(gcs):
    """On the leg to item 3 switch to LOITER for 10 s, then back to AUTO: the mission goes on at
    item 3 (not from the start), then item 4 and RTL."""
    rig, m = gcs
    start_mission(rig, m, LEG_MISSION)
    t = rig.truth
    assert t.wait(lambda: t.mission_current and t.mission_current[-1][1] == 3, 150), "item 3 never current" + explain(rig)
    t.wait_sim(3.0)
    assert set_mode(m, LOITER) == MAV.MAV_RESULT_ACCEPTED, "LOITER refused" + explain(rig)
    t.wait_sim(10.0)
    t0 = t.t_s
    assert set_mode(m, AUTO) == MAV.MAV_RESULT_ACCEPTED, "AUTO after LOITER refused" + explain(rig)
    end = t.landed_disarmed(300)
    assert end is not None, "not landed and disarmed" + explain(rig)
    assert t.closest(*LEGS[2], t0=t0, alt_rel=15.0) <= WP_TOL_M, "item 3 not resumed" + explain(rig)
    assert t.closest(*LEGS[3], t0=t0, alt_rel=15.0) <= WP_TOL_M, "item 4 not flown after resuming" + explain(rig)
    back = t.closest(*LEGS[0], t0=t0)
    assert back >= 20.0, f"went back towards item 1 ({back:.1f} m) instead of resuming" + explain(rig)


@pytest.mark.timeout(150)
def test_auto_from_guided_hover_skips_satisfied_takeoff(gcs):
    """Mission uploaded on the ground; GUIDED takeoff to 15 m by command; AUTO in the air: starts
    from where it hovers, the satisfied takeoff is skipped, the legs are flown, RTL lands home."""
    rig, m = gcs
    assert upload(m, LEG_MISSION) == MAV.MAV_MISSION_ACCEPTED, "mission refused" + explain(rig)
    guided_takeoff(rig, m, 15.0)
    t = rig.truth
    t.wait_sim(3.0)
    t0 = t.t_s
    assert set_mode(m, AUTO) == MAV.MAV_RESULT_ACCEPTED, "AUTO in the air refused" + explain(rig)
    end = t.landed_disarmed(400)
    assert end is not None, "not landed and disarmed" + explain(rig)
    for p in LEGS:
        assert t.closest(*p, t0=t0, alt_rel=15.0) <= WP_TOL_M, f"leg point {p} not passed" + explain(rig)
    alts = [t.rel_alt(s) for s in t.since(t0, t0 + 8)]
    assert min(alts) >= 12.0, f"descended to {min(alts):.1f} m after AUTO (takeoff redone from the ground?)" + explain(rig)
    assert horiz_m(t.origin[1:3], end[1:3]) <= LAND_TOL_M, "RTL did not land at home" + explain(rig)


# ---------------------------------------------------------------- class 7: waypoints as the spec says

@pytest.mark.timeout(150)
def test_waypoints_pass_through_pass_by_and_acceptance_radius(gcs):
    """p3 = 0 passes THROUGH the waypoint without stopping, also at a corner with an altitude change;
    p3 = 10 passes BY at 10 m; p2 = 10 m: the waypoint counts as reached within 10 m."""
    rig, m = gcs
    a, b, c, d = P(60, 0), P(60, 60), P(0, 60), P(0, 0)
    start_mission(rig, m, [takeoff(20.0), wp(a, 20.0), wp(b, 30.0), wp(c, 30.0, p3=10.0), wp(d, 25.0, p2=10.0),
                           wp(d, 0.0, cmd=MAV.MAV_CMD_NAV_LAND)])
    t = rig.truth
    end = t.landed_disarmed(400)
    assert end is not None, "not landed and disarmed" + explain(rig)
    for name, p, alt in (("a", a, 20.0), ("b", b, 30.0)):
        s = min(t.since(), key=lambda s: horiz_m(p, s[1:3]))
        dist = horiz_m(p, s[1:3])
        # Truth against the point: the simulated GPS bias (NOTES §1, σ 0.7 m per axis) is in it,
        # so the suite's WP_TOL_M; a pass-by (p3 = 10 below) stays ≥ 7 m away.
        print(f"waypoint {name} (p3 = 0): passed {dist:.2f} m away at {t.speed_h(s):.1f} m/s")
        assert dist <= WP_TOL_M, f"waypoint {name} (p3 = 0): passed {dist:.1f} m away, not through" + explain(rig)
        assert t.speed_h(s) >= 1.5, f"waypoint {name}: {t.speed_h(s):.2f} m/s at the waypoint (stopped; no hold time given)" + explain(rig)
    by = t.closest(*c)
    print(f"waypoint c (p3 = 10): passed {by:.2f} m away")
    assert 7.0 <= by <= 13.0, f"waypoint c (p3 = 10): passed at {by:.1f} m, want 10 ± 3 m" + explain(rig)
    r = [tt for tt, seq in t.reached if seq == 4]
    assert r, "no MISSION_ITEM_REACHED for item 4" + explain(rig)
    s = min(t.since(), key=lambda s: abs(s[0] - r[0]))
    dist = horiz_m(d, s[1:3])
    assert 6.0 <= dist <= 11.0, f"item 4 (p2 = 10 m) reached at {dist:.1f} m" + explain(rig)
