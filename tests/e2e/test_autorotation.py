"""Autorotation over MAVLink (docs/akrod.md "Autorotation").

GIVEN `akrod --sim` with the default parameters (AROT_ENABLE 1, H_RSC_MODE 0) and a GUIDED hover
at 100 m WHEN a GCS sets SIM_ENGINE_FAIL 1 THEN the HEARTBEAT says AUTOROTATE (custom mode 26)
within a simulated second, a STATUSTEXT CRITICAL says "Autorotation: engine out", a mode change
to LOITER is DENIED (no powered mode with the engine out), and the helicopter touches down
(SIM_STATE: slow just above the ground) and disarms; EXTENDED_SYS_STATE says ON_GROUND.
GIVEN a hover with the engine running WHEN AUTOROTATE is requested with H_RSC_MODE 0 THEN it is
DENIED (the core cannot idle the helicopter's own governor); an out-of-range AROT_TARG_SP is
refused; a mission uploaded with legs out of gliding reach of home is accepted and the
stretches are told in a STATUSTEXT."""
import time

from pymavlink import mavutil

from conftest import Daemon, command, keepalive, mission_items, set_param, take_off, upload, wait_for

mav = mavutil.mavlink
AUTOROTATE = 26
HOME_ALT_M = 488.0


def test_engine_failure_in_hover_autorotates_and_lands(tmp_path):
    d = Daemon(tmp_path / "state", speedup=10.0).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        take_off(m, 100.0)
        time.sleep(0.5)
        pv = set_param(m, "SIM_ENGINE_FAIL", 1, mav.MAV_PARAM_TYPE_INT32)
        assert pv is not None and pv.param_value == 1
        t0 = time.time()
        # The STATUSTEXT and the HEARTBEAT may come in either order.
        t_mode, txt = None, None
        while time.time() < t0 + 3 and (t_mode is None or txt is None):
            msg = m.recv_match(type=["HEARTBEAT", "STATUSTEXT"], blocking=True, timeout=0.5)
            if msg is None:
                continue
            if msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == 1 and msg.custom_mode == AUTOROTATE:
                t_mode = t_mode or time.time() - t0
            elif msg.get_type() == "STATUSTEXT" and msg.text.startswith("Autorotation: engine out"):
                txt = msg
        assert t_mode is not None, "no AUTOROTATE after the engine failure"
        assert txt is not None and txt.severity == mav.MAV_SEVERITY_CRITICAL, txt
        # A powered mode is refused while the engine is out.
        ack = command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 5)
        assert ack is not None and ack.result == mav.MAV_RESULT_DENIED, ack
        # Down to the ground: the last truth sample above 0.3 m and the disarm.
        last_air = None
        disarmed = None
        end = time.time() + 12
        chunks = {}  # STATUSTEXT id -> {chunk_seq: text} (MAVLink 2 splits texts over 50 chars)
        while time.time() < end and disarmed is None:
            msg = m.recv_match(type=["SIM_STATE", "HEARTBEAT", "STATUSTEXT"], blocking=True, timeout=1)
            if msg is None:
                continue
            if msg.get_type() == "STATUSTEXT":
                chunks.setdefault(msg.id, {})[msg.chunk_seq] = msg.text
            elif msg.get_type() == "SIM_STATE":
                if msg.alt - HOME_ALT_M > 0.3:
                    last_air = msg
            elif msg.get_srcSystem() == 1 and not msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED:
                disarmed = time.time()
        assert disarmed is not None, "not disarmed after the autorotation"
        assert last_air is not None
        # The glide phase is reached, and the entry's lowest rotor speed is told in it: above
        # 70 % (the entry's physical floor on this airframe is ≈ 80 %, docs/akrod.md).
        texts = ["".join(c[k] for k in sorted(c)) for c in chunks.values()]
        glide = [t for t in texts if t.startswith("Autorotation: glide after")]
        assert glide, texts
        lowest = int(glide[0].split("(lowest ")[1].split(" %")[0])
        assert lowest >= 70, glide
        landed = wait_for(m, "EXTENDED_SYS_STATE", lambda e: e.landed_state == mav.MAV_LANDED_STATE_ON_GROUND, timeout=3)
        assert landed is not None
        print(f"AUTOROTATE {t_mode:.2f} s wall after SIM_ENGINE_FAIL; disarmed {disarmed - t0:.1f} s wall later; "
              f"last SIM_STATE above 0.3 m: {last_air.alt - HOME_ALT_M:.2f} m, vd {last_air.vd:.2f} m/s, "
              f"v_h {(last_air.vn ** 2 + last_air.ve ** 2) ** 0.5:.2f} m/s, roll {last_air.roll:.2f} pitch {last_air.pitch:.2f} rad")
        # 10 Hz truth: the last sample in the air is ≤ 0.1 s before the skids touch.
        assert last_air.vd < 1.8, last_air
        assert abs(last_air.roll) < 0.3 and abs(last_air.pitch) < 0.3, last_air
        stop.set()
    finally:
        d.stop()


def test_autorotate_for_training_needs_a_motor_channel(tmp_path):
    d = Daemon(tmp_path / "state", speedup=10.0).start()
    try:
        m = d.connect()
        stop = keepalive(m)
        # Refused on the ground, and out-of-range settings are refused.
        assert wait_for(m, "SYS_STATUS", lambda s: s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout=20)
        ack = command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, AUTOROTATE)
        assert ack is not None and ack.result == mav.MAV_RESULT_DENIED, ack
        pv = set_param(m, "AROT_TARG_SP", 100, mav.MAV_PARAM_TYPE_INT32)
        assert pv is not None and pv.param_value == 1100, pv
        # A mission at 20 m with waypoints 20-80 m out (reach (20 - 15) x 1.2 = 6 m): accepted,
        # and the stretches an engine failure could not glide home from are told at upload.
        assert upload(m, mission_items(6)) == mav.MAV_MISSION_ACCEPTED
        said = [t for t in m.upload_texts if t.startswith("Autorotation: no landing site")]
        if not said:
            t = wait_for(m, "STATUSTEXT", lambda t: t.text.startswith("Autorotation: no landing site"), timeout=3)
            said = [t.text] if t else []
        assert said, f"no reach announcement: {m.upload_texts}"
        take_off(m, 20.0)
        ack = command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, AUTOROTATE)
        assert ack is not None and ack.result == mav.MAV_RESULT_DENIED, ack
        txt = wait_for(m, "STATUSTEXT", lambda t: "H_RSC_MODE 2" in t.text, timeout=3)
        assert txt is not None, "no reason for the refusal"
        hb = wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == 1, timeout=3)
        assert hb.custom_mode == 4 and hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED, "still in GUIDED, flying"
        stop.set()
    finally:
        d.stop()
