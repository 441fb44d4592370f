#!/usr/bin/env bash
# Thread sweep of the step loop: OMP_NUM_THREADS = 1 .. nproc (or the list in
# THREADS), each timed by hyperfine over whole runs of `eshelby bench`, whose
# own JSON line (loop alone) is kept too. The prepared packing is cached so
# that each run repeats only the timed loop.
#
#   bench/sweep.sh [N] [STEPS]        defaults: 65536 2000
#   THREADS="1 2 4 8 16" RUNS=5 bench/sweep.sh
#
# Output in bench/results/: sweep-<host>-<n>.json (hyperfine) and
# sweep-<host>-<n>.jsonl (one bench line per run), then a table of medians.
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-65536}
steps=${2:-2000}
runs=${RUNS:-3}
threads=${THREADS:-$(seq -s ' ' 1 "$(nproc)")}
exe=build/eshelby
[ -x "$exe" ] || { echo "build first: cmake -S . -B build && cmake --build build" >&2; exit 2; }

host=$(hostname -s)
out=bench/results
mkdir -p "$out"
cache=$out/.packing-$n.bin
jsonl=$out/sweep-$host-$n.jsonl
: > "$jsonl"

# Prepare (and cache) the packing once, outside the timings.
OMP_NUM_THREADS=$(nproc) "$exe" bench --n "$n" --steps 1 --cache "$cache" > /dev/null 2>&1

list=$(echo "$threads" | tr ' ' ',')
hyperfine --runs "$runs" --warmup 0 \
  --parameter-list t "$list" \
  --export-json "$out/sweep-$host-$n.json" \
  "OMP_NUM_THREADS={t} $exe bench --n $n --steps $steps --cache $cache >> $jsonl"

/usr/bin/env python3 - "$jsonl" <<'PY'
import json, sys, statistics
rows = {}
for line in open(sys.argv[1]):
    line = line.strip()
    if line.startswith("{"):
        d = json.loads(line)
        rows.setdefault(d["threads"], []).append(d)
base = None
print(f"{'threads':>7} {'runs':>4} {'Mparticle-steps/s':>18} {'ns/particle-step':>17} {'speed-up':>8} {'efficiency':>10}")
for t in sorted(rows):
    r = statistics.median(d["particle_steps_per_s"] for d in rows[t])
    if base is None:
        base = r
    print(f"{t:>7} {len(rows[t]):>4} {r/1e6:>18.2f} {1e9/r:>17.2f} {r/base:>8.2f} {r/base/t:>10.1%}")
PY
