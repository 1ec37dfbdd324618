"""MAVSDK-Python (v4, the native binding): connect, arm as soon as global and home position are
OK, upload a mission, arm, start, the mission finishes; action.takeoff (its default 2.5 m) / land
work."""
import asyncio
import subprocess

import pytest

from conftest import AKROD_BIN, free_port, start_akrod

pytest.importorskip("mavsdk")
from mavsdk import ComponentType, Configuration  # noqa: E402
from mavsdk.asyncio.mavsdk import Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.mission.mission import MissionAsync, MissionItem, MissionPlan  # noqa: E402
from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync  # noqa: E402

HOME = (47.397742, 8.545594)


def start(tmp_path, port):
    return start_akrod([AKROD_BIN, "--sim", "--gcs", f"udpout:127.0.0.1:{port}", "--speedup", "10", "--state-dir", str(tmp_path / "state")])


def item(lat, lon, alt):
    return MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=alt, speed_m_s=5.0, is_fly_through=True)


class Latest:
    """Background subscriptions keeping the latest value of each stream (MAVSDK calls back on
    updates; a subscription opened late can miss the one that matters)."""

    def __init__(self, **gens):
        self.v = {}
        self.tasks = [asyncio.ensure_future(self._run(k, g)) for k, g in gens.items()]

    async def _run(self, k, g):
        async for x in g:
            self.v[k] = x

    async def wait(self, k, pred, timeout):
        async def go():
            while not (k in self.v and pred(self.v[k])):
                await asyncio.sleep(0.05)
            return self.v[k]
        try:
            return await asyncio.wait_for(go(), timeout)
        except asyncio.TimeoutError:
            raise AssertionError(f"{k}: last {self.v.get(k)!r}; all: { {n: str(x)[:80] for n, x in self.v.items()} }")

    def stop(self):
        for t in self.tasks:
            t.cancel()


async def first(gen, pred, timeout):
    async def go():
        async for x in gen:
            if pred(x):
                return x
    return await asyncio.wait_for(go(), timeout)


@pytest.mark.timeout(60)
def test_mavsdk_mission_and_actions(tmp_path):
    port = free_port()
    d = start(tmp_path, port)

    async def scenario():
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(config) as sdk:
            await sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
            system = await sdk.first_autopilot(timeout_s=10.0)
            assert system is not None
            tel, action, mission = TelemetryAsync(system), ActionAsync(system), MissionAsync(system)
            latest = Latest(armed=tel.subscribe_armed(), in_air=tel.subscribe_in_air(), pos=tel.subscribe_position(), health=tel.subscribe_health(),
                            progress=mission.subscribe_mission_progress())
            # What the MAVSDK examples wait for before arming (not is_armable): the arm must
            # succeed at that instant (the GPS bit and HOME_POSITION wait for the settled EKF).
            h = await latest.wait("health", lambda h: h.is_global_position_ok and h.is_home_position_ok, 30)
            await action.arm()
            assert h.is_gyrometer_calibration_ok and h.is_accelerometer_calibration_ok and h.is_magnetometer_calibration_ok
            assert h.is_local_position_ok
            await action.disarm()
            await latest.wait("armed", lambda a: not a, 10)
            plan = MissionPlan([item(HOME[0] + 0.0009, HOME[1], 20.0), item(HOME[0] + 0.0009, HOME[1] + 0.0013, 20.0)])
            await mission.upload_mission(plan)
            # The mission from the ground (the implicit takeoff of akro_traj::compile_mission, as
            # PX4 does), then land.
            await action.arm()
            await mission.start_mission()
            await latest.wait("progress", lambda p: p.total > 0 and p.current == p.total, 30)
            await action.land()
            await latest.wait("in_air", lambda a: not a, 30)
            await latest.wait("armed", lambda a: not a, 30)
            # action.takeoff / land.
            await latest.wait("health", lambda h: h.is_armable, 20)
            await action.arm()
            # MAVSDK sends NAV_TAKEOFF with p7 above MSL (PX4 semantics); its default 2.5 m is
            # below the 3 m floor: accepted, climbs to 3 m (with a STATUSTEXT).
            await action.takeoff()
            p = await latest.wait("pos", lambda p: p.relative_altitude_m > 2.6, 25)
            await asyncio.sleep(1.0)
            assert latest.v["pos"].relative_altitude_m < 3.8, latest.v["pos"]
            await action.land()
            await latest.wait("in_air", lambda a: not a, 30)
            await latest.wait("armed", lambda a: not a, 30)
            latest.stop()

    try:
        asyncio.run(scenario())
    finally:
        d.terminate()
        d.wait(timeout=10)
        print("".join(d.log[-40:]))
