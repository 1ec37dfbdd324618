#!/usr/bin/env bash
# The fuzz campaign of fuzz/README.md: every target in turn (one at a time, lowest priority), up
# to RUNS executions or its time budget [s], whichever comes first; grown corpora in
# fuzz/target/grown/<target> (not committed), logs in $LOGS, crashes in fuzz/artifacts/<target>/.
#   fuzz/campaign.sh [target:seconds ...]     (default: every target with the budgets below)
set -uo pipefail
cd "$(dirname "$0")"
RUNS=${RUNS:-10000000}
LOGS=${LOGS:-target/campaign-logs}
mkdir -p "$LOGS"
plan=("$@")
[ ${#plan[@]} -gt 0 ] || plan=(hil_codec:300 wpl:250 params_toml:200 mission:450 framer:600 params:600
    commands_fake:300 heli_toml:300 controllers_toml:300 commands:300)
for tb in "${plan[@]}"; do
    t=${tb%%:*}; secs=${tb##*:}
    mkdir -p "target/grown/$t" "artifacts/$t"
    case $t in heli_toml|controllers_toml) max_len=16384 ;; *) max_len=4096 ;; esac
    echo "== $t: up to $RUNS runs or $secs s =="
    nice -n 19 cargo +nightly fuzz run -s none "$t" "target/grown/$t" "corpus/$t" -- \
        -runs="$RUNS" -max_total_time="$secs" -max_len="$max_len" -timeout=30 -print_final_stats=1 \
        -artifact_prefix="artifacts/$t/" > "$LOGS/$t.log" 2>&1
    echo "exit $?: $(grep -E '^stat::(number_of_executed_units|average_exec_per_sec)' "$LOGS/$t.log" | tr '\n' ' ') corpus $(ls "target/grown/$t" | wc -l) files"
    grep -E "^(==[0-9]+== ERROR|thread '.*' panicked|SUMMARY|artifact_prefix|Test unit written)" "$LOGS/$t.log" | head -5
done
