"""A free-running plant against akrod (issue 8): `sim-plant --free-run --speedup 2` steps on its own
clock, holding the last command it received, whether or not the daemon answered in time; akrod
(`--board tcp:`, deterministic start `--mission --arm-at --duration`) flies a hover (takeoff 10 m,
LOITER_TIME 20 s, land). Counted and printed: the plant's gaps (steps without a fresh command)
and stale replies, the daemon's sensor gaps (missed periods) and frames stepped before its reply.
The hover must hold: mean altitude within 0.5 m of 10 m, RMS about the mean < 1 m horizontal,
< 0.3 m vertical (the same mission in lockstep, embedded, printed alongside); landed at the end.

Binaries: $AKROD_BIN and $SIM_PLANT_BIN (default <repo>/target/release/{akrod,sim-plant})."""
import csv
import math
import re
import subprocess

import pytest

from conftest import AKROD_BIN, UNHEARD
from test_board import SIM_PLANT_BIN

SEED, SPEEDUP, ARM_AT_S, DURATION_S = 5, 2, 15, 65
HOVER_WPL = ("QGC WPL 110\n"
             "0\t1\t3\t22\t0.0\t0.0\t0.0\tNaN\t0.0\t0.0\t10.0\t1\n"
             "1\t0\t3\t19\t20.0\t0.0\t0.0\tNaN\t0.0\t0.0\t10.0\t1\n"
             "2\t0\t3\t21\t0.0\t0.0\t0.0\tNaN\t0.0\t0.0\t0.0\t1\n")


def akrod(tmp_path, name, plant, mission):
    return [AKROD_BIN, *plant, "--gcs", UNHEARD, "--seed", str(SEED), "--state-dir", str(tmp_path / name),
            "--mission", str(mission), "--arm-at", str(ARM_AT_S), "--duration", str(DURATION_S)]


def hover(path, t0_s=32.0, t1_s=44.0):
    rows = list(csv.DictReader(path.read_text().splitlines()))
    win = [r for r in rows if t0_s * 1e6 <= int(r["time_us"]) <= t1_s * 1e6]
    n, e, a = ([float(r[k]) for r in win] for k in ("pos_n_m", "pos_e_m", "pos_d_m"))
    a = [-x for x in a]
    mn, me, ma = (sum(v) / len(v) for v in (n, e, a))
    rms_h = math.sqrt(sum((x - mn) ** 2 + (y - me) ** 2 for x, y in zip(n, e)) / len(n))
    rms_v = math.sqrt(sum((z - ma) ** 2 for z in a) / len(a))
    return {"mean_alt_m": ma, "rms_h_m": rms_h, "rms_v_m": rms_v, "n": len(win), "landed": rows[-1]["on_ground"] == "1"}


def stat(line, key):
    return int(re.search(rf"\b{key}=(\d+)", line).group(1))


@pytest.mark.timeout(120)
def test_free_running_plant_hover(tmp_path):
    mission = tmp_path / "hover.waypoints"
    mission.write_text(HOVER_WPL)
    # Reference: the same mission, embedded, lockstep, as fast as possible.
    emb = tmp_path / "embedded.csv"
    r = subprocess.run(akrod(tmp_path, "s_emb", ["--sim", "--speedup", "0", "--truth-csv", str(emb)], mission), capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    truth = tmp_path / "free.csv"
    plant = subprocess.Popen([SIM_PLANT_BIN, "--tcp", "127.0.0.1:0", "--free-run", "--speedup", str(SPEEDUP), "--seed", str(SEED), "--stats-period", "0",
                              "--duration", str(DURATION_S), "--truth-csv", str(truth)], stderr=subprocess.PIPE, text=True)
    try:
        line = plant.stderr.readline()
        assert "listening on" in line and "free-running" in line, line
        port = line.split("listening on", 1)[1].split()[1].rsplit(":", 1)[1]
        r = subprocess.run(akrod(tmp_path, "s_free", ["--board", f"tcp:127.0.0.1:{port}"], mission), capture_output=True, text=True, timeout=100)
        assert r.returncode == 0, r.stderr
        rest = plant.communicate(timeout=30)[1]
        assert plant.returncode == 0, rest
    finally:
        if plant.poll() is None:
            plant.kill()
            plant.wait()
    done = next(l for l in rest.splitlines() if "done:" in l)
    summary = next(l for l in r.stderr.splitlines() if "plant link:" in l)
    steps, gaps, stale, overruns = (stat(done, k) for k in ("steps", "gaps", "stale", "overruns"))
    d_gaps = int(re.search(r"(\d+) gaps \((\d+) periods missed\)", summary).group(1))
    held = int(re.search(r"(\d+) frames stepped before our reply", summary).group(1))
    fe, ff = hover(emb), hover(truth)
    print(f"free-running at {SPEEDUP}x: plant {steps} steps, {gaps} gaps (command held), {stale} stale replies, {overruns} overruns; "
          f"daemon: {d_gaps} sensor gaps, {held} frames stepped before its reply\n{summary}")
    print(f"hover free-running: {ff}\nhover lockstep:     {fe}")
    assert steps == DURATION_S * 50, done
    assert abs(ff["mean_alt_m"] - 10.0) < 0.5 and ff["rms_h_m"] < 1.0 and ff["rms_v_m"] < 0.3, ff
    assert ff["landed"] and fe["landed"], (ff, fe)
    # Over TCP nothing is lost: the daemon sees every period.
    assert d_gaps == 0, summary
