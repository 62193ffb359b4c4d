#!/bin/sh
# entrain against LAMMPS (the Debian package's `lmp`, `mpirun`) on the same scenes, in one run:
# the cases alternate within each repeat, so both codes see the same load on a shared host.
#
#   benches/peers/compare.sh [REPEATS] [CASES...]
#
# CASES (default: grain10 grain100 settle1 settle2):
#   grain10, grain100   one grain resting in the paper's pocket on a 10 × 10 / 100 × 100 bed,
#                       200,000 steps (µs per step; LAMMPS: gran/hooke/history, the frozen bed
#                       excluded from the neighbour list, one process)
#   settle1, settle2    dem_settle's scene (10⁴ grains after 3,000 steps) for 2,000 steps on
#                       1 thread / 1 process and 2 threads / 2 ranks (ns per mobile particle-step)
#   pile1, pile2        the same grains as a settled, dense pile at rest, 2,000 steps
#   big1                10⁵ grains after 3,000 steps, 500 steps, 1 thread / 1 process
# entrain runs with the law LAMMPS has (spring and dashpot capped together at μ|F_n|,
# `Sliding::CapSum` + `CapNormal::Total`) and, as LAMMPS, no energy account. Scenes are written
# once into $PEER_DIR (default target/peers) by `peer data` / `peer grain`. Each line gives wall
# time and CPU time (entrain: its threads' run time from /proc; LAMMPS: its loop time × its "CPU
# use"); the summary takes each case's smallest wall time over the repeats and the ratio
# LAMMPS / entrain (> 1: entrain is faster). README.md beside this script says what differs
# between the two scenes.
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
repeats=${1:-3}
[ $# -gt 0 ] && shift
cases=${*:-grain10 grain100 settle1 settle2}
command -v lmp >/dev/null || { echo "no lmp (apt-get install lammps)"; exit 1; }
(cd "$root" && cargo build --release -q -p entrain-benches --bin peer)
peer=$root/target/release/peer
dir=${PEER_DIR:-$root/target/peers}
mkdir -p "$dir"
cd "$dir"
cp "$root"/benches/peers/*.in .
asroot=""
[ "$(id -u)" = 0 ] && asroot=--allow-run-as-root
out=results.txt
: >"$out"

# lammps CASE PROCS UNIT_SCALE MOBILE ARGS...: one LAMMPS run, a result line from its log.
lammps() {
    case=$1 procs=$2 scale=$3 mobile=$4
    shift 4
    if [ "$procs" = 1 ]; then
        lmp -log none "$@" >lmp.out 2>&1
    else
        mpirun $asroot -np "$procs" lmp -log none "$@" >lmp.out 2>&1
    fi
    awk -v c="$case" -v s="$scale" -v m="$mobile" -v p="$procs" '
        /^Loop time of/ { loop = $4; steps = $9 }
        /% CPU use/ { cpu = $1 + 0 }
        END {
            if (loop == "") { print "lammps failed: see lmp.out" > "/dev/stderr"; exit 1 }
            per = loop * s / (steps * m)
            printf "%s lammps %.4g %.4g\n", c, per, per * cpu / 100 * p
        }' lmp.out | tee -a "$out"
}

# ours CASE COMMAND...: one entrain run, a result line from its report.
ours() {
    case=$1
    shift
    "$peer" "$@" 2>/dev/null | sed -n 's/.*: \([0-9.]*\) [^ ]* per [a-z -]*step (\([0-9.]*\) [^ ]* CPU).*/\1 \2/p' |
        awk -v c="$case" '{ printf "%s entrain %.4g %.4g\n", c, $1, $2 }' | tee -a "$out"
}

for c in $cases; do
    case $c in
    pile*) [ -f pile10k.data ] || "$peer" data pile10k pile10k.data ;;
    settle*) [ -f settle10k.data ] || "$peer" data settle10k settle10k.data ;;
    big*) [ -f settle100k.data ] || "$peer" data settle100k settle100k.data ;;
    esac
done

echo "case code wall CPU (µs per step for grain*, ns per mobile particle-step otherwise)"
r=0
while [ $r -lt "$repeats" ]; do
    r=$((r + 1))
    uptime
    for c in $cases; do
        case $c in
        grain10 | grain100)
            n=${c#grain}
            ours "$c" grain "${n}x$n" 200000
            lammps "$c" 1 1e6 1 -var data "grain_${n}x$n.data" -var steps 200000 -in grain.in
            ;;
        settle1 | settle2 | pile1 | pile2)
            t=${c#settle}
            t=${t#pile}
            f=settle10k.data
            case $c in pile*) f=pile10k.data ;; esac
            ours "$c" run $f 2000 "$t"
            lammps "$c" "$t" 1e9 10000 -var data $f -var steps 2000 -in settle.in
            ;;
        big1)
            ours big1 run settle100k.data 500 1
            lammps big1 1 1e9 100000 -var data settle100k.data -var steps 500 -in settle.in
            ;;
        *) echo "unknown case $c" >&2; exit 2 ;;
        esac
    done
done

echo
echo "best over $repeats repeat(s): case, entrain wall (CPU), LAMMPS wall (CPU), LAMMPS/entrain by wall (by CPU)"
awk '
    { k = $1 SUBSEP $2
      if (!(k in w) || $3 < w[k]) w[k] = $3
      if (!(k in u) || $4 < u[k]) u[k] = $4
      if (!($1 in seen)) { seen[$1] = 1; order[++n] = $1 } }
    END {
        for (i = 1; i <= n; i++) {
            c = order[i]; e = c SUBSEP "entrain"; l = c SUBSEP "lammps"
            printf "%-9s %9.4g (%.4g)  %9.4g (%.4g)  %.2f (%.2f)\n", c, w[e], u[e], w[l], u[l], w[l] / w[e], u[l] / u[e]
        }
    }' "$out"
