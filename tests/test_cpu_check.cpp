// The library's record of its instruction set (ale/version.hpp) and its CPU-feature query,
// checked against the kernel's independent view of the CPU (/proc/cpuinfo flags).
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "ale/version.hpp"

namespace {

std::set<std::string> ProcCpuFlags() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("flags", 0) != 0) continue;
    std::istringstream ss(line.substr(line.find(':') + 1));
    std::set<std::string> flags;
    std::string f;
    while (ss >> f) flags.insert(f);
    return flags;
  }
  return {};
}

// __builtin_cpu_supports names -> /proc/cpuinfo names
const std::map<std::string, std::string> kProcName = {
    {"sse3", "pni"},         {"ssse3", "ssse3"},       {"sse4.1", "sse4_1"},     {"sse4.2", "sse4_2"},
    {"popcnt", "popcnt"},    {"avx", "avx"},           {"avx2", "avx2"},         {"fma", "fma"},
    {"bmi", "bmi1"},         {"bmi2", "bmi2"},         {"avx512f", "avx512f"},   {"avx512cd", "avx512cd"},
    {"avx512bw", "avx512bw"}, {"avx512dq", "avx512dq"}, {"avx512vl", "avx512vl"},
    {"avx512vp2intersect", "avx512_vp2intersect"}};

TEST(CpuCheck, MissingFeaturesAgreeWithProcCpuinfo) {
  const std::set<std::string> flags = ProcCpuFlags();
  if (flags.empty()) GTEST_SKIP() << "no /proc/cpuinfo flags line";
  std::string all;
  for (const auto& [name, proc] : kProcName) all += (all.empty() ? "" : ",") + name;
  const std::vector<std::string> missing = ale::MissingCpuFeatures(all);
  const std::set<std::string> got(missing.begin(), missing.end());
  for (const auto& [name, proc] : kProcName)
    EXPECT_EQ(got.count(name) == 1, flags.count(proc) == 0) << name << " (/proc/cpuinfo: " << proc << ")";
  EXPECT_TRUE(ale::MissingCpuFeatures("").empty());
  EXPECT_TRUE(ale::MissingCpuFeatures("no-such-feature").empty()) << "unknown names are ignored";
}

TEST(CpuCheck, TheBuildRecordsItsIsaAndThisCpuRunsIt) {
  const std::string arch = ale::BuildArch(), level = ale::BuildArchLevel(), features = ale::BuildCpuFeatures();
  EXPECT_FALSE(arch.empty());
  EXPECT_EQ(level.rfind("x86-64", 0), 0u) << level;
  if (arch != "none") {
    EXPECT_FALSE(features.empty());
  }
  if (level == "x86-64-v3" || level == "x86-64-v4") {
    EXPECT_NE(features.find("avx2"), std::string::npos) << features;
    EXPECT_NE(features.find("fma"), std::string::npos) << features;
  }
  if (level == "x86-64-v4") {
    EXPECT_NE(features.find("avx512f"), std::string::npos) << features;
  }
  // this process passed the load-time check, so the CPU has them all (by /proc/cpuinfo too)
  const std::set<std::string> flags = ProcCpuFlags();
  std::istringstream ss(features);
  std::string f;
  while (std::getline(ss, f, ',')) {
    if (!flags.empty() && kProcName.count(f)) {
      EXPECT_EQ(flags.count(kProcName.at(f)), 1u) << f;
    }
  }
}

}  // namespace
