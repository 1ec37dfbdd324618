#!/usr/bin/env bash
# Main job: build akrod and fly the embedded simulated helicopter, reachable by a GCS on UDP 14550
# (akrod sends to udpout:127.0.0.1:14550 by default, like SITL). Extra arguments go to akrod.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p akrod
exec target/release/akrod --sim "$@"
