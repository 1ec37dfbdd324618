"""One-page HTML flight report bundling the figures (PNG embedded as base64, SVG linked)."""
import base64
import html

import numpy as np

# ArduCopter custom-mode numbers the daemon uses (docs/akrod.md, HEARTBEAT).
MODE_NAMES = {0: "STABILIZE", 1: "ACRO", 3: "AUTO", 4: "GUIDED", 5: "LOITER", 6: "RTL", 9: "LAND", 16: "POSHOLD"}

MISSING = ("This log has no reference path R*: it was not in the standard telemetry of the daemon that wrote "
           "it (before the POSITION_TARGET_LOCAL_NED / ATTITUDE_TARGET streams); targets shown are NAV_CONTROLLER_OUTPUT (nav_roll, nav_pitch, nav_bearing, "
           "alt_error) only, without rate references or the attitude reference q_ref.")
LOGGED = ("Reference: the trajectory generator's path R* (thesis §7.2) as logged, POSITION_TARGET_LOCAL_NED "
          "(position, velocity) and ATTITUDE_TARGET (q_ref, reference body rates, nominal collective).")


def summary(flight):
    """Key figures of the flight as (label, value) rows."""
    e = flight.get("LOCAL_POSITION_NED")
    t0, t1 = float(e["t"][0]), float(e["t"][-1])
    p = flight.estimate_ned_m()
    v = np.linalg.norm(np.column_stack([e["vx"], e["vy"], e["vz"]]), axis=1)
    step = np.linalg.norm(np.diff(p, axis=0), axis=1).sum()
    rows = [("log", flight.path), ("MAVLink frames", f"{flight.n_frames}"),
            ("vehicle time", f"{t0:.1f} … {t1:.1f} s ({t1 - t0:.1f} s)"),
            ("path length (estimate)", f"{step:.0f} m"),
            ("max altitude above home (estimate)", f"{-p[:, 2].min():.1f} m"),
            ("max speed (estimate)", f"{v.max():.1f} m/s"),
            ("mission items reached", ", ".join(f"#{s} at {t:.1f} s" for t, s in flight.reached) or "none"),
            ("modes", ", ".join(f"{MODE_NAMES.get(m, m)} at {t:.1f} s" for t, m in flight.modes) or "none")]
    if flight.has("POSITION_TARGET_LOCAL_NED"):
        r = flight.get("POSITION_TARGET_LOCAL_NED")
        ref = flight.reference_ned_m()
        dev = np.linalg.norm(np.column_stack([np.interp(r["t"], e["t"], p[:, i]) for i in range(3)]) - ref, axis=1)
        rows.append(("path error (estimate − reference R*), RMS / max", f"{np.sqrt((dev ** 2).mean()):.2f} m / {dev.max():.2f} m"))
    if flight.has_truth:
        s = flight.get("SIM_STATE")
        tn = flight.truth_ned_m()
        err = p - np.column_stack([np.interp(e["t"], s["t"], tn[:, i]) for i in range(3)])
        rows.append(("navigation error (estimate − truth), RMS / max", f"{np.sqrt((err ** 2).sum(1).mean()):.2f} m / "
                                                                      f"{np.linalg.norm(err, axis=1).max():.2f} m"))
    else:
        rows.append(("truth", "no SIM_STATE in this log (not a simulated flight)"))
    return rows


def reference_note(flight):
    """What the figures show as the reference (HTML)."""
    if flight.has_reference:
        return html.escape(LOGGED)
    return "<em>Missing from the telemetry:</em> " + html.escape(MISSING)


def figure_html(stem, title, png, svg=None):
    """One figure: the PNG embedded as base64, linked with its SVG (if any) and PNG files."""
    data = base64.b64encode(png.read_bytes()).decode("ascii")
    links = (f'<a href="{svg.name}">SVG</a>, ' if svg is not None else "") + f'<a href="{png.name}">PNG</a>'
    return (f'<figure id="{stem}"><img alt="{html.escape(title)}" src="data:image/png;base64,{data}">'
            f'<figcaption>{html.escape(title)} — {links}</figcaption></figure>')


def html_page(title, body, max_width_px=1000):
    """The report page around `body` (HTML): the flight report's style, also used by
    tools/verify/report.py."""
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:{max_width_px}px;margin:auto}}img{{max-width:100%}}
th{{text-align:left;padding-right:1em}}figure{{margin:1em 0}}figcaption{{font-size:90%;color:#444}}</style>
</head><body>
<h1>{html.escape(title)}</h1>
{body}
</body></html>
"""


def write_report(flight, rendered, out_path):
    rows = "\n".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in summary(flight))
    figs = [figure_html(stem, title, png, svg) for stem, title, png, svg in rendered]
    texts = "\n".join(f"<li>{t:.1f} s [{sev}] {html.escape(txt)}</li>" for t, sev, txt in flight.texts)
    body = f"""<table>{rows}</table>
<p>{reference_note(flight)}</p>
{''.join(figs)}
<h2>Status texts</h2><ul>{texts}</ul>"""
    out_path.write_text(html_page("akro flight report", body), encoding="utf-8")
    return out_path
