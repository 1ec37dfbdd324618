"""Fixtures of the conformance suite; the rig itself is conformance_rig.py (the e2e tests one
level up import their own helpers as `conftest`, so ours have another name)."""
import pytest

from .conformance_rig import Rig


@pytest.fixture
def rig(tmp_path):
    """akrod --sim with a pymavlink client link (udpin) and the truth recorder."""
    r = Rig(tmp_path, client_link="udpin").start()
    yield r
    r.stop()
