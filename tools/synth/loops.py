"""Per-loop definitions: the signals the daemon wires (names, units, frame) and the continuous
H∞ design of each loop from its weight table (thesis 7.4.4, 7.5.2, 7.6)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import control as ct

from . import augment, plants, weights
from .config import number, vector
from .errors import SynthError
from .hinf import synthesise


@dataclass(frozen=True)
class Signals:
    description: str
    inputs: list[str]
    input_units: list[str]
    outputs: list[str]
    output_units: list[str]
    frame: str
    plant_outputs: list[str]  # outputs of the design plant, in the order of `inputs`


SIGNALS = {
    "pos_1x": Signals("position loop 1X: e = s*-s along 1X -> velocity correction y_X1s added to u* (eqs. 7.20, 7.21)",
                      ["e_s1_m"], ["m"], ["y_u_m_s"], ["m/s"], "X", ["s1_m"]),
    "pos_2x": Signals("position loop 2X: e = s*-s along 2X -> velocity reference v_ref (eqs. 7.20, 7.21)",
                      ["e_s2_m"], ["m"], ["y_v_m_s"], ["m/s"], "X", ["s2_m"]),
    "pos_3x": Signals("position loop 3X: e = s*-s along 3X (down) -> velocity correction y_X3s added to w* (eqs. 7.20, 7.21)",
                      ["e_s3_m"], ["m"], ["y_w_m_s"], ["m/s"], "X", ["s3_m"]),
    "vel_1x": Signals("velocity loop 1X: e = u_ref-u -> pitch correction ΔΘ_YX (eqs. 7.22, 7.24)",
                      ["e_u_m_s"], ["m/s"], ["d_theta_rad"], ["rad"], "X", ["u_m_s"]),
    "vel_2x": Signals("velocity loop 2X: e = v_ref-v -> roll correction ΔΦ_YX (eqs. 7.22, 7.25)",
                      ["e_v_m_s"], ["m/s"], ["d_phi_rad"], ["rad"], "X", ["v_m_s"]),
    "roll": Signals("roll attitude: e = [ΔΦ (eq. 7.46), p_ref-p] -> δlat correction u_k,1 before gain scheduling (eq. 7.54)",
                    ["e_phi_rad", "e_p_rad_s"], ["rad", "rad/s"], ["d_lat"], ["-"], "B", ["phi_rad", "p_rad_s"]),
    "pitch": Signals("pitch attitude: e = [ΔΘ (eq. 7.46), q_ref-q] -> δlon correction u_k,2 before gain scheduling (eq. 7.55)",
                     ["e_theta_rad", "e_q_rad_s"], ["rad", "rad/s"], ["d_lon"], ["-"], "B", ["theta_rad", "q_rad_s"]),
    "yaw": Signals("yaw attitude: e = [ΔΨ (eq. 7.46), r_ref-r] -> δyaw correction",
                   ["e_psi_rad", "e_r_rad_s"], ["rad", "rad/s"], ["d_yaw"], ["-"], "B", ["psi_rad", "r_rad_s"]),
    "heave": Signals("heave: e = e_X3v = ±(w_ref-w) (eq. 7.57, sign flipped in inverted flight) -> δcol correction u_c,3",
                     ["e_w_m_s"], ["m/s"], ["d_col"], ["-"], "X", ["w_m_s"]),
}


@dataclass
class Design:
    """Continuous result of one loop: physical plant G, scaled plant Gs, K (scaled, e -> u),
    Kreal = Tu·K·Ty⁻¹ (eq. 7.39) and the weights' bound functions for the plots."""
    name: str
    scheme: str
    plant_kind: str
    G: ct.StateSpace
    Gs: ct.StateSpace
    K: ct.StateSpace
    Kreal: ct.StateSpace
    tu: list[float]
    tx: list[float]
    ty: list[float]
    gamma_min: float
    gamma: float
    cl_norm: float
    bounds: dict = field(default_factory=dict)  # label -> transfer function whose inverse is plotted


def _lead_lag_list(path, name, table, key):
    facs = table.get(key)
    if not isinstance(facs, list) or not facs:
        raise SynthError(name, f"weight file {path}: key '{key}' must be a list of {{omega, m, b}}")
    out = []
    for i, f in enumerate(facs):
        if not isinstance(f, dict):
            raise SynthError(name, f"weight file {path}: {key}[{i}] must be a table {{omega, m, b}}")
        om, m, b = (number(path, name, f, k) for k in ("omega", "m", "b"))
        if om <= 0 or m <= 0 or b <= 0:
            raise SynthError(name, f"weight file {path}: {key}[{i}] needs omega, m, b > 0")
        out.append(weights.lead_lag(om, m, b))
    return weights.product(out)


@dataclass
class Problem:
    """A loop's generalised plant, ready for synthesis (all inputs validated)."""
    name: str
    scheme: str
    plant_kind: str
    G: ct.StateSpace
    Gs: ct.StateSpace
    P: ct.StateSpace
    nmeas: int
    tu: list[float]
    tx: list[float]
    ty: list[float]
    bounds: dict


def problem(name: str, table: dict, params: dict, path: str) -> Problem:
    """Validates a loop's weight table and builds its generalised plant (no synthesis yet, so
    that a bad entry anywhere in the file is reported before minutes of work)."""
    scheme = table.get("scheme")
    kind = table.get("plant")
    if kind not in ("position", "velocity_1x", "velocity_2x", "roll", "pitch", "yaw", "heave"):
        raise SynthError(name, f"weight file {path}: unknown plant {kind!r}")
    G = plants.design_plant(kind, params)
    tu, tx, ty = (vector(path, name, table, k) for k in ("tu", "tx", "ty"))
    if (len(tu), len(tx), len(ty)) != (G.ninputs, G.nstates, G.noutputs):
        raise SynthError(name, f"weight file {path}: scalings need {G.ninputs} tu, {G.nstates} tx, {G.noutputs} ty entries")
    if min(tu + tx + ty) <= 0:
        raise SynthError(name, f"weight file {path}: scalings must be positive")
    Gs = plants.scaled(G, tu, tx, ty)
    bounds = {}
    if scheme == "gst_input":
        w_ubar = number(path, name, table, "w_ubar")
        w_nu = _lead_lag_list(path, name, table, "w_nu")
        w_r = _lead_lag_list(path, name, table, "w_r")
        P = augment.gst_input(Gs, w_ubar, w_nu, w_r)
        nmeas = 1
        bounds = {"(Gs Wν)⁻¹ (bound on Se)": ct.tf(Gs) * w_nu, "Wr⁻¹ (bound on Te)": w_r}
    elif scheme == "gst_extended":
        w_d = number(path, name, table, "w_d")
        wn = number(path, name, table, "omega_n")
        t_hat = number(path, name, table, "t_hat_db")
        ky = number(path, name, table, "k_y")
        pu, zu, py, zy = (vector(path, name, table, k) for k in ("p_ubar", "z_ubar", "p_y", "z_y"))
        if len(pu) != len(zu) or len(py) != len(zy):
            raise SynthError(name, f"weight file {path}: Wū and Wy need as many zeros as poles (biproper, eqs. 7.51, 7.53)")
        if wn <= 0:
            raise SynthError(name, f"weight file {path}: omega_n must be positive")
        w_ubar = weights.relative(weights.k_ubar(t_hat, zu, pu), wn, zu, pu)
        w_y = weights.relative(ky, wn, zy, py)
        P = augment.gst_extended(Gs, w_ubar, w_y, w_d)
        nmeas = 2
        gsa = ct.tf(Gs[0, 0])
        bounds = {"(Wy Gsa)⁻¹ (bound on Su)": w_y * gsa, "Wū⁻¹ (bound on Tu)": w_ubar}
    elif scheme == "s_ks_t":
        we_t, wu_t = table.get("w_e"), table.get("w_u")
        if not isinstance(we_t, dict) or not isinstance(wu_t, dict):
            raise SynthError(name, f"weight file {path}: w_e and w_u must be tables")
        w_e = weights.performance(*(number(path, name, we_t, k) for k in ("omega", "m", "a")))
        w_u = weights.lead_lag(*(number(path, name, wu_t, k) for k in ("omega", "m", "b")))
        w_y = _lead_lag_list(path, name, table, "w_y")
        P = augment.s_ks_t(Gs, w_e, w_u, w_y)
        nmeas = 1
        bounds = {"We⁻¹ (bound on Se)": w_e, "Wy⁻¹ (bound on Te)": w_y, "Wu⁻¹ (bound on KSe)": w_u}
    else:
        raise SynthError(name, f"weight file {path}: unknown scheme {scheme!r}")
    return Problem(name, scheme, kind, G, Gs, P, nmeas, tu, tx, ty, bounds)


def design(pr: Problem, settings: dict) -> Design:
    """H∞ synthesis of one loop and the unscaled controller."""
    K, gmin, gamma, norm = synthesise(pr.name, pr.P, pr.nmeas, 1, settings["gamma_factor"], settings["gamma_max"])
    tu, ty = pr.tu, pr.ty
    # Kreal = Tu K Ty⁻¹ (eq. 7.39): K maps scaled errors ê = Ty⁻¹e to scaled commands û = u/Tu.
    Tu, Tyi = np.diag(tu), np.linalg.inv(np.diag(ty))
    Kreal = ct.ss(K.A, K.B @ Tyi, Tu @ K.C, Tu @ K.D @ Tyi)
    return Design(pr.name, pr.scheme, pr.plant_kind, pr.G, pr.Gs, K, Kreal, pr.tu, pr.tx, pr.ty, gmin, gamma, norm, pr.bounds)
