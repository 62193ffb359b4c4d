#!/usr/bin/env bash
# CI's performance guard: the instruction count of the one-grain step (callgrind, deterministic
# on one machine and toolchain) against the last one recorded in benches/history.csv; fails when
# it grew by more than 3 % (`benches/track.rs` says why that much). Counts as `track` does:
# `pocket_steps` with 20,000 steps less the same with none, over 20,000. Needs valgrind; installs
# it with apt-get when it can, else says why it skips.
set -euo pipefail
cd "$(dirname "$0")/.."

limit=0.03
steps=20000
name="dem_step_one_grain/10000_fixed"

if ! command -v valgrind >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "installing valgrind (apt-get install -y valgrind)"
        apt-get install -y valgrind >/dev/null 2>&1 \
            || { apt-get update >/dev/null 2>&1 && apt-get install -y valgrind >/dev/null 2>&1; } \
            || true
    fi
fi
if ! command -v valgrind >/dev/null 2>&1; then
    echo "skipped: valgrind is not installed and could not be installed here (needs root and" \
         "apt-get; on Debian: apt-get install -y valgrind)"
    exit 0
fi

base=$(awk -F, -v n="$name" '$3 == n && $4 != "" { v = $4 } END { print v }' benches/history.csv)
if [ -z "$base" ]; then
    echo "skipped: no instruction count recorded for $name in benches/history.csv"
    exit 0
fi

cargo build --quiet --release -p entrain-dem --example pocket_steps
bin=target/release/examples/pocket_steps
count() {
    RAYON_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" 2>&1 \
        | awk '/Collected :/ { print $4 }'
}
none=$(count 0)
some=$(count "$steps")
awk -v a="$none" -v b="$some" -v n="$steps" -v base="$base" -v limit="$limit" -v name="$name" 'BEGIN {
    now = (b - a) / n
    growth = now / base - 1
    printf "%s: %.1f instructions per step against %.1f recorded (%+.2f %%, limit +%.0f %%)\n",
        name, now, base, 100 * growth, 100 * limit
    if (growth > limit) {
        print "the one-grain step grew by more than the limit: find the change, or record the new"
        print "count with `cargo run --release -p entrain-benches --bin track -- counts` if it is meant"
        exit 1
    }
}'
