"""H-infinity synthesis with SLICOT (slycot.sb10fd, Glover-Doyle formulas) and a γ bisection.

SB10AD (γ-iteration inside SLICOT) is not used: for the attitude plants, whose weights span eight
decades (Wū poles at ~2·10⁴ rad/s, Wy poles at ~10⁻³ rad/s), its admissibility test rejects every
γ below ≈ 67 although SB10FD returns admissible controllers with closed-loop norms below 1 there.
The bisection below declares a γ feasible when SB10FD succeeds and the closed loop is internally
stable; the shipped controller is computed at `gamma_factor`·γmin (slightly sub-optimal, because
the optimal controller is ill-conditioned), and its closed-loop H∞ norm is verified.
"""

from __future__ import annotations

import numpy as np
import control as ct
import slycot

from .errors import SynthError


def _rank(m: np.ndarray, tol: float = 1e-10) -> int:
    if m.size == 0:
        return 0
    s = np.linalg.svd(m, compute_uv=False)
    return int(np.sum(s > tol * max(1.0, s[0])))


def _pbh_ok(a: np.ndarray, b: np.ndarray, stabilizable: bool) -> bool:
    """PBH test: every eigenvalue with Re ≥ 0 is controllable from b (or observable, transposed)."""
    n = a.shape[0]
    for lam in np.linalg.eigvals(a):
        if lam.real < -1e-9:
            continue
        m = np.hstack([a - lam * np.eye(n), b]) if stabilizable else np.vstack([a - lam * np.eye(n), b])
        if _rank(m, 1e-9) < n:
            return False
    return True


def check_assumptions(loop: str, P: ct.StateSpace, nmeas: int, ncon: int) -> None:
    """The standard H∞ assumptions (A1), (A2); violations are named, not left to SLICOT."""
    n_w = P.ninputs - ncon
    n_z = P.noutputs - nmeas
    B2, C2 = P.B[:, n_w:], P.C[n_z:, :]
    D12, D21 = P.D[:n_z, n_w:], P.D[n_z:, :n_w]
    if not _pbh_ok(P.A, B2, True):
        raise SynthError(loop, "infeasible: the plant is not stabilisable from the control input (check the input gain parameters)")
    if not _pbh_ok(P.A.T, C2.T, True):
        raise SynthError(loop, "infeasible: the plant is not detectable from the measurements")
    if _rank(D12) < ncon:
        raise SynthError(loop, "infeasible: D12 lacks full column rank (the control weight must have a non-zero feed-through)")
    if _rank(D21) < nmeas:
        raise SynthError(loop, "infeasible: D21 lacks full row rank (the measurement/reference weight must have a non-zero feed-through)")


def _try(P: ct.StateSpace, gamma: float, nmeas: int, ncon: int):
    try:
        ak, bk, ck, dk, _rcond = slycot.sb10fd(P.nstates, P.ninputs, P.noutputs, ncon, nmeas, gamma, P.A, P.B, P.C, P.D)
    except (ValueError, ArithmeticError, slycot.exceptions.SlycotError):
        return None
    K = ct.ss(ak, bk, ck, dk)
    CL = P.lft(K, ny=nmeas, nu=ncon)
    if CL.nstates and np.max(np.linalg.eigvals(CL.A).real) >= 0.0:
        return None
    return K, CL


def synthesise(loop: str, P: ct.StateSpace, nmeas: int, ncon: int, gamma_factor: float, gamma_max: float,
               lo: float = 1e-3, hi: float = 1e4, iters: int = 60):
    """Returns (K, gamma_min, gamma_used, closed-loop H∞ norm). K maps the measurements e to u."""
    check_assumptions(loop, P, nmeas, ncon)
    if _try(P, hi, nmeas, ncon) is None:
        raise SynthError(loop, f"infeasible: no stabilising H∞ controller exists even for γ = {hi:g}")
    for _ in range(iters):
        mid = np.sqrt(lo * hi)
        if _try(P, mid, nmeas, ncon) is None:
            lo = mid
        else:
            hi = mid
        if hi / lo < 1.0 + 1e-5:
            break
    gamma_min = hi
    if gamma_min > gamma_max:
        raise SynthError(loop, f"infeasible weights: the smallest achievable γ is {gamma_min:.3f} > gamma_max = {gamma_max:g}, "
                               "the weights' bounds cannot be met")
    gamma = gamma_factor * gamma_min
    res = _try(P, gamma, nmeas, ncon)
    if res is None:
        raise SynthError(loop, f"numerical failure: SB10FD rejected γ = {gamma:.4f} above γmin = {gamma_min:.4f}")
    K, CL = res
    norm = float(ct.linfnorm(CL)[0])
    if not norm <= gamma * (1.0 + 1e-3):
        raise SynthError(loop, f"numerical failure: closed-loop H∞ norm {norm:.4f} exceeds γ = {gamma:.4f}")
    return K, gamma_min, gamma, norm
