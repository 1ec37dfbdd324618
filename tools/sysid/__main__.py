"""CLI of the identification tool.

    python -m tools.sysid fit LOG.tlog [--validate LOG2.tlog] [--reference params/akroheli.toml]
                              [--fix roll.a_beta1s=45.28 ...] [--delay S] --out DIR
    python -m tools.sysid fly --connect udpin:0.0.0.0:14550 [--t1 15] ...

Exit codes: 0 ok, 2 bad input (corrupted/truncated/empty tlog, bad option), 3 not identifiable."""
import argparse
import math
import sys
from pathlib import Path

from .errors import EmptyLogError, NotIdentifiableError, SysidError, TlogFormatError

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_REFERENCE = ROOT / "params" / "akroheli.toml"


def _parse_fix(items, reference):
    from .models import AXES
    fixed = {}
    for item in items or []:
        try:
            lhs, val = item.split("=", 1)
            sec, key = lhs.split(".", 1)
            v = float(val)
        except ValueError:
            raise SysidError(f"--fix {item!r}: expected SECTION.KEY=VALUE, e.g. roll.a_beta1s=45.28") from None
        m = AXES.get(sec)
        if m is None or key not in m.fixable:
            ok = [f"{a}.{k}" for a, mm in AXES.items() for k in mm.fixable]
            raise SysidError(f"--fix {item!r}: only one of {', '.join(ok)} can be fixed (the unidentifiable direction)")
        if not math.isfinite(v) or v == 0:
            raise SysidError(f"--fix {item!r}: value must be finite and non-zero")
        if any(k in m.fixable for k in fixed.get(sec, {})):
            raise SysidError(f"--fix: one prior per axis ({sec} has one already): the data determine the rest")
        fixed.setdefault(sec, {})[key] = v
    return fixed


def cmd_fit(a, argv):
    from .identify import identify, validate
    from .paramsfile import read_reference, write_params
    from .tlog import read_ident_log
    reference = read_reference(a.reference)
    fixed = _parse_fix(a.fix, reference)
    if a.delay is not None and not (0 <= a.delay <= 0.15):
        raise SysidError(f"--delay {a.delay}: must be within [0, 0.15] s")
    log = read_ident_log(a.tlog)
    flat_fixed = {k: v for sec in fixed.values() for k, v in sec.items()}
    res = identify(log, reference, flat_fixed, a.delay, a.output)
    if a.validate:
        res.validation = validate(res, read_ident_log(a.validate), a.output)
    from .figures import render_all
    from .report import table, write_json, write_report
    a.out.mkdir(parents=True, exist_ok=True)
    rows = [r for ar in res.axes.values() for r in ar.physical] + res.gains + res.tilt
    params = write_params(a.reference, rows, Path(a.tlog).name, a.out / "identified.toml")
    figs = render_all(res, reference, a.out)
    rep = write_report(res, figs, params, a.out, argv)
    write_json(res, a.out)
    print(table(res))
    print(f"\nwrote {params}, {rep} and {len(figs)} figure files in {a.out}")
    return 0


def cmd_fly(a, argv):
    from .fly import run
    return run(a)


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(prog="python -m tools.sysid", description="system identification (thesis ch. 5)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    f = sub.add_parser("fit", help="identify the models from an akrod tlog")
    f.add_argument("tlog", type=Path)
    f.add_argument("--validate", type=Path, help="another flight's tlog: VAF of the identified models on it")
    f.add_argument("--reference", type=Path, default=DEFAULT_REFERENCE,
                   help="params file: start values, priors, and the template of the written file")
    f.add_argument("--fix", action="append", metavar="AXIS.KEY=VALUE",
                   help="prior for the unidentifiable direction (default: the reference's a_beta1s / b_beta1c)")
    f.add_argument("--delay", type=float, help="fix the input delay [s] instead of estimating it")
    f.add_argument("--output", choices=("mean", "point"), default="mean",
                   help="IMU sample: mean over the tick (delta angle, default; akrod's sim) or point sample")
    f.add_argument("--out", type=Path, required=True)
    fl = sub.add_parser("fly", help="fly the identification programme against a running akrod")
    from .fly import add_arguments
    add_arguments(fl)
    a = ap.parse_args(argv)
    try:
        return cmd_fit(a, argv) if a.cmd == "fit" else cmd_fly(a, argv)
    except NotIdentifiableError as e:
        print(f"sysid: {e}", file=sys.stderr)
        return 3
    except (TlogFormatError, EmptyLogError, SysidError) as e:
        print(f"sysid: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"sysid: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
