#!/usr/bin/env bash
# Times `eshelby static` and `eshelby moduli` (wall clock, whole commands,
# hyperfine) and their peak memory (/usr/bin/time -v) on a snapshot of a
# biaxial run and on K x K tilings of it (bench/tile_snapshot.py).
#
#   bench/static.sh RUN.h5 FRAME "1 2 4 8" [THREADS...]
#
# RUN.h5 must have been made with the default configuration but grains.n and
# contact.mu (pass them in ESH_SET, e.g. ESH_SET="--set contact.mu=2"). Writes
# bench/results/static-<host>.jsonl (one line per size and thread count) and
# prints a table.
set -euo pipefail
cd "$(dirname "$0")/.."
run=$1 frame=$2 tiles=$3
shift 3
threads=${*:-"1 2"}
e=build/eshelby
py=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
n0=$($py -c "import h5py,sys; print(len(h5py.File(sys.argv[1],'r',swmr=True)['grains/radius']))" "$run")
host=$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //; s/[^A-Za-z0-9]\+/-/g')
mkdir -p bench/results
out=bench/results/static-$host.jsonl
: > "$out"
printf 'cpu: %s\n' "$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')" | tee -a "$out"
printf '%8s %7s %9s %9s %9s %9s\n' N threads static_s static_MB moduli_s moduli_MB
for k in $tiles; do
  n=$((n0 * k * k))
  if [ "$k" = 1 ]; then
    src=$run f=$frame
  else
    src=$work/tile$k.h5 f=0
    $py bench/tile_snapshot.py "$run" "$frame" "$k" "$src" > /dev/null
  fi
  set_n=(--set grains.n=$n ${ESH_SET:-})
  for t in $threads; do
    sj=$work/s-$k-$t.json mj=$work/m-$k-$t.json
    OMP_NUM_THREADS=$t hyperfine -N -w 1 -r 3 --export-json "$sj" \
      "$e static ${set_n[*]} --from $src --frame $f -o $work/s.h5 --force -q" > /dev/null 2>&1
    OMP_NUM_THREADS=$t hyperfine -N -w 1 -r 3 --export-json "$mj" \
      "$e moduli ${set_n[*]} --from $src --frame $f -o $work/m.json --force -q" > /dev/null 2>&1
    sm=$(OMP_NUM_THREADS=$t /usr/bin/time -v $e static "${set_n[@]}" --from "$src" --frame "$f" \
      -o "$work/s.h5" --force -q 2>&1 >/dev/null | awk '/Maximum resident/ {print int($6 / 1024)}')
    mm=$(OMP_NUM_THREADS=$t /usr/bin/time -v $e moduli "${set_n[@]}" --from "$src" --frame "$f" \
      -o "$work/m.json" --force -q 2>&1 >/dev/null | awk '/Maximum resident/ {print int($6 / 1024)}')
    ss=$($py -c "import json,sys; print('%.2f' % json.load(open(sys.argv[1]))['results'][0]['median'])" "$sj")
    ms=$($py -c "import json,sys; print('%.2f' % json.load(open(sys.argv[1]))['results'][0]['median'])" "$mj")
    printf '%8d %7d %9s %9s %9s %9s\n' "$n" "$t" "$ss" "$sm" "$ms" "$mm"
    printf '{"n": %d, "threads": %d, "static_s": %s, "static_MB": %s, "moduli_s": %s, "moduli_MB": %s}\n' \
      "$n" "$t" "$ss" "$sm" "$ms" "$mm" >> "$out"
  done
done
