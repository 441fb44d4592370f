#!/usr/bin/env bash
# One host's row of PERFORMANCE.md ("Hosts met so far"): the step loop on the
# given packings, on 1 to MAXCORES threads, with and without the AVX-512
# gathers (ESHELBY_GATHER=0 and 1), every run interleaved with the others so
# that the machine's load falls alike on all of them.
#
#   bench/host.sh PACKING.h5 [PACKING.h5 ...]         packings from `eshelby prepare`
#   RUNS=5 MAXCORES=2 bench/host.sh p16k.h5 p64k.h5 p256k.h5
#
# Each run times about PSTEPS particle-steps (default 4e7: STEPS = PSTEPS / N,
# at least 100) with `eshelby bench --from`. Prints, per packing, the medians
# in M particle-steps/s for each thread count and gather setting, the
# two-thread efficiency, the cost per particle-step against the first packing,
# and which setting this host chooses by itself (host_gather()); writes every
# bench line to bench/results/host-<host>-f<CPUID family>m<model>.jsonl.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 1 ] || { echo "usage: bench/host.sh PACKING.h5 [PACKING.h5 ...]   (env RUNS 5, MAXCORES nproc, PSTEPS 4e7)" >&2; exit 2; }
runs=${RUNS:-5}
maxcores=${MAXCORES:-$(nproc)}
psteps=${PSTEPS:-40000000}
exe=build/eshelby
[ -x "$exe" ] || { echo "bench/host.sh: build first: cmake -S . -B build && cmake --build build" >&2; exit 2; }
for p in "$@"; do
  [ -r "$p" ] || { echo "bench/host.sh: cannot read $p" >&2; exit 2; }
done
fam=$(awk -F': *' '/^cpu family/{print $2; exit}' /proc/cpuinfo)
mod=$(awk -F': *' '/^model\t/{print $2; exit}' /proc/cpuinfo)
out=bench/results
mkdir -p "$out"
jsonl=$out/host-$(hostname -s)-f${fam}m${mod}.jsonl
: > "$jsonl"
declare -A steps
for p in "$@"; do # N from a one-step run, which also warms the file cache
  n=$("$exe" bench --from "$p" --steps 1 2> /dev/null | sed 's/^{"n": \([0-9]*\),.*/\1/')
  s=$(( psteps / n ))
  steps[$p]=$(( s < 100 ? 100 : s ))
done
for r in $(seq "$runs"); do
  for p in "$@"; do
    for t in $(seq "$maxcores"); do
      for g in 0 1; do
        line=$(ESHELBY_GATHER=$g OMP_NUM_THREADS=$t "$exe" bench --from "$p" --steps "${steps[$p]}" 2> /dev/null)
        echo "${line%\}}, \"round\": $r}" >> "$jsonl"
      done
    done
  done
  echo "bench/host.sh: round $r of $runs done" >&2
done

/usr/bin/env python3 - "$jsonl" "$maxcores" <<'PY'
import json, statistics, sys
rows, auto, cpu = {}, None, None
for line in open(sys.argv[1]):
    d = json.loads(line)
    rows.setdefault((d["n"], d["threads"], d["gather"]), []).append(d["particle_steps_per_s"] / 1e6)
    cpu = d["cpu"]
maxc = int(sys.argv[2])
med = {k: statistics.median(v) for k, v in rows.items()}
sizes = sorted({k[0] for k in med})
print(f"{cpu['model_name']} ({cpu['vendor']}, family {cpu['family']}, model {cpu['model']}; "
      f"L1d {cpu['l1d_kib']} KiB, L2 {cpu['l2_kib']} KiB, L3 {cpu['l3_kib']} KiB); "
      f"medians of {len(next(iter(rows.values())))} runs, M particle-steps/s")
head = "".join(f"  t{t} g{g}" for t in range(1, maxc + 1) for g in (0, 1))
print(f"{'N':>8s}{head}   gathers/none by threads   efficiency t{maxc} (g0 g1)")
for n in sizes:
    vals = "".join(f"{med.get((n, t, g), float('nan')):6.2f}" for t in range(1, maxc + 1) for g in (0, 1))
    ratio = " ".join(f"{med[(n, t, 1)] / med[(n, t, 0)]:.3f}" for t in range(1, maxc + 1))
    eff = " ".join(f"{med[(n, maxc, g)] / (maxc * med[(n, 1, g)]):.1%}" for g in (0, 1))
    print(f"{n:8d}{vals}   {ratio:24s}   {eff}")
print("cost per particle-step against the first size (threads, gathers: cost):")
for t in range(1, maxc + 1):
    for g in (0, 1):
        base = med[(sizes[0], t, g)]
        print(f"  t{t} g{g}: " + ", ".join(f"{n} {base / med[(n, t, g)]:.2f}" for n in sizes))
PY
echo "runs: $jsonl; this host's own choice: ESHELBY_GATHER unset gives gather=$("$exe" bench --from "$1" --steps 1 2> /dev/null | sed 's/.*"gather": \([01]\).*/\1/')"
