"""The state dir across restarts of the real `akrod` binary (issue 17).

- Perfect simulated sensors (SIM_* noise 0) set over MAVLink persist, and the next start comes up
  and hovers (it used to panic in the EKF configuration, exit 101).
- A damaged params.toml / mission.waypoints is named on stderr (no colour codes: stderr is not a
  terminal) and by STATUSTEXT, kept aside as `<name>.corrupt-<UTC>`, and the daemon starts on
  defaults / without a mission.
- kill -9 at random moments: no acknowledged PARAM_SET (PARAM_VALUE echo) or mission upload
  (MISSION_ACK ACCEPTED) is lost. ≈10 cycles in the suite, 100 with `-m slow`."""
import random
import struct
import threading
import time

import pytest
from pymavlink import mavutil

from conftest import Daemon, download, keepalive, same_items, take_off, upload, wait_for

mav = mavutil.mavlink
PERFECT = ("SIM_ACC_NOISE", "SIM_GYRO_NOISE", "SIM_GPS_NOISE", "SIM_BARO_NOISE")


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def set_param(m, name, value, timeout=3.0):
    m.mav.param_set_send(1, 1, name.encode(), value, mav.MAV_PARAM_TYPE_REAL32)
    return wait_for(m, "PARAM_VALUE", lambda p: p.param_id == name and p.param_value == f32(value), timeout)


def read_param(m, name, timeout=3.0):
    for _ in range(3):
        m.mav.param_request_read_send(1, 1, name.encode(), -1)
        p = wait_for(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout / 3)
        if p is not None:
            return p.param_value
    raise AssertionError(f"no PARAM_VALUE {name}")


@pytest.mark.timeout(120)
def test_perfect_simulated_sensors_persist_restart_and_hover(tmp_path):
    d = Daemon(tmp_path / "state", speedup=10).start()
    try:
        m = d.connect()
        for name in PERFECT:
            assert set_param(m, name, 0.0) is not None, name
    finally:
        d.stop()
    d.start()
    try:
        assert d.proc.before_ready == [], d.proc.before_ready
        m = d.connect()
        stop = keepalive(m)
        for name in PERFECT:
            assert read_param(m, name) == 0.0, name
        take_off(m, 10.0, within_m=0.3, settled=True)
        time.sleep(1.0)  # 10 s of simulated hover
        p = wait_for(m, "LOCAL_POSITION_NED", timeout=3)
        print(f"hover on perfect sensors: n {p.x:.2f} e {p.y:.2f} alt {-p.z:.2f} m")
        assert abs(p.z + 10.0) < 0.5 and abs(p.x) < 2.0 and abs(p.y) < 2.0, p
        assert d.alive()
        stop.set()
    finally:
        d.stop()


def test_damaged_state_is_named_kept_aside_and_replaced(tmp_path):
    state = tmp_path / "state"
    d = Daemon(state, speedup=10).start()
    try:
        m = d.connect()
        assert set_param(m, "WPNAV_SPEED", 7.5) is not None
        items = [(mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, [0, 0, 0, 0], 0, 0, 10.0),
                 (mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, [0, 0, 0, 0], 473979220, 85455940, 10.0),
                 (mav.MAV_CMD_NAV_LAND, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, [0, 0, 0, 0], 0, 0, 0.0)]
        assert upload(m, items) == mav.MAV_MISSION_ACCEPTED
    finally:
        d.stop()
    params = (state / "params.toml").read_bytes()
    assert params.startswith(b"# akro-checksum crc32="), params
    (state / "params.toml").write_bytes(params.replace(b"7.5", b"7.\xff"))
    wpl = (state / "mission.waypoints").read_text()
    assert wpl.splitlines()[1].startswith("# akro-checksum"), wpl
    (state / "mission.waypoints").write_text("".join(wpl.splitlines(keepends=True)[:-1]))  # LAND gone
    d.start()
    try:
        said = "".join(d.proc.before_ready)
        assert "\x1b" not in said, repr(said)
        assert "params.toml damaged: not UTF-8 text" in said and "kept as params.toml.corrupt-" in said, said
        assert "mission.waypoints damaged: 3 lines, the integrity line says 4" in said, said
        assert len(list(state.glob("params.toml.corrupt-*"))) == 1 and len(list(state.glob("mission.waypoints.corrupt-*"))) == 1
        # The STATUSTEXT reaches the ground station when it is first heard (the first chunk names
        # it). Each new GCS identity is told once; UDP may lose a datagram of the burst on a
        # loaded machine (seen once in CI: the very first chunk), so a second GCS identity is
        # the retry — what a second ground station connecting would see.
        for attempt, compid in enumerate((190, 191)):
            m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{d.port}", source_system=255, source_component=compid)
            m.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            texts = []
            end = time.time() + 5
            while time.time() < end and not any("mission.waypoints damaged" in t.text for t in texts):
                t = m.recv_match(type="STATUSTEXT", blocking=True, timeout=1)
                if t is not None:
                    texts.append(t)
            firsts = {name: [t for t in texts if t.text.startswith(f"{name} damaged")] for name in ("params.toml", "mission.waypoints")}
            if all(firsts.values()):
                break
            print(f"attempt {attempt}: a chunk was lost: {[x.text for x in texts]}")
        for name, t in firsts.items():
            assert t and t[0].severity == mav.MAV_SEVERITY_ERROR, [x.text for x in texts]
        m.target_system, m.target_component = 1, 1
        assert read_param(m, "WPNAV_SPEED") == 5.0, "defaults"
        assert download(m) == []
        time.sleep(0.5)
        assert "\x1b" not in "".join(d.proc.log)
        assert d.alive()
    finally:
        d.stop()


class Acked:
    """What was sent and what was acknowledged for one parameter or the mission: after a kill the
    stored value must be the last acknowledged one or one sent after it (an unacknowledged change
    may or may not have been saved)."""

    def __init__(self, value):
        self.candidates = [value]

    def sent(self, value):
        self.candidates.append(value)

    def acked(self, value):
        # Everything sent before the acknowledged value is no longer acceptable.
        i = max(i for i, v in enumerate(self.candidates) if v == value)
        self.candidates = self.candidates[i:]

    def check(self, stored, same=lambda a, b: a == b):
        """True when the stored value is one sent after the last acknowledged one."""
        hit = [i for i, v in enumerate(self.candidates) if same(v, stored)]
        assert hit, f"stored {stored!r}, acknowledged/sent since: {self.candidates!r}"
        self.candidates = [self.candidates[hit[-1]]]
        return hit[-1] > 0


SAFE_PARAMS = {"WPNAV_SPEED": (0.5, 20.0), "FENCE_MARGIN": (0.0, 10.0), "ID_AMP": (0.01, 0.3), "ID_T1": (2.0, 300.0),
               "LIM_CLIMB": (0.2, 5.0), "FS_GCS_TIMEOUT": (1.0, 120.0)}


def mission(rng):
    n = rng.randint(1, 6)
    alt = round(rng.uniform(5.0, 40.0), 1)
    items = [(mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, [0, 0, 0, 0], 0, 0, alt)]
    for k in range(n):
        items.append((mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, [0, 0, 0, 0], 473977420 + 1500 * (k + 1), 85455940, alt))
    items.append((mav.MAV_CMD_NAV_LAND, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, [0, 0, 0, 0], 0, 0, 0.0))
    return items


def kill_cycles(tmp_path, cycles, seed):
    """Each cycle: start on the same state dir, check everything acknowledged before, then set
    parameters and upload missions as fast as the echoes come until a kill -9 at a random moment."""
    rng = random.Random(seed)
    state = tmp_path / "state"
    d = Daemon(state, speedup=10)
    params = {}
    plan = Acked([])
    figures = {"param_acked": 0, "param_unacked": 0, "missions_acked": 0, "missions_unacked": 0, "unacked_saved": 0}
    t0 = time.time()
    for cycle in range(cycles + 1):
        d.start()
        try:
            assert d.proc.before_ready == [], f"cycle {cycle}: {d.proc.before_ready}"
            m = d.connect()
            for name in SAFE_PARAMS:
                got = read_param(m, name)
                if name not in params:
                    params[name] = Acked(got)
                figures["unacked_saved"] += params[name].check(got, lambda a, b: f32(a) == f32(b))
            figures["unacked_saved"] += plan.check(download(m, timeout=10), same_items)
            assert not list(state.glob("*.corrupt-*")), f"cycle {cycle}: a state file was damaged"
            if cycle == cycles:
                break
            # kill -9 at a random moment of the next 0.1…1.5 s of traffic.
            threading.Timer(rng.uniform(0.1, 1.5), d.proc.kill).start()
            while d.proc.poll() is None:
                if rng.random() < 0.15:
                    items = mission(rng)
                    plan.sent(items)
                    r = upload(m, items, timeout=2.0)
                    if r == mav.MAV_MISSION_ACCEPTED:
                        plan.acked(items)
                        figures["missions_acked"] += 1
                    else:
                        figures["missions_unacked"] += 1
                else:
                    name = rng.choice(list(SAFE_PARAMS))
                    lo, hi = SAFE_PARAMS[name]
                    value = round(rng.uniform(lo, hi), 2)
                    params[name].sent(value)
                    if set_param(m, name, value, timeout=0.5) is not None:
                        params[name].acked(value)
                        figures["param_acked"] += 1
                    else:
                        figures["param_unacked"] += 1
            d.proc.wait()
            assert d.proc.returncode == -9, d.proc.returncode
        finally:
            d.stop()
    figures["seconds"] = round(time.time() - t0, 1)
    print(f"kill -9 x {cycles}: {figures}")
    assert figures["param_acked"] > 5 * cycles and figures["missions_acked"] > 0, figures
    return figures


@pytest.mark.timeout(90)
def test_kill_9_loses_no_acknowledged_change(tmp_path):
    kill_cycles(tmp_path, 10, seed=17)


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_kill_9_100_times_loses_no_acknowledged_change(tmp_path):
    kill_cycles(tmp_path, 100, seed=1700)
