"""HTML report of an akro-verify campaign: the envelope of all tracks (top view and height over
time), histograms of the lowest point, the path deviation and each maneuver's exit errors, and
the worst run drawn with its reference (flightplot's colours and helicopter glyphs).

Reads the campaign's JSON lines (--runs), DIR/tracks.jsonl (every run thinned to 1 Hz) and
DIR/worst.csv (the worst run's lockstep CSV, akro-fly's format), all written by
`akro-verify --report DIR`; writes DIR/index.html and one PNG per figure.

    python tools/verify/report.py --runs DIR/runs.jsonl --dir DIR [--worst-seed N] [--floor-m 15] [--title T]
"""
import argparse
import html
import json
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tools.flightplot.figures import C_REF, C_TRUE  # noqa: E402
from tools.flightplot.glyph import glyph_lines_enu  # noqa: E402
from tools.flightplot.report import figure_html, html_page  # noqa: E402

C_RUN, C_FAIL = "0.55", "tab:red"
GLYPHS = 12


def read_jsonl(path):
    out = []
    if not Path(path).exists():
        return out
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue  # a line cut by a stopped campaign
    return out


def read_csv(path):
    """The lockstep CSV as a dict of numpy columns (mode is text)."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    head = lines[0].split(",")
    rows = [ln.split(",") for ln in lines[1:]]
    cols = {}
    for i, name in enumerate(head):
        vals = [r[i] for r in rows]
        try:
            cols[name] = np.array([float(v) for v in vals])
        except ValueError:
            cols[name] = np.array(vals)
    return cols


def quantiles(v):
    v = np.sort(np.asarray([x for x in v if x is not None and np.isfinite(x)], dtype=float))
    if len(v) == 0:
        return None
    at = lambda q: v[min(len(v), max(1, int(np.ceil(q * len(v))))) - 1]  # noqa: E731
    return v[0], at(0.05), at(0.5), at(0.95), v[-1], len(v)


def fig_envelope_top(tracks, worst):
    fig, ax = plt.subplots(figsize=(8, 6.5))
    # A long narrow show drawn to scale is a line: past 4:1 the axes are scaled apart.
    n = [v for tr in tracks for v in tr["n"]] or [0.0]
    e = [v for tr in tracks for v in tr["e"]] or [0.0]
    spans = (max(np.ptp(n), 1.0), max(np.ptp(e), 1.0))
    to_scale = max(spans) / min(spans) <= 4.0
    for tr in tracks:
        if tr["ok"]:
            ax.plot(tr["e"], tr["n"], color=C_RUN, lw=0.4, alpha=0.35)
    for tr in tracks:
        if not tr["ok"]:
            ax.plot(tr["e"], tr["n"], color=C_FAIL, lw=0.6, alpha=0.7)
    ax.plot([], [], color=C_RUN, lw=0.8, label=f"{sum(t['ok'] for t in tracks)} good runs (truth, 1 Hz)")
    ax.plot([], [], color=C_FAIL, lw=0.8, label=f"{sum(not t['ok'] for t in tracks)} failed runs")
    if worst is not None:
        ok = np.isfinite(worst["ref_n"])
        ax.plot(worst["ref_e"][ok], worst["ref_n"][ok], color=C_REF, lw=0.9, ls=":", label="worst run: reference R*")
        ax.plot(worst["true_e"], worst["true_n"], color=C_TRUE, lw=1.0, label="worst run: truth")
        p = np.column_stack([worst["true_n"], worst["true_e"], worst["true_d"]])
        span = float(np.ptp(p[:, :2], axis=0).max()) if len(p) else 1.0
        # Glyphs only where the axes are to scale (a stretched helicopter says nothing).
        for i in np.linspace(0, len(p) - 1, GLYPHS).astype(int) if len(p) and to_scale else []:
            for _, ln in glyph_lines_enu(p[i], worst["true_roll"][i], worst["true_pitch"][i], worst["true_yaw"][i], max(2.0, 0.03 * span)):
                ax.plot(ln[:, 0], ln[:, 1], color="0.2", lw=0.6)
    ax.plot([0], [0], "k^", ms=6, label="home")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    if to_scale:
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("Envelope of all tracks, top view" + ("" if to_scale else " (axes not to scale)"))
    ax.grid(True, lw=0.3)
    ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    return fig


def fig_envelope_height(tracks, worst, floor_m):
    fig, ax = plt.subplots(figsize=(9, 4.5))
    if tracks:
        t_max = max((tr["t"][-1] for tr in tracks if tr["t"]), default=1.0)
        grid = np.arange(0.0, t_max + 1.0, 1.0)
        h = np.full((len(tracks), len(grid)), np.nan)
        for k, tr in enumerate(tracks):
            if tr["t"]:
                h[k] = np.interp(grid, tr["t"], tr["alt"], right=np.nan)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN column past the shortest runs
            lo, p5, p95, hi = (np.nanpercentile(h, q, axis=0) for q in (0, 5, 95, 100))
        ax.fill_between(grid, lo, hi, color="0.85", label="min–max of all runs")
        ax.fill_between(grid, p5, p95, color="0.65", label="5–95 %")
        for tr in tracks:
            if not tr["ok"]:
                ax.plot(tr["t"], tr["alt"], color=C_FAIL, lw=0.6, alpha=0.7)
        ax.plot([], [], color=C_FAIL, lw=0.8, label="failed runs")
    if worst is not None:
        t0 = worst["t_s"][0] if len(worst["t_s"]) else 0.0
        ok = np.isfinite(worst["ref_d"])
        ax.plot(worst["t_s"][ok] - t0, -worst["ref_d"][ok], color=C_REF, lw=0.9, ls=":", label="worst run: reference R*")
        ax.plot(worst["t_s"] - t0, -worst["true_d"], color=C_TRUE, lw=1.0, label="worst run: truth")
    ax.axhline(floor_m, color=C_FAIL, lw=0.8, ls="--", label=f"floor {floor_m:g} m")
    ax.set_xlabel("time since arming [s]")
    ax.set_ylabel("height above ground [m]")
    ax.set_title("Envelope of all tracks, height")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)
    fig.tight_layout()
    return fig


def _hist(ax, values, title, xlabel, mark=None):
    v = [x for x in values if x is not None]
    if v:
        ax.hist(v, bins=min(40, max(5, len(v) // 5)), color="tab:blue", alpha=0.8)
    if mark is not None:
        ax.axvline(mark, color=C_FAIL, lw=0.9, ls="--")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel(xlabel, fontsize=8)
    ax.set_ylabel("runs", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(True, lw=0.3)


def fig_histograms(runs, floor_m):
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    _hist(axes[0], [r.get("min_agl_m") for r in runs], "lowest point (floor dashed)", "height above ground [m]", floor_m)
    _hist(axes[1], [r.get("path_rms_m") for r in runs], "path deviation RMS (guided flight)", "[m]")
    _hist(axes[2], [r.get("path_max_m") for r in runs], "path deviation max (guided flight)", "[m]")
    fig.tight_layout()
    return fig


def maneuver_names(runs):
    seen = {}
    for r in runs:
        for m in r.get("maneuvers", []):
            seen.setdefault(m["seq"], m["name"])
    return sorted(seen.items())


def fig_maneuvers(runs):
    names = maneuver_names(runs)
    if not names:
        return None
    fig, axes = plt.subplots(2, len(names), figsize=(2.6 * len(names) + 1, 5.2), squeeze=False)
    for k, (seq, name) in enumerate(names):
        ms = [m for r in runs for m in r.get("maneuvers", []) if m["seq"] == seq]
        _hist(axes[0][k], [m["exit_err_m"] for m in ms], f"#{seq} {name}: exit error", "|truth − R*| [m]")
        _hist(axes[1][k], [m["exit_height_err_m"] for m in ms], f"#{seq} {name}: exit height", "truth − R* height [m]", 0.0)
    fig.suptitle("Per maneuver, at its exit (guidance re-engaged)")
    fig.tight_layout()
    return fig


def fig_worst(worst, seed, floor_m):
    if worst is None:
        return None
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    t = worst["t_s"]
    ok = np.isfinite(worst["ref_d"])
    a.plot(t[ok], -worst["ref_d"][ok], color=C_REF, lw=0.9, ls=":", label="reference R*")
    a.plot(t, -worst["true_d"], color=C_TRUE, lw=1.0, label="truth")
    a.axhline(floor_m, color=C_FAIL, lw=0.8, ls="--", label=f"floor {floor_m:g} m")
    a.set_ylabel("height [m]")
    dev = np.sqrt((worst["true_n"] - worst["ref_n"]) ** 2 + (worst["true_e"] - worst["ref_e"]) ** 2 + (worst["true_d"] - worst["ref_d"]) ** 2)
    b.plot(t, dev, color=C_TRUE, lw=0.9, label="|truth − R*|")
    b.plot(t, worst["f_akro"] * np.nanmax(np.append(dev[np.isfinite(dev)], 1.0)), color="0.6", lw=0.7, label="in a maneuver (f_akro, scaled)")
    b.set_ylabel("deviation [m]")
    b.set_xlabel("time t [s]")
    for ax in (a, b):
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)
    fig.suptitle(f"Worst run: seed {seed}")
    fig.tight_layout()
    return fig


def summary_rows(runs):
    n = len(runs)
    ok = sum(1 for r in runs if r.get("ok"))
    kinds = {}
    for r in runs:
        if not r.get("ok"):
            kinds[r.get("fail") or "unknown"] = kinds.get(r.get("fail") or "unknown", 0) + 1
    rows = [("verdict", ("PASS" if ok == n else "FAIL") + f": {ok}/{n} runs good"),
            ("failures", ", ".join(f"{v} {k}" for k, v in sorted(kinds.items())) or "none")]
    for key, name in (("min_agl_m", "lowest point [m]"), ("path_rms_m", "path deviation RMS [m]"),
                      ("path_max_m", "path deviation max [m]"), ("duration_s", "duration from arming [s]")):
        q = quantiles([r.get(key) for r in runs])
        if q:
            rows.append((name, "min {:.2f} · p5 {:.2f} · median {:.2f} · p95 {:.2f} · max {:.2f} (n {})".format(*q)))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", required=True)
    ap.add_argument("--dir", required=True)
    ap.add_argument("--worst-seed", type=int)
    ap.add_argument("--floor-m", type=float, default=15.0)
    ap.add_argument("--title", default="")
    a = ap.parse_args(argv)
    out = Path(a.dir)
    runs = sorted(read_jsonl(a.runs), key=lambda r: r["seed"])
    if not runs:
        print(f"report.py: no runs in {a.runs}", file=sys.stderr)
        return 1
    tracks = read_jsonl(out / "tracks.jsonl")
    worst = read_csv(out / "worst.csv") if (out / "worst.csv").exists() else None
    figs = [
        ("envelope_top", "Envelope of all tracks, top view", fig_envelope_top(tracks, worst)),
        ("envelope_height", "Envelope of all tracks, height over time", fig_envelope_height(tracks, worst, a.floor_m)),
        ("histograms", "Lowest point and path deviation", fig_histograms(runs, a.floor_m)),
        ("maneuvers", "Exit errors per maneuver", fig_maneuvers(runs)),
        ("worst", f"The worst run (seed {a.worst_seed})", fig_worst(worst, a.worst_seed, a.floor_m)),
    ]
    parts = []
    for stem, title, fig in figs:
        if fig is None:
            continue
        png = out / f"{stem}.png"
        fig.savefig(png, dpi=110)
        plt.close(fig)
        parts.append(figure_html(stem, title, png))
    rows = "\n".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in summary_rows(runs))
    fails = "\n".join(f"<li>seed {r['seed']}: {html.escape(r.get('reason') or '')}</li>" for r in runs if not r.get("ok"))
    body = f"""<p>{html.escape(a.title)}</p>
<table>{rows}</table>
{''.join(parts)}
<h2>Failed runs</h2><ul>{fails or '<li>none</li>'}</ul>"""
    (out / "index.html").write_text(html_page("akro verification report", body, 1100), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
