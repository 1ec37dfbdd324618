"""The identification of one log: per axis the hover fit in identifiable coordinates, the
physical parameters under a stated prior, the rank check of the physical parameterisation,
the velocity gains k (eq. 5.19) from forward/sideways chirps and the tilt law (5.16) from
steady flight."""
from dataclasses import dataclass, field

import numpy as np

from .errors import NotIdentifiableError
from .models import AXES
from .pem import Z95, axis_data, fit, sensitivity_singular_values, vaf
from .segments import chirp_segments, steady_segments
from .tlog import dcm_eb

ROLL_PITCH_K = {"roll": ("k_up", "k_vp"), "pitch": ("k_uq", "k_vq")}
TILT_DIRS = {"fwd": "forward", "bwd": "backward", "swd": "sideways"}


@dataclass
class Row:
    """One line of the result table."""
    section: str
    key: str
    value: float
    ci95: float
    unit: str
    reference: float = float("nan")
    kind: str = "identified"      # identified | derived | fixed | realisation
    note: str = ""


@dataclass
class AxisResult:
    axis: str
    fit: object
    quantities: list               # Rows of identifiable quantities
    physical: list                 # Rows of params-file entries
    rank: tuple = None             # (relative singular values, null direction) of the physical set
    segments: list = field(default_factory=list)


@dataclass
class Result:
    log_path: str
    axes: dict = field(default_factory=dict)        # axis → AxisResult
    gains: list = field(default_factory=list)       # Rows k_up...
    gain_points: dict = field(default_factory=dict) # axis → list of (|u|, |v|, ratio, ci)
    tilt: list = field(default_factory=list)        # Rows c1_fwd...
    tilt_points: dict = field(default_factory=dict) # dir → (speed, alpha) arrays
    skipped: dict = field(default_factory=dict)     # what → reason
    validation: dict = field(default_factory=dict)  # axis → list of (label, VAF %)

    def rows(self):
        out = []
        for a in self.axes.values():
            out += a.quantities + a.physical
        return out + self.gains + self.tilt


def _ref(reference, model):
    return {k: reference[model.section][k] for k in model.phys_names}


def _starts(model, theta0):
    """Extra start points: the resonance ±25/40 % (output error is multimodal in ω_n)."""
    out = []
    if model.axis in ("roll", "pitch", "yaw"):
        i = model.theta_names.index("omega_n")
        for f in (0.6, 0.8, 1.25, 1.6):
            t = np.array(theta0, float)
            t[i] *= f
            out.append(t)
    else:
        for f in (0.6, 1.6):
            out.append(np.asarray(theta0, float) * np.array([f, 1.0, f]))
    return out


def identify_axis(axis, segments, reference, fixed=None, delay_s=None, output="mean"):
    m = AXES[axis]
    hover = [s for s in segments if s.condition == "hover"]
    if not segments:
        raise NotIdentifiableError(axis, "no chirp segment on this axis in the log")
    if not hover:
        raise NotIdentifiableError(axis, "no chirp segment in hover" + (
            f" ({len(segments)} in forward flight only)" if segments else ""))
    data = [axis_data(m, s) for s in hover]
    ref = _ref(reference, m)
    th0 = m.theta_from_phys(ref)
    f = fit(m, data, th0, m.theta_names, lambda x: x, delay_s=delay_s, output=output, starts=_starts(m, th0))
    th_ref = m.theta_from_phys(ref)
    quantities = []
    q_names = list(m.quantities(f.theta))
    vals, cis = f.ci95(lambda x: np.array([v for v, _ in m.quantities(f.theta_of_x(x)).values()]))
    q_ref = m.quantities(th_ref)
    for (name, (_, unit)), v, c in zip(m.quantities(f.theta).items(), vals, cis):
        quantities.append(Row(axis, name, v, c, unit, q_ref[name][0], "identified"))
    _, dc = f.ci95(lambda x: np.array([x[-1] if f.delay_estimated else f.delay_s]))
    quantities.append(Row(axis, "delay_s", f.delay_s, dc[0] if f.delay_estimated else 0.0, "s",
                          reference["servo"]["delay_s"], "identified" if f.delay_estimated else "fixed",
                          "servo + loop transport delay" if f.delay_estimated else "given by --delay"))
    # physical entries under the prior
    if m.fixable:
        key = next(iter(fixed)) if fixed else m.default_fixed
        val = fixed[key] if fixed else ref[key]
        prior = {"fixed": {key: val}}
        note = "from --fix" if fixed else "reference value"
    else:
        prior, key, note = {"reference": ref}, None, ""
    try:
        phys = m.physical(f.theta, prior)
        pv, pc = f.ci95(lambda x: np.array([m.physical(f.theta_of_x(x), prior)[k] for k in m.phys_names]))
    except ValueError as e:
        raise NotIdentifiableError(axis, str(e)) from None
    physical = []
    for k, unit, v, c in zip(m.phys_names, m.phys_units, pv, pc):
        if k == key:
            physical.append(Row(m.section, k, v, 0.0, unit, ref[k], "fixed", f"prior ({note}): the rate output cannot determine it"))
        else:
            kind = "realisation" if axis == "yaw" else ("derived" if m.fixable else "identified")
            physical.append(Row(m.section, k, v, c, unit, ref[k], kind,
                                f"given {key} = {val:g} (fixed)" if key else
                                ("one realisation of the identified r/δyaw in the reference's coordinates" if axis == "yaw" else "")))
    rank = None
    if axis != "heave":
        names = list(m.phys_names)
        rank = sensitivity_singular_values(m, phys, names, f.delay_s, data, output)
    return AxisResult(axis, f, quantities, physical, rank, hover)


def identify_gains(axis, segments, hover_fit, reference, output="mean"):
    """k gains of eq. 5.19: in forward/sideways flight only the input gain changes, so each
    segment is fitted with the hover poles and delay and a free gain ratio g = 1 + k_u|u| + k_v|v|;
    (k_u, k_v) by weighted least squares over the segments."""
    m = AXES[axis]
    moving = [s for s in segments if s.condition != "hover"]
    if not moving:
        raise NotIdentifiableError(f"{axis} velocity gains", "no chirp segment in forward/sideways flight")
    th_h = hover_fit.theta
    k_i = m.theta_names.index("dc_gain")
    pts = []
    for s in moving:
        d = axis_data(m, s)

        def th_of(x, th_h=th_h):
            t = th_h.copy()
            t[k_i] = th_h[k_i] * x[0]
            return t
        f = fit(m, [d], [1.0], ["gain_ratio"], th_of, delay_s=hover_fit.delay_s, output=output,
                what=f"{axis} gain at {s.describe()}")
        ua, va = s.mean_abs_vel_b_m_s()
        pts.append((ua, va, f.x[0], Z95 * np.sqrt(f.cov[0, 0]), f.vaf[0]))
    p = np.array(pts)
    # the hover gain's own uncertainty is common to every ratio; the ratio CIs are per segment
    a = p[:, :2]
    rhs = p[:, 2] - 1.0
    w = 1.0 / np.maximum(p[:, 3] / Z95, 1e-6)
    aw = a * w[:, None]
    if np.linalg.matrix_rank(aw) < 2:
        raise NotIdentifiableError(f"{axis} velocity gains", "needs chirps both in forward and in sideways flight "
                                   f"(speeds |u|,|v| seen: {np.round(a, 1).tolist()})")
    k, *_ = np.linalg.lstsq(aw, rhs * w, rcond=None)
    dof = max(len(rhs) - 2, 1)
    s2 = max(float(np.sum((aw @ k - rhs * w) ** 2)) / dof, 1.0)   # ≥ 1: at least the per-point CIs
    cov = s2 * np.linalg.inv(aw.T @ aw)
    rows = []
    for i, key in enumerate(ROLL_PITCH_K[axis]):
        rows.append(Row(m.section, key, k[i], Z95 * np.sqrt(cov[i, i]), "s/m", reference[m.section][key], "identified",
                        f"{len(pts)} segments, gain ratio vs hover (eq. 5.19)"))
    return rows, pts


def tilt_angle(seg):
    """(speed along the path, tilt α toward the motion, sideslip β) per sample of a steady
    segment: α is the angle of the thrust axis (−z_B) from the vertical in the plane of the
    velocity, negative when the thrust leans into the motion (thesis sign, Fig. 5.11)."""
    log = seg.log
    r = dcm_eb(log.q_eb[seg.sl])
    thrust_ned = -r[:, :, 2]                 # −z_B in NED
    v = log.vel_ned_m_s[seg.sl]
    vh = v[:, :2]
    speed = np.linalg.norm(vh, axis=1)
    dirn = vh / np.maximum(speed[:, None], 1e-9)
    along = np.sum(thrust_ned[:, :2] * dirn, axis=1)
    alpha = -np.arctan2(along, -thrust_ned[:, 2])
    yaw = np.arctan2(r[:, 1, 0], r[:, 0, 0])
    beta = np.arctan2(vh[:, 1], vh[:, 0]) - yaw
    beta = (beta + np.pi) % (2 * np.pi) - np.pi
    return speed, alpha, beta


def identify_tilt(log, reference, min_speed_m_s=2.0):
    """c1, c2 of eq. 5.16 per direction, linear least squares through the origin."""
    rows, points, skipped = [], {}, {}
    samples = {k: ([], []) for k in TILT_DIRS}
    for seg in steady_segments(log):
        sp, al, be = tilt_angle(seg)
        keep = sp > min_speed_m_s
        if not np.any(keep):
            continue
        b = np.median(be[keep])
        if abs(b) < np.radians(15):
            key = "fwd"
        elif abs(b) > np.radians(165):
            key = "bwd"
        elif abs(abs(b) - np.pi / 2) < np.radians(15):
            key = "swd"
        else:
            continue
        samples[key][0].append(sp[keep])
        samples[key][1].append(al[keep])
    for key, (sps, als) in samples.items():
        name = TILT_DIRS[key]
        if not sps:
            skipped[f"tilt {name}"] = "no steady segment in this direction"
            continue
        sp, al = np.concatenate(sps), np.concatenate(als)
        distinct = np.unique(np.round(sp))
        if len(distinct) < 2:
            skipped[f"tilt {name}"] = f"steady flight at one speed only ({distinct.tolist()} m/s): c1, c2 need two"
            continue
        a = np.column_stack([sp, sp ** 2])
        c, *_ = np.linalg.lstsq(a, al, rcond=None)
        r = al - a @ c
        # samples within a leg are correlated: count one independent sample per second
        n_eff = max(len(sp) * log.dt_s, 3.0)
        cov = np.var(r) * np.linalg.inv(a.T @ a) * (len(sp) / n_eff)
        for i, k in enumerate((f"c1_{key}", f"c2_{key}")):
            rows.append(Row("tilt", k, c[i], Z95 * np.sqrt(cov[i, i]), "rad s/m" if i == 0 else "rad s^2/m^2",
                            reference["tilt"][k], "identified", f"{len(sps)} steady legs, {len(distinct)} speeds"))
        points[key] = (sp, al)
    return rows, points, skipped


def identify(log, reference, fixed=None, delay_s=None, output="mean", axes=("roll", "pitch", "yaw", "heave")):
    """Everything identifiable in `log`; raises NotIdentifiableError when nothing is."""
    res = Result(log.path)
    segs = chirp_segments(log)
    if not segs:
        raise NotIdentifiableError(log.path, "no chirp segment in the log (ACTUATOR_CONTROL_TARGET controls[5] "
                                   "never non-zero for 4 s or more): nothing was excited")
    for axis in axes:
        mine = [s for s in segs if s.axis == axis]
        try:
            fx = {k: v for k, v in (fixed or {}).items() if k in AXES[axis].phys_names} or None
            res.axes[axis] = identify_axis(axis, mine, reference, fx, delay_s, output)
        except NotIdentifiableError as e:
            res.skipped[axis] = e.reason
            continue
        if axis in ROLL_PITCH_K and any(s.condition != "hover" for s in mine):
            try:
                rows, pts = identify_gains(axis, mine, res.axes[axis].fit, reference, output)
                res.gains += rows
                res.gain_points[axis] = pts
            except NotIdentifiableError as e:
                res.skipped[f"{axis} velocity gains"] = e.reason
        elif axis in ROLL_PITCH_K:
            res.skipped[f"{axis} velocity gains"] = "no chirp in forward/sideways flight"
    res.tilt, res.tilt_points, sk = identify_tilt(log, reference)
    res.skipped.update(sk)
    if not res.axes:
        raise NotIdentifiableError(log.path, "; ".join(f"{k}: {v}" for k, v in res.skipped.items() if k in axes))
    return res


def validate(res, log, output="mean"):
    """VAF of the identified models, simulated on the hover chirps of another log."""
    out = {}
    for axis, ar in res.axes.items():
        m = AXES[axis]
        segs = [s for s in chirp_segments(log, axis) if s.condition == "hover"]
        out[axis] = [(s.describe(), vaf(m, ar.fit.theta, ar.fit.delay_s, axis_data(m, s), output)) for s in segs]
    return out
