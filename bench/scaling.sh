#!/usr/bin/env bash
# Cost per particle-step against N, one thread count, runs interleaved so that
# the machine's load falls alike on every size.
#
#   bench/scaling.sh [THREADS] [STEPS]     defaults: 1 2000
#   SIZES="16384 65536 262144" RUNS=5 bench/scaling.sh
#   RECIPE=fire bench/scaling.sh 2     packings by FIRE (seconds to make, not
#                                      hours as prepare's at 262144 grains)
#
# Output: bench/results/scaling-<host>-t<THREADS>.jsonl (one bench line per
# run), then a table of medians relative to the smallest size.
set -euo pipefail
cd "$(dirname "$0")/.."
threads=${1:-1}
steps=${2:-2000}
runs=${RUNS:-5}
sizes=${SIZES:-16384 65536 262144}
recipe=${RECIPE:-prepare}
exe=build/eshelby
[ -x "$exe" ] || { echo "build first: cmake -S . -B build && cmake --build build" >&2; exit 2; }

host=$(hostname -s)
out=bench/results
mkdir -p "$out"
jsonl=$out/scaling-$host-t$threads$([ "$recipe" = prepare ] || echo "-$recipe").jsonl
: > "$jsonl"
for n in $sizes; do # prepare and cache each packing once, untimed
  OMP_NUM_THREADS=$(nproc) "$exe" bench --n "$n" --packing "$recipe" --steps 1 \
    --cache "$out/.packing-$recipe-$n.bin" > /dev/null 2>&1
done
for r in $(seq "$runs"); do
  for n in $sizes; do
    OMP_NUM_THREADS=$threads "$exe" bench --n "$n" --packing "$recipe" --steps "$steps" \
      --cache "$out/.packing-$recipe-$n.bin" 2> /dev/null >> "$jsonl"
  done
done

/usr/bin/env python3 - "$jsonl" <<'PY'
import json, sys, statistics
rows = {}
for line in open(sys.argv[1]):
    if line.startswith("{"):
        d = json.loads(line)
        rows.setdefault(d["n"], []).append(d)
base = None
print(f"{'n':>8} {'runs':>4} {'Mparticle-steps/s':>18} {'ns/particle-step':>17} {'cost vs smallest':>16}")
for n in sorted(rows):
    ns = statistics.median(d["ns_per_particle_step"] for d in rows[n])
    base = base or ns
    print(f"{n:>8} {len(rows[n]):>4} {1e3/ns:>18.2f} {ns:>17.2f} {ns/base:>16.2f}")
PY
