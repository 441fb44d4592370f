#!/usr/bin/env bash
# The paper's central experiment at full scale: N = 65536, mu 0.6, an active
# inclusion at eps_yy = 1e-5 (the first column of the paper's Fig. 6), from
# preparation to figures: the dynamic twins and, on the same snapshot with the
# same set C (force-bearing grains only), the static response under both
# sliding rules and the moduli with the far field they predict. Outputs under
# results/paper-inclusion/ (or $1).
# Every stage is skipped when its output exists, so a rerun continues.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/paper-inclusion}
mkdir -p "$out"
e=./build/eshelby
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
# A grain that the free rule leaves without stiffness against some motion is
# removed like a rattler (static.unstable = remove), as in the studies.
at=(--from "$out/biaxial.h5" --strain 1e-5 --set inclusion.force_bearing=1 --set static.unstable=remove)
for rule in stuck free; do
  [ -e "$out/static-$rule.h5" ] || { stage "static ($rule)"; $e static "${common[@]}" "${at[@]}" \
    --set static.sliding=$rule -o "$out/static-$rule.h5"; }
done
[ -e "$out/moduli.json" ] || { stage moduli; $e moduli "${common[@]}" "${at[@]}" -o "$out/moduli.json"; }
[ -e "$out/response.h5" ] || { stage inclusion; $e inclusion "${common[@]}" "${at[@]}" -o "$out/response.h5"; }
stage analyze
for r in response static-stuck static-free; do
  $e analyze "$out/$r.h5" --moduli "$out/moduli.json" -o "$out/$r.json" --force
done
py=/usr/bin/python3
$py scripts/plot_inclusion.py map "$out/response.h5" -o "$out/map.png"
$py scripts/plot_inclusion.py map "$out/response.h5" "$out/static-stuck.h5" "$out/static-free.h5" \
  --label "dynamic twins" "static, stuck" "static, free" -o "$out/map-static.png"
for r in response static-stuck; do
  $py scripts/plot_inclusion.py collapse "$out/$r.json" -o "$out/$r-collapse.png"
done
$py scripts/plot_inclusion.py harmonics "$out/response.json" "$out/static-stuck.json" "$out/static-free.json" \
  --label "dynamic twins" "static, stuck" "static, free" -o "$out/harmonics.png"
$py scripts/plot_biaxial.py "$out/biaxial.h5" -o "$out/biaxial"
stage "done in $(( $(date +%s) - t0 )) s"
