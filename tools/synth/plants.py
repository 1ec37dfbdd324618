"""The design plants of thesis ch. 7, in physical units, built from `params/akroheli.toml`.

Signs follow NOTES §1 (matrices as printed in eqs. 4.83, 4.87, 4.91, 4.92 with the appendix B
values as signed entries). The LPV input gains Aδlat(u,v), Bδlon(u,v) (eqs. 4.84, 4.88) are
evaluated at a given speed; the controllers are designed at u = v = 0 because the gain-scheduling
law (eqs. 7.54-7.56) divides the velocity dependence out of the loop.
"""

from __future__ import annotations

import numpy as np
import control as ct

G_M_S2 = 9.80665  # akro_params::G_M_S2, the one gravity constant of the workspace


def roll(p: dict, u_m_s: float = 0.0, v_m_s: float = 0.0) -> ct.StateSpace:
    """x = [Φ, p, β1s], u = δlat, y = [Φ rad, p rad/s] (eq. 4.83, 4.84)."""
    r = p["roll"]
    a_dlat = r["a_dlat_star"] * (1.0 + r["k_up"] * abs(u_m_s) + r["k_vp"] * abs(v_m_s))
    a = [[0.0, 1.0, 0.0], [0.0, r["lp"], r["l_beta1s"]], [0.0, -1.0, r["a_beta1s"]]]
    return ct.ss(a, [[0.0], [0.0], [a_dlat]], [[1.0, 0, 0], [0, 1.0, 0]], np.zeros((2, 1)))


def pitch(p: dict, u_m_s: float = 0.0, v_m_s: float = 0.0) -> ct.StateSpace:
    """x = [Θ, q, β1c], u = δlon, y = [Θ rad, q rad/s] (eq. 4.87, 4.88)."""
    q = p["pitch"]
    b_dlon = q["b_dlon_star"] * (1.0 + q["k_uq"] * abs(u_m_s) + q["k_vq"] * abs(v_m_s))
    a = [[0.0, 1.0, 0.0], [0.0, q["mq"], q["m_beta1c"]], [0.0, -1.0, q["b_beta1c"]]]
    return ct.ss(a, [[0.0], [0.0], [b_dlon]], [[1.0, 0, 0], [0, 1.0, 0]], np.zeros((2, 1)))


def yaw(p: dict) -> ct.StateSpace:
    """x = [Ψ, r, xyaw1, xyaw2] (RC yaw stabiliser included), u = δyaw, y = [Ψ rad, r rad/s] (eq. 4.91)."""
    y = p["yaw"]
    a = np.zeros((4, 4))
    a[0, 1] = 1.0
    a[1:, 1:] = [[y["a11"], y["a12"], y["a13"]], [y["a21"], y["a22"], y["a23"]], [y["a31"], y["a32"], y["a33"]]]
    b = [[0.0], [y["b1"]], [y["b2"]], [y["b3"]]]
    return ct.ss(a, b, [[1.0, 0, 0, 0], [0, 1.0, 0, 0]], np.zeros((2, 1)))


def heave(p: dict) -> ct.StateSpace:
    """x = [wB m/s, az m/s²], u = δcol, y = wB (eq. 4.92); w positive down."""
    h = p["heave"]
    return ct.ss([[0.0, 1.0], [h["zw"], h["zaz"]]], [[0.0], [h["zdcol"]]], [[1.0, 0.0]], [[0.0]])


def position() -> ct.StateSpace:
    """Position error integrates the commanded velocity: A=0, B=1, C=1, D=0 (eq. 7.33)."""
    return ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]])


def velocity_1x() -> ct.StateSpace:
    """u̇X ≈ −(T/m)·ΔΘYX with T/m = g near level flight (eq. 7.42): B = −g."""
    return ct.ss([[0.0]], [[-G_M_S2]], [[1.0]], [[0.0]])


def velocity_2x() -> ct.StateSpace:
    """v̇X ≈ +(T/m)·ΔΦYX (eq. 7.43): the same magnitude as 1X, sign of a right roll giving +v."""
    return ct.ss([[0.0]], [[G_M_S2]], [[1.0]], [[0.0]])


def design_plant(kind: str, p: dict) -> ct.StateSpace:
    table = {
        "roll": lambda: roll(p), "pitch": lambda: pitch(p), "yaw": lambda: yaw(p), "heave": lambda: heave(p),
        "position": position, "velocity_1x": velocity_1x, "velocity_2x": velocity_2x,
    }
    return table[kind]()


def scaled(g: ct.StateSpace, tu: list[float], tx: list[float], ty: list[float]) -> ct.StateSpace:
    """Scaled plant of eq. 7.34: x = Tx·x̂, u = Tu·û, y = Ty·ŷ, i.e. Â = Tx⁻¹ATx, B̂ = Tx⁻¹BTu,
    Ĉ = Ty⁻¹CTx, D̂ = Ty⁻¹DTu. The T's are the expected magnitudes of the signals (the thesis
    prints their units inverted, e.g. "Tx = 5 m⁻¹" for a 5 m position error)."""
    Tu, Tx, Ty = np.diag(tu), np.diag(tx), np.diag(ty)
    Txi, Tyi = np.linalg.inv(Tx), np.linalg.inv(Ty)
    return ct.ss(Txi @ g.A @ Tx, Txi @ g.B @ Tu, Tyi @ g.C @ Tx, Tyi @ g.D @ Tu)
