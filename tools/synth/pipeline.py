"""The whole chain for every loop: continuous H∞ design (loops.py) -> Hankel reduction
(reduce.py) -> discretisation at each control rate -> analysis -> controller files and report.

Discretisation: Tustin (bilinear) with prewarping at the loop's gain crossover ωc. Tustin maps
the stable controller to a stable one of the same order without aliasing; prewarping makes the
discrete controller's frequency response exact at ωc, where the phase margin is decided. All
crossovers are ≤ 3.2 rad/s, far below the 50 Hz Nyquist frequency (157 rad/s), so the warping
elsewhere in the loop band is negligible. The design plant is discretised exactly with a zero-order
hold (the servos hold each command for one control period), and every reported margin, peak and
step response is computed for that sampled loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import control as ct

from . import analysis, config, loops, reduce
from .errors import SynthError
from .loops import SIGNALS

# Published robustness (thesis Table 7.1 and the text of 7.4.4): (S peak dB, T peak dB) upper values.
THESIS_PEAKS_DB = {
    "pos_1x": (0.8, 0.5), "pos_2x": (0.8, 0.5), "pos_3x": (0.8, 0.5),
    "vel_1x": (0.7, 0.7), "vel_2x": (0.7, 0.7),
    "roll": (0.97, 0.31), "pitch": (0.76, 0.06), "yaw": (2.63, 0.09),
    "heave": (None, None),
}
THESIS_PEAKS_KIND = {n: ("exact" if n in ("roll", "pitch", "yaw") else "upper bound") for n in THESIS_PEAKS_DB}

PLANT_STATES = {
    "roll": ["phi_rad", "p_rad_s", "beta1s_rad"], "pitch": ["theta_rad", "q_rad_s", "beta1c_rad"],
    "yaw": ["psi_rad", "r_rad_s", "x_yaw1", "x_yaw2"], "heave": ["w_m_s", "a_z_m_s2"],
    "position": ["s_m"], "velocity_1x": ["u_m_s"], "velocity_2x": ["v_m_s"],
}


@dataclass
class LoopResult:
    design: loops.Design
    Kred: ct.StateSpace
    hsv: list[float]
    crossover_rad_s: float
    peaks_full: tuple[float, float]
    peaks_reduced: tuple[float, float]
    margins_cont: dict
    discrete: dict = field(default_factory=dict)  # rate -> dict(Kd, Gd, peaks, margins, step)


def run(params_path=config.DEFAULT_PARAMS, weights_path=config.DEFAULT_WEIGHTS) -> tuple[dict, list[LoopResult]]:
    params = config.load_params(params_path)
    w = config.load_weights(weights_path)
    settings = w["synthesis"]
    problems = [loops.problem(name, w["loops"][name], params, w["path"]) for name in config.LOOP_NAMES]
    results = []
    for pr in problems:
        name = pr.name
        d = loops.design(pr, settings)
        Kred = reduce.reduce(name, d.G, d.Kreal, settings["reduction_tol_db"])
        L = analysis.loop_gain(d.G, Kred)
        wc = analysis.gain_crossover(L)
        r = LoopResult(d, Kred, reduce.hankel_sv(d.Kreal), wc, analysis.peaks_db(analysis.loop_gain(d.G, d.Kreal)),
                       analysis.peaks_db(L), analysis.margins(L))
        for rate in settings["rates_hz"]:
            dt = 1.0 / rate
            Kd = ct.sample_system(Kred, dt, method="tustin", prewarp_frequency=wc)
            Gd = ct.sample_system(d.G, dt, method="zoh")
            Ld = analysis.loop_gain(Gd, Kd)
            Acl, _, _ = analysis.discrete_closed_loop(Gd, Kd)
            rho = float(np.max(np.abs(np.linalg.eigvals(Acl))))
            if not rho < 1.0:
                raise SynthError(name, f"discretised loop at {rate:g} Hz is unstable (spectral radius {rho:.4f})")
            r.discrete[rate] = {
                "Kd": Kd, "Gd": Gd, "dt": dt, "spectral_radius": rho,
                "peaks": analysis.peaks_db(Ld, dt), "margins": analysis.margins(Ld, dt),
                "step": analysis.step(Gd, Kd, dt, wc, settings["step_samples"]),
            }
        results.append(r)
    return settings, results


def _mat(m: np.ndarray) -> list[list[float]]:
    return [[float(x) for x in row] for row in np.atleast_2d(m)]


def controller_doc(rate: float, results: list[LoopResult], inputs_sha256: str) -> dict:
    """The controller file of one rate; `inputs_sha256` is staleness.inputs_digest of the inputs
    the results were made from."""
    doc = {"meta": {
        "format_version": 1,
        "rate_hz": float(rate),
        "dt_s": 1.0 / rate,
        "generator": ".venv/bin/python -m tools.synth (tools/synth), from params/akroheli.toml and tools/synth/weights.toml",
        "error_convention": "every controller input is an error e = reference - measurement (heave: sign per eq. 7.57)",
        "discretisation": "controller: Tustin with prewarping at the loop's gain crossover; design plant: zero-order hold",
        "state_update": "u[k] = c x[k] + d e[k]; x[k+1] = a x[k] + b e[k]",
        "loops": [r.design.name for r in results],
        "inputs_sha256": inputs_sha256,
    }}
    for r in results:
        d, dd = r.design, r.discrete[rate]
        sig = SIGNALS[d.name]
        Kd = dd["Kd"]
        key = f"loops.{d.name}"
        doc[key] = {
            "description": sig.description,
            "scheme": d.scheme,
            "rate_hz": float(rate),
            "inputs": sig.inputs, "input_units": sig.input_units,
            "outputs": sig.outputs, "output_units": sig.output_units,
            "frame": sig.frame,
            "order": int(Kd.nstates), "order_full": int(d.K.nstates),
            "gamma": d.gamma, "gamma_min": d.gamma_min, "closed_loop_hinf_norm": d.cl_norm,
            "hankel_singular_values": r.hsv,
            "prewarp_rad_s": r.crossover_rad_s,
            "a": _mat(Kd.A) if Kd.nstates else [], "b": _mat(Kd.B) if Kd.nstates else [],
            "c": _mat(Kd.C) if Kd.nstates else [], "d": _mat(Kd.D),
        }
        doc[f"{key}.scaling"] = {
            "convention": "x = Tx x_hat, u = Tu u_hat, y = Ty y_hat (eq. 7.34); Kreal = Tu K Ty^-1 (eq. 7.39)",
            "tu": d.tu, "tx": d.tx, "ty": d.ty,
        }
        G = d.G
        doc[f"{key}.design_plant"] = {
            "kind": d.plant_kind, "states": PLANT_STATES[d.plant_kind], "outputs": SIGNALS[d.name].plant_outputs,
            "note": "continuous, physical units, LPV evaluated at u = v = 0 m/s",
            "a": _mat(G.A), "b": _mat(G.B), "c": _mat(G.C),
        }
        s_lab, t_lab = ("su_max_db", "tu_max_db") if d.scheme == "gst_extended" else ("se_max_db", "te_max_db")
        ts, tt = THESIS_PEAKS_DB[d.name]
        rob = {
            "peaks": "Su/Tu at the plant input" if d.scheme == "gst_extended" else "Se/Te (SISO loop)",
            f"{s_lab}_full": r.peaks_full[0], f"{t_lab}_full": r.peaks_full[1],
            f"{s_lab}_reduced": r.peaks_reduced[0], f"{t_lab}_reduced": r.peaks_reduced[1],
            f"{s_lab}": dd["peaks"][0], f"{t_lab}": dd["peaks"][1],
        }
        if ts is not None:
            rob[f"thesis_{s_lab}"] = ts
            rob[f"thesis_{t_lab}"] = tt
            rob["thesis_kind"] = THESIS_PEAKS_KIND[d.name]
        doc[f"{key}.robustness"] = rob
        m = dd["margins"]
        doc[f"{key}.margins"] = {
            "note": "reduced discrete controller against the ZOH-sampled full-order design plant, loop broken at the plant input",
            **m, "spectral_radius": dd["spectral_radius"],
        }
        st = dd["step"]
        doc[f"{key}.step"] = {
            "note": "unit step of the reference of the first input, other references 0; y = first plant output sampled before each update",
            "reference": sig.inputs[0], "output": sig.plant_outputs[0],
            "rise_time_s": st["rise_time_s"], "overshoot_pct": st["overshoot_pct"], "y_final": st["y_final"],
            "n_sim": st["n_sim"], "stride": st["stride"], "samples": st["samples"],
        }
    return doc


def header(rate: float) -> str:
    return (f"# akro controllers at {rate:g} Hz: GENERATED by `.venv/bin/python -m tools.synth` (run from the\n"
            "# workspace root) from params/akroheli.toml and tools/synth/weights.toml. Do not edit by hand;\n"
            "# tools/synth/tests/test_synth_committed.py fails when this file is stale. See tools/synth/README.md.")
