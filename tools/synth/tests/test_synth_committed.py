"""The committed controller files are not stale (tools/synth/staleness.py): each records the
digest of the inputs it was made from, and a regeneration on this machine gives the same
controllers in what the loop sees (frequency responses, closed-loop poles, γ), whatever the
BLAS/LAPACK kernels did to the last digits of the matrices."""

import re

import numpy as np
import pytest

from tools.synth import config, output, pipeline, staleness

RATES = (50, 100, 200)


def committed(rate):
    return (config.ROOT / "params" / f"controllers_{rate}hz.toml").read_text()


@pytest.mark.parametrize("rate", RATES)
def test_committed_files_record_the_current_inputs(rate):
    problems = staleness.digest_problems(committed(rate), rate)
    assert not problems, f"params/controllers_{rate}hz.toml is stale, run `.venv/bin/python -m tools.synth`: {problems}"


def test_changing_one_weight_without_regenerating_is_stale(tmp_path):
    text = staleness.config.DEFAULT_WEIGHTS.read_text()
    changed, n = re.subn(r"(?m)^(gamma_factor\s*=\s*)([0-9.]+)", lambda m: m.group(1) + repr(float(m.group(2)) * 1.01), text, count=1)
    assert n == 1, "weights.toml has a synthesis.gamma_factor"
    w = tmp_path / "weights.toml"
    w.write_text(changed)
    problems = staleness.digest_problems(committed(50), 50, weights_path=w)
    assert problems and "other inputs" in problems[0]
    # A plant parameter the design reads, too; a key it does not read does not matter.
    params = config.DEFAULT_PARAMS.read_text()
    p = tmp_path / "akroheli.toml"
    p.write_text(params.replace("value = -52.9499,", "value = -53.0,", 1))  # roll Lp
    assert p.read_text() != params
    assert staleness.digest_problems(committed(50), 50, params_path=p)
    p.write_text(params + "\n[unrelated_section]\nnote = \"not read by the synthesis\"\n")
    assert staleness.digest_problems(committed(50), 50, params_path=p) == []
    assert staleness.digest_problems(committed(50).replace("inputs_sha256", "old_key"), 50)[0].startswith("meta.inputs_sha256: missing")


def test_committed_files_match_a_regeneration(synthesis):
    settings, results = synthesis
    assert sorted(settings["rates_hz"]) == list(RATES)
    for rate in settings["rates_hz"]:
        fresh = output.dumps(pipeline.controller_doc(rate, results, staleness.inputs_digest(rate)), pipeline.header(rate))
        problems = staleness.regeneration_problems(fresh, committed(int(rate)))
        assert not problems, f"params/controllers_{rate:g}hz.toml differs from a regeneration:\n" + "\n".join(problems[:20])


def _perturb_first(text, key, factor):
    """Scales the first entry of the first `key = [` matrix after [loops.heave]."""
    head, tail = text.split("[loops.heave]\n", 1)
    m = re.search(rf"(?m)^{key} = \[\n    \[(-?[0-9.e+-]+)", tail)
    v = float(m.group(1))
    return head + "[loops.heave]\n" + tail[:m.start(1)] + repr(v * factor) + tail[m.end(1):]


def test_regeneration_check_sees_what_matters():
    text = committed(50)
    assert staleness.regeneration_problems(text, text) == []
    # Last-digit noise of the size other CPUs produce (6e-5 relative on one entry) is no change...
    assert staleness.regeneration_problems(_perturb_first(text, "c", 1 + 6e-5), text) == []
    # ...a 2 % gain change of the heave controller is.
    problems = staleness.regeneration_problems(_perturb_first(text, "c", 1.02), text)
    assert any(p.startswith("heave") and "dB" in p for p in problems), problems
    # A moved controller pole shows in the closed loop and in the response.
    problems = staleness.regeneration_problems(_perturb_first(text, "a", 0.98), text)
    assert any(p.startswith("heave") and "pole" in p for p in problems), problems
    # γ beyond 1e-3 relative.
    g = re.search(r"(?m)^gamma = ([0-9.]+)", text)
    changed = text[:g.start(1)] + repr(float(g.group(1)) * 1.002) + text[g.end(1):]
    assert any("gamma" in p for p in staleness.regeneration_problems(changed, text))


def test_a_similarity_transform_is_the_same_controller():
    """A realisation is not unique: T⁻¹AT, T⁻¹B, CT give the same controller (why entries are not compared)."""
    import tomllib
    text = committed(50)
    heave = tomllib.loads(text)["loops"]["heave"]
    a, b, c = (np.array(heave[k]) for k in "abc")
    t = np.array([[1.0, 0.3], [-0.2, 2.0]])
    ti = np.linalg.inv(t)
    moved = dict(heave, a=(ti @ a @ t).tolist(), b=(ti @ b).tolist(), c=(c @ t).tolist())
    ka, kb = staleness._controller(moved, 0.02), staleness._controller(heave, 0.02)
    g = staleness._plant(heave["design_plant"], 0.02)
    assert np.max(np.abs(np.array(moved["a"]) - a)) > 0.05, "the entries really differ"
    assert staleness.loop_fr_problems("heave", staleness.ct.series(g, ka), staleness.ct.series(g, kb), 0.02) == []
    assert staleness.pole_problems("heave", staleness._closed_loop_poles(g, ka), staleness._closed_loop_poles(g, kb), 0.02) == []
