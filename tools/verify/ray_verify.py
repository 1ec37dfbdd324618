"""Fan an akro-verify campaign out over a Ray cluster: one task per batch of seeds, each task
running the akro-verify binary on its seeds (`--seeds A..B --out - --jobs 1`, JSON lines on
stdout), the lines merged into one campaign file as the tasks finish. Every run is a pure
function of (mission, options, seed), so the file holds, seed for seed, the bits a local
`akro-verify --out FILE` writes. At the end the local binary reads the file back (`--resume`:
it flies nothing) and prints the verdict and the distributions, and writes the report with
--report DIR. See docs/verify.md.

    python tools/verify/ray_verify.py MISSION --runs N [--seed0 S] [--batch 50] --out FILE
        [--resume] [--report DIR] [--ray ADDRESS] [--bin PATH] [distribution options of akro-verify]

The distribution options (--plant-spread, --wind-mps, --turbulence, ...) are passed to the binary
as they are. A mission file is read here and shipped to the tasks (built-ins like @demo-show go
as names); the binary must exist at --bin on every node.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_BIN = ROOT / "target" / "release" / "akro-verify"


def batches(seeds, size):
    """Contiguous runs of `seeds` (sorted) of at most `size`, as half-open [a, b) ranges."""
    out, start, prev = [], None, None
    for s in seeds:
        if start is None:
            start = prev = s
        elif s != prev + 1 or s - start >= size:
            out.append((start, prev + 1))
            start = s
        prev = s
    if start is not None:
        out.append((start, prev + 1))
    return out


def recorded_seeds(path):
    """Seeds whose record is complete in `path`; a half-written last line is cut off."""
    p = Path(path)
    if not p.exists():
        return set()
    data = p.read_bytes()
    cut = data.rfind(b"\n") + 1
    if cut < len(data):
        with open(p, "r+b") as f:
            f.truncate(cut)
    seeds = set()
    for line in data[:cut].decode("utf-8").splitlines():
        try:
            seeds.add(json.loads(line)["seed"])
        except (json.JSONDecodeError, KeyError):
            pass
    return seeds


def run_batch(binary, mission_name, mission_text, a, b, dist_args, tracks=False):
    """One task: fly seeds a..b with the binary; (a, b, stdout lines, stderr, exit code, track
    lines: the runs' thinned tracks when `tracks`, for the report)."""
    tmp = None
    track_file = tempfile.mkstemp(suffix=".tracks.jsonl")[1] if tracks else None
    mission = mission_name
    if mission_text is not None:
        # The mission travels with the task: no shared file system needed.
        fd, tmp = tempfile.mkstemp(suffix=Path(mission_name).suffix or ".waypoints")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(mission_text)
        mission = tmp
    try:
        extra = ["--tracks", track_file] if track_file else []
        p = subprocess.run([str(binary), mission, "--seeds", f"{a}..{b}", "--out", "-", "--jobs", "1", *extra, *dist_args],
                           capture_output=True, text=True)
        track_lines = Path(track_file).read_text(encoding="utf-8").splitlines() if track_file else []
    finally:
        for f in (tmp, track_file):
            if f:
                os.unlink(f)
    err = p.stderr.replace(mission, mission_name) if tmp else p.stderr
    return a, b, p.stdout.splitlines(), err, p.returncode, track_lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mission")
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--seed0", type=int, default=0)
    ap.add_argument("--batch", type=int, default=50, help="seeds per Ray task")
    ap.add_argument("--out", required=True, help="campaign file (JSON lines)")
    ap.add_argument("--resume", action="store_true", help="skip the seeds already in --out")
    ap.add_argument("--report", help="write the HTML report here at the end (akro-verify --report)")
    ap.add_argument("--ray", dest="address", help="address of a running cluster (default: a local ray.init())")
    ap.add_argument("--num-cpus", type=int, help="CPUs of the local instance (default: all)")
    ap.add_argument("--bin", default=str(DEFAULT_BIN), help="the akro-verify binary (same path on every node)")
    a, dist_args = ap.parse_known_args(argv)
    import ray

    binary = Path(a.bin)
    if not binary.exists():
        print(f"ray_verify: no akro-verify binary at {binary} (cargo build --release -p akro-verify)", file=sys.stderr)
        return 2
    # The options are checked once, locally, before a task is started.
    check = subprocess.run([str(binary), a.mission, "--runs", "0", *dist_args], capture_output=True, text=True)
    if check.returncode == 2:
        print(check.stderr, end="", file=sys.stderr)
        return 2
    mission_text = None if a.mission.startswith("@") else Path(a.mission).read_text(encoding="utf-8")
    seeds = list(range(a.seed0, a.seed0 + a.runs))
    done = recorded_seeds(a.out) if a.resume else set()
    todo = [s for s in seeds if s not in done]
    if a.address:
        ray.init(address=a.address)
    else:
        ray.init(num_cpus=a.num_cpus, include_dashboard=False)
    task = ray.remote(num_cpus=1)(run_batch)
    t0 = time.monotonic()
    pending = [task.remote(str(binary), a.mission, mission_text, lo, hi, dist_args, bool(a.report)) for lo, hi in batches(todo, a.batch)]
    failed = 0
    tracks = None
    if a.report:
        Path(a.report).mkdir(parents=True, exist_ok=True)
        tracks = open(Path(a.report) / "tracks.jsonl", "a" if a.resume else "w", encoding="utf-8")
    with open(a.out, "a" if a.resume else "w", encoding="utf-8") as out:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            lo, hi, lines, err, code, track_lines = ray.get(ready[0])
            if code not in (0, 1) or len(lines) != hi - lo:
                print(f"ray_verify: seeds {lo}..{hi}: exit {code}, {len(lines)} records\n{err}", file=sys.stderr)
                return 1
            for line in lines:
                out.write(line + "\n")
            out.flush()
            if tracks:
                tracks.writelines(t + "\n" for t in track_lines)
            for ln in err.splitlines():
                if ln.startswith("FAIL seed"):
                    failed += 1
                    print(ln)
    wall = time.monotonic() - t0
    if tracks:
        tracks.close()
    print(f"{len(todo)} runs in {len(batches(todo, a.batch))} Ray tasks in {wall:.1f} s ({len(todo) / max(wall, 1e-9):.2f} runs/s); "
          f"{failed} failed")
    ray.shutdown()
    # The verdict and the distributions from the merged file (the binary flies nothing here).
    cmd = [str(binary), a.mission, "--seed0", str(a.seed0), "--runs", str(a.runs), "--resume", "--out", a.out, *dist_args]
    if a.report:
        cmd += ["--report", a.report]
    return subprocess.run(cmd).returncode


if __name__ == "__main__":
    sys.exit(main())
