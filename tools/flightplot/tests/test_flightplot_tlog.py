"""Reader: decoding, units, time base, and the typed errors on bad input (with byte offsets)."""
import math
import struct

import numpy as np
import pytest

from tools.flightplot import EmptyLogError, TlogFormatError, read_tlog
from tools.flightplot.tlog import iter_frames, ned_from_geodetic


def offsets(path, n=None):
    out = []
    for off, _stamp, _msg in iter_frames(path):
        out.append(off)
        if n and len(out) >= n:
            break
    return out


def test_reference_flight_decodes(flight):
    assert flight.n_frames > 20_000
    for mtype in ("ATTITUDE", "LOCAL_POSITION_NED", "SIM_STATE", "NAV_CONTROLLER_OUTPUT", "SERVO_OUTPUT_RAW"):
        assert flight.has(mtype), mtype
    # The mission has 6 items, every one reached in order, AUTO (3) engaged.
    assert [s for _, s in flight.reached] == [0, 1, 2, 3, 4, 5]
    assert 3 in [m for _, m in flight.modes]
    assert flight.home_lat_lon_alt == pytest.approx((47.397742, 8.545594, 488.0), abs=1e-7)


def test_time_axis_is_vehicle_time(flight):
    for mtype, d in flight.series.items():
        assert np.all(np.diff(d["t"]) >= 0), mtype
    a = flight.get("ATTITUDE")
    # ATTITUDE at the default 10 Hz of simulated time (the wall stamps at --speedup 0 are ~100x denser).
    assert np.median(np.diff(a["t"])) == pytest.approx(0.1, abs=1e-6)
    assert 300.0 < a["t"][-1] < 900.0


def test_servo_pwm_back_to_commands(flight):
    so = flight.get("SERVO_OUTPUT_RAW")
    np.testing.assert_allclose(so["d_col"], (so["servo3_raw"] - 1500.0) / 500.0)
    assert so["d_lat"].min() >= -1.0 and so["d_lat"].max() <= 1.0
    assert so["d_col"][0] == 0.0          # 1500 µs on the ground before arming


def test_geodetic_to_ned():
    home = (47.397742, 8.545594, 488.0)
    ned = ned_from_geodetic([47.397742 + 1e-3], [8.545594 + 1e-3], [478.0], home)
    # WGS-84 at 47.4°: meridian radius M = a(1-e²)/(1-e² sin²φ)^1.5 ≈ 6.3701e6 m → 111.18 m per 1e-3°
    # of latitude; prime vertical N = a/sqrt(1-e² sin²φ) ≈ 6.3891e6 m → 75.46 m per 1e-3° of longitude.
    s2 = math.sin(math.radians(47.397742)) ** 2
    e2 = (1 / 298.257223563) * (2 - 1 / 298.257223563)
    m = 6378137.0 * (1 - e2) / (1 - e2 * s2) ** 1.5
    n = 6378137.0 / math.sqrt(1 - e2 * s2)
    assert ned[0, 0] == pytest.approx(math.radians(1e-3) * m, abs=0.02)
    assert ned[0, 0] == pytest.approx(111.18, abs=0.02)
    assert ned[0, 0] - math.radians(1e-3) * 6378137.0 < -0.1   # not the spherical a: 111.32 m
    assert ned[0, 1] == pytest.approx(math.radians(1e-3) * n * math.cos(math.radians(47.397742)), abs=0.02)
    assert ned[0, 2] == pytest.approx(10.0, abs=0.005)
    # Home maps to the origin.
    assert np.abs(ned_from_geodetic([home[0]], [home[1]], [home[2]], home)).max() < 1e-6


def test_global_and_local_estimates_agree(flight):
    """GLOBAL_POSITION_INT converted by ned_from_geodetic matches LOCAL_POSITION_NED (same estimate)."""
    g, e = flight.get("GLOBAL_POSITION_INT"), flight.get("LOCAL_POSITION_NED")
    ned = ned_from_geodetic(g["lat"], g["lon"], g["alt"], flight.home_lat_lon_alt)
    err = ned - flight.estimate_ned_m()
    assert np.abs(err[:, :2]).max() < 0.02     # 1e-7 deg quantisation = 1.1 cm; a sphere would give ~1.3 m
    assert np.abs(err[:, 2]).max() < 0.01
    assert np.ptp(e["x"]) > 100.0             # and the flight went somewhere


def test_truth_follows_estimate_in_flight(flight):
    e, s = flight.get("LOCAL_POSITION_NED"), flight.get("SIM_STATE")
    tn = flight.truth_ned_m()
    airborne = -e["z"] > 5.0
    err = flight.estimate_ned_m()[airborne] - np.column_stack([np.interp(e["t"][airborne], s["t"], tn[:, i]) for i in range(3)])
    assert np.sqrt((err ** 2).sum(1).mean()) < 5.0
    assert -tn[:, 2].min() > 70.0             # climbed to the 80 m mission altitude


def test_cropped(flight):
    c = flight.cropped(200.0, 260.0)
    assert c.get("ATTITUDE")["t"].min() >= 200.0 and c.get("ATTITUDE")["t"].max() <= 260.0
    assert all(200.0 <= t <= 260.0 for t, _ in c.reached)
    with pytest.raises(ValueError):
        flight.cropped(5.0, 5.0)
    with pytest.raises(EmptyLogError):
        flight.cropped(1e6, 2e6)


def test_empty_file(tmp_path):
    p = tmp_path / "empty.tlog"
    p.write_bytes(b"")
    with pytest.raises(EmptyLogError, match="0 bytes"):
        read_tlog(p)


def test_log_without_flight_data(tmp_path, reference_tlog):
    """Only the first few frames (HEARTBEAT etc.): valid tlog, nothing to plot."""
    data = reference_tlog.read_bytes()
    offs = offsets(reference_tlog, 4)
    frames = []
    for off, _stamp, msg in iter_frames(reference_tlog):
        if msg.get_type() in ("HEARTBEAT", "SYS_STATUS"):
            frames.append((off, 8 + len(msg.get_msgbuf())))
        if len(frames) >= 5:
            break
    p = tmp_path / "heartbeats.tlog"
    p.write_bytes(b"".join(data[o:o + n] for o, n in frames))
    assert offs[0] == 0
    with pytest.raises(EmptyLogError, match="5 MAVLink frame"):
        read_tlog(p)


def test_truncated_mid_frame_names_offset(tlog_copy):
    offs = offsets(tlog_copy, 1001)
    data = tlog_copy.read_bytes()
    tlog_copy.write_bytes(data[:offs[1000] + 13])        # timestamp + 5 bytes of frame #1000
    with pytest.raises(TlogFormatError) as e:
        read_tlog(tlog_copy)
    assert e.value.offset == offs[1000]
    assert f"byte offset {offs[1000]}" in str(e.value) and "truncated" in str(e.value)


def test_truncated_in_timestamp(tlog_copy):
    offs = offsets(tlog_copy, 11)
    tlog_copy.write_bytes(tlog_copy.read_bytes()[:offs[10] + 3])
    with pytest.raises(TlogFormatError, match=f"byte offset {offs[10]}: truncated record"):
        read_tlog(tlog_copy)


@pytest.mark.parametrize("where, expect_rel, reason", [
    (lambda off, n: off + 8, 8, "no MAVLink start byte"),           # magic byte
    (lambda off, n: off + n - 1, 8, "undecodable MAVLink frame"),   # CRC byte
    (lambda off, n: off, 0, "implausible timestamp"),               # timestamp high byte
    (lambda off, n: off + 3, 0, "jumps"),                           # timestamp middle byte (~days)
])
def test_corrupted_byte_names_offset(tlog_copy, where, expect_rel, reason):
    data = bytearray(tlog_copy.read_bytes())
    target = None
    for i, (off, _stamp, msg) in enumerate(iter_frames(tlog_copy)):
        if i == 5000:
            target = (off, 8 + len(msg.get_msgbuf()))
            break
    pos = where(*target)
    data[pos] ^= 0xA5
    tlog_copy.write_bytes(bytes(data))
    with pytest.raises(TlogFormatError) as e:
        read_tlog(tlog_copy)
    assert e.value.offset == target[0] + expect_rel
    assert reason in str(e.value)


def test_record_stamps_are_big_endian_microseconds(reference_tlog):
    data = reference_tlog.read_bytes()
    (stamp,) = struct.unpack_from(">Q", data, 0)
    assert 1.7e15 < stamp < 2.2e15       # 2023..2039 in µs since the epoch
