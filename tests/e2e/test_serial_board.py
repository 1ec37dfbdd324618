"""Issue 8 over a real serial line: `akrod --board serial:PTY:921600` flies the separate
`sim-plant --serial PTY:921600` process through a socat pseudo-terminal pair, and its tracking
figures (SIM_STATE truth) match the same mission flown by `akrod --sim` (embedded plant, same
seed) within 10 %.

Missions: (a) hover — takeoff to 10 m, LOITER_TIME 30 s, land; (b) a shortened show — takeoff to
60 m, waypoint 200 m north, LOOP, waypoint home, land; (c) the full show mission
(tests/data/show_mission.waypoints: loiter turns, pirouette, aileron roll, hammerhead, inverted
flight, loop) with the deterministic start (`--mission --arm-at --duration`): truth
bit-identical to the embedded run and its tracking figures (tlog) equal. Figures: hover position RMS about its mean
(3-D, during the loiter after a 5 s settling), max truth distance from the planned path (hover:
the vertical segment home..10 m; show: the vertical north-down plane through home that holds
every leg and the loop).

Binaries: $AKROD_BIN and $SIM_PLANT_BIN (default <repo>/target/release/{akrod,sim-plant}).
Skipped (with the reason printed) only if socat is not installed."""
import math
import re
import shutil
import subprocess
import time

import pytest
from pymavlink import mavutil

from conftest import AKROD_BIN, Daemon, keepalive, ready_links, ready_ports, wait_for
from test_board import HOME, SIM_PLANT_BIN, drain
from conftest import stop_process as stop

mav = mavutil.mavlink
R = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
M = mav.MAV_FRAME_MISSION
N = float("nan")
HOME_ALT_M = 488.0
BAUD = 921600
SEED = 5
SPEEDUP = 20
SETTLE_S = 5.0      # hover samples skipped after the loiter begins
TOL = 0.10          # issue 8: within 10 % of the embedded run
ARM_AT_S = 30.0     # simulated time of arming and mission start (akrod --mission F --arm-at, see mission_args)
FLOOR_M = 0.02      # absolute floor of the 10 % band: ≈ 2× the truth quantization (1e-7 deg ≈ 1.1 cm)
M_PER_DEG_LAT = 111320.0
M_PER_DEG_LON = 111320.0 * math.cos(math.radians(HOME[0]))


def ll(dn, de):
    return int((HOME[0] + dn / M_PER_DEG_LAT) * 1e7), int((HOME[1] + de / M_PER_DEG_LON) * 1e7)


HOVER_ALT_M = 10.0
HOVER = [
    (mav.MAV_CMD_NAV_TAKEOFF, R, [0, 0, 0, N], 0, 0, HOVER_ALT_M),
    (mav.MAV_CMD_NAV_LOITER_TIME, R, [30.0, 0, 0, N], 0, 0, HOVER_ALT_M),   # 0,0: here
    (mav.MAV_CMD_NAV_LAND, R, [0, 0, 0, N], 0, 0, 0.0),
]
SHOW_ALT_M = 60.0
SHOW = [
    (mav.MAV_CMD_NAV_TAKEOFF, R, [0, 0, 0, N], 0, 0, SHOW_ALT_M),
    (mav.MAV_CMD_NAV_WAYPOINT, R, [0, 0, 0, N], *ll(200, 0), SHOW_ALT_M),
    (31000, M, [0, 1, 0, 0], 0, 0, 0.0),  # LOOP
    (mav.MAV_CMD_NAV_WAYPOINT, R, [0, 0, 0, N], *ll(0, 0), SHOW_ALT_M),
    (mav.MAV_CMD_NAV_LAND, R, [0, 0, 0, N], 0, 0, 0.0),
]

SOCAT_MISSING = "socat is not installed (apt-get install socat): no pseudo-terminal pair for the serial line"


@pytest.fixture
def needs_socat():
    if shutil.which("socat") is None:
        print(f"SKIP: {SOCAT_MISSING}")
        pytest.skip(SOCAT_MISSING)


# ---- processes -------------------------------------------------------------------------------

def start_pty_pair():
    """socat pty pair; returns (proc, path_a, path_b) parsed from its `-d -d` stderr."""
    proc = subprocess.Popen(["socat", "-d", "-d", "pty,raw,echo=0", "pty,raw,echo=0"],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    paths, lines = [], []
    end = time.time() + 5
    while len(paths) < 2 and time.time() < end:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        hit = re.search(r"PTY is (\S+)", line)
        if hit:
            paths.append(hit.group(1))
    assert len(paths) == 2, f"socat gave no pty pair: {lines!r} rc={proc.poll()}"
    # Wait for the transfer loop: before it, bytes written to one end are not forwarded.
    while time.time() < end:
        line = proc.stderr.readline()
        lines.append(line)
        if not line or "starting data transfer loop" in line:
            break
    drain(proc)
    return proc, paths[0], paths[1]


def start_serial_plant(path):
    proc = subprocess.Popen([SIM_PLANT_BIN, "--serial", f"{path}:{BAUD}", "--seed", str(SEED), "--speedup", str(SPEEDUP), "--stats-period", "0"],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    line = proc.stderr.readline()
    assert "listening on" in line, f"sim-plant did not start: {line!r} rc={proc.poll()}"
    drain(proc)
    return proc


def connect_gcs(gcs_port):
    m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{gcs_port}", source_system=255, source_component=190)
    m.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert m.recv_match(type="HEARTBEAT", blocking=True, timeout=10) is not None, "no heartbeat"
    m.target_system, m.target_component = 1, 1
    return m


def start_serial_daemon(path, state_dir, extra=()):
    proc = subprocess.Popen([AKROD_BIN, "--board", f"serial:{path}:{BAUD}", "--gcs", "udpin:127.0.0.1:0",
                             "--speedup", "0", "--seed", str(SEED), "--state-dir", str(state_dir), *extra],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    line = proc.stderr.readline()
    assert "board ready" in line, f"akrod did not start: {line!r} rc={proc.poll()}"
    drain(proc)
    return proc, connect_gcs(ready_ports(ready_links(line))[0])


# ---- flying and recording ---------------------------------------------------------------------

def mission_args(path, items):
    """The mission as a QGC WPL file for `akrod --mission FILE --arm-at ARM_AT_S`: the core arms
    and starts it at exactly that simulated time in both runs, so they see the seeded sensor
    noise at the same steps. A GCS arming at a simulated time it reads from telemetry lands
    within ≈ 0.1 s of it (latency × speedup), a different noise realization each run: the show's
    path deviation then spread 1.65–2.26 m between two embedded runs, beyond the 10 % band
    (the upload over the serial board's GCS link is tested in test_board / test_serial_gcs)."""
    lines = ["QGC WPL 110"]
    for seq, (cmd, frame, p, x, y, z) in enumerate(items):
        lat, lon = (x * 1e-7, y * 1e-7) if frame != M else (0.0, 0.0)
        lines.append("\t".join([str(seq), "0", str(frame), str(cmd), *(repr(float(v)) for v in p), f"{lat:.7f}", f"{lon:.7f}", repr(float(z)), "1"]))
    path.write_text("\n".join(lines) + "\n")
    return ["--mission", str(path), "--arm-at", str(ARM_AT_S)]


def fly(m, timeout_s):
    """Record the mission the daemon arms at ARM_AT_S until landed and disarmed. Returns a dict
    with the truth samples [(t_s, n_m, e_m, alt_m)], the reached items [(t_s, seq)] and the
    outcome."""
    rec = {"truth": [], "reached": [], "landed": False, "texts": [], "max_xtrack_m": 0.0, "t_arm_s": None}
    t_s = 0.0          # simulated time of the last time-stamped message (SIM_STATE has none)
    armed_seen = False
    end = time.time() + timeout_s
    while time.time() < end and not rec["landed"]:
        msg = m.recv_match(type=["HEARTBEAT", "GLOBAL_POSITION_INT", "MISSION_ITEM_REACHED", "SIM_STATE", "STATUSTEXT", "NAV_CONTROLLER_OUTPUT"],
                           blocking=True, timeout=1.0)
        if msg is None:
            continue
        t = msg.get_type()
        if t == "GLOBAL_POSITION_INT":
            t_s = msg.time_boot_ms / 1000.0
        elif t == "SIM_STATE":
            # lat_int/lon_int (1e-7 deg ≈ 1.1 cm): the float lat/lon are f32 degrees, 0.42 m steps here.
            rec["truth"].append((t_s, (msg.lat_int * 1e-7 - HOME[0]) * M_PER_DEG_LAT, (msg.lon_int * 1e-7 - HOME[1]) * M_PER_DEG_LON, msg.alt - HOME_ALT_M))
        elif t == "MISSION_ITEM_REACHED":
            if msg.seq not in [s for _, s in rec["reached"]]:
                rec["reached"].append((t_s, msg.seq))
        elif t == "STATUSTEXT":
            rec["texts"].append(msg.text)
        elif t == "NAV_CONTROLLER_OUTPUT":
            rec["max_xtrack_m"] = max(rec["max_xtrack_m"], abs(msg.xtrack_error))
        elif t == "HEARTBEAT" and msg.get_srcSystem() == 1:
            armed = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
            if armed and not armed_seen:
                rec["t_arm_s"] = t_s
            armed_seen |= armed
            if armed_seen and not armed:
                ext = wait_for(m, "EXTENDED_SYS_STATE", timeout=3.0)
                rec["landed"] = ext is not None and ext.landed_state == mav.MAV_LANDED_STATE_ON_GROUND
    st = wait_for(m, "SYS_STATUS", timeout=3.0)
    rec["errors_comm"] = None if st is None else st.errors_comm
    rec["drop_rate_comm"] = None if st is None else st.drop_rate_comm
    return rec


def reached_time(rec, seq):
    hits = [t for t, s in rec["reached"] if s == seq]
    assert hits, f"item {seq} never reached: {rec['reached']}"
    return hits[0]


def hover_figures(rec):
    """Position RMS about the mean during the loiter (3-D, m) and the max distance of the truth
    from the planned path, the vertical segment from home up to the hover point (m)."""
    t0, t1 = reached_time(rec, 0) + SETTLE_S, reached_time(rec, 1)
    hold = [(n, e, a) for t, n, e, a in rec["truth"] if t0 <= t <= t1]
    assert len(hold) > 100, f"only {len(hold)} hover samples between {t0:.1f} and {t1:.1f} s"
    mean = [sum(p[i] for p in hold) / len(hold) for i in range(3)]
    rms = math.sqrt(sum(sum((p[i] - mean[i]) ** 2 for i in range(3)) for p in hold) / len(hold))

    def off_path(n, e, a):
        above = max(0.0, a - HOVER_ALT_M) + max(0.0, -a)
        return math.hypot(math.hypot(n, e), above)

    dev = max(off_path(n, e, a) for _, n, e, a in rec["truth"])
    return {"hover_rms_m": rms, "path_dev_m": dev, "n_hover": len(hold), "hover_mean": mean}


def show_figures(rec):
    """Max distance of the truth from the vertical north-down plane through home (every leg and
    the loop lie in it), and the loop's top height above the cruise altitude."""
    dev = max(abs(e) for _, _, e, _ in rec["truth"])
    rms = math.sqrt(sum(e * e for _, _, e, _ in rec["truth"]) / len(rec["truth"]))
    top = max(a for _, _, _, a in rec["truth"])
    return {"path_dev_m": dev, "path_rms_m": rms, "loop_top_m": top - SHOW_ALT_M}


def fly_serial(tmp_path, items, timeout_s):
    socat, pty_plant, pty_daemon = start_pty_pair()
    plant = daemon = stop_ka = None
    try:
        plant = start_serial_plant(pty_plant)
        daemon, m = start_serial_daemon(pty_daemon, tmp_path / "state_serial", mission_args(tmp_path / "serial.waypoints", items))
        stop_ka = keepalive(m)
        t = time.time()
        rec = fly(m, timeout_s)
        rec["wall_s"] = time.time() - t
        rec["alive"] = daemon.poll() is None and plant.poll() is None and socat.poll() is None
        return rec
    finally:
        if stop_ka is not None:
            stop_ka.set()
        for p in (daemon, plant, socat):
            if p is not None:
                stop(p)


def fly_embedded(tmp_path, items, timeout_s):
    d = Daemon(tmp_path / "state_sim", extra=["--seed", str(SEED), *mission_args(tmp_path / "embedded.waypoints", items)], speedup=SPEEDUP).start()
    stop_ka = None
    try:
        m = d.connect()
        stop_ka = keepalive(m)
        t = time.time()
        rec = fly(m, timeout_s)
        rec["wall_s"] = time.time() - t
        rec["alive"] = d.alive()
        return rec
    finally:
        if stop_ka is not None:
            stop_ka.set()
        d.stop()


def within(serial, embedded):
    return abs(serial - embedded) <= max(TOL * abs(embedded), FLOOR_M)


def check_run(rec, items, label):
    assert rec["alive"], f"{label}: a process died"
    assert rec["landed"], f"{label}: not landed+disarmed; reached {rec['reached']}, texts {rec['texts'][-5:]}"
    assert {s for _, s in rec["reached"]} >= set(range(len(items))), f"{label}: reached {rec['reached']}"
    assert len(rec["truth"]) > 0, f"{label}: no SIM_STATE"


# ---- tests -------------------------------------------------------------------------------------

@pytest.mark.timeout(120)
def test_serial_hover_matches_embedded(tmp_path, needs_socat):
    ser = fly_serial(tmp_path, HOVER, timeout_s=60)
    emb = fly_embedded(tmp_path, HOVER, timeout_s=60)
    check_run(ser, HOVER, "serial")
    check_run(emb, HOVER, "embedded")
    fs, fe = hover_figures(ser), hover_figures(emb)
    print(f"hover serial:   RMS {fs['hover_rms_m']:.4f} m over {fs['n_hover']} samples, path dev {fs['path_dev_m']:.4f} m, "
          f"wall {ser['wall_s']:.1f} s, errors_comm {ser['errors_comm']} drop {ser['drop_rate_comm']}")
    print(f"hover embedded: RMS {fe['hover_rms_m']:.4f} m over {fe['n_hover']} samples, path dev {fe['path_dev_m']:.4f} m, wall {emb['wall_s']:.1f} s")
    print(f"hover: armed at simulated {ser['t_arm_s']:.2f} s (serial) / {emb['t_arm_s']:.2f} s (embedded); {len(ser['truth'])} / {len(emb['truth'])} SIM_STATE; "
          f"truth identical: {ser['truth'] == emb['truth']}")
    assert ser["errors_comm"] == 0 and ser["drop_rate_comm"] == 0, (ser["errors_comm"], ser["drop_rate_comm"])
    assert abs(fs["hover_mean"][2] - HOVER_ALT_M) < 0.5, fs
    assert within(fs["hover_rms_m"], fe["hover_rms_m"]), (fs, fe)
    assert within(fs["path_dev_m"], fe["path_dev_m"]), (fs, fe)


@pytest.mark.timeout(120)
def test_serial_show_matches_embedded(tmp_path, needs_socat):
    ser = fly_serial(tmp_path, SHOW, timeout_s=60)
    emb = fly_embedded(tmp_path, SHOW, timeout_s=60)
    check_run(ser, SHOW, "serial")
    check_run(emb, SHOW, "embedded")
    fs, fe = show_figures(ser), show_figures(emb)
    print(f"show serial:   plane dev max {fs['path_dev_m']:.4f} m rms {fs['path_rms_m']:.4f} m, loop top {fs['loop_top_m']:.2f} m above cruise, "
          f"max |xtrack| {ser['max_xtrack_m']:.3f} m, wall {ser['wall_s']:.1f} s, errors_comm {ser['errors_comm']} drop {ser['drop_rate_comm']}")
    print(f"show embedded: plane dev max {fe['path_dev_m']:.4f} m rms {fe['path_rms_m']:.4f} m, loop top {fe['loop_top_m']:.2f} m above cruise, "
          f"max |xtrack| {emb['max_xtrack_m']:.3f} m, wall {emb['wall_s']:.1f} s")
    print(f"show: armed at simulated {ser['t_arm_s']:.2f} s (serial) / {emb['t_arm_s']:.2f} s (embedded); {len(ser['truth'])} / {len(emb['truth'])} SIM_STATE; "
          f"truth identical: {ser['truth'] == emb['truth']}")
    assert ser["errors_comm"] == 0 and ser["drop_rate_comm"] == 0, (ser["errors_comm"], ser["drop_rate_comm"])
    assert within(fs["path_dev_m"], fe["path_dev_m"]), (fs, fe)
    assert fs["loop_top_m"] > 10.0, fs     # the loop was flown (its top above the cruise altitude)
    assert within(fs["path_rms_m"], fe["path_rms_m"]), (fs, fe)
    assert within(fs["loop_top_m"], fe["loop_top_m"]), (fs, fe)


@pytest.mark.timeout(300)
def test_serial_full_show_is_identical_to_embedded(tmp_path, needs_socat):
    """(c): lockstep as fast as the line goes (sim-plant --speedup 0). A socat pty does not pace
    at the baud rate, so the rate printed is the pty's; a real 921600-baud line carries 92 kB/s
    each way: HIL_SENSOR 74 + HIL_STATE_QUATERNION 76 (+ HIL_GPS 48 once a second) ≈ 151 bytes
    per frame to the daemon, HIL_ACTUATOR_CONTROLS 93 back ⇒ ≈ 610 frames/s ≈ 12× real time
    (the show's 330 s in ≈ 28 s)."""
    import test_deterministic as det
    socat, pty_plant, pty_daemon = start_pty_pair()
    truth = tmp_path / "serial.csv"
    plant = None
    try:
        plant = subprocess.Popen([SIM_PLANT_BIN, "--serial", f"{pty_plant}:{BAUD}", "--seed", str(det.SEED), "--speedup", "0", "--stats-period", "0",
                                  "--duration", str(det.DURATION_S), "--truth-csv", str(truth)], stderr=subprocess.PIPE, text=True)
        line = plant.stderr.readline()
        assert "listening on" in line, line
        t0 = time.monotonic()
        r = subprocess.run(det.akrod_args(tmp_path / "s_ser", ["--board", f"serial:{pty_daemon}:{BAUD}"]), capture_output=True, text=True, timeout=240)
        wall = time.monotonic() - t0
        assert r.returncode == 0, r.stderr
        rest = plant.communicate(timeout=30)[1]
        assert plant.returncode == 0 and "done:" in rest, rest
        done = next(l for l in rest.splitlines() if "done:" in l)
        assert "bad_crc=0" in done and "skipped_bytes=0" in done, done
    finally:
        if plant is not None and plant.poll() is None:
            plant.kill()
            plant.wait()
        stop(socat)
    emb = det.fly_embedded(tmp_path)
    a, b = emb.read_text().splitlines(), truth.read_text().splitlines()
    assert len(a) == len(b) == det.DURATION_S * 50 + 1, (len(a), len(b))
    det.check_show_truth(a)
    fe, fs = det.tlog_figures(tmp_path / "s_emb"), det.tlog_figures(tmp_path / "s_ser")
    print(f"full show serial:   {fs}\nfull show embedded: {fe}")
    print(f"serial: {det.DURATION_S} s simulated in {wall:.1f} s wall ({det.DURATION_S / wall:.0f}x real time); {done.strip()}")
    assert fe["finished"] and fe["reached"] == set(range(det.SHOW_ITEMS)), fe
    assert fs["finished"] and fs["reached"] == fe["reached"], fs
    for k in ("xtrack_max_m", "xtrack_rms_m", "alt_err_max_m"):
        assert within(fs[k], fe[k]), (k, fs[k], fe[k])
    d = det.first_difference(a, b)
    assert d is None, f"truth differs from line {d}: {a[d]!r} vs {b[d]!r}"
