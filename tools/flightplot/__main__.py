"""CLI: `python -m tools.flightplot LOG.tlog --out DIR` → DIR/*.png, *.svg, report.html.
Exit codes: 0 ok, 2 bad input (corrupted/truncated/empty tlog, unreadable file)."""
import argparse
import math
import sys
from pathlib import Path

from .errors import FlightplotError


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m tools.flightplot", description=__doc__.splitlines()[0])
    ap.add_argument("tlog", type=Path, help="telemetry log written by akrod (<state-dir>/logs/*.tlog)")
    ap.add_argument("--out", type=Path, required=True, help="output directory (created)")
    ap.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"),
                    help="only vehicle time T0..T1 s (e.g. one manoeuvre, as the thesis figures show)")
    a = ap.parse_args(argv)
    try:
        from .figures import render_all
        from .report import write_report
        from .tlog import read_tlog
        flight = read_tlog(a.tlog)
        if a.window:
            if not all(map(math.isfinite, a.window)) or a.window[0] >= a.window[1]:
                raise FlightplotError(f"--window {a.window[0]} {a.window[1]}: need finite T0 < T1")
            flight = flight.cropped(*a.window)
        a.out.mkdir(parents=True, exist_ok=True)
        rendered = render_all(flight, a.out)
        report = write_report(flight, rendered, a.out / "report.html")
    except FlightplotError as e:
        print(f"flightplot: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"flightplot: error: {e}", file=sys.stderr)
        return 2
    print(f"{len(rendered)} figures and {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
