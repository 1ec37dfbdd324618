#!/usr/bin/env bash
# The whole test suite, from a fresh machine: system packages, Python venv, Rust unit/closed-loop
# tests, synthesis checks, end-to-end tests against the real akrod binary.
set -euo pipefail
cd "$(dirname "$0")/.."

# System packages the tests use (installed only when missing).
need=()
command -v socat >/dev/null || need+=(socat)
if [ ${#need[@]} -gt 0 ]; then
    if [ "$(id -u)" = 0 ]; then
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}"
    else
        sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}"
    fi
fi

bash scripts/venv.sh
# MAVSDK-Python 3.x (gRPC, with mavsdk_server) for the conformance suite: its own venv, since it
# has the same package name as the 4.x binding in .venv (tests/e2e/conformance/).
bash scripts/venv-mavsdk3.sh
export PATH="$PWD/.venv/bin:$PATH"

echo "== cargo test (release) =="
cargo test --release --workspace 2>&1

py_suites=()
[ -d tools/synth/tests ] && py_suites+=(tools/synth/tests)
[ -d tools/flightplot/tests ] && py_suites+=(tools/flightplot/tests)
[ -d tools/sysid/tests ] && py_suites+=(tools/sysid/tests)
[ -d tests/e2e ] && py_suites+=(tests/e2e)
if [ ${#py_suites[@]} -gt 0 ]; then
    echo "== pytest: ${py_suites[*]} =="
    export AKROD_BIN="$PWD/target/release/akrod"
    export SIM_PLANT_BIN="$PWD/target/release/sim-plant"
    .venv/bin/python -m pytest -q "${py_suites[@]}"
fi
