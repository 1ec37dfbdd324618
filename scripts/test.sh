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

logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT

# Both runners run even when the first fails; the last line sums them up.
echo "== cargo test (release) =="
t0=$SECONDS
set +e
cargo test --release --workspace --no-fail-fast 2>&1 | tee "$logs/cargo.log"
cargo_rc=${PIPESTATUS[0]}
set -e
cargo_s=$((SECONDS - t0))

py_suites=()
[ -d tools/synth/tests ] && py_suites+=(tools/synth/tests)
[ -d tools/flightplot/tests ] && py_suites+=(tools/flightplot/tests)
[ -d tools/sysid/tests ] && py_suites+=(tools/sysid/tests)
[ -d tools/verify/tests ] && py_suites+=(tools/verify/tests)
[ -d tests/e2e ] && py_suites+=(tests/e2e)
py_rc=0
t0=$SECONDS
if [ ${#py_suites[@]} -gt 0 ]; then
    echo "== pytest: ${py_suites[*]} =="
    export AKROD_BIN="$PWD/target/release/akrod"
    export SIM_PLANT_BIN="$PWD/target/release/sim-plant"
    set +e
    # Two xdist workers: most e2e tests wait on simulated time the daemon paces and need little
    # CPU. A file's tests stay on one worker (its module fixtures are made once); tests marked
    # `serial` (wall-clock waits and rates, MAVProxy) run with no other test beside them (conftest.py).
    .venv/bin/python -m pytest -q -n 2 --dist loadfile "${py_suites[@]}" 2>&1 | tee "$logs/pytest.log"
    py_rc=${PIPESTATUS[0]}
    set -e
fi
py_s=$((SECONDS - t0))

# Optional: the real libFuzzer targets (fuzz/, nightly + cargo-fuzz) for AKRO_FUZZ_SECONDS each.
# Off unless asked for (the nightly build of fuzz/ alone takes minutes); the stable smoke run of
# every target is in the cargo tests above (tools/fuzz/tests/smoke.rs). See fuzz/README.md.
fuzz_summary=""
if [ "${AKRO_FUZZ_SECONDS:-0}" -gt 0 ] && cargo +nightly --version >/dev/null 2>&1 && cargo fuzz --version >/dev/null 2>&1; then
    echo "== libFuzzer: every target for ${AKRO_FUZZ_SECONDS} s =="
    t0=$SECONDS
    fuzz_rc=0
    for t in $(cd fuzz && cargo fuzz list); do
        # New inputs go to a scratch corpus (first directory); the committed seeds stay as they are.
        mkdir -p "$logs/corpus-$t" "fuzz/artifacts/$t"
        (cd fuzz && cargo +nightly fuzz run -s none "$t" "$logs/corpus-$t" "corpus/$t" -- -max_total_time="$AKRO_FUZZ_SECONDS" \
            -max_len=4096 -artifact_prefix="artifacts/$t/" 2>&1 | { grep -E "^Done|panicked|ERROR|Test unit" || true; } | sed "s/^/$t: /") || fuzz_rc=1
    done
    fuzz_summary="; libFuzzer $((SECONDS - t0)) s (exit ${fuzz_rc})"
fi

# cargo: the sum of every "test result:" line; pytest: its final counts line.
cargo_counts=$(awk '/^test result:/ { for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i; if ($(i+1) ~ /^ignored/) g += $i } }
    END { printf "%d passed, %d failed, %d ignored", p, f, g }' "$logs/cargo.log")
py_counts=$(grep -E '[0-9]+ (passed|failed|errors?|skipped)' "$logs/pytest.log" 2>/dev/null | tail -n 1 |
    awk '{ gsub(/[,=]/, " "); for (i = 1; i < NF; i++) { if ($(i+1) ~ /^passed/) p = $i; if ($(i+1) ~ /^(failed|errors?)$/) f += $i; if ($(i+1) ~ /^skipped/) k = $i } }
    END { printf "%d passed, %d failed, %d skipped", p, f, k }')
verdict=OK
[ "$cargo_rc" = 0 ] && [ "$py_rc" = 0 ] && [ "${fuzz_rc:-0}" = 0 ] || verdict=FAILED
echo "== summary: cargo test ${cargo_counts} (${cargo_s} s, exit ${cargo_rc}); pytest ${py_counts} (${py_s} s, exit ${py_rc})${fuzz_summary}; ${verdict} =="
[ "$verdict" = OK ]
