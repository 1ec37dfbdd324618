"""The SISO models of thesis ch. 5 and what of them a rate (or acceleration) output determines.

Each model is fitted in identifiable coordinates θ (transfer-function quantities) and mapped to
the physical entries of params/akroheli.toml with the unidentifiable directions fixed by a
stated prior:
- roll (eqs. 5.9-5.10): p/δlat = Lβ1s·A*δlat / (s² − (Lp + Aβ1s)s + Lp·Aβ1s + Lβ1s): 3 coefficients,
  4 parameters → one parameter fixed (default Aβ1s). θ = (ω_n, ζ, K_dc).
- pitch (eqs. 5.12-5.13): the same with (Mq, Mβ1c, Bβ1c, B*δlon); default fixed Bβ1c.
- yaw (eqs. 5.14-5.15): 12 entries of (A, b) but a 3rd-order r/δyaw with 6 coefficients;
  θ = (σ real pole, ω_n, ζ of the pair, numerator n2, n1, n0); the [r, x1, x2] entries written
  are the realisation in the reference model's coordinates (one of infinitely many).
- heave (eq. 4.92): a_z/δcol = Zδcol·s / (s² − Zaz·s − Zw): 3 coefficients, 3 parameters, all
  identifiable; θ = (Zw, Zaz, Zδcol)."""
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import ss2tf

from .lti import tf_to_ss


def _roll_like_tf(lp, lb, ab, a_star):
    return np.array([lb * a_star]), np.array([1.0, -(lp + ab), lp * ab + lb])


def _roll_like_ss(lp, lb, ab, a_star):
    return np.array([[lp, lb], [-1.0, ab]]), np.array([0.0, a_star]), np.array([1.0, 0.0])


@dataclass
class AxisModel:
    axis: str                   # roll, pitch, yaw, heave
    section: str                # params file section
    input_name: str             # δlat ...
    output_name: str            # p ...
    output_unit: str
    theta_names: tuple          # identifiable coordinates (fitted)
    theta_units: tuple
    phys_names: tuple           # params file keys
    phys_units: tuple
    fixable: tuple = ()         # keys one of which is fixed by a prior (roll, pitch)
    default_fixed: str = ""
    extra: dict = field(default_factory=dict)

    # --- identifiable coordinates ---------------------------------------------------------
    def tf(self, theta):
        """Continuous num, den (den monic) of the fitted output per unit input."""
        t = np.asarray(theta, float)
        if self.axis in ("roll", "pitch"):
            wn, zeta, k = t
            return np.array([k * wn * wn]), np.array([1.0, 2 * zeta * wn, wn * wn])
        if self.axis == "yaw":
            sigma, wn, zeta, n2, n1, n0 = t
            den = np.polymul([1.0, sigma], [1.0, 2 * zeta * wn, wn * wn])
            return np.array([n2, n1, n0]), den
        zw, zaz, zd = t        # heave: output a_z
        return np.array([zd, 0.0]), np.array([1.0, -zaz, -zw])

    def ss(self, theta):
        """(A, B, C) of the fitted output, for simulation."""
        if self.axis == "heave":
            zw, zaz, zd = theta
            return np.array([[0.0, 1.0], [zw, zaz]]), np.array([0.0, zd]), np.array([0.0, 1.0])
        return tf_to_ss(*self.tf(theta))

    def theta_from_tf(self, num, den):
        num, den = np.asarray(num, float) / den[0], np.asarray(den, float) / den[0]
        if self.axis in ("roll", "pitch"):
            wn = np.sqrt(den[2])
            return np.array([wn, den[1] / (2 * wn), num[-1] / den[2]])
        if self.axis == "yaw":
            r = np.roots(den)
            real = r[np.argmin(np.abs(r.imag))]
            pair = np.polydiv(den, [1.0, -real.real])[0]
            wn = np.sqrt(pair[2])
            n = np.concatenate([np.zeros(3 - len(num)), num])
            return np.array([-real.real, wn, pair[1] / (2 * wn), *n])
        return np.array([-den[2], -den[1], num[0]])

    def theta_from_phys(self, phys):
        return self.theta_from_tf(*self.phys_tf(phys))

    # --- physical parameters ---------------------------------------------------------------
    def phys_tf(self, phys):
        """Transfer function from the params-file entries (dict key → value)."""
        v = [phys[k] for k in self.phys_names]
        if self.axis in ("roll", "pitch"):
            return _roll_like_tf(*v)
        if self.axis == "yaw":
            a, b = _yaw_matrices(phys)
            num, den = ss2tf(a, b.reshape(-1, 1), np.eye(1, 3), np.zeros((1, 1)))
            return num[0][1:], den          # strictly proper: the s³ coefficient is 0
        zw, zaz, zd = v
        return np.array([zd, 0.0]), np.array([1.0, -zaz, -zw])

    def phys_ss(self, phys):
        v = [phys[k] for k in self.phys_names]
        if self.axis in ("roll", "pitch"):
            return _roll_like_ss(*v)
        if self.axis == "yaw":
            a, b = _yaw_matrices(phys)
            return a, b, np.eye(1, 3).ravel()
        return self.ss(v)

    def physical(self, theta, prior):
        """Params-file entries for θ; `prior` holds the fixed key (roll/pitch) or the reference
        entries (yaw: its coordinates). Raises ValueError when θ has no real physical match."""
        t = np.asarray(theta, float)
        num, den = self.tf(t)
        if self.axis in ("roll", "pitch"):
            lp_k, lb_k, ab_k, a_k = self.phys_names
            d1, d0, n0 = den[1], den[2], num[-1]
            (fixed_key, fixed_val), = prior["fixed"].items()
            if fixed_key in (ab_k, lp_k):
                other = -d1 - fixed_val
                lp, ab = (other, fixed_val) if fixed_key == ab_k else (fixed_val, other)
                lb = d0 - lp * ab
                a_star = n0 / lb
            else:
                lb = fixed_val if fixed_key == lb_k else n0 / fixed_val
                a_star = n0 / lb
                # Lp, Aβ1s are the roots of x² + d1·x + (d0 − Lβ1s); Lp the negative one
                disc = d1 * d1 - 4 * (d0 - lb)
                if disc < 0:
                    raise ValueError(f"{fixed_key}={fixed_val}: no real ({lp_k}, {ab_k}) for the identified poles")
                lp, ab = (-d1 - np.sqrt(disc)) / 2, (-d1 + np.sqrt(disc)) / 2
            return {lp_k: lp, lb_k: lb, ab_k: ab, a_k: a_star}
        if self.axis == "yaw":
            a, b = realisation_like(num, den, prior["reference"])
            keys = ["a11", "a12", "a13", "a21", "a22", "a23", "a31", "a32", "a33"]
            out = {k: a.ravel()[i] for i, k in enumerate(keys)}
            out.update({"b1": b[0], "b2": b[1], "b3": b[2]})
            return out
        return dict(zip(self.phys_names, t))

    # --- reported quantities ------------------------------------------------------------------
    def quantities(self, theta):
        """Identifiable quantities reported with CIs: name → (value, unit)."""
        num, den = self.tf(theta)
        out = {}
        if self.axis in ("roll", "pitch"):
            wn, zeta, k = theta
            out["omega_n"] = (wn, "rad/s")
            out["zeta"] = (zeta, "-")
            out["dc_gain"] = (k, "rad/s per unit")
            out["den_s1"] = (den[1], "1/s")
            out["den_s0"] = (den[2], "1/s^2")
            out["num_s0"] = (num[-1], "rad/s^3 per unit")
            out["pole_re"] = (-zeta * wn, "1/s")
            out["pole_im"] = (wn * np.sqrt(max(1 - zeta * zeta, 0.0)), "rad/s")
        elif self.axis == "yaw":
            sigma, wn, zeta = theta[:3]
            out["pole_real"] = (-sigma, "1/s")
            out["omega_n"] = (wn, "rad/s")
            out["zeta"] = (zeta, "-")
            out["dc_gain"] = (num[-1] / den[-1], "rad/s per unit")
            for i, c in enumerate(den[1:]):
                out[f"den_s{2 - i}"] = (c, f"1/s^{i + 1}")
            for i, c in enumerate(num):
                out[f"num_s{2 - i}"] = (c, "rad/s^" + str(i + 1) + " per unit")
        else:
            p = np.sort(np.roots(den).real)
            out["pole_fast"] = (p[0], "1/s")
            out["pole_slow"] = (p[1], "1/s")
            out["w_dc_gain"] = (num[0] / den[2], "m/s per unit")
        return out


def _yaw_matrices(phys):
    a = np.array([[phys[f"a{i}{j}"] for j in (1, 2, 3)] for i in (1, 2, 3)])
    b = np.array([phys["b1"], phys["b2"], phys["b3"]])
    return a, b


def realisation_like(num, den, reference):
    """A realisation (A, b) with output r = x[0] of num/den in the coordinates of the reference
    yaw model: T = O_ref⁻¹·O_obs maps the reference's observable canonical form onto its own
    matrices; applied to the identified canonical form it gives the reference back exactly when
    the transfer functions agree."""
    a_ref, b_ref = _yaw_matrices(reference)
    c = np.eye(1, 3)
    n_r, d_r = AXES["yaw"].phys_tf(reference)
    a_or, b_or, _ = tf_to_ss(n_r, d_r)
    obs = lambda a: np.vstack([c, c @ a, c @ a @ a])
    t = np.linalg.solve(obs(a_ref), obs(a_or))
    a_o, b_o, _ = tf_to_ss(num, den)
    return t @ a_o @ np.linalg.inv(t), t @ b_o


AXES = {
    "roll": AxisModel("roll", "roll", "δlat", "p", "rad/s", ("omega_n", "zeta", "dc_gain"),
                      ("rad/s", "-", "rad/s per unit"), ("lp", "l_beta1s", "a_beta1s", "a_dlat_star"),
                      ("1/s", "1/s^2", "1/s", "rad/s"), fixable=("lp", "l_beta1s", "a_beta1s", "a_dlat_star"),
                      default_fixed="a_beta1s", extra={"gyro": 0, "input": 0}),
    "pitch": AxisModel("pitch", "pitch", "δlon", "q", "rad/s", ("omega_n", "zeta", "dc_gain"),
                       ("rad/s", "-", "rad/s per unit"), ("mq", "m_beta1c", "b_beta1c", "b_dlon_star"),
                       ("1/s", "1/s^2", "1/s", "rad/s"), fixable=("mq", "m_beta1c", "b_beta1c", "b_dlon_star"),
                       default_fixed="b_beta1c", extra={"gyro": 1, "input": 1}),
    "yaw": AxisModel("yaw", "yaw", "δyaw", "r", "rad/s", ("sigma", "omega_n", "zeta", "n2", "n1", "n0"),
                     ("1/s", "rad/s", "-", "rad/s^2", "rad/s^3", "rad/s^4"),
                     ("a11", "a12", "a13", "a21", "a22", "a23", "a31", "a32", "a33", "b1", "b2", "b3"),
                     ("1/s",) * 9 + ("rad/s^2", "1/s", "1/s"), extra={"gyro": 2, "input": 3}),
    "heave": AxisModel("heave", "heave", "δcol", "a_z", "m/s^2", ("zw", "zaz", "zdcol"),
                       ("1/s^2", "1/s", "m/s^3"), ("zw", "zaz", "zdcol"), ("1/s^2", "1/s", "m/s^3"),
                       extra={"accel": 2, "input": 2}),
}
