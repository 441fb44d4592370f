#!/usr/bin/env bash
# The paper's central experiment at full scale: N = 65536, mu 0.6, an active
# inclusion at eps_yy = 1e-5 (the first column of the paper's Fig. 6), from
# preparation to figures. Outputs under results/paper-inclusion/ (or $1).
# Every stage is skipped when its output exists, so a rerun continues.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/paper-inclusion}
mkdir -p "$out"
e=/tmp/bin/eshelby
common=(--set grains.n=65536 --set contact.mu=0.6)
stage() { printf '%s: %s\n' "$(date +%T)" "$*"; }
t0=$(date +%s)
[ -e "$out/packing.h5" ] || { stage prepare; $e prepare "${common[@]}" -o "$out/packing.h5"; }
load=(--set biaxial.target_strain=1.2e-5 --set biaxial.snapshot_strain=1e-5)
if [ -e "$out/biaxial.ckpt" ]; then
  stage "biaxial (resumed)"; $e biaxial "${common[@]}" "${load[@]}" -o "$out/biaxial.h5" --resume
else
  stage biaxial; $e biaxial "${common[@]}" "${load[@]}" --from "$out/packing.h5" -o "$out/biaxial.h5" --force
fi
[ -e "$out/response.h5" ] || { stage inclusion; $e inclusion "${common[@]}" --from "$out/biaxial.h5" \
  --strain 1e-5 -o "$out/response.h5"; }
stage analyze
$e analyze "$out/response.h5" -o "$out/summary.json" --force
py=/usr/bin/python3
$py scripts/plot_inclusion.py map "$out/response.h5" -o "$out/map.png"
$py scripts/plot_inclusion.py collapse "$out/summary.json" -o "$out/collapse.png"
$py scripts/plot_inclusion.py harmonics "$out/summary.json" -o "$out/harmonics.png"
$py scripts/plot_biaxial.py "$out/biaxial.h5" -o "$out/biaxial"
stage "done in $(( $(date +%s) - t0 )) s"
