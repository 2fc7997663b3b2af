// Smoke test: a headless OSMesa core-profile context can be created and used.
#include <gtest/gtest.h>

#include <iostream>
#include <stdexcept>
#include <string>

#include "ale/render/osmesa_probe.hpp"

TEST(RenderSmoke, OsmesaCoreContext) {
    std::string info;
    ASSERT_NO_THROW(info = ale::render::ProbeOsmesa());  // throws if no context
    ASSERT_FALSE(info.empty());
    const auto sep = info.find(" | ");
    ASSERT_NE(sep, std::string::npos) << info;
    EXPECT_GT(sep, 0u) << "empty GL_RENDERER: " << info;
    EXPECT_LT(sep + 3, info.size()) << "empty GL_VERSION: " << info;
    RecordProperty("gl_info", info);
    std::cout << "[ OSMesa   ] " << info << std::endl;
}

TEST(RenderSmoke, RepeatedProbesDoNotLeakContexts) {
    for (int i = 0; i < 3; ++i) EXPECT_FALSE(ale::render::ProbeOsmesa().empty());
}
