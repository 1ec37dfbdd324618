"""The logged reference path R* (POSITION_TARGET_LOCAL_NED, ATTITUDE_TARGET; akrod streams them while a
trajectory is flown) is read and drawn as the reference; logs without it fall back to the
NAV_CONTROLLER_OUTPUT targets. The log here is synthetic: a 40 m circle at 20 m flown with a
known attitude reference, written in the tlog framing the daemon uses."""
import math
import struct

import matplotlib.pyplot as plt
import numpy as np
import pytest
from pymavlink import mavutil

from tools.flightplot import read_tlog
from tools.flightplot.figures import FIGURES, fig_axis_heave, fig_axis_roll, fig_path_top, fig_velocity
from tools.flightplot.report import summary, reference_note

T0_US = 1_700_000_000_000_000
RADIUS_M, OMEGA_RAD_S, ALT_M = 40.0, 0.2, 20.0
ROLL_REF_RAD, YAW_RATE_RAD_S = 0.3, 0.2


def quat_zyx(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = (f(a / 2) for a in (roll, pitch, yaw) for f in (math.cos, math.sin))
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]


@pytest.fixture(scope="module")
def ref_tlog(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "circle.tlog"
    mav = mavutil.mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    out = bytearray()
    for k in range(300):                       # 30 s at 10 Hz
        t = 0.1 * k
        ms = int(round(t * 1000))
        a = OMEGA_RAD_S * t
        n, e = RADIUS_M * math.cos(a), RADIUS_M * math.sin(a)
        vn, ve = -RADIUS_M * OMEGA_RAD_S * math.sin(a), RADIUS_M * OMEGA_RAD_S * math.cos(a)
        yaw = (a + math.pi / 2 + math.pi) % (2 * math.pi) - math.pi
        q = quat_zyx(ROLL_REF_RAD, 0.0, yaw)
        msgs = [
            mav.attitude_encode(ms, ROLL_REF_RAD * 0.9, 0.0, yaw, 0.0, 0.0, YAW_RATE_RAD_S),
            mav.local_position_ned_encode(ms, n + 0.5, e, -ALT_M + 0.2, vn, ve, 0.0),
            mav.position_target_local_ned_encode(ms, 1, 64 | 128 | 256 | 1024 | 2048, n, e, -ALT_M, vn, ve, 0.0, 0, 0, 0, 0, 0),
            mav.attitude_target_encode(ms, 0, q, 0.0, 0.0, YAW_RATE_RAD_S, 0.34),
        ]
        for m in msgs:
            out += struct.pack(">Q", T0_US + 100_000 * k) + m.pack(mav)
    path.write_bytes(bytes(out))
    return path


@pytest.fixture(scope="module")
def ref_flight(ref_tlog):
    return read_tlog(ref_tlog)


def lines(fig, ax_index=0):
    return {l.get_label(): l for l in fig.axes[ax_index].get_lines()}


def test_reference_series_are_read(ref_flight):
    assert ref_flight.has_reference
    r = ref_flight.get("ATTITUDE_TARGET")
    assert len(r["t"]) == 300
    # q_ref back to Euler angles: the roll reference and the heading along the circle.
    assert np.allclose(r["roll"], ROLL_REF_RAD, atol=1e-6) and np.allclose(r["pitch"], 0.0, atol=1e-6)
    assert np.allclose(r["body_yaw_rate"], YAW_RATE_RAD_S) and np.allclose(r["thrust"], 0.34)
    p = ref_flight.reference_ned_m()
    assert np.allclose(np.hypot(p[:, 0], p[:, 1]), RADIUS_M, atol=1e-3) and np.allclose(p[:, 2], -ALT_M)


def test_figures_draw_the_logged_reference(ref_flight):
    fig = fig_axis_roll(ref_flight)
    try:
        ref = lines(fig)["φ reference (ATTITUDE_TARGET q_ref)"]
        assert np.allclose(ref.get_ydata(), math.degrees(ROLL_REF_RAD), atol=1e-4)
        assert not any("NAV_CONTROLLER_OUTPUT" in k for k in lines(fig))
        assert "p reference (ATTITUDE_TARGET)" in lines(fig, 1)
    finally:
        plt.close(fig)
    fig = fig_axis_heave(ref_flight)
    try:
        assert np.allclose(lines(fig)["h reference (POSITION_TARGET_LOCAL_NED)"].get_ydata(), ALT_M)
    finally:
        plt.close(fig)
    fig = fig_velocity(ref_flight)
    try:
        v = lines(fig)["|v| reference (POSITION_TARGET_LOCAL_NED)"].get_ydata()
        assert np.allclose(v, RADIUS_M * OMEGA_RAD_S, atol=1e-4)
    finally:
        plt.close(fig)
    fig = fig_path_top(ref_flight)
    try:
        assert "reference path R* (POSITION_TARGET_LOCAL_NED)" in lines(fig)
    finally:
        plt.close(fig)


@pytest.mark.parametrize("stem, title, build, n_axes", FIGURES)
def test_every_figure_builds_without_truth(ref_flight, stem, title, build, n_axes):
    fig = build(ref_flight)
    try:
        assert len(fig.axes) == n_axes(False)
    finally:
        plt.close(fig)


def test_report_names_the_reference_and_its_tracking_error(ref_flight, flight):
    rows = dict(summary(ref_flight))
    rms, mx = (float(x.split()[0]) for x in rows["path error (estimate − reference R*), RMS / max"].split(" / "))
    # The estimate is offset by (0.5, 0, 0.2) m from the reference.
    assert abs(rms - math.hypot(0.5, 0.2)) < 0.006 and abs(mx - math.hypot(0.5, 0.2)) < 0.006   # printed to cm
    assert "ATTITUDE_TARGET" in reference_note(ref_flight)
    # The committed log predates the reference streams: fallback to NAV_CONTROLLER_OUTPUT, said so.
    assert not flight.has_reference and "Missing" in reference_note(flight)
    fig = fig_axis_roll(flight)
    try:
        assert any("NAV_CONTROLLER_OUTPUT" in k for k in lines(fig))
    finally:
        plt.close(fig)
