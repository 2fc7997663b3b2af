#!/usr/bin/env bash
# Build (scripts/build.sh) and run the test suite, excluding tests labelled
# "stress" or "fuzz".  Exit code is ctest's.  Extra arguments are passed to ctest, e.g.
#   bash scripts/test.sh -R Bridge        # only matching tests
# Run stress tests explicitly with: ctest --test-dir build -L stress
# and the fuzz test (configure with -DALE_BUILD_FUZZ=ON) with: ctest --test-dir build -L fuzz
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash "$ROOT/scripts/build.sh"

BUILD_DIR="${BUILD_DIR:-build}"
JOBS="${JOBS:-2}"
set +e
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" -LE "stress|fuzz" "$@"
rc=$?
set -e
exit "$rc"
