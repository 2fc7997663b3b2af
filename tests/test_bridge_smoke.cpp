// Smoke tests for the build: the Simbody bridge links and runs, and the Eigen
// ABI seen here (non-native TU) matches the one ale_plugin was compiled with.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include "ale/bridge/simbody_info.hpp"
#include "ale/version.hpp"

TEST(BridgeSmoke, PendulumHasOneMobility) {
    EXPECT_EQ(ale::bridge::SimbodySmokeMobilityCount(), 1);
}

TEST(BridgeSmoke, VersionStringMentionsSimbodyAndOneMobility) {
    const std::string s = ale::bridge::SimbodyVersionString();
    EXPECT_NE(s.find("Simbody 3."), std::string::npos) << s;
    EXPECT_NE(s.find("mobilities=1"), std::string::npos) << s;
}

TEST(BuildAbi, EigenAlignmentMatchesPlugin) {
    // ale_plugin may be built with -march=native; mismatched Eigen alignment
    // between it and its consumers corrupts the heap / struct layouts.
    EXPECT_EQ(ale::EigenMaxAlignBytesInPlugin(), EIGEN_MAX_ALIGN_BYTES);
    EXPECT_EQ(ale::EigenMaxStaticAlignBytesInPlugin(), EIGEN_MAX_STATIC_ALIGN_BYTES);
    EXPECT_STRNE(ale::Version(), "");
}
