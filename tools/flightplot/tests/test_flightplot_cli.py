"""The command line: outputs and exit codes (0 ok, 2 bad input) with the messages users see."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def run(*args):
    return subprocess.run([sys.executable, "-m", "tools.flightplot", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_outputs(rendered):
    for stem in ("path_3d", "path_top", "axis_roll", "axis_pitch", "axis_yaw", "axis_heave", "velocity", "guidance"):
        assert (rendered / f"{stem}.png").stat().st_size > 10_000
        assert (rendered / f"{stem}.svg").stat().st_size > 10_000
    assert (rendered / "report.html").stat().st_size > 100_000


def test_truncated_exit_2_names_offset(tmp_path, tlog_copy):
    data = tlog_copy.read_bytes()
    tlog_copy.write_bytes(data[:len(data) - 7])        # last record loses 7 bytes
    r = run(tlog_copy, "--out", tmp_path / "o")
    assert r.returncode == 2
    assert "byte offset" in r.stderr and "truncated" in r.stderr
    off = int(r.stderr.split("byte offset ")[1].split(":")[0])
    assert len(data) - 7 - 300 < off < len(data) - 7   # the start of the last record
    assert not (tmp_path / "o").exists()               # nothing half-written


def test_corrupted_exit_2(tmp_path, tlog_copy):
    data = bytearray(tlog_copy.read_bytes())
    for i in range(100_000, 100_004):
        data[i] ^= 0xFF
    tlog_copy.write_bytes(bytes(data))
    r = run(tlog_copy, "--out", tmp_path / "o")
    assert r.returncode == 2 and "corrupted or truncated tlog at byte offset" in r.stderr
    off = int(r.stderr.split("byte offset ")[1].split(":")[0])
    assert 99_700 < off <= 100_003


def test_empty_exit_2(tmp_path):
    p = tmp_path / "e.tlog"
    p.write_bytes(b"")
    r = run(p, "--out", tmp_path / "o")
    assert r.returncode == 2 and "empty log" in r.stderr


def test_missing_file_exit_2(tmp_path):
    r = run(tmp_path / "nope.tlog", "--out", tmp_path / "o")
    assert r.returncode == 2 and "nope.tlog" in r.stderr


def test_bad_window_exit_2(tmp_path, reference_tlog):
    r = run(reference_tlog, "--out", tmp_path / "o", "--window", "300", "nan")
    assert r.returncode == 2 and "--window" in r.stderr


def test_window(tmp_path, reference_tlog):
    r = run(reference_tlog, "--out", tmp_path / "o", "--window", "200", "280")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "o" / "axis_pitch.png").exists()
