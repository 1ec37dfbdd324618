"""SYS_STATUS `errors_comm` / `drop_rate_comm` count what the ground-station links threw away
(docs/akrod.md "Link error counters"): every stretch of bytes that was no valid frame (random
bytes, a bad CRC, a frame cut off at the end of its datagram) is one corrupt packet; a clean link
leaves both at 0."""
import random
import socket
import time

from pymavlink import mavutil

from conftest import Daemon, keepalive, wait_for

mav = mavutil.mavlink


def sys_status(m, timeout=5):
    st = wait_for(m, "SYS_STATUS", lambda s: s.get_srcSystem() == 1, timeout=timeout)
    assert st is not None, "no SYS_STATUS"
    return st


def test_corrupt_datagrams_raise_errors_comm_clean_link_stays_zero(tmp_path):
    d = Daemon(tmp_path / "state", speedup=5).start()
    try:
        m = d.connect()
        stop = keepalive(m, period=0.2)
        # Clean traffic both ways: heartbeats, a parameter list, a few seconds of telemetry.
        m.mav.param_request_list_send(1, 1)
        assert wait_for(m, "PARAM_VALUE", lambda p: p.param_index == p.param_count - 1, timeout=5)
        time.sleep(2.0)
        st = sys_status(m)
        print(f"clean link: errors_comm {st.errors_comm}, drop_rate_comm {st.drop_rate_comm} c%")
        assert (st.errors_comm, st.drop_rate_comm) == (0, 0), st

        # A second sender on the same UDP port: 20 datagrams of random bytes (no valid frame in
        # them), 5 heartbeats with a broken CRC, 5 heartbeats cut in half.
        rng = random.Random(7)
        enc = mavutil.mavlink.MAVLink(None, srcSystem=250, srcComponent=190)
        enc.robust_parsing = True
        hb = enc.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(enc)
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        junk = [bytes(rng.randrange(256) for _ in range(rng.randrange(20, 300))) for _ in range(20)]
        bad_crc = [hb[:-1] + bytes([hb[-1] ^ 0x5A]) for _ in range(5)]
        cut = [hb[: len(hb) // 2] for _ in range(5)]
        for dgram in junk + bad_crc + cut:
            s.sendto(dgram, ("127.0.0.1", d.port))
            time.sleep(0.005)
        expected = len(junk) + len(bad_crc) + len(cut)
        st = wait_for(m, "SYS_STATUS", lambda s: s.get_srcSystem() == 1 and s.errors_comm >= expected, timeout=5)
        assert st is not None, f"errors_comm never reached {expected}: {sys_status(m)}"
        print(f"after {expected} corrupt datagrams: errors_comm {st.errors_comm}, drop_rate_comm {st.drop_rate_comm} c%")
        assert st.errors_comm == expected, st
        assert st.drop_rate_comm > 0, st
        # A clean frame from the same sender is accepted (the link was not poisoned), and clean
        # traffic adds no errors; the drop rate falls as good frames arrive.
        s.sendto(hb, ("127.0.0.1", d.port))
        time.sleep(1.0)
        st2 = sys_status(m)
        assert st2.errors_comm == expected and st2.drop_rate_comm <= st.drop_rate_comm, (st, st2)
        assert d.alive()
        stop.set()
    finally:
        d.stop()


def test_tcp_stream_counts_each_corrupt_stretch_once(tmp_path):
    d = Daemon(tmp_path / "state", speedup=5, tcp=True).start()
    try:
        m = d.connect()
        stop = keepalive(m, period=0.2)
        enc = mavutil.mavlink.MAVLink(None, srcSystem=250, srcComponent=190)
        hb = enc.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(enc)
        rng = random.Random(3)
        junk = bytes(rng.randrange(256) for _ in range(500))
        bad = hb[:-1] + bytes([hb[-1] ^ 0x5A])
        # Three corrupt stretches, each ended by a valid heartbeat: 500 random bytes; a bad CRC;
        # half a frame. Sent in small pieces: a stretch split over reads still counts once. Clean
        # heartbeats follow, as from a live client: a start byte in the noise may announce a
        # frame longer than what came after it, and the parser waits for those bytes.
        stream = junk + hb + bad + hb + hb[: len(hb) // 2] + hb * 20
        c = socket.create_connection(("127.0.0.1", d.tcp_port))
        for i in range(0, len(stream), 7):
            c.sendall(stream[i:i + 7])
            time.sleep(0.001)
        st = wait_for(m, "SYS_STATUS", lambda s: s.get_srcSystem() == 1 and s.errors_comm >= 3, timeout=5)
        assert st is not None, sys_status(m).errors_comm
        time.sleep(0.5)
        st = sys_status(m)
        print(f"TCP: 3 corrupt stretches in {len(stream)} bytes: errors_comm {st.errors_comm}, drop_rate_comm {st.drop_rate_comm} c%")
        assert st.errors_comm == 3, st
        c.close()
        stop.set()
    finally:
        d.stop()
