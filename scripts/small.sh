#!/usr/bin/env bash
# The main job on a small default: data/small.ini (2048 grains) prepared,
# loaded biaxially to 3% strain, and its stress-strain and volume figures,
# all under results/small/. Run from anywhere after building into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
out=results/small
mkdir -p "$out"
./build/eshelby prepare -c data/small.ini -o "$out/packing.h5" --force
./build/eshelby biaxial -c data/small.ini --from "$out/packing.h5" -o "$out/biaxial.h5" --force
/usr/bin/python3 scripts/plot_biaxial.py "$out/biaxial.h5" -o "$out/biaxial"
