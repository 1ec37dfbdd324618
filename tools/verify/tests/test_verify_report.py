"""report.py on a small campaign written by the binary (--report DIR): index.html with every
figure embedded, the worst run's CSV, one track line per run; the batching of ray_verify.py."""
import json
import subprocess
import sys
from pathlib import Path


HERE = Path(__file__).resolve().parent
SHORT = HERE / "data" / "short.waypoints"
if str(HERE.parent) not in sys.path:
    sys.path.insert(0, str(HERE.parent))

import ray_verify  # noqa: E402


def test_report_of_a_small_campaign(tmp_path, verify_bin):
    rep = tmp_path / "rep"
    p = subprocess.run([str(verify_bin), str(SHORT), "--runs", "3", "--floor-m", "5", "--turbulence", "light",
                        "--report", str(rep)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "verdict: PASS: 3/3" in p.stdout
    runs = [json.loads(ln) for ln in (rep / "runs.jsonl").read_text().splitlines()]
    assert sorted(r["seed"] for r in runs) == [0, 1, 2]
    tracks = [json.loads(ln) for ln in (rep / "tracks.jsonl").read_text().splitlines()]
    assert sorted(t["seed"] for t in tracks) == [0, 1, 2]
    # 1 Hz from arming over the ≈ 40 s flight, heights up to the mission's 10 m (the truth carries the navigation error in turbulence).
    assert all(35 <= len(t["t"]) <= 60 and 9.0 < max(t["alt"]) < 13.0 for t in tracks), [(len(t["t"]), max(t["alt"])) for t in tracks]
    page = (rep / "index.html").read_text()
    assert "akro verification report" in page and "PASS: 3/3 runs good" in page
    assert "e+0" not in page.split("<figure")[0], "figures in fixed notation"
    for stem in ("envelope_top", "envelope_height", "histograms", "worst"):
        assert (rep / f"{stem}.png").stat().st_size > 10_000, stem
        assert f'id="{stem}"' in page
    # No maneuver in this mission: no maneuver figure.
    assert not (rep / "maneuvers.png").exists()
    head = (rep / "worst.csv").read_text().splitlines()[0]
    assert head.startswith("t_s,mode,armed,item")


def test_batches_cover_the_seeds_without_overlap():
    assert ray_verify.batches([0, 1, 2, 3, 4, 5, 6], 3) == [(0, 3), (3, 6), (6, 7)]
    # Holes (seeds already recorded) split the batches.
    assert ray_verify.batches([0, 1, 4, 5, 6, 9], 10) == [(0, 2), (4, 7), (9, 10)]
    assert ray_verify.batches([], 5) == []


def test_recorded_seeds_cuts_a_half_written_line(tmp_path):
    f = tmp_path / "c.jsonl"
    f.write_text('{"seed": 3}\n{"seed": 4}\n{"seed": 5, "ok": tr')
    assert ray_verify.recorded_seeds(f) == {3, 4}
    assert f.read_text() == '{"seed": 3}\n{"seed": 4}\n'
