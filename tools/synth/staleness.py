"""Is a committed controller file stale? Two questions, answered separately.

1. **Made from the current inputs?** Every file records `meta.inputs_sha256`: a SHA-256 over
   everything the synthesis reads (the design-plant parameters of params/akroheli.toml as loaded,
   the whole weight file as parsed, the control rate, and SYNTH_VERSION). Recomputing it needs no
   synthesis and no floating-point library, so it gives the same answer on every machine; a changed
   weight or plant parameter without a regeneration changes it.
2. **Does a regeneration give the same controllers?** The H∞ γ-iteration, the balancing and the
   reduction run through LAPACK/BLAS, whose last digits change with the CPU's vector kernels, and a
   state-space realisation is not unique anyway. So a regeneration is compared by what the loop
   sees: each controller's frequency response as the loop sees it, K·G with the sampled design
   plant, on a grid up to Nyquist (≤ 0.05 dB and 0.5°), the sampled closed-loop poles (2 %), the
   orders, γ (relative 1e-3) and every string. Not by matrix entries.

   Why K·G and not K alone: every controller drives one actuator; for the single-input loops K·G is
   K times a fixed plant, the same comparison. The yaw controller takes two errors (yaw angle and
   rate, thesis 7.4.4) of one kinematic chain; near γmin its response in the direction the plant
   cannot excite is ill-conditioned: between two OpenBLAS kernels of one machine its entries differ
   by up to 2.4 dB while K·G differs by 0.005 dB and the S/T peaks by 1e-4 dB.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import control as ct

from . import analysis, config

# Bump when a change of tools/synth alters the designs for the same inputs (the digest then says
# every committed file is stale until it is regenerated).
SYNTH_VERSION = 1

FR_TOL_DB = 0.05
FR_TOL_DEG = 0.5
LOOP_MIN_GAIN = 0.01  # |L| below which L is not compared (−40 dB)
# Closed-loop poles as continuous equivalents: 2 % of |s| is far below what moves a step response
# visibly, and far above what rounding does (yaw, the worst: 0.6 % between two machines).
POLE_RTOL = 0.02
POLE_ATOL = 1e-3  # rad/s, for poles at the origin (integrators)
GAMMA_RTOL = 1e-3


def inputs_digest(rate_hz: float, params_path: Path = config.DEFAULT_PARAMS, weights_path: Path = config.DEFAULT_WEIGHTS) -> str:
    """SHA-256 (hex) of the synthesis inputs for one control rate (see the module doc)."""
    params = config.load_params(params_path)  # only the keys the design plants use, validated
    weights = tomllib.loads(Path(weights_path).read_text())
    config.load_weights(weights_path)  # validated like a synthesis would
    canonical = json.dumps(
        {"synth_version": SYNTH_VERSION, "rate_hz": float(rate_hz), "params": params, "weights": weights},
        sort_keys=True, separators=(",", ":"), allow_nan=False,
    )
    return hashlib.sha256(canonical.encode()).hexdigest()


def digest_problems(committed_text: str, rate_hz: float, params_path: Path = config.DEFAULT_PARAMS,
                    weights_path: Path = config.DEFAULT_WEIGHTS) -> list[str]:
    """Empty when the committed file records the digest of the current inputs."""
    meta = tomllib.loads(committed_text).get("meta", {})
    recorded = meta.get("inputs_sha256")
    want = inputs_digest(rate_hz, params_path, weights_path)
    if recorded is None:
        return ["meta.inputs_sha256: missing (file written by an older tools.synth)"]
    if recorded != want:
        return [f"meta.inputs_sha256: {recorded} was made from other inputs than the current ones ({want})"]
    return []


def _mat(x) -> np.ndarray:
    return np.atleast_2d(np.asarray(x, dtype=float))


def _controller(t: dict, dt: float) -> ct.StateSpace:
    d = _mat(t["d"])
    if int(t["order"]) == 0:
        return ct.ss(np.zeros((0, 0)), np.zeros((0, d.shape[1])), np.zeros((d.shape[0], 0)), d, dt)
    return ct.ss(_mat(t["a"]), _mat(t["b"]), _mat(t["c"]), d, dt)


def _plant(t: dict, dt: float) -> ct.StateSpace:
    a, b, c = _mat(t["a"]), _mat(t["b"]), _mat(t["c"])
    return ct.sample_system(ct.ss(a, b, c, np.zeros((c.shape[0], b.shape[1]))), dt, method="zoh")


def loop_fr_problems(name: str, la: ct.StateSpace, lb: ct.StateSpace, dt: float) -> list[str]:
    """Frequency responses of two discrete loop gains L = K·G (one actuator: SISO) on a log grid up
    to 0.95 × Nyquist: |L| within FR_TOL_DB and its phase within FR_TOL_DEG wherever |L| ≥ −40 dB."""
    w = np.logspace(-3, math.log10(0.95 * math.pi / dt), 300)
    ha, hb = analysis.frequency_response(la, w).reshape(-1), analysis.frequency_response(lb, w).reshape(-1)
    out = []
    # Only where the loop has gain (|L| ≥ −40 dB): below, an error of 0.05 dB or 0.5° moves
    # S = 1/(1+L) by < 1e-4 and T = L/(1+L) is negligible itself (the last octave below Nyquist
    # of the 200 Hz yaw loop, far below −40 dB, differs by 0.12 dB between two machines).
    live = np.abs(hb) >= LOOP_MIN_GAIN
    ddb = np.where(live, np.abs(20 * np.log10(np.abs(ha) / np.abs(hb))), 0.0)
    ddeg = np.where(live, np.abs(np.degrees(np.angle(ha / hb))), 0.0)
    k = int(np.argmax(ddb))
    if ddb[k] > FR_TOL_DB:
        out.append(f"{name}: |K·G| differs by {ddb[k]:.4f} dB at {w[k]:.4g} rad/s (limit {FR_TOL_DB} dB)")
    k = int(np.argmax(ddeg))
    if ddeg[k] > FR_TOL_DEG:
        out.append(f"{name}: phase of K·G differs by {ddeg[k]:.3f} deg at {w[k]:.4g} rad/s (limit {FR_TOL_DEG} deg)")
    return out


def _s_plane(z: np.ndarray, dt: float) -> np.ndarray:
    """Continuous equivalent s = ln(z)/dt of discrete poles (a pole at z = 0 clipped to |z| = 1e-12)."""
    z = np.where(np.abs(z) < 1e-12, 1e-12, z).astype(complex)
    return np.log(z) / dt


def pole_problems(name: str, pa: np.ndarray, pb: np.ndarray, dt: float) -> list[str]:
    """Two discrete pole sets, compared as continuous equivalents s = ln(z)/dt, matched greedily
    (nearest first): every pair within POLE_RTOL·|s| + POLE_ATOL."""
    if len(pa) != len(pb):
        return [f"{name}: {len(pa)} closed-loop poles != {len(pb)}"]
    sa, left = _s_plane(np.asarray(pa), dt), list(_s_plane(np.asarray(pb), dt))
    out = []
    for p in sorted(sa, key=abs):
        k = int(np.argmin([abs(p - q) for q in left]))
        q = left.pop(k)
        if abs(p - q) > POLE_RTOL * abs(q) + POLE_ATOL:
            out.append(f"{name}: closed-loop pole {q:.4g} moved to {p:.4g} rad/s (limit {POLE_RTOL:.0%} + {POLE_ATOL:g} rad/s)")
    return out


def _closed_loop_poles(gd: ct.StateSpace, kd: ct.StateSpace) -> np.ndarray:
    acl, _, _ = analysis.discrete_closed_loop(gd, kd)
    return np.linalg.eigvals(acl)


def regeneration_problems(fresh_text: str, committed_text: str) -> list[str]:
    """Differences that matter between a regenerated and a committed controller file."""
    a, b = tomllib.loads(fresh_text), tomllib.loads(committed_text)
    out = []
    ma, mb = dict(a.get("meta", {})), dict(b.get("meta", {}))
    ma.pop("inputs_sha256", None), mb.pop("inputs_sha256", None)
    if ma != mb:
        keys = sorted(k for k in set(ma) | set(mb) if ma.get(k) != mb.get(k))
        out.append(f"meta: {', '.join(keys)} differ")
    dt = float(mb["dt_s"])
    la, lb = a.get("loops", {}), b.get("loops", {})
    if sorted(la) != sorted(lb):
        return out + [f"loops: {sorted(la)} != {sorted(lb)}"]
    for name in lb:
        ta, tb = la[name], lb[name]
        for k in ("description", "scheme", "inputs", "input_units", "outputs", "output_units", "frame", "order", "order_full"):
            if ta.get(k) != tb.get(k):
                out.append(f"{name}.{k}: {ta.get(k)!r} != {tb.get(k)!r}")
        for k in ("gamma", "gamma_min", "closed_loop_hinf_norm"):
            if not math.isclose(ta[k], tb[k], rel_tol=GAMMA_RTOL):
                out.append(f"{name}.{k}: {ta[k]!r} != {tb[k]!r} (relative limit {GAMMA_RTOL:g})")
        if ta.get("order") != tb.get("order"):
            continue
        ka, kb = _controller(ta, dt), _controller(tb, dt)
        ga, gb = _plant(ta["design_plant"], dt), _plant(tb["design_plant"], dt)
        out += loop_fr_problems(name, ct.series(ga, ka), ct.series(gb, kb), dt)
        out += pole_problems(name, _closed_loop_poles(ga, ka), _closed_loop_poles(gb, kb), dt)
    return out
