"""ray_verify.py on a local Ray instance: the same 20 seeds of the short mission give, seed for
seed, the JSON lines of the local thread pool bit for bit. Skipped when ray is not installed
(tools/requirements-ray.txt)."""
import json
import subprocess
import sys
from pathlib import Path

import pytest


pytest.importorskip("ray")

HERE = Path(__file__).resolve().parent
SHORT = HERE / "data" / "short.waypoints"
OPTS = ["--floor-m", "5", "--turbulence", "light", "--wind-mps", "0..5", "--gps-glitch-rate", "2"]


def by_seed(path):
    return {json.loads(ln)["seed"]: ln for ln in Path(path).read_text().splitlines()}


def test_ray_gives_the_local_bits_per_seed(tmp_path, verify_bin):
    local, remote = tmp_path / "local.jsonl", tmp_path / "ray.jsonl"
    p = subprocess.run([str(verify_bin), str(SHORT), "--runs", "20", "--jobs", "2", "--out", str(local), *OPTS],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode in (0, 1), p.stderr
    r = subprocess.run([sys.executable, str(HERE.parent / "ray_verify.py"), str(SHORT), "--runs", "20", "--batch", "6",
                        "--num-cpus", "2", "--bin", str(verify_bin), "--out", str(remote), *OPTS],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode in (0, 1), r.stdout + r.stderr
    assert "20 runs in 4 Ray tasks" in r.stdout, r.stdout
    a, b = by_seed(local), by_seed(remote)
    assert sorted(a) == list(range(20)) and len(Path(remote).read_text().splitlines()) == 20
    assert a == b
    # The merged file's verdict, printed by the binary from the file.
    assert "20 runs of" in r.stdout and "verdict:" in r.stdout
