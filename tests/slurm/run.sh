#!/usr/bin/env bash
# The sharded run on a real Slurm cluster: starts a single-node cluster on this machine (Debian's
# slurm-wlm and munge; a munge key, munged, a minimal slurm.conf with this host as controller and
# node, slurmctld, slurmd, their state and logs in a temporary folder), submits the paper scenario
# as a 4-task job array with `entrain slurm --submit`, waits for its merge job, and compares the
# merged results.csv with a single-machine run of the same scenario, every column but wall_s.
# Every daemon it started is stopped by its process id, on success and on failure.
#
# Needs root (the daemons, /etc/slurm) and the Debian archive when the packages are missing.
# Exit 0: passed; 1: failed; 77: skipped (the reason is printed), as automake's tests do.
#
# Usage: tests/slurm/run.sh [path/to/entrain]   (default: target/release/entrain, built if absent)
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
skip() { echo "slurm test SKIPPED: $*"; exit 77; }

[ "$(id -u)" = 0 ] || skip "not root (the Slurm daemons and /etc/slurm need it)"
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    echo "== installing slurm-wlm and munge from the Debian archive"
    if ! (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge) >/tmp/entrain-slurm-apt.log 2>&1; then
        tail -5 /tmp/entrain-slurm-apt.log
        skip "slurm-wlm and munge could not be installed (see /tmp/entrain-slurm-apt.log)"
    fi
fi

BIN=${1:-$ROOT/target/release/entrain}
if [ ! -x "$BIN" ]; then
    cargo build --release --quiet --bin entrain
fi
BIN=$(readlink -f "$BIN")

S=$(mktemp -d /tmp/entrain-slurm.XXXXXX)
H=$(hostname -s)
STARTED_MUNGE=""
CONF=/etc/slurm/slurm.conf
SAVED_CONF=""

stop() {
    rc=$?
    set +e
    for f in "$S/slurmd.pid" "$S/slurmctld.pid"; do
        if [ -s "$f" ]; then
            kill "$(cat "$f")" 2>/dev/null
        fi
    done
    if [ -n "$STARTED_MUNGE" ] && [ -s /run/munge/munged.pid ]; then
        kill "$(cat /run/munge/munged.pid)" 2>/dev/null
    fi
    # Wait for them to go, by the same ids.
    for _ in $(seq 50); do
        alive=0
        for f in "$S/slurmd.pid" "$S/slurmctld.pid"; do
            [ -s "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null && alive=1
        done
        [ "$alive" = 0 ] && break
        sleep 0.1
    done
    if [ -n "$SAVED_CONF" ]; then
        mv "$SAVED_CONF" "$CONF"
    else
        rm -f "$CONF"
    fi
    # The daemons' folder goes with a run that passed; a failed one keeps its logs.
    if [ "$rc" = 0 ]; then
        rm -rf "$S"
    else
        echo "kept $S for its logs"
    fi
}
trap stop EXIT

echo "== munge"
[ -f /etc/munge/munge.key ] || mungekey -c
chown munge:munge /etc/munge/munge.key
chmod 400 /etc/munge/munge.key
mkdir -p /run/munge && chown munge:munge /run/munge
if [ -s /run/munge/munged.pid ] && kill -0 "$(cat /run/munge/munged.pid)" 2>/dev/null; then
    echo "munged already running (pid $(cat /run/munge/munged.pid)): used, not stopped"
else
    su -s /bin/sh munge -c /usr/sbin/munged
    STARTED_MUNGE=1
fi
munge -n | unmunge | grep -q Success

echo "== slurmctld and slurmd in $S"
mkdir -p "$S/state" "$S/spool" /etc/slurm
if [ -f "$CONF" ]; then
    SAVED_CONF="$S/slurm.conf.saved"
    cp "$CONF" "$SAVED_CONF"
fi
cat > "$CONF" <<CONF
ClusterName=entrain-test
SlurmctldHost=$H
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldLogFile=$S/slurmctld.log
SlurmdLogFile=$S/slurmd.log
NodeName=$H CPUs=$(nproc) RealMemory=20000 State=UNKNOWN
PartitionName=debug Nodes=$H Default=YES MaxTime=INFINITE State=UP
CONF
/usr/sbin/slurmctld
/usr/sbin/slurmd
for _ in $(seq 100); do
    sinfo -h -o %T 2>/dev/null | grep -q idle && break
    sleep 0.2
done
sinfo

echo "== the paper scenario as a 4-task array"
OUT="$S/sharded"
SUBMIT=$("$BIN" slurm scenarios/paper.ron --tasks 4 --out "$OUT" --cpus-per-task 1 --time 00:30:00 --submit)
echo "$SUBMIT"
MERGE=$(echo "$SUBMIT" | sed -n 's/^merge job: \([0-9]*\).*/\1/p')
[ -n "$MERGE" ] || { echo "no merge job id in the output"; exit 1; }

echo "== the single-machine run meanwhile"
"$BIN" run scenarios/paper.ron --out "$S/single" --quiet >/dev/null

echo "== waiting for merge job $MERGE"
for _ in $(seq 1200); do
    state=$(scontrol show job "$MERGE" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
    case "$state" in
        COMPLETED) break ;;
        FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|DEADLINE)
            echo "merge job $state"; tail -20 "$OUT"/slurm/*.log; exit 1 ;;
    esac
    # A job array's dependency that can never be met leaves the merge pending forever.
    if scontrol show job "$MERGE" 2>/dev/null | grep -q "Reason=DependencyNeverSatisfied"; then
        echo "an array task failed"; tail -20 "$OUT"/slurm/*.log; "$BIN" merge "$OUT" || true; exit 1
    fi
    sleep 0.5
done
[ "$state" = COMPLETED ] || { echo "merge job not done in 10 min (state $state)"; exit 1; }
"$BIN" status "$OUT"

echo "== merged results.csv against the single run (all columns but wall_s)"
python3 - "$OUT/results.csv" "$S/single/results.csv" <<'PY'
import csv, sys
def rows(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        w = header.index("wall_s")
        return header, [row[:w] + row[w + 1:] for row in r]
(ha, a), (hb, b) = rows(sys.argv[1]), rows(sys.argv[2])
assert ha == hb, "headers differ"
assert len(a) == len(b), f"{len(a)} merged rows against {len(b)} single-run rows"
bad = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
if bad:
    i = bad[0]
    sys.exit(f"{len(bad)} rows differ; the first, row {i + 2}:\n  merged {a[i]}\n  single {b[i]}")
print(f"identical: {len(a)} rows")
PY
for f in summary.json fig9_force_duration.png; do
    [ -s "$OUT/$f" ] || { echo "merge wrote no $f"; exit 1; }
done
echo "slurm test passed"
