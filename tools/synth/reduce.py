"""Order reduction of the unscaled controller Kreal by balanced truncation on its Hankel singular
values (SLICOT AB09AD via python-control's balred). The controllers must be stable: the daemon
fades controller states in and out around aerobatics (thesis 7.3), which needs stable dynamics.

The order is the smallest one whose closed loop with the full-order plant is stable and whose peaks
of |S| and |T| differ from the full-order controller's by at most `tol_db` (thesis 7.4.4, 7.5.2:
"the resulting controllers are reduced in order using Hankel singular-value-based algorithms").
"""

from __future__ import annotations

import numpy as np
import control as ct
import slycot

from . import analysis
from .errors import SynthError


def hankel_sv(K: ct.StateSpace) -> list[float]:
    """Hankel singular values of a stable controller (SLICOT AB09AD, square-root method: the
    Gramian-product route of python-control loses the smallest ones to rounding)."""
    if np.max(np.linalg.eigvals(K.A).real) >= 0.0:
        raise ValueError("Hankel singular values need a stable controller")
    out = slycot.ab09ad("C", "B", "N", K.nstates, K.ninputs, K.noutputs, K.A, K.B, K.C, nr=K.nstates, tol=0.0)
    return [float(v) for v in out[-1]]


def reduce(name: str, G: ct.StateSpace, K: ct.StateSpace, tol_db: float) -> ct.StateSpace:
    if np.max(np.linalg.eigvals(K.A).real) >= 0.0:
        raise SynthError(name, "the H∞ controller is unstable; state fading (thesis 7.3) needs stable controllers")
    s_full, t_full = analysis.peaks_db(analysis.loop_gain(G, K))
    for order in range(1, K.nstates + 1):
        try:
            Kr = ct.balred(K, order, method="truncate")
        except (ValueError, ArithmeticError):
            continue
        L = analysis.loop_gain(G, Kr)
        cl = ct.feedback(L, 1)
        if np.max(np.linalg.eigvals(cl.A).real) >= 0.0:
            continue
        s, t = analysis.peaks_db(L)
        if abs(s - s_full) <= tol_db and abs(t - t_full) <= tol_db:
            return canonical_signs(ct.ss(Kr.A, Kr.B, Kr.C, Kr.D))
    raise SynthError(name, "order reduction failed: no reduced controller keeps the closed loop stable")


def canonical_signs(K: ct.StateSpace) -> ct.StateSpace:
    """A balanced realisation is unique up to the sign of each state; fix it (first non-negligible
    entry of each column of C, else of each row of B, positive) so that the shipped matrices do
    not depend on the LAPACK build and the staleness test compares like with like."""
    n = K.nstates
    signs = np.ones(n)
    for j in range(n):
        col = np.concatenate([K.C[:, j], K.B[j, :]])
        big = np.nonzero(np.abs(col) > 1e-9 * max(1.0, float(np.max(np.abs(col)))))[0]
        if len(big) and col[big[0]] < 0.0:
            signs[j] = -1.0
    T = np.diag(signs)  # T = T⁻¹
    return ct.ss(T @ K.A @ T, T @ K.B, K.C @ T, K.D)
