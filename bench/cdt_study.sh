#!/usr/bin/env bash
# The time-step factor c_dt (dt = c_dt t_c): the same packing loaded with
# several c_dt, each run's stress-strain curve and its inclusion's band angles
# at the beginning compared with the smallest c_dt's (bench/cdt_compare.py).
#   bench/cdt_study.sh [N] [OUT_DIR]    defaults 4096, /tmp/cdt
# Loading as in the quick study (2e-3 H0/T0 to 1%, friction 0.6), two runs at a
# time on one thread each. Results: OUT_DIR/summary.json, bench/results/cdt-<N>.json
# and docs/figures/cdt-<N>.png.
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-4096}
out=${2:-/tmp/cdt}
e=$PWD/build/eshelby
mkdir -p "$out"
common=(--set grains.n="$n" --set contact.mu=0.6 --set biaxial.rate=2e-3
        --set biaxial.target_strain=0.01 --set biaxial.record_every=50
        --set biaxial.snapshot_strain=1e-3 --set biaxial.fine_until=3e-5
        --set inclusion.rate_factor=100)
[ -e "$out/packing.h5" ] || OMP_NUM_THREADS=2 "$e" prepare --set grains.n="$n" -o "$out/packing.h5" -q
one() {
  local c=$1 d="$out/c$1"
  mkdir -p "$d"
  local t0=$(date +%s%N)
  OMP_NUM_THREADS=1 "$e" biaxial "${common[@]}" --set numerics.c_dt="$c" --from "$out/packing.h5" \
    -o "$d/biaxial.h5" --force -q
  local t1=$(date +%s%N)
  OMP_NUM_THREADS=1 "$e" inclusion "${common[@]}" --set numerics.c_dt="$c" --from "$d/biaxial.h5" \
    --strain 1e-5 -o "$d/inc.h5" --force -q
  "$e" analyze "$d/inc.h5" --force --quiet
  echo "{\"c_dt\": $c, \"biaxial_seconds\": $(( (t1 - t0) / 1000000 ))e-3}" > "$d/time.json"
}
cdts=(0.0125 0.02 0.025 0.0333 0.04 0.05)
for ((i = 0; i < ${#cdts[@]}; i += 2)); do
  one "${cdts[i]}" & one "${cdts[i+1]}" & wait
done
/usr/bin/python3 bench/cdt_compare.py "$out" "${cdts[@]}" -o bench/results/cdt-"$n".json \
  --figure docs/figures/cdt-"$n".png
