#!/usr/bin/env bash
# Memory references and cache misses per particle-step of the step loop,
# measured by Valgrind's cache simulator (cachegrind) on one thread.
#
#   bench/traffic.sh                          sizes 16384 65536 262144
#   SIZES="16384 1048576" STEPS="10 60" LL=2097152,16,64 bench/traffic.sh
#
# For each N, `eshelby bench` runs under cachegrind twice, for S1 and S2 timed
# steps (STEPS, default "10 60"), on the packing bench/scaling.sh caches; the
# difference of the two runs' counts, divided by N (S2 - S1), is the loop's own
# cost per particle-step, without the set-up. The simulated caches: D1 48 KiB
# 12-way, and LL (default: 2 MiB 16-way, this machine's L2 per core), 64-byte
# lines; the shared L3 is not simulated, so "beyond LL" means from the L3 or
# memory. Cachegrind counts a line fill for each read or write miss
# (read-for-ownership included) but not the write-backs of dirty lines.
# Valgrind's CPU has no AVX-512, so the AVX2 clones of the kernels run: the
# bytes are those of the same data layout, the instruction counts are not those
# of the AVX-512 build.
# Output: bench/results/traffic-<host>-LL<bytes>.jsonl (one line per N) and a table.
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=${SIZES:-16384 65536 262144}
read -r s1 s2 <<< "${STEPS:-10 60}"
ll=${LL:-2097152,16,64}
for v in s1 s2; do
  [[ ${!v} =~ ^[1-9][0-9]*$ ]] || { echo "traffic.sh: STEPS needs two positive whole numbers, got '${STEPS:-}'" >&2; exit 2; }
done
[ "$s2" -gt "$s1" ] || { echo "traffic.sh: STEPS: the second count must exceed the first" >&2; exit 2; }
exe=build/eshelby
[ -x "$exe" ] || { echo "build first: cmake -S . -B build && cmake --build build" >&2; exit 2; }
if ! command -v valgrind > /dev/null; then # installed by this script, as every dependency
  echo "traffic.sh: installing valgrind with apt-get" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q valgrind > /dev/null || { apt-get update -q > /dev/null && apt-get install -y -q valgrind > /dev/null; }
fi

host=$(hostname -s)
out=bench/results
mkdir -p "$out"
jsonl=$out/traffic-$host-LL${ll%%,*}.jsonl
: > "$jsonl"
tmp=$(mktemp -d /tmp/traffic.XXXXXX)
for n in $sizes; do
  [[ $n =~ ^[1-9][0-9]*$ ]] || { echo "traffic.sh: SIZES: '$n' is not a whole number" >&2; exit 2; }
  pk=$out/.packing-$n.bin # prepared natively, once: under Valgrind it would take hours
  OMP_NUM_THREADS=$(nproc) "$exe" bench --n "$n" --steps 1 --cache "$pk" > /dev/null 2>&1
  for s in "$s1" "$s2"; do
    echo "traffic.sh: N = $n, $s steps under cachegrind" >&2
    OMP_NUM_THREADS=1 valgrind --tool=cachegrind --cache-sim=yes --D1=49152,12,64 --LL="$ll" \
      --cachegrind-out-file="$tmp/cg-$n-$s.out" "$exe" bench --n "$n" --steps "$s" --cache "$pk" \
      > "$tmp/bench-$n-$s.json" 2> "$tmp/valgrind-$n-$s.log"
  done
  /usr/bin/env python3 - "$tmp" "$n" "$s1" "$s2" "$ll" >> "$jsonl" <<'PY'
import json, sys
tmp, n, s1, s2, ll = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
def counts(s):
    ev = tot = None
    for line in open("%s/cg-%d-%d.out" % (tmp, n, s)):
        if line.startswith("events:"):
            ev = line.split()[1:]
        elif line.startswith("summary:"):
            tot = [int(x) for x in line.split()[1:]]
    return dict(zip(ev, tot))
def bench(s):
    return json.loads(open("%s/bench-%d-%d.json" % (tmp, n, s)).read())
a, b = counts(s1), counts(s2)
per = {k: (b[k] - a[k]) / (n * (s2 - s1)) for k in a}
ba, bb = bench(s1), bench(s2)
fills = per["DLmr"] + per["DLmw"]
print(json.dumps({
    "n": n, "steps": [s1, s2], "LL": ll,
    "instructions": round(per["Ir"], 2), "data_reads": round(per["Dr"], 2), "data_writes": round(per["Dw"], 2),
    "D1_misses": round(per["D1mr"] + per["D1mw"], 3), "LL_read_misses": round(per["DLmr"], 3),
    "LL_write_misses": round(per["DLmw"], 3), "bytes_beyond_LL": round(64 * fills, 1),
    "rebuilds": [ba["rebuilds"], bb["rebuilds"]],
    "contacts_per_particle": bb["contacts_per_particle"], "neighbors_per_particle": bb["neighbors_per_particle"]}))
PY
done
rm -rf "$tmp"

/usr/bin/env python3 - "$jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
print("per particle-step, one thread, LL %s (cachegrind, AVX2 clones)" % rows[0]["LL"])
print("%9s %12s %10s %10s %10s %12s %12s %14s" % ("N", "instructions", "reads", "writes", "D1 misses",
      "LL rd miss", "LL wr miss", "B beyond LL"))
for d in rows:
    print("%9d %12.1f %10.1f %10.1f %10.2f %12.2f %12.2f %14.1f%s" % (d["n"], d["instructions"], d["data_reads"],
          d["data_writes"], d["D1_misses"], d["LL_read_misses"], d["LL_write_misses"], d["bytes_beyond_LL"],
          "" if d["rebuilds"][0] == d["rebuilds"][1] else "  (a list rebuild between the two runs)"))
PY
