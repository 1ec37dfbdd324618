"""The flight programme's mission (no daemon needed): items, legs, headings, lengths."""
import argparse
import math

import pytest

from tools.sysid.fly import LAT0, add_arguments, plan


def args(*argv):
    ap = argparse.ArgumentParser()
    add_arguments(ap)
    return ap.parse_args(["--connect", "udpin:0.0.0.0:14550", *argv])


def north_m(lat_e7):
    return (lat_e7 * 1e-7 - LAT0) * 111320.0


def test_default_programme():
    a = args()
    items, legs = plan(a)
    assert items[0][0] == 22 and items[0][5] == a.alt                 # takeoff
    assert items[1][0] == 19 and legs[1] == ("hover", 0.0, ["roll", "pitch", "yaw", "heave"])
    assert items[1][2][0] >= 4 * (2 * a.t1)                            # the hover holds all 4 sweeps
    assert items[-1][0] == 21                                          # land
    kinds = [(k, s) for k, s, _ in legs.values() if k != "hover"]
    assert kinds == [("forward", 5.0), ("forward", 10.0), ("forward", 15.0), ("sideways", 5.0),
                     ("sideways", 10.0), ("backward", 5.0), ("backward", 10.0), ("backward", 15.0)]
    north, prev = 0.0, 0.0
    for seq, (kind, speed, axes) in legs.items():
        if kind == "hover":
            continue
        cmd, _, p, lat, _, _ = items[seq]
        assert cmd == 16 and items[seq - 1][0] == 178 and items[seq - 1][2][1] == speed
        north = north_m(lat)
        track = 0.0 if north > prev else 180.0
        rel = {"forward": 0.0, "sideways": 90.0, "backward": 180.0}[kind]
        assert p[3] == pytest.approx((track + rel) % 360.0)
        # long enough for acceleration, steady flight and the chirps of the leg
        assert abs(north - prev) >= speed * (len(axes) * 2 * a.t1 + 20.0)
        assert axes == ([] if kind == "backward" else ["roll", "pitch"])
        prev = north
    lats = [it[3] for it in items if it[0] == 16]
    assert all(abs(north_m(x) - north_m(y)) > 1.0 for x, y in zip(lats, lats[1:])), "zero-length leg"


def test_hover_only_programme():
    items, legs = plan(args("--speeds", "--sideways-speeds", "--no-backward", "--hover-axes", "yaw"))
    assert [it[0] for it in items] == [22, 19, 178, 21]
    assert list(legs.values()) == [("hover", 0.0, ["yaw"])]


def test_bad_axis_is_refused():
    with pytest.raises(SystemExit):
        args("--hover-axes", "tail")
