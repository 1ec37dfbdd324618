"""MAVProxy's `fence` and `rally` modules (MAVProxy 1.8.75: the mission protocol with
mission_type FENCE / RALLY) in a scripted session: fence load of a legacy FENCE_POINT file,
rally load of a QGC WPL file, list, enable (DO_FENCE_ENABLE), a refused rally list, clear; what
the daemon stored is read back over pymavlink after a restart."""
import pytest

from conftest import Daemon, free_port
from test_fence import download_type, ll
from test_mavproxy import mavproxy, start

# MAVProxy's waits are wall time: alone under xdist (conftest.py at the top).
pytestmark = pytest.mark.serial

# Legacy fence file: return point, the vertices, the closing vertex (MAVProxy drops it).
SQUARE = [(-40, -40), (40, -40), (40, 40), (-40, 40)]
FENCE_TXT = "\n".join(f"{a / 1e7:.7f} {b / 1e7:.7f}" for a, b in [ll(0, 0)] + [ll(*p) for p in SQUARE + SQUARE[:1]]) + "\n"
RALLY_WPL = "QGC WPL 110\n" + "".join(f"{i}\t0\t3\t5100\t0\t0\t0\t0\t{a / 1e7:.7f}\t{b / 1e7:.7f}\t15.000000\t0\n" for i, (a, b) in enumerate([ll(25, 25), ll(0, -45)]))
# The legacy RALLY format: pymavlink's loader sends the altitude ×1000 (15000 m): refused.
RALLY_LEGACY = "RALLY 47.3979670 8.5459270 15 0 0 0\n"


def session(tmp_path, port):
    return mavproxy(tmp_path, port, modules="fence,rally,cmdlong,misc")


@pytest.mark.timeout(90)
def test_mavproxy_fence_and_rally(tmp_path):
    (tmp_path / "fence.txt").write_text(FENCE_TXT)
    (tmp_path / "rally.txt").write_text(RALLY_WPL)
    (tmp_path / "rally_legacy.txt").write_text(RALLY_LEGACY)
    port = free_port()
    state = tmp_path / "state"
    d = start(tmp_path, port)
    try:
        c = session(tmp_path, port)
        c.sendline("fence load fence.txt")
        c.expect("Sent all 5 fence items")
        c.expect("MISSION_ACK: TYPE_FENCE: ACCEPTED", timeout=10)
        c.sendline("rally load rally.txt")
        c.expect("Sent all 2 rally items")
        c.expect("MISSION_ACK: TYPE_RALLY: ACCEPTED", timeout=10)
        c.sendline("fence list")
        c.expect("Saved 5 fence items", timeout=10)
        c.sendline("rally list")
        c.expect("Saved 2 rally items", timeout=10)
        c.sendline("fence enable")
        c.expect("DO_FENCE_ENABLE: ACCEPTED", timeout=10)
        c.sendline("rally load rally_legacy.txt")
        c.expect("rally item 0: altitude 15000 m", timeout=10)
        c.expect("MISSION_ACK: TYPE_RALLY: INVALID_PARAM7", timeout=10)
        c.sendline("exit")
        c.close()
    finally:
        d.terminate()
        d.wait(timeout=10)
    # What the daemon stored (and persisted): the return point and the square; both rally points.
    dm = Daemon(state).start()
    try:
        m = dm.connect()
        fence = download_type(m, 1)
        assert [f[0] for f in fence] == [5000, 5001, 5001, 5001, 5001], fence
        # (through a 7-decimal text file and MAVProxy's float degrees: ±2e-7 deg)
        assert all(near(f[3:5], ll(*p)) for f, p in zip(fence[1:], SQUARE)), fence
        assert all(f[2][0] == 4 for f in fence[1:])
        rally = download_type(m, 2)
        assert len(rally) == 2 and near(rally[0][3:5], ll(25, 25)) and near(rally[1][3:5], ll(0, -45)), rally
        assert [r[5] for r in rally] == [15.0, 15.0]
        m.param_fetch_one("FENCE_ENABLE")
        assert wait_param(m, "FENCE_ENABLE") == 1.0, "DO_FENCE_ENABLE persists FENCE_ENABLE"
    finally:
        dm.stop()
    # MAVProxy's `fence clear` empties the fence, the rally points stay.
    d = start(tmp_path, port)
    try:
        c = session(tmp_path, port)
        c.sendline("fence clear")
        c.expect("MISSION_ACK: TYPE_FENCE: ACCEPTED", timeout=10)
        c.sendline("rally list")
        c.expect("Saved 2 rally items", timeout=10)
        c.sendline("fence list")
        c.expect("Requesting 0 fence items", timeout=10)
        c.sendline("exit")
        c.close()
    finally:
        d.terminate()
        d.wait(timeout=10)


def near(xy, ref):
    return abs(xy[0] - ref[0]) <= 2 and abs(xy[1] - ref[1]) <= 2


def wait_param(m, name):
    from conftest import wait_for
    p = wait_for(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout=5)
    return p.param_value if p else None
