"""Generalised plants of the three weighting schemes of thesis ch. 7.

Every scheme measures the error e = r − y (reference minus measurement) and the controller acts
as u = K·e, so the synthesised K is wired as "error in, command out" (python-control's hinfsyn
convention is positive feedback u = K·y_meas; our y_meas is already the negated output).
"""

from __future__ import annotations

import numpy as np
import control as ct


def _ss(sys, inputs, outputs):
    s = ct.ss(sys)
    s.set_inputs(inputs)
    s.set_outputs(outputs)
    return s


def gst_input(gs: ct.StateSpace, w_ubar: float, w_nu: ct.TransferFunction, w_r: ct.TransferFunction) -> ct.StateSpace:
    """GS/T with input weights (Fig. 7.7, eq. 7.35), SISO.

    w = [wν, wr], z = [zū = Wū·ū, zy = y], measurement e = −(y + Wr·wr), plant input ū + Wν·wν.
    Tzw = [[−Wū·Tu·Wν, Wū·K·Se·Wr], [Se·Gs·Wν, Te·Wr]] up to signs.
    """
    G = _ss(gs, ["ut"], ["y"])
    Wn = _ss(w_nu, ["wnu"], ["dnu"])
    Wr = _ss(w_r, ["wr"], ["nr"])
    Wu = ct.ss([], [], [], [[w_ubar]], inputs=["u"], outputs=["zu"])
    zy = ct.ss([], [], [], [[1.0]], inputs=["y"], outputs=["zy"])
    s_in = ct.summing_junction(["u", "dnu"], "ut")
    s_e = ct.summing_junction(["-y", "-nr"], "e")
    P = ct.interconnect([G, Wn, Wr, Wu, zy, s_in, s_e], inplist=["wnu", "wr", "u"], outlist=["zu", "zy", "e"])
    return ct.ss(P)


def gst_extended(gs: ct.StateSpace, w_ubar: ct.TransferFunction, w_y: ct.TransferFunction, w_d: float) -> ct.StateSpace:
    """Extended GS/T with angle and rate outputs (Fig. 7.14, eqs. 7.48, 7.49).

    Gs = [Gsa; Gsr]; w = [w (plant-input disturbance), wr1, wr2 (measurement noise)],
    z = [zū = Wū·ū, zy = Wy·ya], measurements e = −([ya; yr] + Wd·wr).
    Tzw = [[−Wū·Tu, Wū·Su·K·Wd], [Wy·Gsa·Su, Wy·Gsa·Su·K·Wd]]: 1/Wū bounds Tu, 1/(Wy·Gsa) bounds Su.
    """
    G = _ss(gs, ["ut"], ["ya", "yr"])
    Wu = _ss(w_ubar, ["u"], ["zu"])
    Wy = _ss(w_y, ["ya"], ["zy"])
    Wd = ct.ss([], [], [], w_d * np.eye(2), inputs=["wr1", "wr2"], outputs=["n1", "n2"])
    s_in = ct.summing_junction(["u", "w"], "ut")
    e1 = ct.summing_junction(["-ya", "-n1"], "e1")
    e2 = ct.summing_junction(["-yr", "-n2"], "e2")
    P = ct.interconnect([G, Wu, Wy, Wd, s_in, e1, e2], inplist=["w", "wr1", "wr2", "u"], outlist=["zu", "zy", "e1", "e2"])
    return ct.ss(P)


def s_ks_t(gs: ct.StateSpace, w_e: ct.TransferFunction, w_u: ct.TransferFunction, w_y: ct.TransferFunction) -> ct.StateSpace:
    """S/KS/T (Fig. 7.19, eq. 7.58): w = r, e = r − y, z = [We·e, Wu·u, Wy·y]."""
    G = _ss(gs, ["u"], ["y"])
    We = _ss(w_e, ["e"], ["ze"])
    Wu = _ss(w_u, ["u"], ["zu"])
    Wy = _ss(w_y, ["y"], ["zy"])
    s_e = ct.summing_junction(["r", "-y"], "e")
    P = ct.interconnect([G, We, Wu, Wy, s_e], inplist=["r", "u"], outlist=["ze", "zu", "zy", "e"])
    return ct.ss(P)
