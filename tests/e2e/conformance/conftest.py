"""Fixtures of the conformance suite; the rig itself is conformance_rig.py."""
import pytest

from .conformance_rig import Rig, keepalive


@pytest.fixture
def gcs(tmp_path):
    """akrod --sim with a pymavlink GCS on the client link (heartbeat kept alive) and the truth
    recorder on the second link; yields (rig, mavlink connection)."""
    rig = Rig(tmp_path, client_link="udpin").start()
    m = rig.connect()
    stop = keepalive(m)
    yield rig, m
    stop.set()
    rig.stop()
