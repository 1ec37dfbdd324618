"""`.venv/bin/python -m tools.synth [--params FILE] [--weights FILE] [--out-dir DIR] [--report-dir DIR] [--no-report]`

Regenerates params/controllers_{50,100,200}hz.toml and tools/synth/report/. Exits 2 with
"synth: <loop or file:key>: <reason>" on stderr when the inputs are invalid or a synthesis is
infeasible.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from . import config, output, pipeline, staleness
from .errors import SynthError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.synth", description=__doc__.splitlines()[0])
    ap.add_argument("--params", type=Path, default=config.DEFAULT_PARAMS)
    ap.add_argument("--weights", type=Path, default=config.DEFAULT_WEIGHTS)
    ap.add_argument("--out-dir", type=Path, default=config.ROOT / "params")
    ap.add_argument("--report-dir", type=Path, default=Path(__file__).resolve().parent / "report")
    ap.add_argument("--no-report", action="store_true", help="write only the controller files")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore", category=FutureWarning)
    try:
        settings, results = pipeline.run(args.params, args.weights)
    except SynthError as e:
        print(f"synth: {e}", file=sys.stderr)
        return 2
    args.out_dir.mkdir(parents=True, exist_ok=True)
    for rate in settings["rates_hz"]:
        path = args.out_dir / f"controllers_{rate:g}hz.toml"
        digest = staleness.inputs_digest(rate, args.params, args.weights)
        path.write_text(output.dumps(pipeline.controller_doc(rate, results, digest), pipeline.header(rate)))
        print(f"wrote {path}")
    if not args.no_report:
        from . import report
        report.write(args.report_dir, settings, results)
        print(f"wrote {args.report_dir}/report.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
