"""Loop analysis: sensitivities, margins, discrete closed loop, step response.

Every loop has one actuator, so the loop is broken at the plant input: Lu = K·G (1×1, with K of
size 1×ny and G of size ny×1). For the SISO loops Lu equals the output loop gain Le, so
Su = Se = 1/(1+L) and Tu = Te = L/(1+L).
"""

from __future__ import annotations

import math

import numpy as np
import control as ct


def loop_gain(G: ct.StateSpace, K: ct.StateSpace) -> ct.StateSpace:
    """L = K·G at the plant input (K acts on e = r − y, negative feedback)."""
    return ct.series(G, K)


def freq_grid(dt: float | None, n: int = 4000) -> np.ndarray:
    hi = 1e3 if dt is None else math.pi / dt * 0.9999
    return np.logspace(-4, math.log10(hi), n)


def frequency_response(sys: ct.StateSpace, w: np.ndarray) -> np.ndarray:
    """C (λI − A)⁻¹ B + D at λ = jω (continuous) or e^{jωdt} (discrete), shape (p, m, len(w)).
    Batched LAPACK solves: python-control's per-point evaluation is ~100x slower here."""
    w = np.asarray(w, dtype=float)
    lam = np.exp(1j * w * sys.dt) if sys.isdtime(strict=True) else 1j * w
    p, m = sys.noutputs, sys.ninputs
    if sys.nstates == 0:
        return np.repeat(np.asarray(sys.D, dtype=complex)[:, :, None], len(w), axis=2)
    n = sys.nstates
    M = lam[:, None, None] * np.eye(n)[None, :, :] - sys.A[None, :, :]
    X = np.linalg.solve(M, np.broadcast_to(sys.B.astype(complex), (len(w), n, m)))
    H = np.einsum("pn,knm->pmk", sys.C, X) + sys.D[:, :, None]
    return H.reshape(p, m, len(w))


def response(L: ct.StateSpace, w: np.ndarray) -> np.ndarray:
    """Frequency response of a SISO system."""
    return frequency_response(ct.ss(L), w).reshape(-1)


def peaks_db(L: ct.StateSpace, dt: float | None = None) -> tuple[float, float]:
    """(max |S| dB, max |T| dB) over frequency (up to Nyquist for discrete loops)."""
    w = freq_grid(dt)
    lw = response(L, w)
    s, t = 1.0 / (1.0 + lw), lw / (1.0 + lw)
    # refine around the peaks
    out = []
    for f in (s, t):
        k = int(np.argmax(np.abs(f)))
        lo, hi = w[max(k - 1, 0)], w[min(k + 1, len(w) - 1)]
        wf = np.linspace(lo, hi, 400)
        lf = response(L, wf)
        ff = 1.0 / (1.0 + lf) if f is s else lf / (1.0 + lf)
        out.append(20.0 * math.log10(max(np.max(np.abs(ff)), np.max(np.abs(f)))))
    return out[0], out[1]


def margins(L: ct.StateSpace, dt: float | None = None) -> dict:
    """Classical margins of the SISO loop L on a dense grid (up to Nyquist when discrete): gain
    margin (dB, inf if the phase never reaches −180°), phase margin (deg, smallest over all gain
    crossovers), the gain crossover frequency (highest 0 dB crossing), the phase crossover and
    the stability margin min|1 + L|."""
    w = freq_grid(dt, 40000)
    lw = response(L, w)
    mag = np.abs(lw)
    ph = np.degrees(np.unwrap(np.angle(lw)))
    pm, wgc = math.inf, math.nan
    for k in np.nonzero((mag[:-1] - 1.0) * (mag[1:] - 1.0) <= 0.0)[0]:
        f = math.log(mag[k]) / (math.log(mag[k]) - math.log(mag[k + 1])) if mag[k] != mag[k + 1] else 0.0
        phase = ph[k] + f * (ph[k + 1] - ph[k])
        margin = (phase + 180.0) % 360.0
        margin = margin - 360.0 if margin > 180.0 else margin
        pm = min(pm, margin)
        wgc = float(w[k] * (w[k + 1] / w[k]) ** f)
    gm, wpc = math.inf, math.inf
    shifted = (ph + 180.0) / 360.0
    for k in np.nonzero(np.floor(shifted[:-1]) != np.floor(shifted[1:]))[0]:
        level = 360.0 * max(math.floor(shifted[k]), math.floor(shifted[k + 1])) - 180.0
        f = (level - ph[k]) / (ph[k + 1] - ph[k])
        m = mag[k] * (mag[k + 1] / mag[k]) ** f
        g = -20.0 * math.log10(m)
        if abs(g) < abs(gm):
            gm, wpc = g, float(w[k] * (w[k + 1] / w[k]) ** f)
    return {
        "gain_margin_db": float(gm),
        "phase_margin_deg": float(pm),
        "crossover_rad_s": wgc,
        "phase_crossover_rad_s": wpc,
        "stability_margin": float(np.min(np.abs(1.0 + lw))),
    }


def gain_crossover(L: ct.StateSpace) -> float:
    """Highest frequency where |L| crosses 1 (continuous loop)."""
    w = np.logspace(-4, 4, 20000)
    mag = np.abs(response(L, w))
    idx = np.nonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0))[0]
    if len(idx) == 0:
        raise ValueError("loop gain never crosses 0 dB")
    k = idx[-1]
    # log-interpolate
    f = math.log(mag[k]) / (math.log(mag[k]) - math.log(mag[k + 1]))
    return float(w[k] * (w[k + 1] / w[k]) ** f)


def discrete_closed_loop(Gd: ct.StateSpace, Kd: ct.StateSpace) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Acl, Bcl, c1) of the sampled loop with reference r on the first error channel:
    e = E·r − y, u = Cc·xc + Dc·e, state [xp, xc]; c1 picks the first plant output. The same
    recursion the Rust check runs (akro-control src/closed_loop.rs, tests/shipped_controllers.rs)."""
    Ap, Bp, Cp = Gd.A, Gd.B, Gd.C
    Ac, Bc, Cc, Dc = Kd.A, Kd.B, Kd.C, Kd.D
    ny = Cp.shape[0]
    E = np.zeros((ny, 1))
    E[0, 0] = 1.0
    n_p, n_c = Ap.shape[0], Ac.shape[0]
    Acl = np.block([[Ap - Bp @ Dc @ Cp, Bp @ Cc], [-Bc @ Cp, Ac]])
    Bcl = np.vstack([Bp @ Dc @ E, Bc @ E])
    c1 = np.hstack([Cp[0:1, :], np.zeros((1, n_c))])
    assert Acl.shape == (n_p + n_c, n_p + n_c)
    return Acl, Bcl, c1


def step(Gd: ct.StateSpace, Kd: ct.StateSpace, dt: float, crossover_rad_s: float, n_samples: int) -> dict:
    """Unit step of the reference of the first error channel; y is the first plant output,
    sampled before each update. Rise time 10-90 % of the final value with linear interpolation
    between samples; overshoot over the window relative to the final value (the DC gain)."""
    Acl, Bcl, c1 = discrete_closed_loop(Gd, Kd)
    n = Acl.shape[0]
    y_final = float((c1 @ np.linalg.solve(np.eye(n) - Acl, Bcl))[0, 0])
    horizon_s = 12.0 / crossover_rad_s
    stride = max(1, math.ceil(horizon_s / dt / n_samples))
    n_sim = n_samples * stride
    x = np.zeros((n, 1))
    y = np.empty(n_sim)
    for k in range(n_sim):
        y[k] = float((c1 @ x)[0, 0])
        x = Acl @ x + Bcl
    return {
        "y_final": y_final,
        "rise_time_s": rise_time(y, y_final, dt),
        "overshoot_pct": max(0.0, (float(np.max(y)) - y_final) / abs(y_final) * 100.0),
        "stride": stride,
        "n_sim": n_sim,
        "samples": [float(v) for v in y[::stride]],
    }


def rise_time(y: np.ndarray, y_final: float, dt: float) -> float:
    def crossing(level: float) -> float:
        for k in range(1, len(y)):
            if (y[k] - level) * np.sign(y_final) >= 0.0:
                f = (level - y[k - 1]) / (y[k] - y[k - 1])
                return (k - 1 + f) * dt
        return math.nan
    return crossing(0.9 * y_final) - crossing(0.1 * y_final)
