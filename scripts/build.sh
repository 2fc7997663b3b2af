#!/usr/bin/env bash
# Install dependencies (if missing), configure into build/ (Release) and build.
#   JOBS=<n>            parallel build jobs (default 2)
#   BUILD_DIR=<dir>     build directory (default build)
#   ALE_SHARED_DIR=<d>  shared peer directory (reference data in <d>/reference)
#   CMAKE_ARGS="..."    extra arguments for the configure step
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash "$ROOT/scripts/setup.sh"

JOBS="${JOBS:-2}"
BUILD_DIR="${BUILD_DIR:-build}"

configure_args=(-S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release)
if [[ -n "${ALE_SHARED_DIR:-}" ]]; then
  configure_args+=("-DALE_SHARED_DIR=${ALE_SHARED_DIR}")
fi
if [[ -n "${CMAKE_ARGS:-}" ]]; then
  # shellcheck disable=SC2206
  configure_args+=(${CMAKE_ARGS})
fi

cmake "${configure_args[@]}"
cmake --build "$BUILD_DIR" -j "$JOBS"
