"""Bad inputs make `python -m tools.synth` exit non-zero naming the loop (or file:key) and the reason."""

import re
import subprocess
import sys

from tools.synth import config

WEIGHTS = config.DEFAULT_WEIGHTS.read_text()
PARAMS = config.DEFAULT_PARAMS.read_text()


def run(tmp_path, weights=WEIGHTS, params=PARAMS):
    (tmp_path / "w.toml").write_text(weights)
    (tmp_path / "p.toml").write_text(params)
    return subprocess.run(
        [sys.executable, "-m", "tools.synth", "--weights", str(tmp_path / "w.toml"), "--params", str(tmp_path / "p.toml"),
         "--out-dir", str(tmp_path / "out"), "--no-report"],
        cwd=config.ROOT, capture_output=True, text=True, timeout=120)


def in_section(text, section, old, new):
    head = f"[{section}]\n"
    i = text.index(head)
    j = text.index(old, i)
    return text[:j] + new + text[j + len(old):]


def test_unreachable_bound_is_infeasible(tmp_path):
    # |Tu| <= -20 dB at DC cannot hold: the plant's integrator forces Tu(0) = 1
    r = run(tmp_path, weights=in_section(WEIGHTS, "roll", "t_hat_db = 1.2", "t_hat_db = -20.0"))
    assert r.returncode == 2
    assert re.search(r"synth: roll: infeasible weights: the smallest achievable γ is \d+\.\d+ > gamma_max", r.stderr), r.stderr
    assert not (tmp_path / "out").exists()


def test_zero_control_weight_is_rank_deficient(tmp_path):
    r = run(tmp_path, weights=in_section(WEIGHTS, "pos_1x", "w_ubar = 0.001", "w_ubar = 0.0"))
    assert r.returncode == 2
    assert "synth: pos_1x: infeasible: D12 lacks full column rank" in r.stderr, r.stderr


def test_zero_input_gain_is_not_stabilisable(tmp_path):
    params = PARAMS.replace("a_dlat_star = { value = 1.0616,", "a_dlat_star = { value = 0.0,")
    assert params != PARAMS
    r = run(tmp_path, params=params)
    assert r.returncode == 2
    assert "synth: roll: infeasible: the plant is not stabilisable" in r.stderr, r.stderr


def test_malformed_inputs_name_file_and_key(tmp_path):
    r = run(tmp_path, weights=in_section(WEIGHTS, "heave", "w_e = { omega = 0.85,", "w_e = { omega = nan,"))
    assert r.returncode == 2 and "heave" in r.stderr and "omega" in r.stderr and "not a finite number" in r.stderr, r.stderr
    r = run(tmp_path, params=PARAMS.replace("zdcol = { value = -1393.3,", "zdcol = { value = \"x\","))
    assert r.returncode == 2 and "heave.zdcol" in r.stderr, r.stderr
    r = run(tmp_path, weights=WEIGHTS.replace("[pitch]", "[pitchh]"))
    assert r.returncode == 2 and "pitch" in r.stderr, r.stderr
