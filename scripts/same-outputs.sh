#!/usr/bin/env bash
# Do two builds write the same outputs? For a change that must keep behaviour
# and bits (a refactor):
#
#   scripts/same-outputs.sh OLD_ESHELBY NEW_ESHELBY [WORKDIR]
#   N=4096 scripts/same-outputs.sh ...   (the runs at N grains; default 512)
#
# runs the same small runs of every subcommand with each (N grains: prepare,
# biaxial at mu 0.6 and 0.2, inclusion, static, moduli, analyze alone, with
# --moduli and pooled, theory, the three exports, bench with a FIRE packing and
# --from, config, two bad usages; about 20 s each on two cores) into
# WORKDIR/old and WORKDIR/new (default /tmp/same-outputs), then compares them
# with scripts/compare_outputs.py: every HDF5 dataset bit for bit, every
# attribute but provenance and timings, JSON but provenance, text but lines
# naming versions, times or load. Prints each difference; exit 1 if any.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
[ $# -ge 2 ] || { sed -n 2,15p "$0" >&2; exit 2; }
work=${3:-/tmp/same-outputs}
for b in "$1" "$2"; do
  [ -x "$b" ] || { echo "same-outputs.sh: $b is not an executable" >&2; exit 2; }
done

runs() {  # ESHELBY DIR
  local esh dir
  esh=$(readlink -f "$1"); dir=$2
  rm -rf "$dir"; mkdir -p "$dir"
  (
    cd "$dir" || exit 2
    local B=(--set grains.n="${N:-512}")
    local R=("${B[@]}" --set biaxial.rate=2e-3 --set biaxial.target_strain=3e-4
             --set biaxial.snapshot_strain=1e-4 --set biaxial.record_every=100)
    r() { local tag=$1; shift; echo "+ $tag: $*" >> cmds.log
          "$esh" "$@" > "$tag.stdout" 2> "$tag.stderr"; echo "rc $?" >> cmds.log; }
    r config-defaults config --defaults
    r config-doc config --doc
    r prepare prepare -q "${B[@]}" -o pack.h5
    r biaxial biaxial -q "${R[@]}" --from pack.h5 -o run.h5
    r biaxial-mu02 biaxial -q "${R[@]}" --set contact.mu=0.2 --from pack.h5 -o run-mu02.h5
    r inclusion inclusion -q "${R[@]}" --set inclusion.t_ramp=0.5 --set inclusion.t_hold=0.5 \
      --from run.h5 --frame 2 -o incl.h5
    r static static -q "${R[@]}" --from run.h5 --frame 2 -o static.h5
    r moduli moduli -q "${R[@]}" --from run.h5 --frame 2 -o moduli.json
    r analyze-incl analyze -q incl.h5 -o incl.json
    r analyze-static analyze -q static.h5 -o static.json --moduli moduli.json
    r analyze-pool analyze -q incl.h5 static.h5 -o pool.json
    r theory theory --lambda 2 --mu 1 --eps 0.3 --table theory.csv
    r theory-moduli theory --moduli moduli.json
    r export-xyz export --format extxyz run.h5 --frame 1 -o run.xyz
    r export-lmp export --format lammps run.h5 --frame 1 -o run.dump
    r export-xdmf export --format xdmf run.h5 --frame 1 -o runx
    r bench bench --n 1024 --steps 200 --packing fire --relax 200 --no-cache
    r bench-from bench --from pack.h5 --steps 200
    r bad-set biaxial --set grains.n=3 --from pack.h5 -o bad.h5
    r bad-opt static --bogus
  )
}

runs "$1" "$work/old"
runs "$2" "$work/new"
/usr/bin/python3 "$here/compare_outputs.py" "$work/old" "$work/new"
