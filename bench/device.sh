#!/usr/bin/env bash
# Issue 18, point 4: the step loop on a lent 16-core machine (the `device`
# tool of this workplace), in one call well under its 10 minutes:
#   1. a thread sweep, 1 to MAXT threads (default: all cores), at N = 65536
#      (a prepared packing) and N = 262144 (a FIRE packing), ROUNDS rounds
#      (default 3), the thread counts interleaved, `eshelby bench --from` or
#      `--cache`, 1000 steps each;
#   2. thread invariance at MAXT threads: a frictional biaxial run of 16384
#      grains from a prepared packing (38000 steps, to eps_yy = 1e-3), on 1 and
#      on MAXT threads; scripts/compare_outputs.py then compares every dataset
#      bit for bit, and the last checkpoints byte for byte.
#
# Here, once, on the build to be measured:
#   bench/device.sh pack PK16384.h5 PK65536.h5 FIRE262144.bin
# packs build/eshelby, every shared library it loads (the C library and its
# loader too, so that it runs whatever that machine's system is) and the three
# packings into .dev/bundle.tar.gz (git-ignored, some 32 MB: the tool carries
# 64 MiB with the working tree). FIRE262144.bin is the cache
# of `eshelby bench --n 262144 --packing fire --cache FILE`, made by the same
# build; PK*.h5 come from `eshelby prepare`.
# There, as the tool's command with carry [".dev"]:
#   bash bench/device.sh run
# writes into $OUT (the tool's folder; elsewhere /tmp/device-out) device.jsonl
# (one bench line per run, with its round), device.log (everything printed)
# and cpu.txt (lscpu), and ends with a table of the medians.
set -uo pipefail
cd "$(dirname "$0")/.."
bundle=.dev/bundle.tar.gz

usage() {
  sed -n 2,25p "$0" >&2
  exit 2
}

pack() {
  [ $# -eq 3 ] || usage
  local exe=build/eshelby f
  [ -x "$exe" ] || { echo "device.sh: build first (cmake -S . -B build && cmake --build build)" >&2; exit 2; }
  for f in "$@"; do
    [ -r "$f" ] || { echo "device.sh: cannot read '$f'" >&2; exit 2; }
  done
  local dev
  dev=$(mktemp -d)
  mkdir -p "$dev/lib"
  cp "$exe" "$dev/eshelby"
  # Every library the binary loads, the loader included.
  ldd "$exe" | awk '$3 ~ /^\// {print $3} $1 ~ /^\// {print $1}' | while read -r f; do
    cp -L "$f" "$dev/lib/"
  done
  cp "$1" "$dev/pk16384.h5"
  cp "$2" "$dev/pk65536.h5"
  cp "$3" "$dev/fire262144.bin"
  git rev-parse --short HEAD > "$dev/git"
  mkdir -p "$(dirname "$bundle")"
  tar -C "$dev" -czf "$bundle" .
  rm -rf "$dev"
  du -h "$bundle"
}

run() {
  local out=$1 maxt=${MAXT:-$(nproc)} rounds=${ROUNDS:-3}
  local work=/tmp/device-work dev=/tmp/device-bundle loader
  [ -r "$bundle" ] || { echo "device.sh: no $bundle: run 'bench/device.sh pack ...' here first and carry .dev" >&2; exit 2; }
  rm -rf "$dev"
  mkdir -p "$dev"
  tar -C "$dev" -xzf "$bundle"
  loader=$(ls "$dev"/lib/ld-linux*.so* | head -1)
  esh() { "$loader" --library-path "$dev/lib" "$dev/eshelby" "$@"; }
  rm -rf "$work"
  mkdir -p "$work"
  echo "device.sh: build $(cat "$dev/git"), $(nproc) cores, up to $maxt threads, $rounds rounds"
  lscpu > "$out/cpu.txt"
  grep -m1 'model name' /proc/cpuinfo
  local jsonl=$out/device.jsonl r t n
  : > "$jsonl"
  # 1. the sweep: per round every thread count at both sizes.
  for r in $(seq "$rounds"); do
    for t in $(seq "$maxt"); do
      for n in 65536 262144; do
        local src=(--from "$dev/pk65536.h5")
        [ "$n" = 262144 ] && src=(--n 262144 --packing fire --cache "$dev/fire262144.bin")
        local line
        line=$(OMP_NUM_THREADS=$t esh bench "${src[@]}" --steps 1000 2> "$work/bench.err" | tail -1)
        if [ -z "$line" ]; then
          echo "bench N=$n, $t threads failed:"
          cat "$work/bench.err"
          continue
        fi
        echo "{\"round\": $r, ${line#\{}" >> "$jsonl"
        echo "round $r, N=$n, $t threads: $(echo "$line" | grep -o '"particle_steps_per_s": [0-9.e+]*')"
      done
    done
  done
  # 2. thread invariance: the same run on 1 and on maxt threads.
  local a=(biaxial -q --from "$dev/pk16384.h5" --set grains.n=16384 --set biaxial.rate=1e-2
           --set biaxial.target_strain=1e-3 --set biaxial.snapshot_strain=2.5e-4
           --set biaxial.record_every=100 --set biaxial.checkpoint_interval=0 --set threads.adapt=0)
  mkdir -p "$work/one" "$work/many"
  OMP_NUM_THREADS=1 esh "${a[@]}" -o "$work/one/run.h5"
  OMP_NUM_THREADS=$maxt esh "${a[@]}" -o "$work/many/run.h5"
  local py="" p
  for p in python3 /usr/bin/python3; do # the first with h5py (this project's machines: the second)
    if [ -z "$py" ] && "$p" -c 'import h5py, numpy' 2> /dev/null; then py=$p; fi
  done
  local same="the last checkpoints (the same bytes)"
  cmp "$work/one/run.ckpt" "$work/many/run.ckpt" || same=""
  if [ -n "$same" ] && [ -n "$py" ]; then
    "$py" scripts/compare_outputs.py "$work/one" "$work/many" && same="every dataset and $same" || same=""
  elif [ -n "$same" ]; then
    same="$same (no Python with h5py here for the datasets)"
  fi
  if [ -n "$same" ]; then
    echo "thread invariance: 1 and $maxt threads give $same"
  else
    echo "thread invariance: FAILED between 1 and $maxt threads"
  fi
  # 3. the medians.
  "${py:-python3}" - "$jsonl" <<'PY'
import json, statistics, sys
rows = {}
for line in open(sys.argv[1]):
    d = json.loads(line)
    rows.setdefault((d["n"], d["threads"]), []).append(d["particle_steps_per_s"] / 1e6)
for n in sorted({k[0] for k in rows}):
    one = statistics.median(rows[(n, 1)]) if (n, 1) in rows else None
    print("N = %d: threads, median M particle-steps/s, speed-up, efficiency" % n)
    for t in sorted(k[1] for k in rows if k[0] == n):
        m = statistics.median(rows[(n, t)])
        if one:
            print("  %2d  %8.2f  %5.2f  %5.1f%%" % (t, m, m / one, 100 * m / one / t))
        else:
            print("  %2d  %8.2f" % (t, m))
PY
}

case "${1:-}" in
  pack) shift; pack "$@" ;;
  run)
    out=${OUT:-/tmp/device-out}
    mkdir -p "$out"
    run "$out" 2>&1 | tee "$out/device.log"
    ;;
  *) usage ;;
esac
