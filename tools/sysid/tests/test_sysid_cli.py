"""The command line on synthetic tlogs: outputs, params file round trip, bad input, no excitation."""
import re
import tomllib

import numpy as np
import pytest

from tools.synth.config import load_params
from tools.sysid.__main__ import main
from tools.sysid.tests import synthetic
from tools.sysid.tlog import read_ident_log

from .conftest import T1


@pytest.fixture(scope="module")
def fitted(nominal_tlog, tmp_path_factory, capsys_module=None):
    out = tmp_path_factory.mktemp("fit")
    val = synthetic.write_tlog(synthetic.flight(seed=9, t1_s=T1), out / "validation.tlog")
    rc = main(["fit", str(nominal_tlog), "--validate", str(val), "--out", str(out / "res")])
    assert rc == 0
    return out / "res"


def test_tlog_reader_roundtrip(nominal_tlog, nominal_log):
    log = read_ident_log(nominal_tlog)
    assert len(log) == len(nominal_log)
    assert np.allclose(log.u, nominal_log.u, atol=1e-6)
    assert np.array_equal(log.chirp_ch, nominal_log.chirp_ch)
    assert np.allclose(log.gyro_b_rad_s, nominal_log.gyro_b_rad_s, atol=1e-6)
    assert np.allclose(log.vel_ned_m_s, nominal_log.vel_ned_m_s, atol=1e-5)


def test_outputs(fitted):
    names = {p.name for p in fitted.iterdir()}
    for axis in ("roll", "pitch", "yaw", "heave"):
        assert {f"fit_{axis}.png", f"fit_{axis}.svg"} <= names
    assert {"singular_values.png", "velocity_gains.png", "tilt_law.png", "report.md", "identified.toml"} <= names
    for p in fitted.glob("*.png"):
        assert p.stat().st_size > 20_000, p
    rep = (fitted / "report.md").read_text()
    assert "rank 3 of 4" in rep and "fixed" in rep and "validation" in rep
    for axis in ("roll", "pitch", "yaw", "heave"):
        assert re.search(rf"{axis}: VAF (9\d|100)\.\d % on", rep), axis


def test_params_file_round_trip(fitted, reference):
    path = fitted / "identified.toml"
    loaded = load_params(path)                  # the project's Python loader accepts it
    raw = tomllib.loads(path.read_text())
    ref_raw = tomllib.loads(synthetic.REFERENCE.read_text())
    assert set(raw) == set(ref_raw)
    for sec, tab in ref_raw.items():
        assert set(raw[sec]) == set(tab)
        for key, entry in tab.items():
            src = raw[sec][key]["source"]
            assert raw[sec][key]["unit"] == entry["unit"]
            if src.startswith("identified:") and "one realisation" in src:
                assert np.isfinite(raw[sec][key]["value"])      # its TF is checked in test_sysid_models
            elif src.startswith("identified:"):
                assert "nominal.tlog, ±" in src
                assert raw[sec][key]["value"] == pytest.approx(entry["value"], rel=0.1, abs=1e-3), (sec, key)
            elif src.startswith("fixed prior"):
                assert raw[sec][key]["value"] == entry["value"]
            else:
                assert raw[sec][key] == entry, (sec, key)     # copied unchanged
    assert raw["roll"]["lp"]["source"].startswith("identified:")
    assert "a_beta1s = 45.28 (fixed)" in raw["roll"]["lp"]["source"]
    assert raw["roll"]["a_beta1s"]["source"].startswith("fixed prior")
    assert "one realisation" in raw["yaw"]["a21"]["source"]
    assert loaded["heave"]["zw"] == raw["heave"]["zw"]["value"]


def test_truncated_tlog_names_offset(nominal_tlog, tmp_path, capsys):
    data = nominal_tlog.read_bytes()
    bad = tmp_path / "trunc.tlog"
    bad.write_bytes(data[: len(data) // 2 + 7])
    assert main(["fit", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    m = re.search(r"byte offset (\d+)", err)
    assert m and "truncated" in err
    assert 0 < int(m.group(1)) <= len(data) // 2 + 7


def test_corrupted_tlog_names_offset(nominal_tlog, tmp_path, capsys):
    data = bytearray(nominal_tlog.read_bytes())
    at = 100_000
    data[at] ^= 0xFF
    data[at + 1] ^= 0x55
    bad = tmp_path / "corrupt.tlog"
    bad.write_bytes(bytes(data))
    assert main(["fit", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    m = re.search(r"byte offset (\d+)", err)
    assert m, err
    assert at - 300 < int(m.group(1)) <= at + 1


def test_no_excitation_exits_3_without_numbers(tmp_path, capsys):
    log = synthetic.flight(seed=4, t1_s=T1, axes=(), steady=[("fwd", 5.0)])
    path = synthetic.write_tlog(log, tmp_path / "hover.tlog")
    assert main(["fit", str(path), "--out", str(tmp_path / "o")]) == 3
    cap = capsys.readouterr()
    assert "not identifiable" in cap.err and "no chirp segment" in cap.err
    assert cap.out == ""
    assert not (tmp_path / "o" / "identified.toml").exists()


def test_bad_options(nominal_tlog, tmp_path, capsys):
    assert main(["fit", str(nominal_tlog), "--fix", "roll.zeta=1", "--out", str(tmp_path)]) == 2
    assert "only one of" in capsys.readouterr().err
    assert main(["fit", str(nominal_tlog), "--fix", "roll.lp=-50", "--fix", "roll.a_beta1s=40", "--out", str(tmp_path)]) == 2
    assert "one prior per axis" in capsys.readouterr().err
    assert main(["fit", str(tmp_path / "missing.tlog"), "--out", str(tmp_path)]) == 2


def test_log_without_ident_messages(tmp_path, capsys):
    from tools.flightplot.tests.conftest import REFERENCE_TLOG
    assert main(["fit", str(REFERENCE_TLOG), "--out", str(tmp_path)]) == 2
    assert "no ACTUATOR_CONTROL_TARGET" in capsys.readouterr().err
