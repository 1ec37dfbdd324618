"""MAVSDK-Python 4.x (native binding): a QGroundControl plan with a geofence and rally points
imported by mission_raw and uploaded (mission, geofence, rally points), downloaded back; the
geofence plugin's upload_geofence replaces the fence; then a flight out of the fence: the
daemon returns to the nearest rally point, watched by the truth (SIM_STATE on a second link)."""
import asyncio
import json
import math
import socket

import pytest
from pymavlink import mavutil

from conftest import AKROD_BIN, free_port, start_akrod, wait_for

pytest.importorskip("mavsdk")
from mavsdk import ComponentType, Configuration  # noqa: E402
from mavsdk.asyncio.mavsdk import Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.geofence.geofence import GeofenceAsync  # noqa: E402
from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync  # noqa: E402
from mavsdk.plugins.geofence.geofence import Circle, FenceType, GeofenceData, Point, Polygon  # noqa: E402

HOME = (47.397742, 8.545594, 488.0)
M_LAT = 111320.0
M_LON = 111320.0 * math.cos(math.radians(HOME[0]))


def ll(dn, de):
    return HOME[0] + dn / M_LAT, HOME[1] + de / M_LON


def ne(truth):
    return (truth.lat_int / 1e7 - HOME[0]) * M_LAT, (truth.lon_int / 1e7 - HOME[1]) * M_LON


def square(half_m):
    return [list(ll(n, e)) for n, e in [(-half_m, -half_m), (half_m, -half_m), (half_m, half_m), (-half_m, half_m)]]


# A QGC plan (the format QGroundControl saves): one waypoint, an inclusion square of ±50 m with
# an exclusion circle, and two rally points (one 25 m N 25 m E, one 45 m W).
PLAN = {
    "fileType": "Plan",
    "groundStation": "QGroundControl",
    "version": 1,
    "mission": {
        "cruiseSpeed": 5,
        "firmwareType": 3,
        "hoverSpeed": 5,
        "items": [
            {"autoContinue": True, "command": 22, "doJumpId": 1, "frame": 3, "params": [0, 0, 0, None, HOME[0], HOME[1], 15], "type": "SimpleItem"},
            {"autoContinue": True, "command": 16, "doJumpId": 2, "frame": 3, "params": [0, 0, 0, None, *ll(20, 0), 15], "type": "SimpleItem"},
        ],
        "plannedHomePosition": [HOME[0], HOME[1], HOME[2]],
        "vehicleType": 4,
        "version": 2,
    },
    "geoFence": {
        "circles": [{"circle": {"center": list(ll(-30, -30)), "radius": 6}, "inclusion": False, "version": 1}],
        "polygons": [{"inclusion": True, "polygon": square(50.0), "version": 1}],
        "version": 2,
    },
    "rallyPoints": {"points": [[*ll(25, 25), 15], [*ll(0, -45), 15]], "version": 2},
}


@pytest.mark.timeout(120)
def test_mavsdk_qgc_plan_geofence_rally_and_breach(tmp_path):
    port, truth_port = free_port(), free_port()
    d = start_akrod([AKROD_BIN, "--sim", "--gcs", f"udpout:127.0.0.1:{port}", "--gcs", f"udpin:127.0.0.1:{truth_port}", "--speedup", "10",
                     "--state-dir", str(tmp_path / "state")])
    truth = mavutil.mavlink_connection(f"udpout:127.0.0.1:{truth_port}", source_system=250, source_component=1)
    truth.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 * 1024 * 1024)
    truth.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert wait_for(truth, "HEARTBEAT", timeout=10)

    async def scenario():
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(config) as sdk:
            await sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
            system = await sdk.first_autopilot(timeout_s=10.0)
            raw, geofence = MissionRawAsync(system), GeofenceAsync(system)
            tel, action = TelemetryAsync(system), ActionAsync(system)
            imported = await raw.import_qgroundcontrol_mission_from_string(json.dumps(PLAN))
            assert (len(imported.geofence_items), len(imported.rally_items)) == (5, 2), imported
            await raw.upload_mission(imported.mission_items)
            await raw.upload_geofence(imported.geofence_items)
            await raw.upload_rally_points(imported.rally_items)
            fence_back = await raw.download_geofence()
            assert [(i.command, i.x, i.y) for i in fence_back] == [(i.command, i.x, i.y) for i in imported.geofence_items]
            rally_back = await raw.download_rallypoints()
            assert [(i.x, i.y) for i in rally_back] == [(i.x, i.y) for i in imported.rally_items]
            # The geofence plugin's own upload replaces the fence (±40 m square and a circle).
            poly = Polygon([Point(*p) for p in square(40.0)], FenceType.INCLUSION)
            circle = Circle(Point(*ll(-30, -30)), 6.0, FenceType.EXCLUSION)
            await geofence.upload_geofence(GeofenceData([poly], [circle]))
            fence_back = await raw.download_geofence()
            assert [i.command for i in fence_back] == [5001] * 4 + [5004], fence_back
            assert abs(fence_back[2].x / 1e7 - ll(40, 40)[0]) < 1e-6
            # Fly out of the fence: RTL to the nearest rally point (25 N, 25 E).
            # Enabled from the second link with DO_FENCE_ENABLE (a second way in; MAVSDK's own
            # bytewise set_param_int is covered by conformance test_geofence_breach_returns).
            truth.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_DO_FENCE_ENABLE, 0, 1, 0, 0, 0, 0, 0, 0)
            assert await truth_wait("FENCE_STATUS", lambda f: True, 5)
            async for h in tel.subscribe_health():
                if h.is_armable and h.is_global_position_ok:
                    break
            await action.arm()
            await action.set_takeoff_altitude(10.0)
            await action.takeoff()
            async for p in tel.subscribe_position():
                if p.relative_altitude_m > 9.0:
                    break
            lat, lon = ll(0, 90)
            await action.goto_location(lat, lon, HOME[2] + 10.0, float("nan"))
            # The breach: RTL (ArduCopter custom mode 6), then landed and disarmed.
            assert await truth_wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1 and h.custom_mode == 6, 30), "no RTL"
            async for a in tel.subscribe_armed():
                if not a:
                    break

    async def truth_wait(type, cond, timeout):
        end = asyncio.get_running_loop().time() + timeout
        while asyncio.get_running_loop().time() < end:
            msg = truth.recv_match(type=type, blocking=False)
            if msg is None:
                await asyncio.sleep(0.02)
            elif cond(msg):
                return msg
        return None

    try:
        asyncio.run(asyncio.wait_for(scenario(), 100))
        while truth.recv_match(blocking=False) is not None:
            pass  # what queued up while MAVSDK flew: the truth after the landing comes next
        t = wait_for(truth, "SIM_STATE", timeout=5)
        n, e = ne(t)
        print(f"MAVSDK breach: landed at N {n:.1f} E {e:.1f} (rally 25, 25)")
        assert math.hypot(n - 25.0, e - 25.0) < 3.0, (n, e)
        assert t.alt - HOME[2] < 0.5
    finally:
        d.terminate()
        d.wait(timeout=10)
        print("".join(d.log[-30:]))
