#pragma once
// Build/version information of the ale_plugin library.

namespace ale {

/// Version string of the ale_ancf project, e.g. "0.1.0".
const char* Version();

/// EIGEN_MAX_ALIGN_BYTES / EIGEN_MAX_STATIC_ALIGN_BYTES as they were when
/// ale_plugin itself was compiled.  Consumers compiled with different SIMD
/// flags must see the same values (Eigen ABI); the build pins them, and a test
/// compares these against the values seen in a consumer translation unit.
int EigenMaxAlignBytesInPlugin();
int EigenMaxStaticAlignBytesInPlugin();

}  // namespace ale
