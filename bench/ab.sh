#!/usr/bin/env bash
# Side-by-side throughput of two or more builds of eshelby on one cached
# packing, runs interleaved (A B A B ...) so that the machine's load falls
# alike on every build: the way to decide whether a change to the step loop
# is faster on a shared, noisy machine.
#
#   bench/ab.sh N STEPS RUNS BIN_A BIN_B [BIN ...]
#   THREADS=2 bench/ab.sh 65536 400 7 /tmp/eshelby-before build/eshelby
#
# With PACKING=FILE.h5 (a packing from `eshelby prepare`), every build times
# that packing (`bench --from`, N unused): the way to compare builds whose
# bench caches differ (the cache format and recipe changed on 2026-12-18).
#
# Prints, per build, the median and the best M particle-steps/s and every run;
# the bench lines go to bench/results/ab-<host>-<N>-t<THREADS>.jsonl (not kept in
# git: the builds compared are usually scratch ones), each with its binary as "bin".
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 5 ] || { echo "usage: bench/ab.sh N STEPS RUNS BIN_A BIN_B [BIN ...]   (env THREADS, default 1)" >&2; exit 2; }
n=$1 steps=$2 runs=$3
shift 3
threads=${THREADS:-1}
for b in "$@"; do
  [ -x "$b" ] || { echo "bench/ab.sh: $b is not an executable" >&2; exit 2; }
done
out=bench/results
mkdir -p "$out"
cache=$out/.packing-$n.bin
jsonl=$out/ab-$(hostname -s)-$n-t$threads.jsonl
: > "$jsonl"
if [ -n "${PACKING:-}" ]; then
  src=(--from "$PACKING")
else
  # The packing is prepared once, untimed, by the first build.
  src=(--n "$n" --cache "$cache")
  OMP_NUM_THREADS=$(nproc) "$1" bench "${src[@]}" --steps 1 > /dev/null 2>&1
fi
for r in $(seq "$runs"); do
  for b in "$@"; do
    line=$(OMP_NUM_THREADS=$threads "$b" bench "${src[@]}" --steps "$steps" 2> /dev/null)
    echo "${line%\}}, \"bin\": \"$b\"}" >> "$jsonl"
  done
done
/usr/bin/env python3 - "$jsonl" <<'PY'
import json, statistics, sys
runs = {}
for line in open(sys.argv[1]):
    d = json.loads(line)
    runs.setdefault(d["bin"], []).append(d["particle_steps_per_s"] / 1e6)
base = None
for b, v in runs.items():
    med = statistics.median(v)
    base = base or med
    print(f"{b:36s} median {med:6.2f}  best {max(v):6.2f}  ratio {med / base:5.3f}  "
          f"runs {' '.join(f'{x:.1f}' for x in v)}  (M particle-steps/s)")
PY
