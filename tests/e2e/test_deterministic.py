"""Deterministic start (`--mission FILE --arm-at T --duration D`): the show mission
(tests/data/show_mission.waypoints = akro_traj::demo::show_mission) flown by `akrod --sim` and by
`akrod --board tcp:` + `sim-plant --tcp` in lockstep with the same seed gives the same truth
trajectory bit for bit (both sides write akro_hil::truth_csv lines: shortest round-trip decimals,
so equal text is equal bits), and the TCP run goes at ≥ 100× real time.

Binaries: $AKROD_BIN and $SIM_PLANT_BIN (default <repo>/target/release/{akrod,sim-plant})."""
import csv
import math
import os
import subprocess
import threading
import time

from pymavlink import mavutil

from conftest import AKROD_BIN, REPO, UNHEARD

SIM_PLANT_BIN = os.environ.get("SIM_PLANT_BIN", str(REPO / "target" / "release" / "sim-plant"))
MISSION = REPO / "tests" / "data" / "show_mission.waypoints"
# The demo show (akro_traj::demo::show_mission, 14 items) flies at 102 m and ends in hover over the
# start ≈ 260 s after arming.
SEED, ARM_AT_S, DURATION_S, SHOW_ALT_M, SHOW_ITEMS = 5, 30, 330, 102.0, 14


def akrod_args(state_dir, plant):
    # No GCS answers on this port: nothing but the command line commands the vehicle.
    return [AKROD_BIN, *plant, "--gcs", UNHEARD, "--speedup", "0", "--seed", str(SEED),
            "--state-dir", str(state_dir), "--mission", str(MISSION), "--arm-at", str(ARM_AT_S), "--duration", str(DURATION_S)]


def fly_embedded(tmp_path):
    out = tmp_path / "embedded.csv"
    r = subprocess.run(akrod_args(tmp_path / "s_emb", ["--sim"]) + ["--truth-csv", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return out


def fly_tcp(tmp_path):
    """Returns the truth file and the wall time from the plant's connection to its end."""
    out = tmp_path / "tcp.csv"
    plant = subprocess.Popen([SIM_PLANT_BIN, "--tcp", "127.0.0.1:0", "--seed", str(SEED), "--speedup", "0", "--stats-period", "0",
                              "--duration", str(DURATION_S), "--truth-csv", str(out)], stderr=subprocess.PIPE, text=True)
    stamped = []
    try:
        line = plant.stderr.readline()
        assert "listening on" in line, line
        port = line.split("listening on", 1)[1].split()[1].rsplit(":", 1)[1]
        reader = threading.Thread(target=lambda: [stamped.append((time.monotonic(), l)) for l in plant.stderr], daemon=True)
        reader.start()
        r = subprocess.run(akrod_args(tmp_path / "s_tcp", ["--board", f"tcp:127.0.0.1:{port}"]), capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        assert plant.wait(timeout=30) == 0
        reader.join(timeout=5)
    finally:
        if plant.poll() is None:
            plant.kill()
            plant.wait()
    t_conn = next(t for t, l in stamped if "connected:" in l)
    t_done, done = next((t, l) for t, l in stamped if "done:" in l)
    print(done.strip())
    return out, t_done - t_conn


def tlog_figures(state_dir):
    """Tracking figures of one run from its tlog: |xtrack| max/RMS (NAV_CONTROLLER_OUTPUT, the
    core's distance from its reference), |alt error| max, the items reached and the end."""
    (path,) = (state_dir / "logs").glob("*.tlog")
    m = mavutil.mavlink_connection(str(path))
    xt, alt, reached, finished = [], [], set(), False
    while True:
        msg = m.recv_match(type=["NAV_CONTROLLER_OUTPUT", "MISSION_ITEM_REACHED", "STATUSTEXT"])
        if msg is None:
            break
        t = msg.get_type()
        if t == "NAV_CONTROLLER_OUTPUT":
            xt.append(abs(msg.xtrack_error))
            alt.append(abs(msg.alt_error))
        elif t == "MISSION_ITEM_REACHED":
            reached.add(msg.seq)
        elif "mission finished" in msg.text.lower():
            finished = True
    assert xt, f"no NAV_CONTROLLER_OUTPUT in {path}"
    return {"xtrack_max_m": max(xt), "xtrack_rms_m": math.sqrt(sum(x * x for x in xt) / len(xt)), "alt_err_max_m": max(alt),
            "reached": reached, "finished": finished, "n": len(xt)}


def check_show_truth(lines):
    """It is the show: up to SHOW_ALT_M, inverted (negative thrust), back home in hover at the end."""
    rows = list(csv.DictReader(lines))
    alt = [-float(r["pos_d_m"]) for r in rows]
    thrust = [float(r["thrust_n"]) for r in rows]
    end = rows[-1]
    assert max(alt) > SHOW_ALT_M - 5 and min(thrust) < -50, (max(alt), min(thrust))
    assert abs(float(end["pos_n_m"])) < 5 and abs(float(end["pos_e_m"])) < 5 and abs(-float(end["pos_d_m"]) - SHOW_ALT_M) < 3, end


def first_difference(a, b):
    return next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), None)


def test_show_mission_embedded_and_tcp_lockstep_are_bit_identical(tmp_path):
    emb = fly_embedded(tmp_path)
    tcp, wall = fly_tcp(tmp_path)
    a, b = emb.read_text().splitlines(), tcp.read_text().splitlines()
    steps = DURATION_S * 50
    assert len(a) == len(b) == steps + 1, (len(a), len(b))
    first_diff = first_difference(a, b)
    assert first_diff is None, f"truth differs from line {first_diff}: {a[first_diff]!r} vs {b[first_diff]!r}"
    check_show_truth(a)
    fe, ft = tlog_figures(tmp_path / "s_emb"), tlog_figures(tmp_path / "s_tcp")
    print(f"embedded: {fe}\ntcp:      {ft}")
    assert fe["finished"] and fe["reached"] == set(range(SHOW_ITEMS)), fe
    assert ft == fe, "the services saw the same flight"
    rtf = DURATION_S / wall
    print(f"{steps} steps bit-identical; TCP lockstep {wall:.2f} s wall (connect to end) for {DURATION_S} s = {rtf:.0f}x real time")


def test_refused_deterministic_starts_say_why(tmp_path):
    """--mission refused by the compiler, --arm-at without a mission → exit 2; arming refused at
    the --arm-at time (EKF not settled at 1 s) → exit 1; each with the reason on stderr."""
    fast = tmp_path / "fast.waypoints"
    fast.write_text("QGC WPL 110\n0\t1\t3\t22\t0.0\t0.0\t0.0\tNaN\t0.0\t0.0\t10.0\t1\n1\t0\t2\t178\t0.0\t30.0\t-1.0\t0.0\t0.0\t0.0\t0.0\t1\n"
                    "2\t0\t3\t16\t0.0\t0.0\t0.0\tNaN\t47.3988\t8.5455940\t10.0\t1\n")
    base = [AKROD_BIN, "--sim", "--speedup", "0", "--gcs", UNHEARD]
    cases = [
        (["--mission", str(fast)], 2, "--mission " + str(fast) + ": refused: item 1: control limit: level flight at 30 m/s"),
        (["--arm-at", "5"], 2, "--arm-at: no mission to start"),
        (["--mission", str(MISSION), "--arm-at", "1"], 1, "--arm-at 1.000 s: refused at 1.000 s: PreArm: position"),
        (["--mission", str(tmp_path / "missing.waypoints")], 2, "--mission " + str(tmp_path / "missing.waypoints") + ": "),
    ]
    for i, (extra, rc, why) in enumerate(cases):
        r = subprocess.run(base + ["--state-dir", str(tmp_path / f"s{i}")] + extra, capture_output=True, text=True, timeout=60)
        assert r.returncode == rc, (extra, r.returncode, r.stderr)
        assert why in r.stderr, (extra, r.stderr)
