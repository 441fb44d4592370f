#!/usr/bin/env bash
# Installs every Debian package the project needs to build, test and benchmark.
# Safe to run again: apt-get skips what is already installed.
#   --viz  also ParaView (pvpython) and Xvfb, for scripts/render_paraview.py: Debian's
#          ParaView renders through X, so without a display it runs under xvfb-run.
set -euo pipefail

packages=(
  build-essential cmake        # compiler and build system
  hyperfine                    # whole-program timings (bench/)
  python3                      # bench/ and scripts/ helpers
  libhdf5-dev hdf5-tools       # output files (HDF5, H5MD layout) and h5dump/h5clear
  libinih-dev pkg-config       # configuration files (INI)
  libsuitesparse-dev           # CHOLMOD: the static response's sparse Cholesky
  python3-numpy python3-h5py   # reading outputs in tests and scripts
  python3-matplotlib           # figures (scripts/)
  python3-ase                  # tests/test_export.py reads the extended XYZ back with ASE
)

for arg in "$@"; do
  case "$arg" in
    --viz) packages+=(paraview python3-paraview xvfb xauth) ;;  # pvpython, xvfb-run
    *) echo "usage: $0 [--viz]" >&2; exit 2 ;;
  esac
done

if [ "$(id -u)" -ne 0 ]; then
  sudo=sudo
else
  sudo=
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
