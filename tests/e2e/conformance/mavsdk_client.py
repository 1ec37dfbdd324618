"""MAVSDK-Python client scenarios, run by the conformance tests as a subprocess with either
generation's interpreter:

    .venv/bin/python         mavsdk_client.py SCENARIO --port P ...   # native binding, mavsdk 4.x
    .venv-mavsdk3/bin/python mavsdk_client.py SCENARIO --port P ...   # gRPC binding, mavsdk 3.x + mavsdk_server

Each scenario does what the public MAVSDK-Python example of the same name does (telemetry.py, takeoff_and_land.py,
mission.py, mission_import.py, geofence.py, goto.py, do_orbit.py, offboard_position_ned.py,
manual_control.py), written here from the behaviour of those examples, with the examples' own
defaults (e.g. the default takeoff altitude), so that the daemon sees exactly what that client
sends. The client only drives; the test that started it checks the flight from SIM_STATE truth on
a second link. Progress goes to stdout as `step: ...` lines; an exception exits non-zero with the
client's own error (that is the failure message of the test).

Both generations expose the same plugin methods; what differs is how one connects, how streams are
named (`telemetry.position()` vs `subscribe_position()`) and where the data types live. `Drone`
hides exactly that and nothing else.
"""
import argparse
import asyncio
import json
import os
import sys
import time

import warnings

warnings.filterwarnings("ignore", category=FutureWarning)  # 3.17 announces its rename to mavsdk-grpc
import mavsdk  # noqa: E402

GEN = 4
try:  # the gRPC generation (mavsdk < 4) has mavsdk.System and the plugin modules at top level
    from mavsdk import System as _System3  # noqa: F401
    import mavsdk.mission as _mission_t
    import mavsdk.geofence as _geofence_t
    import mavsdk.offboard as _offboard_t
    import mavsdk.action as _action_t
    GEN = 3
except ImportError:
    import mavsdk.plugins.mission as _mission_t
    import mavsdk.plugins.geofence as _geofence_t
    import mavsdk.plugins.offboard as _offboard_t
    import mavsdk.plugins.action as _action_t
    GEN = 4


SPEEDUP = 10.0  # set from --speedup: the daemon's simulated/wall time ratio


def step(*a):
    print("step:", *a, flush=True)


class Drone:
    """The plugins of one connected autopilot, the same attribute names in both generations."""

    async def connect(self, port, grpc_port):
        url = f"udpin://127.0.0.1:{port}"
        if GEN == 3:
            from mavsdk import System
            self.system = System(port=grpc_port)
            await self.system.connect(system_address=url)
            async for st in self.system.core.connection_state():
                if st.is_connected:
                    break
            s = self.system
            self.action, self.telemetry, self.mission, self.mission_raw = s.action, s.telemetry, s.mission, s.mission_raw
            self.geofence, self.offboard, self.manual_control, self.param = s.geofence, s.offboard, s.manual_control, s.param
        else:
            from mavsdk import ComponentType, Configuration
            from mavsdk.asyncio.mavsdk import Mavsdk
            from mavsdk.asyncio.plugins.action.action import ActionAsync
            from mavsdk.asyncio.plugins.geofence.geofence import GeofenceAsync
            from mavsdk.asyncio.plugins.manual_control.manual_control import ManualControlAsync
            from mavsdk.asyncio.plugins.mission.mission import MissionAsync
            from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
            from mavsdk.asyncio.plugins.offboard.offboard import OffboardAsync
            from mavsdk.asyncio.plugins.param.param import ParamAsync
            from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
            self.sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
            await self.sdk.__aenter__()
            await self.sdk.add_any_connection(url)
            sys_ = await self.sdk.first_autopilot(timeout_s=20.0)
            assert sys_ is not None, "no autopilot discovered"
            self.action, self.telemetry, self.mission = ActionAsync(sys_), TelemetryAsync(sys_), MissionAsync(sys_)
            self.mission_raw, self.geofence, self.offboard = MissionRawAsync(sys_), GeofenceAsync(sys_), OffboardAsync(sys_)
            self.manual_control, self.param = ManualControlAsync(sys_), ParamAsync(sys_)
        step("connected, mavsdk generation", GEN)
        return self

    def stream(self, plugin, name):
        return getattr(plugin, name)() if GEN == 3 else getattr(plugin, "subscribe_" + name)()

    async def first(self, plugin, name, pred=lambda x: True, timeout=60.0):
        """The first value of a stream that satisfies pred; timeout in simulated seconds (the
        client has no simulated clock: 3× the nominal wall time + 10 s, for a loaded machine)."""
        wall_s = 3.0 * timeout / SPEEDUP + 10.0

        async def go():
            async for x in self.stream(plugin, name):
                if pred(x):
                    return x
        try:
            return await asyncio.wait_for(go(), wall_s)
        except asyncio.TimeoutError:
            raise AssertionError(f"timeout ({timeout} s simulated) waiting for {name}")

    async def wait_ready(self):
        # What every example does before arming: wait for global position and home OK.
        step("waiting for global position estimate and home")
        await self.first(self.telemetry, "health", lambda h: h.is_global_position_ok and h.is_home_position_ok, 60)

    async def wait_landed_disarmed(self, timeout=120):
        await self.first(self.telemetry, "in_air", lambda a: not a, timeout)
        await self.first(self.telemetry, "armed", lambda a: not a, timeout)

    async def close(self):
        if GEN == 4:
            await self.sdk.__aexit__(None, None, None)


def mission_item(lat, lon, alt, speed=5.0, fly_through=True, loiter_s=float("nan"), acceptance_m=float("nan")):
    """A MissionItem as mission.py builds it (the 3.x constructor wants every field)."""
    M = _mission_t.MissionItem
    return M(lat, lon, alt, speed, fly_through, float("nan"), float("nan"), M.CameraAction.NONE, loiter_s,
             float("nan"), acceptance_m, float("nan"), float("nan"), M.VehicleAction.NONE)


async def takeoff_to(d, alt_m):
    """The prologue of goto.py, do_orbit.py, manual_control.py: wait until ready, set the takeoff
    altitude, arm, take off, wait for the height; returns the home position."""
    await d.wait_ready()
    await d.action.set_takeoff_altitude(alt_m)
    await d.action.arm()
    await d.action.takeoff()
    await d.first(d.telemetry, "position", lambda p: p.relative_altitude_m > alt_m - 2.0, 60)
    return await d.first(d.telemetry, "home", timeout=10)


# ---------------------------------------------------------------- scenarios

async def takeoff_and_land(d, a):
    """takeoff_and_land.py: arm, takeoff with the default altitude, hover, land."""
    await d.wait_ready()
    step("arming")
    await d.action.arm()
    step("taking off (default altitude)")
    await d.action.takeoff()
    await d.first(d.telemetry, "in_air", lambda x: x, 30)
    await asyncio.sleep(20 / a.speedup)  # the example hovers a while before landing
    step("landing")
    await d.action.land()
    await d.wait_landed_disarmed()


async def mission_rtl(d, a):
    """mission.py: three waypoints around home, return to launch after the mission."""
    pts = json.loads(a.points)
    plan = _mission_t.MissionPlan([mission_item(lat, lon, alt) for lat, lon, alt in pts])
    await d.mission.set_return_to_launch_after_mission(True)
    step("uploading mission")
    await d.mission.upload_mission(plan)
    await d.wait_ready()
    step("arming")
    await d.action.arm()
    step("starting mission")
    await d.mission.start_mission()
    await d.first(d.mission, "mission_progress", lambda p: p.total > 0 and p.current == p.total, 240)
    step("mission finished, returning")
    await d.wait_landed_disarmed(240)


async def mission_import(d, a):
    """mission_import.py: import a QGC plan, upload its mission and its rally points, fly it."""
    data = await d.mission_raw.import_qgroundcontrol_mission(a.plan)
    step(f"{len(data.mission_items)} mission items, {len(data.rally_items)} rally points, {len(data.geofence_items)} fence items imported")
    await d.mission_raw.upload_mission(data.mission_items)
    step("mission uploaded")
    if data.geofence_items:
        await d.mission_raw.upload_geofence(data.geofence_items)
        step("geofence uploaded")
        back = await d.mission_raw.download_geofence()
        assert len(back) == len(data.geofence_items), f"fence items downloaded back: {len(back)} of {len(data.geofence_items)}"
    if data.rally_items:
        await d.mission_raw.upload_rally_points(data.rally_items)
        step("rally points uploaded")
        back = await d.mission_raw.download_rallypoints()
        assert len(back) == len(data.rally_items), f"rally points downloaded back: {len(back)} of {len(data.rally_items)}"
    await d.wait_ready()
    await d.action.arm()
    await d.mission_raw.start_mission()
    step("mission started")
    await d.wait_landed_disarmed(300)


async def geofence(d, a):
    """geofence.py: an inclusion polygon around home; then (as a user would check it) fly
    towards a point outside it with goto."""
    G = _geofence_t
    lat, lon = a.home_lat, a.home_lon
    h = a.fence_half_deg
    pts = [G.Point(lat - h, lon - h), G.Point(lat + h, lon - h), G.Point(lat + h, lon + h), G.Point(lat - h, lon + h)]
    poly = G.Polygon(pts, G.FenceType.INCLUSION)
    step("uploading geofence")
    await d.geofence.upload_geofence(G.GeofenceData([poly], []))
    step("geofence uploaded")
    await d.param.set_param_int("FENCE_ENABLE", 1)
    home = await takeoff_to(d, 15.0)
    step("goto outside the fence")
    await d.action.goto_location(a.out_lat, a.out_lon, home.absolute_altitude_m + 15.0, 0.0)
    await d.wait_landed_disarmed(300)


async def goto(d, a):
    """goto.py: takeoff, goto_location to a point at home altitude + 20 m, hold there, land."""
    home = await takeoff_to(d, 10.0)
    step("goto", a.tgt_lat, a.tgt_lon)
    await d.action.goto_location(a.tgt_lat, a.tgt_lon, home.absolute_altitude_m + 20.0, 0.0)
    await asyncio.sleep(60 / a.speedup)
    print("mark: goto_end", flush=True)
    await d.action.land()
    await d.wait_landed_disarmed()


async def orbit(d, a):
    """do_orbit.py: takeoff, orbit a centre at a radius and speed, then return to launch."""
    home = await takeoff_to(d, 15.0)
    step("orbit")
    await d.action.do_orbit(a.radius, a.orbit_speed, _action_t.OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER,
                            a.tgt_lat, a.tgt_lon, home.absolute_altitude_m + 15.0)
    await asyncio.sleep(a.orbit_s / a.speedup)
    print("mark: orbit_end", flush=True)
    await d.action.return_to_launch()
    await d.wait_landed_disarmed(200)


async def offboard(d, a):
    """offboard_position_ned.py: takeoff, a first setpoint, offboard start, NED setpoints, stop, land."""
    O = _offboard_t
    await d.wait_ready()
    await d.action.arm()
    await d.action.takeoff()
    await d.first(d.telemetry, "in_air", lambda x: x, 30)
    await asyncio.sleep(5 / a.speedup)
    await d.offboard.set_position_ned(O.PositionNedYaw(0.0, 0.0, 0.0, 0.0))
    step("offboard start")
    await d.offboard.start()
    for n, e, dn in json.loads(a.points):
        await d.offboard.set_position_ned(O.PositionNedYaw(n, e, dn, 0.0))
        await asyncio.sleep(a.hold_s / a.speedup)
        print(f"mark: at {n} {e} {dn}", flush=True)
    await d.offboard.stop()
    await d.action.land()
    await d.wait_landed_disarmed()


async def manual_control(d, a):
    """manual_control.py: sticks centred before arming, arm, takeoff, position control, stick
    input forward for a while, centred, land."""
    await d.manual_control.set_manual_control_input(0.0, 0.0, 0.5, 0.0)
    await takeoff_to(d, 10.0)
    await d.manual_control.set_manual_control_input(0.0, 0.0, 0.5, 0.0)
    step("start position control")
    await d.manual_control.start_position_control()
    print("mark: sticks_forward", flush=True)
    end = time.time() + a.stick_s / a.speedup
    while time.time() < end:  # the example streams inputs at ≈ 10 Hz
        await d.manual_control.set_manual_control_input(0.5, 0.0, 0.5, 0.0)
        await asyncio.sleep(0.1)
    print("mark: sticks_centred", flush=True)
    end = time.time() + 10 / a.speedup
    while time.time() < end:
        await d.manual_control.set_manual_control_input(0.0, 0.0, 0.5, 0.0)
        await asyncio.sleep(0.1)
    await d.action.land()
    await d.wait_landed_disarmed()


def _name(x):
    """An enum value's name in both generations (3.x: Enum with __str__, 4.x: IntEnum)."""
    n = getattr(x, "name", None)
    return n if isinstance(n, str) else str(x)


async def telemetry(d, a):
    """telemetry.py: position, home, GPS info, flight mode, armed and in-air as the client reads
    them; printed as JSON for the test to compare with the truth."""
    await d.wait_ready()
    pos = await d.first(d.telemetry, "position", timeout=20)
    home = await d.first(d.telemetry, "home", timeout=20)
    gps = await d.first(d.telemetry, "gps_info", timeout=20)
    mode = await d.first(d.telemetry, "flight_mode", timeout=20)
    armed = await d.first(d.telemetry, "armed", timeout=20)
    in_air = await d.first(d.telemetry, "in_air", timeout=20)
    print("telemetry: " + json.dumps({"lat": pos.latitude_deg, "lon": pos.longitude_deg, "alt_amsl": pos.absolute_altitude_m,
                                      "alt_rel": pos.relative_altitude_m, "home_lat": home.latitude_deg, "home_lon": home.longitude_deg,
                                      "home_alt": home.absolute_altitude_m, "fix": _name(gps.fix_type), "sats": gps.num_satellites,
                                      "mode": _name(mode), "armed": armed, "in_air": in_air}), flush=True)


SCENARIOS = {f.__name__: f for f in (telemetry, takeoff_and_land, mission_rtl, mission_import, geofence, goto, orbit, offboard, manual_control)}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("scenario", choices=sorted(SCENARIOS))
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--grpc-port", type=int, default=50051)
    p.add_argument("--speedup", type=float, default=10.0)
    p.add_argument("--points", default="[]")
    p.add_argument("--plan", default="")
    p.add_argument("--home-lat", type=float, default=47.397742)
    p.add_argument("--home-lon", type=float, default=8.545594)
    p.add_argument("--fence-half-deg", type=float, default=0.0005)
    p.add_argument("--out-lat", type=float, default=0.0)
    p.add_argument("--out-lon", type=float, default=0.0)
    p.add_argument("--tgt-lat", type=float, default=0.0)
    p.add_argument("--tgt-lon", type=float, default=0.0)
    p.add_argument("--radius", type=float, default=15.0)
    p.add_argument("--orbit-speed", type=float, default=3.0)
    p.add_argument("--orbit-s", type=float, default=60.0)
    p.add_argument("--hold-s", type=float, default=15.0)
    p.add_argument("--stick-s", type=float, default=8.0)
    a = p.parse_args()
    global SPEEDUP
    SPEEDUP = a.speedup

    async def run():
        d = await Drone().connect(a.port, a.grpc_port)
        try:
            await SCENARIOS[a.scenario](d, a)
            step("done")
        finally:
            await d.close()

    rc = 0
    try:
        asyncio.run(run())
    except Exception as e:  # the client's own error is the failure message
        print(f"client error: {type(e).__name__}: {e}", flush=True)
        rc = 1
    # The 3.x binding's gRPC threads (and its mavsdk_server child) can keep the interpreter alive.
    sys.stdout.flush()
    os._exit(rc)


if __name__ == "__main__":
    main()
