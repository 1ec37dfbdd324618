import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def verify_bin():
    """The akro-verify binary (cargo build --release -p akro-verify; scripts/test.sh's cargo test builds it)."""
    b = Path(os.environ.get("AKRO_VERIFY_BIN", ROOT / "target" / "release" / "akro-verify"))
    assert b.exists(), f"no akro-verify binary at {b}: cargo build --release -p akro-verify"
    return b
