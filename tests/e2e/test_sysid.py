"""Identification flights against the real akrod (--sim --speedup 25) and the sysid tool (thesis ch. 5).

GIVEN the nominal airframe WHEN tools/sysid/fly.py flies hover chirps on each axis, forward and
sideways legs at 5/10/15 m/s (sideways 5/10) with roll/pitch chirps and steady legs, and
`python -m tools.sysid fit` identifies the daemon's tlog THEN the identifiable roll, pitch, yaw and
heave quantities are within 5 % of those computed from params/akroheli.toml, the k gains within
20 %, and the models explain ≥ 90 % of the variance (VAF) of a validation flight with another seed.
GIVEN a perturbed airframe (±30 %, `--plant-airframe`, the flight core keeps the nominal one)
THEN the tool finds the PERTURBED values within 5 % (it measures, it does not echo the defaults)."""
import argparse
import json
import re
import shutil
import sys
import tomllib
from pathlib import Path

import pytest

from conftest import REPO, Daemon

sys.path.insert(0, str(REPO))
from tools.sysid.__main__ import main as sysid_main  # noqa: E402
from tools.sysid.fly import add_arguments, run as fly_run  # noqa: E402
from tools.sysid.models import AXES  # noqa: E402

REFERENCE = REPO / "params" / "akroheli.toml"
# ±30 % on what the simulated plant flies, keeping every axis stable (Lp < −Aβ1s,
# Lp·Aβ1s + Lβ1s > 0, likewise pitch); Aβ1s and Bβ1c are the priors of the tool and stay.
PERTURB = {("roll", "lp"): 1.3, ("roll", "l_beta1s"): 1.3, ("roll", "a_dlat_star"): 0.7,
           ("pitch", "mq"): 1.3, ("pitch", "m_beta1c"): 1.3, ("pitch", "b_dlon_star"): 0.7,
           ("yaw", "b1"): 1.3, ("yaw", "b2"): 1.3, ("yaw", "b3"): 1.3, ("yaw", "a11"): 0.9,
           ("roll", "k_up"): 1.3, ("roll", "k_vp"): 0.7, ("pitch", "k_uq"): 0.7, ("pitch", "k_vq"): 1.3,
           # heave: the plant's thrust comes from blade-element theory (NOTES §1), so the heave
           # model is perturbed through the thrust lag τ and the collective gain K_col:
           ("rotor", "thrust_lag_s"): 1.3, ("rotor", "k_col_rad"): 0.8}


def _entries(text):
    sec, out = None, {}
    for line in text.splitlines():
        m = re.match(r"^\[(\w+)\]", line)
        if m:
            sec = m.group(1)
        m = re.match(r"^(\w+)(\s*)=\s*\{\s*value\s*=\s*([^,]+),", line)
        if m:
            out[(sec, m.group(1))] = line
    return out


def perturbed_airframe(path):
    """params/akroheli.toml with PERTURB applied; the heave entries (which the plant does not
    read) set to what the perturbed physics implies: Zaz = −1/τ, and Zw, Zδcol scale with 1/τ
    (the damping dT/dw and the static gain ∝ K_col are unchanged per unit of lag; eq. 4.92)."""
    raw = tomllib.loads(REFERENCE.read_text())
    val = {(s, k): e["value"] for s, t in raw.items() for k, e in t.items()}
    new = {key: val[key] * f for key, f in PERTURB.items()}
    lag = val[("rotor", "thrust_lag_s")] / new[("rotor", "thrust_lag_s")]       # τ/τ'
    kcol = new[("rotor", "k_col_rad")] / val[("rotor", "k_col_rad")]
    new[("heave", "zaz")] = val[("heave", "zaz")] * lag
    new[("heave", "zw")] = val[("heave", "zw")] * lag
    new[("heave", "zdcol")] = val[("heave", "zdcol")] * lag * kcol
    text = REFERENCE.read_text()
    lines = _entries(text)
    for key, v in new.items():
        old = lines[key]
        text = text.replace(old, re.sub(r"value\s*=\s*[^,]+,", f"value = {v:.6g},", old, count=1))
    path.write_text(text)
    return {sec: {k: new.get((sec, k), val[(sec, k)]) for k in t} for sec, t in raw.items()}


FLY_SPEEDUP = 25


def fly(tmp, name, seed, fly_args, extra=()):
    state = tmp / name
    # A bounded speedup, not 0: as fast as possible is ≈ 100× here (≈ 6000 datagrams/s), more than
    # a Python client on a loaded core reads, and a lost "ident: done" STATUSTEXT fails the flight.
    d = Daemon(state, speedup=FLY_SPEEDUP, extra=["--seed", str(seed), *extra]).start()
    try:
        ap = argparse.ArgumentParser()
        add_arguments(ap)
        rc = fly_run(ap.parse_args(["--connect", f"udpout:127.0.0.1:{d.port}", "--timeout", "600", *fly_args]))
    finally:
        d.stop()
    assert rc == 0, f"identification flight {name} failed"
    logs = sorted((state / "logs").glob("*.tlog"))
    assert logs, "daemon wrote no tlog"
    out = tmp / f"{name}.tlog"
    shutil.copy(logs[-1], out)
    return out


def expected(phys, axis):
    m = AXES[axis]
    return {k: v for k, (v, _) in m.quantities(m.theta_from_phys({k: phys[m.section][k] for k in m.phys_names})).items()}


def fit(tlog, out, *extra):
    assert sysid_main(["fit", str(tlog), "--out", str(out), *extra]) == 0
    return json.loads((out / "results.json").read_text())


def check_axes(res, phys, tol, label):
    """Every identifiable quantity of every axis within tol of the model computed from phys."""
    report, bad = [], []
    for axis in ("roll", "pitch", "yaw", "heave"):
        assert axis in res["axes"], f"{label}: {axis} not identified: {res['not_identified']}"
        exp = expected(phys, axis)
        for q in res["axes"][axis]["quantities"]:
            if q["key"] not in exp:
                continue
            err = q["value"] / exp[q["key"]] - 1
            report.append(f"{label} {axis}.{q['key']}: {q['value']:.5g} ± {q['ci95']:.2g} vs {exp[q['key']]:.5g} ({100 * err:+.2f} %)")
            if abs(err) > tol:
                bad.append(report[-1])
    print("\n".join(report))
    assert not bad, bad


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sysid")
    airframe = tmp / "perturbed.toml"
    perturbed = perturbed_airframe(airframe)
    full = ["--t1", "15", "--speeds", "5", "10", "15", "--sideways-speeds", "5", "10"]   # the defaults
    return {
        "tmp": tmp,
        "nominal": fly(tmp, "nominal", 1, full),
        "validation": fly(tmp, "validation", 7, ["--t1", "10", "--speeds", "--sideways-speeds", "--no-backward"]),
        "perturbed": fly(tmp, "perturbed", 3, ["--t1", "15", "--speeds", "5", "10", "--sideways-speeds", "5", "10", "--no-backward"],
                         ["--plant-airframe", str(airframe)]),
        "perturbed_phys": perturbed,
        "airframe": airframe,
    }


@pytest.fixture(scope="module")
def nominal_fit(flights):
    return fit(flights["nominal"], flights["tmp"] / "fit_nominal", "--validate", str(flights["validation"]))


@pytest.mark.timeout(1200)
def test_nominal_airframe_within_5_percent(nominal_fit):
    ref = tomllib.loads(REFERENCE.read_text())
    phys = {s: {k: e["value"] for k, e in t.items()} for s, t in ref.items()}
    check_axes(nominal_fit, phys, 0.05, "nominal")
    for axis, a in nominal_fit["axes"].items():
        print(f"nominal {axis}: fit VAF {a['vaf_percent']}, delay {1e3 * a['delay_s']:.1f} ms")
        assert min(a["vaf_percent"]) >= 90.0


def test_nominal_velocity_gains_within_20_percent(nominal_fit):
    gains = {g["key"]: g for g in nominal_fit["velocity_gains"]}
    assert set(gains) == {"k_up", "k_vp", "k_uq", "k_vq"}, nominal_fit["not_identified"]
    for axis in ("roll", "pitch"):      # forward 5/10/15 and sideways 5/10 m/s legs, all flown
        assert len(nominal_fit["gain_points"][axis]) == 5, nominal_fit["gain_points"][axis]
    for k, g in gains.items():
        print(f"nominal {k}: {g['value']:.4f} ± {g['ci95']:.4f} vs {g['reference']} ({100 * (g['value'] / g['reference'] - 1):+.1f} %)")
        assert g["value"] == pytest.approx(g["reference"], rel=0.2)


def test_validation_flight_vaf_at_least_90_percent(nominal_fit):
    val = nominal_fit["validation"]
    for axis in ("roll", "pitch", "yaw", "heave"):
        assert val.get(axis), f"no {axis} hover chirp in the validation flight"
        for item in val[axis]:
            print(f"validation {axis}: VAF {item['vaf_percent']:.1f} % on {item['segment']}")
            assert item["vaf_percent"] >= 90.0


def test_tilt_law_and_outputs(nominal_fit, flights):
    out = flights["tmp"] / "fit_nominal"
    tilt = {t["key"]: t for t in nominal_fit["tilt"]}
    assert set(tilt) == {"c1_fwd", "c2_fwd", "c1_bwd", "c2_bwd", "c1_swd", "c2_swd"}, nominal_fit["not_identified"]
    for key in ("fwd", "bwd", "swd"):      # the tilt at 10 m/s (drag model: within 10 %, NOTES §1)
        a = tilt[f"c1_{key}"]["value"] * 10 + tilt[f"c2_{key}"]["value"] * 100
        r = tilt[f"c1_{key}"]["reference"] * 10 + tilt[f"c2_{key}"]["reference"] * 100
        print(f"nominal tilt {key} at 10 m/s: {a:.4f} rad vs {r:.4f} ({100 * (a / r - 1):+.1f} %)")
        assert a == pytest.approx(r, rel=0.15)
    for name in ("fit_roll", "fit_pitch", "fit_yaw", "fit_heave", "singular_values", "velocity_gains", "tilt_law"):
        assert (out / f"{name}.png").stat().st_size > 20_000 and (out / f"{name}.svg").exists()
    # the identified airframe flies: akrod's own (Rust) loader accepts the written file
    d = Daemon(flights["tmp"] / "reload", speedup=0, extra=["--plant-airframe", str(out / "identified.toml")]).start()
    try:
        assert d.alive()
    finally:
        d.stop()


@pytest.mark.timeout(1200)
def test_perturbed_airframe_identified_to_perturbed_values(flights):
    res = fit(flights["perturbed"], flights["tmp"] / "fit_perturbed")     # nominal reference file
    phys = flights["perturbed_phys"]
    check_axes(res, phys, 0.05, "perturbed")
    nominal = tomllib.loads(REFERENCE.read_text())
    for axis, keys in (("roll", ("lp", "l_beta1s", "a_dlat_star")), ("pitch", ("mq", "m_beta1c", "b_dlon_star")),
                       ("heave", ("zw", "zaz", "zdcol"))):
        got = {p["key"]: p["value"] for p in res["axes"][axis]["physical"]}
        for k in keys:
            print(f"perturbed {axis}.{k}: {got[k]:.5g} vs perturbed {phys[axis][k]:.5g} (nominal {nominal[axis][k]['value']})")
            assert got[k] == pytest.approx(phys[axis][k], rel=0.05)
            assert abs(got[k] / nominal[axis][k]["value"] - 1) > 0.15     # not the defaults
    gains = {g["key"]: g["value"] for g in res["velocity_gains"]}
    for sec, k in (("roll", "k_up"), ("roll", "k_vp"), ("pitch", "k_uq"), ("pitch", "k_vq")):
        print(f"perturbed {k}: {gains[k]:.4f} vs {phys[sec][k]:.4f}")
        assert gains[k] == pytest.approx(phys[sec][k], rel=0.2)
