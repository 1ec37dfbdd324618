#!/usr/bin/env bash
# Creates/refreshes ./.venv-mavsdk3 with tools/requirements-mavsdk3.txt (MAVSDK-Python 3.x, the gRPC
# generation with its bundled mavsdk_server). Idempotent: a stamp file skips pip when the
# requirements did not change.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv-mavsdk3/bin/python ]; then
    python3 -m venv .venv-mavsdk3
fi
stamp=.venv-mavsdk3/.requirements.sha
want=$(sha256sum tools/requirements-mavsdk3.txt | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
    .venv-mavsdk3/bin/pip install --quiet --upgrade pip
    .venv-mavsdk3/bin/pip install --quiet -r tools/requirements-mavsdk3.txt
    echo "$want" > "$stamp"
fi
