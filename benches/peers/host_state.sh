#!/usr/bin/env bash
# Logs which state the host is in next to what each code's two threads or ranks give on
# `settle10k`: the time a cache line takes to cross between the two vCPUs (fork_cost's last
# line, before and after), entrain's `peer run` on 2 and 1 threads and, when `lmp` is
# installed, LAMMPS on 2 and 1 ranks (ns per mobile particle-step). docs/performance.md,
# "Against LAMMPS", reads such a log.
#
# Usage: benches/peers/host_state.sh [SAMPLES [PAUSE_S [STEPS]]]   (default 10 20 2000)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
samples=${1:-10} pause=${2:-20} steps=${3:-2000}
(cd "$root" && cargo build --release -q -p entrain-benches --bin peer &&
    cargo build --release -q -p entrain-dem --example fork_cost)
peer=$root/target/release/peer
fork=$root/target/release/examples/fork_cost
dir=${PEER_DIR:-$root/target/peers}
mkdir -p "$dir"
cd "$dir"
cp "$root"/benches/peers/*.in .
[ -f settle10k.data ] || "$peer" data settle10k settle10k.data
asroot=""
[ "$(id -u)" = 0 ] && asroot=--allow-run-as-root
handover() { "$fork" 2000 | tail -1 | sed "s/.*: \([0-9.]*\) ns/\1/"; }
ours() { "$peer" run settle10k.data "$steps" "$1" 2>/dev/null | sed 's/.*: \([0-9.]*\) ns per.*/\1/'; }
lammps() {
    command -v lmp >/dev/null || { echo -; return; }
    if [ "$1" = 1 ]; then
        lmp -log none -var data settle10k.data -var steps "$steps" -in settle.in >lmp.out 2>&1
    else
        mpirun $asroot -np "$1" lmp -log none -var data settle10k.data -var steps "$steps" \
            -in settle.in >lmp.out 2>&1
    fi
    awk -v s="$steps" '/^Loop time of/ { printf "%.1f\n", $4 * 1e9 / (s * 10000) }' lmp.out
}
echo "time handover_before_ns handover_after_ns entrain_2 entrain_1 lammps_2 lammps_1"
for _ in $(seq "$samples"); do
    h=$(handover)
    e2=$(ours 2)
    l2=$(lammps 2)
    e1=$(ours 1)
    l1=$(lammps 1)
    echo "$(date +%T) $h $(handover) $e2 $e1 $l2 $l1"
    sleep "$pause"
done
