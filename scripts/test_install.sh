#!/usr/bin/env bash
# Installs the build tree's libraries into a scratch prefix, then configures, builds and runs
# the out-of-tree examples (examples/spinning_beam, examples/deploying_boom) against the installed
# package.
#   bash scripts/test_install.sh BUILD_DIR
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$(cd "${1:?usage: test_install.sh BUILD_DIR}" && pwd)"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/ale_install.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
cmake --install "$BUILD" --prefix "$WORK/prefix" > "$WORK/install.log"
# the scene runner is installed and runs from the prefix
"$WORK/prefix/bin/ale_scene" list | grep -q "^pendulum " \
  || { echo "test_install.sh: the installed ale_scene does not list its scenes" >&2; exit 1; }
for ex in spinning_beam deploying_boom; do
  cmake -S "$ROOT/examples/$ex" -B "$WORK/build_$ex" -DCMAKE_BUILD_TYPE=Release \
        -DCMAKE_PREFIX_PATH="$WORK/prefix" > "$WORK/configure.log" || { cat "$WORK/configure.log"; exit 1; }
  cmake --build "$WORK/build_$ex" -j "${JOBS:-2}" > "$WORK/build.log" || { cat "$WORK/build.log"; exit 1; }
  echo "== examples/$ex"
  "$WORK/build_$ex/$ex"
done

# The package refuses, at configure time and with a message, an ISA this machine cannot run or
# this compiler cannot target: a copy of the installed package with a feature list no CPU of
# this kind has in full (AVX-512F and VP2INTERSECT), then with an -march the compiler rejects.
cp -a "$WORK/prefix" "$WORK/prefix_bad"
cfg="$WORK/prefix_bad/lib/cmake/ale_ancf/ale_ancfConfig.cmake"
[[ -f "$cfg" ]] || cfg="$(find "$WORK/prefix_bad" -name ale_ancfConfig.cmake | head -n 1)"
cpu_flags="$(grep -m1 '^flags' /proc/cpuinfo || true)"
if [[ " $cpu_flags " == *" avx512f "* && " $cpu_flags " == *" avx512_vp2intersect "* ]]; then
  echo "test_install.sh: this CPU has avx512f and avx512_vp2intersect: CPU-refusal check skipped"
else
  sed -i 's/^set(ale_ancf_CPU_FEATURES "\(.*\)")/set(ale_ancf_CPU_FEATURES "\1;avx512f;avx512vp2intersect")/' "$cfg"
  if cmake -S "$ROOT/examples/spinning_beam" -B "$WORK/build_bad" -DCMAKE_PREFIX_PATH="$WORK/prefix_bad" \
       > "$WORK/bad.log" 2>&1; then
    echo "test_install.sh: a package needing CPU features this machine lacks was accepted" >&2; exit 1
  fi
  grep -q "but this machine's CPU" "$WORK/bad.log" && grep -q "lacks .*avx512" "$WORK/bad.log" \
    || { echo "test_install.sh: no clear message for a missing CPU feature:" >&2; cat "$WORK/bad.log" >&2; exit 1; }
  echo "test_install.sh: missing CPU features refused at configure time: ok"
  # ... and accepted when the check is skipped on purpose (building for other machines)
  rm -rf "$WORK/build_bad"
  cmake -S "$ROOT/examples/spinning_beam" -B "$WORK/build_bad" -DCMAKE_PREFIX_PATH="$WORK/prefix_bad" \
        -DALE_ANCF_SKIP_CPU_CHECK=ON > "$WORK/bad.log" 2>&1 \
    || { echo "test_install.sh: ALE_ANCF_SKIP_CPU_CHECK=ON did not skip the check:" >&2; cat "$WORK/bad.log" >&2; exit 1; }
  sed -i 's/;avx512f;avx512vp2intersect")/")/' "$cfg"
fi
rm -rf "$WORK/build_bad"
sed -i 's/^set(ale_ancf_ARCH_FLAGS ".*")/set(ale_ancf_ARCH_FLAGS "-march=no-such-cpu")/' "$cfg"
if cmake -S "$ROOT/examples/spinning_beam" -B "$WORK/build_bad" -DCMAKE_PREFIX_PATH="$WORK/prefix_bad" \
     > "$WORK/bad.log" 2>&1; then
  echo "test_install.sh: a package built for an ISA the compiler cannot target was accepted" >&2; exit 1
fi
grep -q "cannot target" "$WORK/bad.log" \
  || { echo "test_install.sh: no clear message for an unknown -march:" >&2; cat "$WORK/bad.log" >&2; exit 1; }
echo "test_install.sh: ISA the compiler cannot target refused at configure time: ok"
