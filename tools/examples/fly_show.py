#!/usr/bin/env python3
"""Upload a show (takeoff, loop, aileron roll, back, land) to `akrod --sim` and fly it.
Start the daemon first:  target/release/akrod --sim --speedup 5   (sends to udp 14550)"""
import math, time
from pymavlink import mavutil

m = mavutil.mavlink_connection("udpin:0.0.0.0:14550"); m.wait_heartbeat()
mav, R, M, N = mavutil.mavlink, 6, 2, float("nan")   # GLOBAL_RELATIVE_ALT_INT, MISSION frame
lat0, lon0 = 47.397742, 8.545594
ll = lambda n, e: (int((lat0 + n / 111320) * 1e7), int((lon0 + e / (111320 * math.cos(math.radians(lat0)))) * 1e7))
items = [(22, R, 0, 0, 0, 0, 0, 0, 110), (16, R, 0, 0, 0, N, *ll(200, 0), 110),
         (31000, M, 0, 1, 0, 0, 0, 0, 0), (31001, M, 0, 1, 1, 0, 0, 0, 0),   # LOOP, AILERON_ROLL right
         (16, R, 0, 0, 0, N, *ll(0, 0), 110), (21, R, 0, 0, 0, N, 0, 0, 0)]
m.mav.mission_count_send(1, 1, len(items), 0)
while (r := m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True)).get_type() != "MISSION_ACK":
    c, f, *p = items[r.seq]; m.mav.mission_item_int_send(1, 1, r.seq, f, c, 0, 1, *p, 0)
print("upload:", r.type)                                   # 0 = accepted, else see STATUSTEXT
m.set_mode("AUTO"); time.sleep(3)                           # let the EKF settle
m.arducopter_arm(); m.mav.command_long_send(1, 1, mav.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0)
while (e := m.recv_match(type=["MISSION_ITEM_REACHED", "STATUSTEXT"], blocking=True)):
    print(e.get_type(), getattr(e, "seq", getattr(e, "text", "")))
