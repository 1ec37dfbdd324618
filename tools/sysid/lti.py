"""Simulation of a continuous LTI SISO model from a sampled input, as the data were recorded:
the input is held over each control tick (zero-order hold) and reaches the plant after a
transport delay τ (servo + loop), which need not be a whole number of ticks; the output is either
the sample at the tick or, like the simulated IMU (delta-angle / delta-velocity), the mean over the
preceding tick. The exact discretisation uses the block-exponential of Van Loan."""
import numpy as np
from scipy.linalg import expm
from scipy.signal import lfilter, ss2tf

OUTPUT_MODES = ("mean", "point")


def _phi_gamma(a, b, h):
    """e^{Ah} and ∫_0^h e^{As} ds · B."""
    n = a.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[:n, :n], m[:n, n] = a * h, b * h
    e = expm(m)
    return e[:n, :n], e[:n, n]


def discretise(a, b, c, dt_s, delay_s, output="mean"):
    """Discrete model y[k] = Σ_j h_j(z) u[k - j]: returns a list of (num, den, shift) terms.

    With τ = d·T + ε (0 ≤ ε < T) the input u[k] acts on [kT + τ, (k+1)T + τ), so over the step
    from kT to (k+1)T the state sees u[k-d-1] for ε and u[k-d] for T - ε:
        x[k+1] = Φ x[k] + Γ1 u[k-d-1] + Γ0 u[k-d].
    For the mean output the model is augmented by z' = C x over one step."""
    a, b, c = (np.atleast_2d(np.asarray(a, float)), np.asarray(b, float).ravel(), np.asarray(c, float).ravel())
    if not delay_s >= 0.0:
        raise ValueError(f"delay {delay_s} s must be >= 0")
    n = a.shape[0]
    d = int(np.floor(delay_s / dt_s + 1e-12))
    eps = delay_s - d * dt_s
    if output == "mean":
        aa = np.zeros((n + 1, n + 1))
        aa[:n, :n], aa[n, :n] = a, c
        bb = np.concatenate([b, [0.0]])
    elif output == "point":
        aa, bb = a, b
    else:
        raise ValueError(f"output mode {output!r}, expected one of {OUTPUT_MODES}")
    phi, g_late = _phi_gamma(aa, bb, dt_s - eps)      # from the switch instant to the end of the step
    phi_eps, g_early = _phi_gamma(aa, bb, eps)
    phi_full = phi @ phi_eps
    gamma0 = g_late
    gamma1 = phi @ g_early
    if output == "point":
        terms = []
        for g, sh in ((gamma0, d), (gamma1, d + 1)):
            num, den = ss2tf(phi_full, g.reshape(-1, 1), c.reshape(1, -1), np.zeros((1, 1)))
            terms.append((num[0], den, sh))
        return terms
    # mean over the step from x[k] (the z entry restarts at 0 each step): y[k+1] = Cm x[k] + D u
    cm = phi_full[n, :n] / dt_s
    terms = []
    for g, sh in ((gamma0, d), (gamma1, d + 1)):
        num, den = ss2tf(phi_full[:n, :n], g[:n].reshape(-1, 1), cm.reshape(1, -1), np.array([[g[n] / dt_s]]))
        terms.append((num[0], den, sh + 1))         # y[k] is the mean over (k-1, k]
    return terms


def simulate(terms, u):
    """Response of the discretised model to u (zero initial state, u = 0 before the first sample)."""
    u = np.asarray(u, float)
    y = np.zeros_like(u)
    for num, den, sh in terms:
        if sh >= len(u):
            continue
        part = lfilter(num, den, u)
        y[sh:] += part[: len(u) - sh]
    return y


def tf_to_ss(num, den):
    """Observable canonical realisation (C = [1 0 ... 0]) of a strictly proper num/den."""
    den = np.asarray(den, float)
    num = np.atleast_1d(np.asarray(num, float)) / den[0]
    den = den / den[0]
    n = len(den) - 1
    num = np.concatenate([np.zeros(n - len(num)), num]) if len(num) < n else num[-n:]
    a = np.zeros((n, n))
    a[:, 0] = -den[1:]
    a[: n - 1, 1:] = np.eye(n - 1)
    return a, num.copy(), np.eye(1, n).ravel()
