"""The weighting functions of thesis ch. 7, with the reading chosen for each mangled formula.

The PDF extraction lost the fraction bars; the readings below are the ones whose bounds reproduce
the thesis's published peaks (Table 7.1, 7.4.4; see README.md and report/report.md):

- `lead_lag(ω, M, B) = (s + ω/M) / (B·s + ω)`: DC gain 1/M, high-frequency gain 1/B, used as
  the factors of Wν (eq. 7.37), Wr (eqs. 7.38, 7.44), Wy of the heave loop (eq. 7.60) and Wu
  (eq. 7.61, with ω = ωu, M = Mu, B = Bu).
- `performance(ω, M, A) = (s/M + ω) / (s + ω·A)`: DC gain 1/A, high-frequency gain 1/M, the
  heave sensitivity weight We (eq. 7.59).
- `relative(k, ωn, Z, P) = k·Π(s + ωn·10^Zi) / Π(s + ωn·10^Pi)`: Wū (eq. 7.51) and Wy (eq. 7.53)
  of the attitude loops; for Wū the gain is kū = 10^(ΣP − ΣZ − T̂/20) (eq. 7.52) with T̂ the
  largest admissible complementary sensitivity **in dB**, so that 1/Wū(0) = T̂ dB.
"""

from __future__ import annotations

import numpy as np
import control as ct


def lead_lag(omega: float, m: float, b: float) -> ct.TransferFunction:
    return ct.tf([1.0, omega / m], [b, omega])


def performance(omega: float, m: float, a: float) -> ct.TransferFunction:
    return ct.tf([1.0 / m, omega], [1.0, omega * a])


def relative(k: float, omega_n: float, zeros_exp: list[float], poles_exp: list[float]) -> ct.TransferFunction:
    num = np.array([k])
    for z in zeros_exp:
        num = np.polymul(num, [1.0, omega_n * 10.0 ** z])
    den = np.array([1.0])
    for p in poles_exp:
        den = np.polymul(den, [1.0, omega_n * 10.0 ** p])
    return ct.tf(num, den)


def k_ubar(t_hat_db: float, zeros_exp: list[float], poles_exp: list[float]) -> float:
    """Static gain of Wū (eq. 7.52)."""
    return 10.0 ** (sum(poles_exp) - sum(zeros_exp) - t_hat_db / 20.0)


def product(factors: list[ct.TransferFunction]) -> ct.TransferFunction:
    out = ct.tf([1.0], [1.0])
    for f in factors:
        out = out * f
    return out
