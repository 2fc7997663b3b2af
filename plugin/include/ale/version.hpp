#pragma once
// Build/version information of the ale_plugin library.

#include <string>
#include <vector>

namespace ale {

/// Version string of the ale_ancf project, e.g. "0.1.0".
const char* Version();

/// EIGEN_MAX_ALIGN_BYTES / EIGEN_MAX_STATIC_ALIGN_BYTES as they were when
/// ale_plugin itself was compiled.  Consumers compiled with different SIMD
/// flags must see the same values (Eigen ABI); the build pins them, and a test
/// compares these against the values seen in a consumer translation unit.
int EigenMaxAlignBytesInPlugin();
int EigenMaxStaticAlignBytesInPlugin();

/// The instruction set the library was compiled for (CMake option ALE_ARCH): the -march value
/// (e.g. "native", "x86-64-v3"; "none" without one), the x86-64 psABI level it reaches
/// ("x86-64-v4" = AVX-512, "x86-64-v3" = AVX2 + FMA, ...) and the CPU features the compiler may
/// use under it, comma-separated (names of __builtin_cpu_supports, e.g. "avx2,fma").
const char* BuildArch();
const char* BuildArchLevel();
const char* BuildCpuFeatures();

/// The features of a comma-separated list this CPU does not have (unknown names are ignored).
/// At load time the library checks BuildCpuFeatures() this way and stops the program with a
/// message (exit status 132) if any is missing, instead of dying on an illegal instruction.
std::vector<std::string> MissingCpuFeatures(const std::string& csv);

}  // namespace ale
