#!/usr/bin/env bash
# Builds the project and runs its tests.
#   scripts/test.sh             Release build in build/, every test
#   scripts/test.sh --fast      Release build, only the tests labelled "fast"
#   scripts/test.sh --sanitize  -fsanitize=address,undefined build in
#                               build-sanitize/, the fast tests
set -euo pipefail
cd "$(dirname "$0")/.."

mode=all
case "${1:-}" in
  "") ;;
  --fast) mode=fast ;;
  --sanitize) mode=sanitize ;;
  *) echo "usage: scripts/test.sh [--fast | --sanitize]" >&2; exit 2 ;;
esac

bash scripts/install-deps.sh
jobs=$(nproc)

if [ "$mode" = sanitize ]; then
  cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DESHELBY_SANITIZE=ON
  cmake --build build-sanitize -j "$jobs"
  # Leak checking cannot follow OpenMP's thread pool teardown reliably.
  ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-sanitize -L fast --output-on-failure
else
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
  cmake --build build -j "$jobs"
  if [ "$mode" = fast ]; then
    ctest --test-dir build -L fast --output-on-failure
  else
    ctest --test-dir build --output-on-failure
  fi
fi
