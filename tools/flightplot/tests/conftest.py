import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

DATA = Path(__file__).resolve().parent / "data"
# Recorded with the real daemon at --speedup 0 by make_tlog.py (takeoff, waypoint, LOOP,
# AILERON_ROLL, back, land).
REFERENCE_TLOG = DATA / "show_speedup0.tlog"


@pytest.fixture(scope="session")
def reference_tlog():
    assert REFERENCE_TLOG.stat().st_size < 2_000_000
    return REFERENCE_TLOG


@pytest.fixture(scope="session")
def flight(reference_tlog):
    from tools.flightplot import read_tlog
    return read_tlog(reference_tlog)


@pytest.fixture(scope="session")
def rendered(tmp_path_factory, reference_tlog):
    """Output directory of one CLI run on the reference tlog."""
    from tools.flightplot.__main__ import main
    out = tmp_path_factory.mktemp("flightplot")
    assert main([str(reference_tlog), "--out", str(out)]) == 0
    return out


@pytest.fixture
def tlog_copy(tmp_path, reference_tlog):
    p = tmp_path / "copy.tlog"
    shutil.copy(reference_tlog, p)
    return p
