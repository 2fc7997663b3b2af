#!/usr/bin/env bash
# Installs the build tree's libraries into a scratch prefix, then configures, builds and runs
# the out-of-tree example (examples/spinning_beam) against the installed package.
#   bash scripts/test_install.sh BUILD_DIR
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$(cd "${1:?usage: test_install.sh BUILD_DIR}" && pwd)"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/ale_install.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
cmake --install "$BUILD" --prefix "$WORK/prefix" > "$WORK/install.log"
cmake -S "$ROOT/examples/spinning_beam" -B "$WORK/build" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$WORK/prefix" > "$WORK/configure.log" || { cat "$WORK/configure.log"; exit 1; }
cmake --build "$WORK/build" -j "${JOBS:-2}" > "$WORK/build.log" || { cat "$WORK/build.log"; exit 1; }
"$WORK/build/spinning_beam"
