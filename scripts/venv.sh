#!/usr/bin/env bash
# Creates/refreshes ./.venv with tools/requirements.txt. Idempotent: a stamp file skips pip when
# the requirements did not change.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
stamp=.venv/.requirements.sha
want=$(sha256sum tools/requirements.txt | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
    .venv/bin/pip install --quiet --upgrade pip
    .venv/bin/pip install --quiet -r tools/requirements.txt
    echo "$want" > "$stamp"
fi
# Ray (tools/verify/ray_verify.py; the suite's local-pool-vs-Ray test): its own stamp, and not
# fatal: without it that one test skips (it says so).
rstamp=.venv/.requirements-ray.sha
rwant=$(sha256sum tools/requirements-ray.txt | cut -d' ' -f1)
if [ "$(cat "$rstamp" 2>/dev/null || true)" != "$rwant" ]; then
    if .venv/bin/python -m pip install --quiet -r tools/requirements-ray.txt; then
        echo "$rwant" > "$rstamp"
    else
        echo "scripts/venv.sh: ray not installed: tools/verify/tests/test_verify_ray.py will skip" >&2
    fi
fi
