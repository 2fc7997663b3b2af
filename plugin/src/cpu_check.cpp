// Load-time check that this CPU can run the instruction set the library was compiled for.
//
// ale_plugin (and every consumer of the installed package) is compiled for one ISA (ALE_ARCH,
// cmake/AleArch.cmake). Run on a CPU without, say, AVX-512, such code dies with SIGILL somewhere
// in a kernel, with no hint why. This file is compiled for the x86-64 baseline (its own
// -march=x86-64 in plugin/CMakeLists.txt), and its constructor runs before any other static
// initialiser of the program (priority 101; the package links it in with --undefined), so the
// process stops with a message naming the missing features and the fix instead.
// ALE_ANCF_SKIP_CPU_CHECK=1 in the environment skips the check (at one's own risk).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "ale/version.hpp"

#ifndef ALE_REQUIRED_CPU_FEATURES
#define ALE_REQUIRED_CPU_FEATURES ""
#endif
#ifndef ALE_ARCH_NAME
#define ALE_ARCH_NAME "none"
#endif
#ifndef ALE_ARCH_LEVEL_NAME
#define ALE_ARCH_LEVEL_NAME "x86-64"
#endif

namespace {

// The check itself calls nothing of external linkage but libc: a template instance (a weak
// symbol, e.g. a std::vector member) could come from another translation unit compiled for the
// library's ISA and run before the check did.

// __builtin_cpu_supports needs a literal: one entry per feature cmake/AleArch.cmake can record.
// 1: present, 0: absent, -1: a name this check does not know.
int CpuHas(const char* f, size_t n) {
#if defined(__x86_64__) || defined(__i386__)
#define ALE_FEATURE(name) \
  if (n == sizeof(name) - 1 && std::strncmp(f, name, n) == 0) return __builtin_cpu_supports(name) ? 1 : 0;
  ALE_FEATURE("sse3") ALE_FEATURE("ssse3") ALE_FEATURE("sse4.1") ALE_FEATURE("sse4.2") ALE_FEATURE("popcnt")
  ALE_FEATURE("avx") ALE_FEATURE("avx2") ALE_FEATURE("fma") ALE_FEATURE("bmi") ALE_FEATURE("bmi2")
  ALE_FEATURE("avx512f") ALE_FEATURE("avx512cd") ALE_FEATURE("avx512bw") ALE_FEATURE("avx512dq")
  ALE_FEATURE("avx512vl") ALE_FEATURE("avx512vp2intersect")
#undef ALE_FEATURE
#else
  (void)f;
  (void)n;
#endif
  return -1;
}

// Calls visit(name, length) for every feature of the comma-separated list this CPU lacks;
// returns their number.
template <class Visit>
int ForEachMissing(const char* csv, Visit visit) {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();  // may run before libgcc's own initialiser
#endif
  int count = 0;
  for (const char* p = csv; *p;) {
    const char* end = std::strchr(p, ',');
    const size_t n = end ? static_cast<size_t>(end - p) : std::strlen(p);
    if (n > 0 && CpuHas(p, n) == 0) {
      visit(p, n);
      ++count;
    }
    p += n + (end ? 1 : 0);
  }
  return count;
}

}  // namespace

namespace ale {

const char* BuildArch() { return ALE_ARCH_NAME; }
const char* BuildArchLevel() { return ALE_ARCH_LEVEL_NAME; }
const char* BuildCpuFeatures() { return ALE_REQUIRED_CPU_FEATURES; }

std::vector<std::string> MissingCpuFeatures(const std::string& csv) {
  std::vector<std::string> missing;
  ForEachMissing(csv.c_str(), [&](const char* p, size_t n) { missing.emplace_back(p, n); });
  return missing;
}

}  // namespace ale

// The check (C linkage: the package names it in `-Wl,--undefined=` so that a static link always
// keeps this object).
extern "C" void ale_ancf_cpu_check() {
  const char* skip = std::getenv("ALE_ANCF_SKIP_CPU_CHECK");
  if (skip && std::strcmp(skip, "1") == 0) return;
  char list[256] = "";
  size_t used = 0;
  const int missing = ForEachMissing(ALE_REQUIRED_CPU_FEATURES, [&](const char* p, size_t n) {
    if (used + n + 3 >= sizeof(list)) return;
    if (used > 0) {
      list[used++] = ',';
      list[used++] = ' ';
    }
    std::memcpy(list + used, p, n);
    used += n;
    list[used] = '\0';
  });
  if (missing == 0) return;
  std::fprintf(stderr,
               "ale_ancf: this program was built for the instruction set %s (-march=%s: %s), but this CPU "
               "lacks %s. Rebuild ale_ancf and the program on this machine (the default ALE_ARCH=native) or "
               "for a level it has, e.g. -DALE_ARCH=x86-64-v3 (AVX2 + FMA).\n",
               ALE_ARCH_LEVEL_NAME, ALE_ARCH_NAME, ALE_REQUIRED_CPU_FEATURES, list);
  std::fflush(stderr);
  std::_Exit(132);  // the status a shell reports for SIGILL (128 + 4), which is what it prevents
}

namespace {
__attribute__((constructor(101))) void RunCpuCheck() { ale_ancf_cpu_check(); }
}  // namespace
