#!/usr/bin/env bash
# Load-time ISA check (plugin/src/cpu_check.cpp): a program whose library needs CPU features
# this machine lacks stops before main() with status 132 and a message naming them, instead of
# dying on an illegal instruction; ALE_ANCF_SKIP_CPU_CHECK=1 lets it run.
# The reference for "lacks" is the kernel's own view of the CPU, /proc/cpuinfo.
#   bash tests/cpu_check_test.sh PATH_TO_cpu_check_probe
set -u
probe="${1:?usage: cpu_check_test.sh PROBE}"
flags=" $(grep -m1 '^flags' /proc/cpuinfo | cut -d: -f2) "
missing=()
[[ "$flags" == *" avx512f "* ]] || missing+=(avx512f)
[[ "$flags" == *" avx512_vp2intersect "* ]] || missing+=(avx512vp2intersect)
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "this CPU has every feature the probe requires: nothing to refuse (skipped)"
  exit 77
fi
out="$("$probe" 2>&1)"; rc=$?
if [[ $rc -ne 132 ]]; then echo "FAIL: status $rc (expected 132); output: $out"; exit 1; fi
if [[ "$out" == *"reached main"* ]]; then echo "FAIL: main() ran: $out"; exit 1; fi
for f in "${missing[@]}"; do
  [[ "$out" == *"lacks"*"$f"* ]] || { echo "FAIL: the message does not name $f: $out"; exit 1; }
done
echo "refused with status 132: $out"
out="$(ALE_ANCF_SKIP_CPU_CHECK=1 "$probe" 2>&1)"; rc=$?
if [[ $rc -ne 0 || "$out" != *"reached main"* ]]; then
  echo "FAIL: ALE_ANCF_SKIP_CPU_CHECK=1 did not skip the check (status $rc): $out"; exit 1
fi
echo "ALE_ANCF_SKIP_CPU_CHECK=1: ran"
