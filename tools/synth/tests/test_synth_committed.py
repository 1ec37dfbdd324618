"""The committed controller files are not stale: regenerating them from the shipped inputs gives
the same numbers (relative tolerance 1e-6)."""

from tools.synth import config, output, pipeline


def test_committed_files_match_a_regeneration(synthesis, tmp_path):
    settings, results = synthesis
    for rate in settings["rates_hz"]:
        fresh = output.dumps(pipeline.controller_doc(rate, results), pipeline.header(rate))
        (tmp_path / f"controllers_{rate:g}hz.toml").write_text(fresh)
        committed = (config.ROOT / "params" / f"controllers_{rate:g}hz.toml").read_text()
        diffs = output.compare(fresh, committed)
        assert not diffs, f"params/controllers_{rate:g}hz.toml is stale, run `.venv/bin/python -m tools.synth`:\n" + "\n".join(diffs[:20])


def test_compare_detects_a_change():
    text = (config.ROOT / "params" / "controllers_50hz.toml").read_text()
    changed = text.replace("gamma = 0.", "gamma = 1.", 1)
    assert output.compare(changed, text)
    assert output.compare(text, text) == []
