"""MAVLink 2 signing (issue 17): SETUP_SIGNING from pymavlink and from MAVProxy's `signing setup`;
then signed commands work, unsigned and replayed ones have no effect and get no answer; the key
survives a restart (file mode 0600, timestamp advanced); the all-zero key (`signing remove`) turns
signing off."""
import hashlib
import os
import stat
import sys
import time
from pathlib import Path

import pexpect
import pytest
from pymavlink import mavutil

from conftest import AKROD_BIN, Daemon, command, free_port, gcs_connect, start_akrod, stop_process, wait_for

mav = mavutil.mavlink
MAVPROXY = str(Path(sys.executable).parent / "mavproxy.py")
EPOCH_2015 = 1420070400


def now_ts():
    return int((time.time() - EPOCH_2015) * 1e5)


def read_param(m, name, timeout=2.0):
    m.mav.param_request_read_send(1, 1, name.encode(), -1)
    p = wait_for(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout=timeout)
    return None if p is None else p.param_value


def set_param(m, name, value, timeout=2.0):
    m.mav.param_set_send(1, 1, name.encode(), value, mav.MAV_PARAM_TYPE_REAL32)
    p = wait_for(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout=timeout)
    return None if p is None else p.param_value


def drain(m):
    while m.recv_match(blocking=False) is not None:
        pass


def unanswered_set(m, name, value):
    """A PARAM_SET that must have no effect (dropped: unsigned): no PARAM_VALUE with the value
    (the list another GCS fetches goes to every link, so PARAM_VALUEs of the name may pass)."""
    drain(m)
    m.mav.param_set_send(1, 1, name.encode(), value, mav.MAV_PARAM_TYPE_REAL32)
    return wait_for(m, "PARAM_VALUE", lambda p: p.param_id == name and p.param_value == value, timeout=1.5) is None


def key_file(state):
    f = state / "signing.key"
    assert stat.S_IMODE(f.stat().st_mode) == 0o600, oct(f.stat().st_mode)
    text = f.read_text()
    return text, int(text.split("timestamp = ")[1].split()[0])


def sign(m, key):
    m.setup_signing(key, sign_outgoing=True, link_id=1)


@pytest.mark.timeout(90)
def test_pymavlink_setup_signing_unsigned_refused_replay_restart_clear(tmp_path):
    state = tmp_path / "state"
    d = Daemon(state, extra=["--gcs", "udpin:127.0.0.1:0"], speedup=10).start()
    port_u = d.link_ports[1]
    key = hashlib.sha256(b"akro test key").digest()
    try:
        m = d.connect(source_system=255)
        u = d.connect(source_system=250, port=port_u)   # an unsigned GCS on another link
        m.mav.setup_signing_send(1, 1, list(key), now_ts())
        sign(m, key)
        assert wait_for(m, "STATUSTEXT", lambda t: "signing on" in t.text, timeout=3), "no 'signing on'"
        text, ts0 = key_file(state)
        assert key.hex() in text
        # Signed: a command and a parameter work, and what comes back verifies with the key.
        assert command(m, mav.MAV_CMD_REQUEST_MESSAGE, 148).result == mav.MAV_RESULT_ACCEPTED
        assert set_param(m, "SR_POSITION", 6) == 6
        good0 = m.mav.signing.goodsig_count
        assert wait_for(m, "HEARTBEAT", timeout=3)
        assert m.mav.signing.goodsig_count > good0 and m.mav.signing.badsig_count == 0
        # Unsigned (another link, and the same link with signing off): no effect, no answer.
        assert unanswered_set(u, "SR_POSITION", 9)
        assert command(u, mav.MAV_CMD_REQUEST_MESSAGE, 148, timeout=1.5) is None
        m.disable_signing()
        assert command(m, mav.MAV_CMD_REQUEST_MESSAGE, 148, timeout=1.5) is None
        sign(m, key)
        assert read_param(m, "SR_POSITION") == 6, "the unsigned PARAM_SET changed nothing"
        # A wrong key is refused too.
        w = d.connect(source_system=251, port=port_u)
        sign(w, hashlib.sha256(b"wrong").digest())
        assert command(w, mav.MAV_CMD_REQUEST_MESSAGE, 148, timeout=1.5) is None
        # Replay: the same signed frame twice gets one answer.
        frame = m.mav.command_long_encode(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0).pack(m.mav)
        m.write(frame)
        m.write(frame)
        end, acks = time.time() + 1.5, 0
        while time.time() < end:
            a = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.1)
            acks += a is not None and a.command == mav.MAV_CMD_REQUEST_MESSAGE
        assert acks == 1, acks
        d.stop()
        assert any("signing dropped" in l for l in d.proc.log), d.proc.log[-5:]
        _, ts_stop = key_file(state)
        assert ts_stop >= ts0
        # Restart: the key is loaded, the timestamp advanced by a minute and saved at once.
        d.start()
        _, ts_start = key_file(state)
        assert ts_start >= ts_stop + 60 * 100_000, (ts_stop, ts_start)
        m = d.connect(source_system=255)
        sign(m, key)
        assert command(m, mav.MAV_CMD_REQUEST_MESSAGE, 148).result == mav.MAV_RESULT_ACCEPTED
        u = d.connect(source_system=250, port=port_u)
        assert command(u, mav.MAV_CMD_REQUEST_MESSAGE, 148, timeout=1.5) is None
        # The all-zero key (signed) turns signing off: unsigned works again.
        m.mav.setup_signing_send(1, 1, [0] * 32, 0)
        assert wait_for(m, "STATUSTEXT", lambda t: "signing off" in t.text, timeout=3)
        m.disable_signing()
        assert command(u, mav.MAV_CMD_REQUEST_MESSAGE, 148).result == mav.MAV_RESULT_ACCEPTED
        text, ts_off = key_file(state)
        assert "0" * 64 in text and ts_off >= ts_start, "off, and the timestamp kept"
    finally:
        d.stop()


@pytest.mark.serial  # MAVProxy's waits are wall time: alone under xdist (conftest.py at the top)
@pytest.mark.timeout(90)
def test_mavproxy_signing_setup_and_remove(tmp_path):
    port = free_port()  # MAVProxy listens there
    state = tmp_path / "state"
    d = start_akrod([AKROD_BIN, "--sim", "--gcs", f"udpout:127.0.0.1:{port}", "--gcs", "udpin:127.0.0.1:0",
                     "--speedup", "10", "--state-dir", str(state)])
    c = None
    try:
        c = pexpect.spawn(MAVPROXY, [f"--master=udpin:127.0.0.1:{port}", "--nowait", "--default-modules=param,cmdlong,signing",
                                     f"--state-basedir={tmp_path / 'mp'}"], encoding="utf-8", timeout=20, cwd=str(tmp_path),
                          env=dict(os.environ, MAVLINK20="1"))
        c.expect("online system 1")
        u = gcs_connect(d.ports[1], source_system=250)
        c.sendline("signing setup akro-passphrase")
        c.expect("Sent secret_key")
        c.expect("signing on", timeout=10)
        text, _ = key_file(state)
        assert hashlib.sha256(b"akro-passphrase").hexdigest() in text
        # MAVProxy checks our signatures: the parameter list arrives (signed), its signed PARAM_SET
        # works; the unsigned one from pymavlink does nothing.
        c.expect(r"Received \d+ parameters", timeout=20)
        c.sendline("param set SR_EXTRA2 7")
        time.sleep(1)
        assert unanswered_set(u, "SR_EXTRA2", 3)
        c.sendline("param show SR_EXTRA2")
        c.expect(r"SR_EXTRA2\s{2,}7", timeout=10)
        assert command(u, mav.MAV_CMD_REQUEST_MESSAGE, 148, timeout=1.5) is None
        # `signing remove` (zero key, sent signed): signing off, unsigned answered again.
        c.sendline("signing remove")
        c.expect("Removed signing")
        c.expect("signing off", timeout=10)
        assert command(u, mav.MAV_CMD_REQUEST_MESSAGE, 148).result == mav.MAV_RESULT_ACCEPTED
        assert set_param(u, "SR_EXTRA2", 3) == 3
    finally:
        if c is not None:
            c.close(force=True)
        stop_process(d)


def test_damaged_key_file_refuses_the_start(tmp_path):
    """A signing.key that does not parse: exit 2 naming the file, rather than running unsigned."""
    import subprocess
    state = tmp_path / "state"
    state.mkdir()
    (state / "signing.key").write_text('key = "00ff"\ntimestamp = 12\n')
    r = subprocess.run([AKROD_BIN, "--sim", "--gcs", "udpin:127.0.0.1:0", "--state-dir", str(state)],
                       capture_output=True, text=True, timeout=20)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "signing.key: key: not 64 hex digits (delete it to start without signing)" in r.stderr, r.stderr
