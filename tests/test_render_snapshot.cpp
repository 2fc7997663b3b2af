// The renderer on its own (no physics): where primitives land in the image, and the fit camera.
#include <gtest/gtest.h>

#include <cmath>

#include "ale/render/camera.hpp"
#include "ale/render/renderer.hpp"

namespace {

using namespace ale::render;

bool IsInk(const Image& img, int x, int y) {
  const auto* p = img.pixel(x, y);
  return p[0] < 245 || p[1] < 245 || p[2] < 245;
}

TEST(RenderSnapshot, SphereCentroidLandsOnItsProjection) {
  Snapshot s;
  s.show_time = false;
  RigidPrimitive ball;
  ball.kind = RigidPrimitive::Kind::kSphere;
  ball.radius = 0.05f;
  ball.pose.origin = {0.4f, 0.1f, -0.2f};
  s.rigid.push_back(ball);
  ViewCamera cam;
  cam.eye = {0, -3, 0};
  cam.target = {0, 0, 0};
  Renderer r(400, 300);
  const Image& img = r.Render(s, cam);
  double sx = 0, sy = 0, n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (IsInk(img, x, y)) sx += x + 0.5, sy += y + 0.5, n += 1;
  ASSERT_GT(n, 50);
  float px, py;
  ASSERT_TRUE(ProjectToPixel(cam, 400, 300, ball.pose.origin, &px, &py));
  // The right-handed view: +X to the right, +Z up when looking along +Y.
  EXPECT_GT(px, 200);
  EXPECT_GT(py, 150);
  EXPECT_NEAR(sx / n, px, 1.0);
  EXPECT_NEAR(sy / n, py, 1.0);
}

TEST(RenderSnapshot, FitCameraKeepsEverythingInsideTheImage) {
  Snapshot s;
  s.show_time = false;
  RigidPrimitive bar;
  bar.kind = RigidPrimitive::Kind::kBox;
  bar.half_extents = {2.0f, 0.05f, 0.05f};
  bar.pose.origin = {5, 5, 5};
  s.rigid.push_back(bar);
  CameraRig rig(CameraSpec{});
  const long before = Renderer::ContextsCreated();
  Renderer r(320, 180);
  const Image& img = r.Render(s, rig.Resolve(s, 320.0f / 180.0f));
  long ink = 0, border = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (IsInk(img, x, y)) {
        ++ink;
        border += x == 0 || y == 0 || x == img.width - 1 || y == img.height - 1;
      }
  EXPECT_GT(ink, 500);
  EXPECT_EQ(border, 0);
  EXPECT_EQ(Renderer::ContextsCreated(), before + 1);  // one renderer, one context
}

}  // namespace
