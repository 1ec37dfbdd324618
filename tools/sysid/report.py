"""The printed table, DIR/report.md and DIR/results.json (the same numbers, machine-readable)."""
import json
import math
from pathlib import Path

import numpy as np

from .pem import MAX_REL_CI, RANK_TOL


def _n(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    return f"{v:.5g}"


def _pct(r):
    if math.isnan(r.reference) or r.reference == 0:
        return "—"
    return f"{100 * (r.value / r.reference - 1):+.1f} %"


def table(res):
    """Plain-text table: parameter, value, 95 % CI, reference, deviation, kind, VAF per axis."""
    lines = [f"{'parameter':<24} {'value':>12} {'± 95 % CI':>11} {'reference':>12} {'dev':>8}  kind",
             "-" * 84]
    for axis, ar in res.axes.items():
        v = ", ".join(f"{x:.1f}" for x in ar.fit.vaf)
        lines.append(f"[{axis}]  fit VAF {v} %  (residual σ {ar.fit.sigma:.3g}, {len(ar.fit.data)} segment(s))")
        for r in ar.quantities + ar.physical:
            lines.append(f"{r.section + '.' + r.key:<24} {_n(r.value):>12} {_n(r.ci95):>11} {_n(r.reference):>12} "
                         f"{_pct(r):>8}  {r.kind}")
        if ar.rank is not None:
            s, null = ar.rank
            names = ar.fit.model.phys_names
            rk = int(np.sum(s > RANK_TOL))
            lines.append(f"  sensitivity of {ar.fit.model.output_name} to ({', '.join(names)}): relative singular values "
                         f"{', '.join(f'{x:.1e}' for x in s)} → rank {rk} of {len(names)}")
    if res.gains:
        lines.append("[velocity gains, eq. 5.19]")
        for r in res.gains:
            lines.append(f"{r.section + '.' + r.key:<24} {_n(r.value):>12} {_n(r.ci95):>11} {_n(r.reference):>12} "
                         f"{_pct(r):>8}  {r.kind}")
    if res.tilt:
        lines.append("[tilt law, eq. 5.16]")
        for r in res.tilt:
            lines.append(f"{r.section + '.' + r.key:<24} {_n(r.value):>12} {_n(r.ci95):>11} {_n(r.reference):>12} "
                         f"{_pct(r):>8}  {r.kind}")
    if res.validation:
        lines.append("[validation]")
        for axis, items in res.validation.items():
            for label, v in items:
                lines.append(f"  {axis}: VAF {v:.1f} % on {label}")
            if not items:
                lines.append(f"  {axis}: no hover chirp of this axis in the validation log")
    for what, why in res.skipped.items():
        lines.append(f"not identified: {what}: {why}")
    return "\n".join(lines)


def write_report(res, figures, params_path, out_dir, argv):
    md = [f"# System identification of `{Path(res.log_path).name}`", "",
          f"Command: `python -m tools.sysid {' '.join(argv)}`", "",
          "Method: output-error prediction-error method (thesis eqs. 5.1-5.2), models simulated from the "
          "measured servo commands (operating-point means removed, one output bias per segment projected "
          "out), exact zero-order-hold discretisation with an estimated transport delay, IMU output as the "
          "mean over each tick. 95 % intervals from the Jacobian at the optimum (σ̂²(JᵀJ)⁻¹, delta method for "
          "derived quantities); closed-loop residuals are coloured, so the intervals are a lower bound.", "",
          "Identifiability: the rate output determines the transfer function only. Roll and pitch have 3 "
          "coefficients for 4 parameters: one entry is **fixed** by a prior and the others are **derived** "
          "from it. The 12 yaw entries are **one realisation** (in the reference model's coordinates) of the "
          "identified 3rd-order r/δyaw (6 coefficients). Heave (3 for 3) and the velocity gains are identified. "
          f"Data are rejected as not identifiable when a relative singular value of the scaled sensitivity is "
          f"below {RANK_TOL:g} or a fitted coordinate's 95 % half-width exceeds {100 * MAX_REL_CI:.0f} %.", "",
          "## Results", "", "```", table(res), "```", "",
          f"Params file: `{Path(params_path).name}` (the reference file with the identified entries replaced; "
          "it loads with the project's loader).", "", "## Figures", ""]
    for p in figures:
        if p.suffix == ".png":
            md += [f"![{p.stem}]({p.name})", ""]
    path = Path(out_dir) / "report.md"
    path.write_text("\n".join(md))
    return path


def write_json(res, out_dir):
    """results.json: every row, the per-axis fit VAF and the validation VAFs."""
    def row(r):
        return {"section": r.section, "key": r.key, "value": float(r.value), "ci95": float(r.ci95),
                "unit": r.unit, "reference": None if math.isnan(r.reference) else float(r.reference),
                "kind": r.kind, "note": r.note}
    doc = {"log": res.log_path,
           "axes": {a: {"vaf_percent": [float(v) for v in ar.fit.vaf], "delay_s": ar.fit.delay_s,
                        "segments": [d.label for d in ar.fit.data],
                        "quantities": [row(r) for r in ar.quantities], "physical": [row(r) for r in ar.physical],
                        "sensitivity_singular_values": None if ar.rank is None else [float(x) for x in ar.rank[0]]}
                    for a, ar in res.axes.items()},
           "velocity_gains": [row(r) for r in res.gains],
           "gain_points": {a: [[float(x) for x in p] for p in pts] for a, pts in res.gain_points.items()},
           "tilt": [row(r) for r in res.tilt],
           "validation": {a: [{"segment": l, "vaf_percent": float(v)} for l, v in items] for a, items in res.validation.items()},
           "not_identified": res.skipped}
    path = Path(out_dir) / "results.json"
    path.write_text(json.dumps(doc, indent=1))
    return path
