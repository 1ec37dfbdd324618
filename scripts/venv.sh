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
