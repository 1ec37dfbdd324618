"""Figures like thesis Figs. 5.3, 5.5, 5.7, 5.9 (input; measured vs model output; zoom at high
frequency), 5.4 (singular values of the identified rate and angle subsystems vs the reference),
plus the velocity-gain and tilt-law fits. Each is written as PNG and SVG."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .identify import ROLL_PITCH_K  # noqa: E402
from .models import AXES  # noqa: E402
from .pem import predict  # noqa: E402

THESIS_FIG = {"roll": "5.3", "pitch": "5.5", "yaw": "5.7", "heave": "5.9"}
INPUT_LABEL = {"roll": r"$\delta_{lat}$ [–]", "pitch": r"$\delta_{lon}$ [–]", "yaw": r"$\delta_{yaw}$ [–]",
               "heave": r"$\delta_{col}$ [–]"}
OUTPUT_LABEL = {"roll": "p [rad/s]", "pitch": "q [rad/s]", "yaw": "r [rad/s]", "heave": r"$a_z$ [m/s$^2$]"}


def _save(fig, out_dir, name):
    paths = []
    for ext in ("png", "svg"):
        p = out_dir / f"{name}.{ext}"
        fig.savefig(p, dpi=110 if ext == "png" else None)
        paths.append(p)
    plt.close(fig)
    return paths


def time_fit(ar, out_dir):
    """Input, measured vs model output, and a zoom at the highest frequencies of the first segment."""
    axis, f = ar.axis, ar.fit
    m = AXES[axis]
    d = f.data[0]
    seg = ar.segments[0]
    k0 = d.n_lead
    t = d.t_s
    yhat = predict(m, f.theta, f.delay_s, d, f.output)
    bias = np.mean((d.y - yhat)[k0:])
    y_meas, y_mod = d.y + d.y_raw[k0:].mean(), yhat + bias + d.y_raw[k0:].mean()
    chirp = seg.log.chirp_du[seg.sl]
    n_rows = 4 if axis == "heave" else 3
    fig, ax = plt.subplots(n_rows, 1, figsize=(9, 2.3 * n_rows), constrained_layout=True)
    ax[0].plot(t, d.u_raw - chirp, "C1--", lw=1, label="command without chirp (pilot/controller)")
    ax[0].plot(t, d.u_raw, "C0", lw=0.8, label="command with chirp (to the servo)")
    ax[0].set_ylabel(INPUT_LABEL[axis])
    ax[1].plot(t[k0:], y_meas[k0:], "C0", lw=0.8, label="experiment")
    ax[1].plot(t[k0:], y_mod[k0:], "C3--", lw=0.9, label=f"model (VAF {f.vaf[0]:.1f} %)")
    ax[1].set_ylabel(OUTPUT_LABEL[axis])
    # zoom: 6 s around the top of the sweep (the highest frequency, middle of the chirp)
    on = np.flatnonzero(seg.log.chirp_ch[seg.sl] != 0)
    tc = t[on[len(on) // 2]] if len(on) else t[len(t) // 2]
    z = (t >= tc - 3) & (t <= tc + 3)
    ax[2].plot(t[z], y_meas[z], "C0", lw=0.9, label="experiment")
    ax[2].plot(t[z], y_mod[z], "C3--", lw=1.0, label="model")
    ax[2].set_ylabel(OUTPUT_LABEL[axis])
    if axis == "heave":
        from .lti import discretise, simulate
        a, b, _ = m.ss(f.theta)
        w_mod = simulate(discretise(a, b, np.array([1.0, 0.0]), d.dt_s, f.delay_s, "point"), d.u)
        w_meas = seg.log.vel_b_m_s()[seg.sl, 2]
        w_meas = w_meas - w_meas[k0:].mean()
        ax[3].plot(t[k0:], w_meas[k0:], "C0", lw=0.8, label="experiment (EKF)")
        ax[3].plot(t[k0:], w_mod[k0:] - w_mod[k0:].mean(), "C3--", lw=0.9, label="model")
        ax[3].set_ylabel(r"$w_B$ − mean [m/s]")
    for a_ in ax:
        a_.grid(alpha=0.3)
        a_.legend(loc="upper right", fontsize=8)
    ax[-1].set_xlabel("time [s]")
    ax[0].set_title(f"{axis}: identification sequence (cf. thesis Fig. {THESIS_FIG[axis]})\n{seg.describe()}", fontsize=10)
    return _save(fig, out_dir, f"fit_{axis}")


def _mag_db(num, den, w):
    s = 1j * w
    return 20 * np.log10(np.abs(np.polyval(num, s) / np.polyval(den, s)))


def singular_values(res, reference, out_dir):
    """Thesis Fig. 5.4 style: |G_a| (angle, or w for heave) and |G_r| (rate, or a_z) in dB."""
    axes = list(res.axes)
    fig, ax = plt.subplots(len(axes), 1, figsize=(8, 2.8 * len(axes)), constrained_layout=True, squeeze=False)
    w = np.logspace(-3, 3, 600)
    for a_, axis in zip(ax[:, 0], axes):
        m = AXES[axis]
        ar = res.axes[axis]
        num, den = m.tf(ar.fit.theta)
        ref = {k: reference[m.section][k] for k in m.phys_names}
        num_r, den_r = m.phys_tf(ref)
        if axis == "heave":
            pairs = [(r"$G_{heave,w}$ (w)", np.polydiv(num, [1.0, 0.0])[0], np.polydiv(num_r, [1.0, 0.0])[0]),
                     (r"$G_{heave,a}$ ($a_z$)", num, num_r)]
        else:
            pairs = [(rf"$G_{{{axis},a}}$ (angle)", num, num_r), (rf"$G_{{{axis},r}}$ (rate)", num, num_r)]
        for i, (label, n, nr) in enumerate(pairs):
            dd, ddr = (np.polymul(den, [1.0, 0.0]), np.polymul(den_r, [1.0, 0.0])) if (axis != "heave" and i == 0) else (den, den_r)
            a_.semilogx(w, _mag_db(n, dd, w), f"C{i}", lw=1.4, label=f"{label} identified")
            a_.semilogx(w, _mag_db(nr, ddr, w), f"C{i}--", lw=1.0, label=f"{label} reference")
        a_.set_ylim(-40, 40)
        a_.set_ylabel("singular values [dB]")
        a_.grid(alpha=0.3, which="both")
        a_.legend(fontsize=8, loc="lower left")
        a_.set_title(f"{axis} (cf. thesis Figs. 5.4, 5.6, 5.8)")
    ax[-1, 0].set_xlabel("frequency [rad/s]")
    return _save(fig, out_dir, "singular_values")


def gains(res, out_dir):
    if not res.gain_points:
        return []
    fig, ax = plt.subplots(1, len(res.gain_points), figsize=(5 * len(res.gain_points), 3.6),
                           constrained_layout=True, squeeze=False)
    for a_, (axis, pts) in zip(ax[0], res.gain_points.items()):
        p = np.array(pts)
        k = {r.key: r.value for r in res.gains if r.section == axis}
        ku, kv = (k[n] for n in ROLL_PITCH_K[axis])
        fwd = p[:, 0] >= p[:, 1]
        a_.errorbar(p[fwd, 0], p[fwd, 2], yerr=p[fwd, 3], fmt="o", label="forward chirps (|u_B|)")
        a_.errorbar(p[~fwd, 1], p[~fwd, 2], yerr=p[~fwd, 3], fmt="s", label="sideways chirps (|v_B|)")
        sp = np.linspace(0, max(p[:, :2].max(), 1.0), 20)
        a_.plot(sp, 1 + ku * sp, "C0--", label=f"1 + k_u·|u| (k_u = {ku:.4f})")
        a_.plot(sp, 1 + kv * sp, "C1--", label=f"1 + k_v·|v| (k_v = {kv:.4f})")
        a_.set_xlabel("speed [m/s]")
        a_.set_ylabel("input gain / hover gain [–]")
        a_.set_title(f"{axis}: eq. 5.19")
        a_.grid(alpha=0.3)
        a_.legend(fontsize=8)
    return _save(fig, out_dir, "velocity_gains")


def tilt(res, reference, out_dir):
    if not res.tilt_points:
        return []
    fig, a_ = plt.subplots(figsize=(7, 4), constrained_layout=True)
    c = {r.key: r.value for r in res.tilt}
    for i, (key, (sp, al)) in enumerate(res.tilt_points.items()):
        a_.plot(sp, al, ".", color=f"C{i}", ms=2, alpha=0.4, label=f"{key}: steady flight")
        u = np.linspace(0, sp.max() * 1.05, 50)
        a_.plot(u, c[f"c1_{key}"] * u + c[f"c2_{key}"] * u ** 2, color=f"C{i}", label=f"{key}: identified")
        t = reference["tilt"]
        a_.plot(u, t[f"c1_{key}"] * u + t[f"c2_{key}"] * u ** 2, "--", color=f"C{i}", lw=0.8, label=f"{key}: reference")
    a_.set_xlabel(r"$u_X$ [m/s]")
    a_.set_ylabel(r"$\alpha_{BX}$ [rad]")
    a_.set_title("tilt angle in steady flight (eq. 5.16, cf. thesis Fig. 5.11)")
    a_.grid(alpha=0.3)
    a_.legend(fontsize=7, ncol=2)
    return _save(fig, out_dir, "tilt_law")


def render_all(res, reference, out_dir):
    paths = []
    for ar in res.axes.values():
        paths += time_fit(ar, out_dir)
    paths += singular_values(res, reference, out_dir)
    paths += gains(res, out_dir)
    paths += tilt(res, reference, out_dir)
    return paths
