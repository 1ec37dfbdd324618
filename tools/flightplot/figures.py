"""The thesis-style figures (Gerig 2008 ch. 8): flight path with glyphs (Figs. 8.23, 8.27, 8.32,
8.36), per-axis angle/rate/control (Figs. 8.1-8.7), velocity along the path (Figs. 8.3, 8.11) and
the guidance errors. Each builder returns a matplotlib Figure; `FIGURES` lists them in report order.
The reference is the logged R* (POSITION_TARGET_LOCAL_NED, ATTITUDE_TARGET) when the log has it,
else the targets NAV_CONTROLLER_OUTPUT carries (logs of older daemons)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .glyph import glyph_lines_enu  # noqa: E402

C_EST, C_TRUE, C_REF, C_CMD = "tab:blue", "tab:orange", "k", "tab:green"
GLYPH_COUNT = 14   # glyphs drawn along the path
AIRBORNE_M = 1.0   # height above home that counts as airborne (glyph spacing)


def _events(ax, flight, label=False):
    """Dotted vertical lines where a mission item was reached (MISSION_ITEM_REACHED)."""
    for t, seq in flight.reached:
        ax.axvline(t, color="0.6", lw=0.7, ls=":")
        if label:
            ax.annotate(f"#{seq}", (t, 0.98), xycoords=("data", "axes fraction"), fontsize=7,
                        ha="left", va="top", color="0.4")


def _finish(fig, axes, flight, title, xlabel="time t [s]"):
    for ax in axes:
        _events(ax, flight, label=ax is axes[0])
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)
    axes[-1].set_xlabel(xlabel)
    if flight.reached:
        axes[-1].annotate("dotted lines: mission item #n reached", (0.0, -0.28), xycoords="axes fraction",
                          fontsize=7, color="0.4")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def wrapped_deg(rad):
    """Angle in degrees wrapped to [-180, 180) with NaN at the ±180 wrap, so no vertical jump is drawn
    and estimate and truth stay comparable (unwrapping drifts apart by multiples of 360 deg)."""
    d = (np.degrees(np.asarray(rad, dtype=float)) + 180.0) % 360.0 - 180.0
    out = d.copy()
    out[1:][np.abs(np.diff(d)) > 180.0] = np.nan
    return out


def _interp_att(flight, t):
    a = flight.get("ATTITUDE")
    # Unwrap before interpolating so a ±180° flip does not average to 0.
    return tuple(np.interp(t, a["t"], np.unwrap(a[k])) for k in ("roll", "pitch", "yaw"))


def _airborne_span(t, p):
    """First and last time the path is more than AIRBORNE_M above home."""
    up = np.flatnonzero(-p[:, 2] > AIRBORNE_M)
    return (t[up[0]], t[up[-1]]) if len(up) else (t[0], t[-1])


def _glyph_samples(t, p):
    """Indices of GLYPH_COUNT samples evenly spaced in time over the airborne part."""
    if len(t) == 0:
        return np.array([], dtype=int)
    t0, t1 = _airborne_span(t, p)
    return np.unique(np.searchsorted(t, np.linspace(t0, t1, GLYPH_COUNT)).clip(0, len(t) - 1))


def _glyph_size(*paths):
    span = max(float(np.ptp(p[:, :2], axis=0).max()) for p in paths)
    return max(2.0, 0.06 * span)


def _paths(flight):
    e = flight.get("LOCAL_POSITION_NED")
    out = [("estimate", e["t"], flight.estimate_ned_m(), C_EST)]
    if flight.has_truth:
        out.append(("truth (SIM_STATE)", flight.get("SIM_STATE")["t"], flight.truth_ned_m(), C_TRUE))
    return out


def _ref_path(flight):
    """The logged reference path R* (NED), or None for logs without POSITION_TARGET_LOCAL_NED."""
    return flight.reference_ned_m() if flight.has("POSITION_TARGET_LOCAL_NED") else None


REF_PATH_LABEL = "reference path R* (POSITION_TARGET_LOCAL_NED)"


def fig_path_3d(flight):
    fig = plt.figure(figsize=(8, 6.5))
    ax = fig.add_subplot(projection="3d")
    paths = _paths(flight)
    ref = _ref_path(flight)
    size = _glyph_size(*(p for _, _, p, _ in paths))
    if ref is not None:
        ax.plot(ref[:, 1], ref[:, 0], -ref[:, 2], color=C_REF, lw=0.9, ls=":", label=REF_PATH_LABEL, zorder=5)
    for name, t, p, c in paths:
        ax.plot(p[:, 1], p[:, 0], -p[:, 2], color=c, lw=1.0, label=f"path, {name}")
    # Glyphs on the truth if there is one (true attitude), else on the estimate.
    name, t, p, c = paths[-1]
    roll, pitch, yaw = _truth_or_est_att(flight, t)
    for i in _glyph_samples(t, p):
        for _, ln in glyph_lines_enu(p[i], roll[i], pitch[i], yaw[i], size):
            ax.plot(ln[:, 0], ln[:, 1], ln[:, 2], color="0.2", lw=0.7)
    ax.plot([], [], color="0.2", lw=0.7, label=f"helicopter ({name}), every {_fmt_s(_glyph_dt(t, p))} s")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.set_zlabel("altitude above home [m]")
    ax.set_title("Flight path (3-D)")
    _equal_3d(ax, [p for _, _, p, _ in paths] + ([ref] if ref is not None else []))
    ax.legend(loc="upper left", fontsize=7)
    fig.tight_layout()
    return fig


def _fmt_s(x):
    return f"{x:.0f}" if x >= 10 else f"{x:.2g}"


def _glyph_dt(t, p):
    t0, t1 = _airborne_span(t, p)
    return (t1 - t0) / max(1, GLYPH_COUNT - 1)


def _truth_or_est_att(flight, t):
    if flight.has_truth and len(t) == len(flight.get("SIM_STATE")["t"]):
        s = flight.get("SIM_STATE")
        return s["roll"], s["pitch"], s["yaw"]
    return _interp_att(flight, t)


def _equal_3d(ax, paths):
    """Equal metres on all three axes (as the thesis path figures), the box shaped to the data; the
    vertical extent is padded to at least a tenth of the horizontal one so level flight is not flat."""
    allp = np.vstack(paths)
    enu = np.column_stack([allp[:, 1], allp[:, 0], -allp[:, 2]])
    lo, hi = enu.min(axis=0), enu.max(axis=0)
    rng = np.maximum(hi - lo, 1.0)
    rng[:2] = rng[:2].max()                 # square ground footprint
    rng[2] = max(rng[2], 0.1 * rng[0])
    mid = 0.5 * (lo + hi)
    z0 = max(lo[2] - 0.05 * rng[2], mid[2] - 0.5 * rng[2]) if lo[2] >= 0 else mid[2] - 0.5 * rng[2]
    ax.set_xlim(mid[0] - 0.5 * rng[0], mid[0] + 0.5 * rng[0])
    ax.set_ylim(mid[1] - 0.5 * rng[1], mid[1] + 0.5 * rng[1])
    ax.set_zlim(z0, z0 + rng[2])
    ax.set_box_aspect(tuple(rng))


def fig_path_top(flight):
    fig, ax = plt.subplots(figsize=(7, 7))
    paths = _paths(flight)
    size = _glyph_size(*(p for _, _, p, _ in paths))
    ref = _ref_path(flight)
    if ref is not None:
        ax.plot(ref[:, 1], ref[:, 0], color=C_REF, lw=0.9, ls=":", label=REF_PATH_LABEL, zorder=5)
    for name, t, p, c in paths:
        ax.plot(p[:, 1], p[:, 0], color=c, lw=1.0, label=f"path, {name}")
    name, t, p, c = paths[-1]
    roll, pitch, yaw = _truth_or_est_att(flight, t)
    for i in _glyph_samples(t, p):
        for _, ln in glyph_lines_enu(p[i], roll[i], pitch[i], yaw[i], size):
            ax.plot(ln[:, 0], ln[:, 1], color="0.2", lw=0.7)
    ax.plot([], [], color="0.2", lw=0.7, label=f"helicopter ({name}), every {_fmt_s(_glyph_dt(t, p))} s")
    ax.plot([0], [0], "k^", ms=6, label="home")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("Flight path, top view")
    ax.grid(True, lw=0.3)
    ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    return fig


_AXIS = {  # name: (ATTITUDE angle, rate, SIM_STATE angle, gyro, NAV target, servo field, control label)
    "roll": ("roll", "rollspeed", "roll", "xgyro", "nav_roll", "d_lat", "lateral cyclic δ_lat [-]"),
    "pitch": ("pitch", "pitchspeed", "pitch", "ygyro", "nav_pitch", "d_lon", "longitudinal cyclic δ_lon [-]"),
    "yaw": ("yaw", "yawspeed", "yaw", "zgyro", "nav_bearing", "d_yaw", "tail rotor δ_yaw [-]"),
}
_SYM = {"roll": ("φ", "p"), "pitch": ("θ", "q"), "yaw": ("ψ", "r")}


def _fig_axis(flight, axis):
    angle, rate, s_angle, s_gyro, target, servo, ctl_label = _AXIS[axis]
    sym, rsym = _SYM[axis]
    a = flight.get("ATTITUDE")
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True)
    axes[0].plot(a["t"], wrapped_deg(a[angle]), color=C_EST, lw=0.9, label=f"{sym} estimate")
    if flight.has_truth:
        s = flight.get("SIM_STATE")
        axes[0].plot(s["t"], wrapped_deg(s[s_angle]), color=C_TRUE, lw=0.9, ls="--", label=f"{sym} truth")
        axes[1].plot(s["t"], np.degrees(s[s_gyro]), color=C_TRUE, lw=0.9, ls="--", label=f"{rsym} truth")
    if flight.has("ATTITUDE_TARGET"):
        # The logged reference: q_ref of calcQuatRef (eq. 7.32) and the reference body rates.
        r = flight.get("ATTITUDE_TARGET")
        axes[0].plot(r["t"], wrapped_deg(r[axis]), color=C_REF, lw=0.8, ls=":", label=f"{sym} reference (ATTITUDE_TARGET q_ref)")
        axes[1].plot(r["t"], np.degrees(r[f"body_{axis}_rate"]), color=C_REF, lw=0.8, ls=":",
                     label=f"{rsym} reference (ATTITUDE_TARGET)")
    elif flight.has("NAV_CONTROLLER_OUTPUT"):
        # Older logs: the target reconstructed from NAV_CONTROLLER_OUTPUT.
        n = flight.get("NAV_CONTROLLER_OUTPUT")
        ref = wrapped_deg(np.radians(n[target]))
        axes[0].plot(n["t"], ref, color=C_REF, lw=0.8, ls=":", label=f"{sym} target (NAV_CONTROLLER_OUTPUT.{target})")
    axes[0].set_ylabel(f"{axis} angle {sym} [deg]")
    axes[1].plot(a["t"], np.degrees(a[rate]), color=C_EST, lw=0.9, label=f"{rsym} estimate")
    axes[1].set_ylabel(f"{axis} rate {rsym} [deg/s]")
    _control(axes[2], flight, servo, ctl_label)
    return _finish(fig, axes, flight, f"{axis.capitalize()} axis: angle, rate and control")


def _control(ax, flight, servo, label):
    if flight.has("SERVO_OUTPUT_RAW"):
        so = flight.get("SERVO_OUTPUT_RAW")
        ax.step(so["t"], so[servo], where="post", color=C_CMD, lw=0.9, label=f"{servo} (SERVO_OUTPUT_RAW)")
        # Zoom on small commands (hover trims are a few %), never beyond the ±1 saturation.
        peak = float(np.abs(so[servo]).max()) if len(so[servo]) else 1.0
        lim = min(1.05, max(0.05, 1.2 * peak))
        ax.set_ylim(-lim, lim)
    ax.set_ylabel(label)


def fig_axis_roll(flight):
    return _fig_axis(flight, "roll")


def fig_axis_pitch(flight):
    return _fig_axis(flight, "pitch")


def fig_axis_yaw(flight):
    return _fig_axis(flight, "yaw")


def fig_axis_heave(flight):
    e = flight.get("LOCAL_POSITION_NED")
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True)
    axes[0].plot(e["t"], -e["z"], color=C_EST, lw=0.9, label="h estimate")
    axes[1].plot(e["t"], -e["vz"], color=C_EST, lw=0.9, label="climb rate estimate")
    if flight.has_truth:
        s = flight.get("SIM_STATE")
        axes[0].plot(s["t"], -flight.truth_ned_m()[:, 2], color=C_TRUE, lw=0.9, ls="--", label="h truth")
        axes[1].plot(s["t"], -s["vd"], color=C_TRUE, lw=0.9, ls="--", label="climb rate truth")
    if flight.has("POSITION_TARGET_LOCAL_NED"):
        r = flight.get("POSITION_TARGET_LOCAL_NED")
        axes[0].plot(r["t"], -r["z"], color=C_REF, lw=0.8, ls=":", label="h reference (POSITION_TARGET_LOCAL_NED)")
        axes[1].plot(r["t"], -r["vz"], color=C_REF, lw=0.8, ls=":", label="climb rate reference")
    elif flight.has("NAV_CONTROLLER_OUTPUT"):
        n = flight.get("NAV_CONTROLLER_OUTPUT")
        # alt_error = target - current (MAVLink definition): target = estimate + error.
        h_est = np.interp(n["t"], e["t"], -e["z"])
        axes[0].plot(n["t"], h_est + n["alt_error"], color=C_REF, lw=0.8, ls=":", label="h target (h + alt_error)")
    axes[0].set_ylabel("altitude above home h [m]")
    axes[1].set_ylabel("climb rate −v_D [m/s]")
    _control(axes[2], flight, "d_col", "collective δ_col [-]")
    return _finish(fig, axes, flight, "Heave axis: altitude, climb rate and collective")


def fig_velocity(flight):
    e = flight.get("LOCAL_POSITION_NED")
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    v_est = np.column_stack([e["vx"], e["vy"], e["vz"]])
    axes[0].plot(e["t"], np.linalg.norm(v_est, axis=1), color=C_EST, lw=0.9, label="|v| estimate")
    if flight.has_truth:
        s = flight.get("SIM_STATE")
        axes[0].plot(s["t"], np.linalg.norm(np.column_stack([s["vn"], s["ve"], s["vd"]]), axis=1),
                     color=C_TRUE, lw=0.9, ls="--", label="|v| truth")
    if flight.has("POSITION_TARGET_LOCAL_NED"):
        r = flight.get("POSITION_TARGET_LOCAL_NED")
        axes[0].plot(r["t"], np.linalg.norm(np.column_stack([r["vx"], r["vy"], r["vz"]]), axis=1), color=C_REF, lw=0.8,
                     ls=":", label="|v| reference (POSITION_TARGET_LOCAL_NED)")
    axes[0].set_ylabel("speed along path |v| [m/s]")
    for k, name, c in (("vx", "v_N", "tab:red"), ("vy", "v_E", "tab:purple"), ("vz", "v_D", "tab:brown")):
        axes[1].plot(e["t"], e[k], color=c, lw=0.9, label=f"{name} estimate")
    axes[1].set_ylabel("velocity, NED [m/s]")
    return _finish(fig, axes, flight, "Velocity along the path")


def fig_guidance(flight):
    n_axes = 3 + (1 if flight.has_truth else 0)
    fig, axes = plt.subplots(n_axes, 1, figsize=(10, 2.2 * n_axes + 1), sharex=True)
    if flight.has("NAV_CONTROLLER_OUTPUT"):
        n = flight.get("NAV_CONTROLLER_OUTPUT")
        axes[0].plot(n["t"], n["wp_dist"], color=C_EST, lw=0.9, label="wp_dist")
        axes[1].plot(n["t"], n["xtrack_error"], color=C_EST, lw=0.9, label="xtrack_error")
        axes[2].plot(n["t"], n["alt_error"], color=C_EST, lw=0.9, label="alt_error (target - h)")
    axes[0].set_ylabel("distance to waypoint [m]")
    axes[1].set_ylabel("cross-track error [m]")
    axes[2].set_ylabel("altitude error [m]")
    if flight.has_truth:
        e, s = flight.get("LOCAL_POSITION_NED"), flight.get("SIM_STATE")
        tn = flight.truth_ned_m()
        for i, name, c in ((0, "N", "tab:red"), (1, "E", "tab:purple"), (2, "D", "tab:brown")):
            err = flight.estimate_ned_m()[:, i] - np.interp(e["t"], s["t"], tn[:, i])
            axes[3].plot(e["t"], err, color=c, lw=0.9, label=f"{name} estimate − truth")
        axes[3].set_ylabel("navigation error [m]")
    return _finish(fig, axes, flight, "Guidance (NAV_CONTROLLER_OUTPUT) and navigation errors")


HOVER_SPEED_M_S = 0.3   # horizontal estimated speed below which the helicopter counts as hovering


def hover_window(flight):
    """(t, NED [m], source name) of the longest stretch of hover (estimated horizontal speed
    < HOVER_SPEED_M_S, airborne), truth (SIM_STATE) when logged, else the estimate; None if there
    is no stretch of 10 samples."""
    e = flight.get("LOCAL_POSITION_NED")
    te, pe = e["t"], flight.estimate_ned_m()
    hov = (np.hypot(e["vx"], e["vy"]) < HOVER_SPEED_M_S) & (-pe[:, 2] > AIRBORNE_M)
    best, start = (0, 0), None
    for i, h in enumerate(list(hov) + [False]):
        if h and start is None:
            start = i
        elif not h and start is not None:
            best = max(best, (i - start, start), key=lambda b: b[0])
            start = None
    n, i0 = best
    if n < 10:
        return None
    t0, t1 = te[i0], te[i0 + n - 1]
    if flight.has_truth:
        ts, p = flight.get("SIM_STATE")["t"], flight.truth_ned_m()
        sel = (ts >= t0) & (ts <= t1)
        if sel.sum() >= 10:
            return ts[sel], p[sel], "truth (SIM_STATE)"
    return te[i0:i0 + n], pe[i0:i0 + n], "estimate"


def fig_hover_scatter(flight):
    """Horizontal position about its mean over the longest hover, with the 1σ and 2σ circles
    (σ per axis of the scatter, √((σ_N² + σ_E²)/2); a 2-D Gaussian puts 39 % / 86 % inside)."""
    fig, ax = plt.subplots(figsize=(7, 7))
    w = hover_window(flight)
    if w is None:
        ax.plot([], [], label="no hover stretch in this log")
    else:
        t, p, name = w
        d = p[:, :2] - p[:, :2].mean(axis=0)
        sigma = np.sqrt((d[:, 0].var() + d[:, 1].var()) / 2)
        r = np.hypot(d[:, 0], d[:, 1])
        c = C_TRUE if name.startswith("truth") else C_EST
        ax.plot(d[:, 1], d[:, 0], ".", ms=5, color=c, label=f"{name}, {t[-1] - t[0]:.0f} s from t = {t[0]:.0f} s, RMS {np.sqrt((r ** 2).mean()):.3f} m")
        a = np.linspace(0, 2 * np.pi, 181)
        for k, ls in ((1, "-"), (2, "--")):
            inside = (r <= k * sigma).mean() * 100
            ax.plot(k * sigma * np.sin(a), k * sigma * np.cos(a), "k", ls=ls, lw=0.9, label=f"{k}σ = {k * sigma:.3f} m ({inside:.0f} % inside)")
    ax.set_xlabel("East about the mean [m]")
    ax.set_ylabel("North about the mean [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("Hover scatter, horizontal")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    return fig


def fig_rotor(flight):
    """Rotor speed, collective, height and speeds (issue 20: spool-up, engine failure, and the
    autorotation to come): RAW_RPM index 0, δcol, h, climb rate and ground speed."""
    r = flight.get("RAW_RPM")
    main = r["index"] == 0
    e = flight.get("LOCAL_POSITION_NED")
    fig, axes = plt.subplots(4, 1, figsize=(10, 9), sharex=True)
    axes[0].plot(r["t"][main], r["frequency"][main], color=C_EST, lw=0.9, label="main rotor (RAW_RPM)")
    axes[0].set_ylabel("rotor speed [rpm]")
    _control(axes[1], flight, "d_col", "collective δ_col [-]")
    axes[2].plot(e["t"], -e["z"], color=C_EST, lw=0.9, label="h estimate")
    if flight.has_truth:
        s = flight.get("SIM_STATE")
        axes[2].plot(s["t"], -flight.truth_ned_m()[:, 2], color=C_TRUE, lw=0.9, ls="--", label="h truth")
    axes[2].set_ylabel("altitude above home h [m]")
    axes[3].plot(e["t"], -e["vz"], color=C_EST, lw=0.9, label="climb rate −v_D estimate")
    axes[3].plot(e["t"], np.hypot(e["vx"], e["vy"]), color=C_CMD, lw=0.9, label="ground speed estimate")
    axes[3].set_ylabel("speed [m/s]")
    return _finish(fig, axes, flight, "Rotor speed, collective, height and speeds")


# (file stem, title, builder, expected number of axes given has_truth)
FIGURES = [
    ("path_3d", "Flight path, 3-D (cf. Figs. 8.23, 8.27, 8.32, 8.36)", fig_path_3d, lambda truth: 1),
    ("path_top", "Flight path, top view", fig_path_top, lambda truth: 1),
    ("axis_roll", "Roll axis (cf. Figs. 8.1-8.7)", fig_axis_roll, lambda truth: 3),
    ("axis_pitch", "Pitch axis", fig_axis_pitch, lambda truth: 3),
    ("axis_yaw", "Yaw axis", fig_axis_yaw, lambda truth: 3),
    ("axis_heave", "Heave axis", fig_axis_heave, lambda truth: 3),
    ("velocity", "Velocity along the path (cf. Figs. 8.3, 8.11)", fig_velocity, lambda truth: 2),
    ("guidance", "Guidance and navigation errors", fig_guidance, lambda truth: 4 if truth else 3),
    ("hover_scatter", "Hover scatter with the 1σ / 2σ circles", fig_hover_scatter, lambda truth: 1),
]


# Figures drawn only when the log has what they show: (stem, title, builder, axes, wanted).
OPTIONAL_FIGURES = [
    ("rotor", "Rotor speed, collective, height and speeds", fig_rotor, lambda truth: 4, lambda flight: flight.has("RAW_RPM")),
]


def render_all(flight, out_dir):
    """Write every figure as PNG and SVG into out_dir (the optional ones when the log has their
    data); returns [(stem, title, png path, svg path)]."""
    out = []
    optional = [f[:4] for f in OPTIONAL_FIGURES if f[4](flight)]
    for stem, title, build, _ in FIGURES + optional:
        fig = build(flight)
        png, svg = out_dir / f"{stem}.png", out_dir / f"{stem}.svg"
        fig.savefig(png, dpi=110)
        fig.savefig(svg)
        plt.close(fig)
        out.append((stem, title, png, svg))
    return out
