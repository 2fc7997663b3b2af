// The renderer on its own (no physics): where primitives land in the image, and the fit camera.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "ale/render/camera.hpp"
#include "ale/render/renderer.hpp"
#include "ale/render/scale.hpp"

namespace {

using namespace ale::render;

float f_mid(const Floor& f, int k) { return f.origin[k] + 0.5f * f.size_u * f.u[k] + 0.5f * f.size_v * f.v[k]; }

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


// ---- readable legends (scale.hpp) ---------------------------------------------------------------

TEST(RenderScale, SpinupStressRangeGetsRoundEndsInMegapascal) {
  // The range a spin-up frame had (3.86e-06 ... 6.23e+07 Pa): a bar from 0 to 70 MPa in steps of 10.
  const Ticks t = NiceTicks(0.0, 6.23e7);
  EXPECT_EQ(t.lo, 0.0);
  EXPECT_DOUBLE_EQ(t.hi, 7e7);
  EXPECT_DOUBLE_EQ(t.step, 1e7);
  ASSERT_EQ(t.values.size(), 8u);
  const UnitScale u = ChooseUnitScale(t.hi, "Pa");
  EXPECT_EQ(u.unit, "MPa");
  EXPECT_DOUBLE_EQ(u.factor, 1e-6);
  EXPECT_EQ(FormatTick(t.values[7] * u.factor, t.step * u.factor), "70");
  EXPECT_EQ(FormatTick(t.values[3] * u.factor, t.step * u.factor), "30");
}

TEST(RenderScale, TicksCoverTheRangeWithFewRoundSteps) {
  for (const auto& [lo, hi] : std::vector<std::pair<double, double>>{
           {-0.0123, 0.0051}, {3.86e-6, 6.23e7}, {0.97, 1.03}, {-5e-9, -1e-9}, {12.0, 12.0}, {0, 1}}) {
    const Ticks t = NiceTicks(lo, hi);
    EXPECT_LE(t.lo, lo) << lo << " " << hi;
    EXPECT_GE(t.hi, hi) << lo << " " << hi;
    EXPECT_GE(t.values.size(), 3u) << lo << " " << hi;
    EXPECT_LE(t.values.size(), 9u) << lo << " " << hi;
    // Every tick a whole multiple of a step of 1, 2, 2.5 or 5 x 10^k.
    const double m = t.step / std::pow(10.0, std::floor(std::log10(t.step)));
    EXPECT_TRUE(std::abs(m - 1) < 1e-9 || std::abs(m - 2) < 1e-9 || std::abs(m - 2.5) < 1e-9 || std::abs(m - 5) < 1e-9) << m;
    for (double v : t.values) EXPECT_NEAR(v / t.step, std::round(v / t.step), 1e-6) << v;
  }
  EXPECT_EQ(ChooseUnitScale(0.005, "m").unit, "mm");
  EXPECT_EQ(ChooseUnitScale(2.5e9, "Pa").unit, "GPa");
  EXPECT_EQ(ChooseUnitScale(0.004, "-").unit, "1e-3");  // a strain: a power of ten, no prefix
  EXPECT_EQ(ChooseUnitScale(0.5, "rad").unit, "1e-3 rad");
}

// ---- anti-aliasing --------------------------------------------------------------------------------

// A black unlit triangle on white: pixels neither white nor black are edge pixels blended by AA.
long BlendedPixels(int samples, int* samples_used) {
  Snapshot s;
  s.show_time = false;
  TriangleMesh m;
  m.lit = false;
  m.positions = {{-1, 0, -0.8f}, {1.1f, 0, -0.5f}, {-0.2f, 0, 0.9f}};
  m.normals = {{0, -1, 0}, {0, -1, 0}, {0, -1, 0}};
  m.colors = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  m.triangles = {{0, 1, 2}};
  s.meshes.push_back(m);
  ViewCamera cam;
  cam.eye = {0, -4, 0};
  cam.target = {0, 0, 0};
  Renderer r(200, 150, samples);
  *samples_used = r.samples();
  const Image& img = r.Render(s, cam);
  long blended = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const int g = img.pixel(x, y)[0];
      blended += g > 8 && g < 247;
    }
  return blended;
}

TEST(RenderAntiAliasing, MultisamplingBlendsTheEdgesAndOnlyThem) {
  int used1 = 0, used4 = 0;
  const long hard = BlendedPixels(1, &used1), smooth = BlendedPixels(4, &used4);
  EXPECT_EQ(used1, 1);
  ASSERT_EQ(used4, 4) << "llvmpipe offers 4 samples per pixel";
  EXPECT_EQ(hard, 0) << "without anti-aliasing every pixel is the triangle's or the background's";
  // The triangle's perimeter is about 3 x 100 px here: with 4 samples, most pixels the edges cross
  // are blends, and nothing inside or outside is.
  EXPECT_GT(smooth, 150);
  EXPECT_LT(smooth, 900);
}

// ---- floor and scale bar --------------------------------------------------------------------------

TEST(RenderFloor, FloorLiesUnderTheBodyWithARoundSpacing) {
  const Vec3f lo{0, -0.1f, -0.3f}, hi{3.0f, 0.1f, 0.2f};
  const Floor f = MakeFloor(lo, hi, {0, 0, 1});
  EXPECT_TRUE(f.visible);
  EXPECT_FLOAT_EQ(f.spacing, 0.25f);  // the nice number nearest a tenth of the 3 m footprint... 0.3 -> 0.25
  EXPECT_LT(f.origin[2], lo[2]);      // below the lowest point
  EXPECT_GT(f.origin[2], lo[2] - 0.2f);
  // The footprint [0, 3] x [-0.1, 0.1] lies inside the floor, with a margin.
  float u0 = 1e9f, u1 = -1e9f, v0 = 1e9f, v1 = -1e9f;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      const float x = f.origin[0] + a * f.size_u * f.u[0] + b * f.size_v * f.v[0];
      const float y = f.origin[1] + a * f.size_u * f.u[1] + b * f.size_v * f.v[1];
      u0 = std::min(u0, x), u1 = std::max(u1, x), v0 = std::min(v0, y), v1 = std::max(v1, y);
    }
  EXPECT_LT(u0, 0.0f);
  EXPECT_GT(u1, 3.0f);
  EXPECT_LT(v0, -0.1f);
  EXPECT_GT(v1, 0.1f);
}

TEST(RenderFloor, FloorIsDrawnBelowTheBodyAndTheFitCameraShowsAllOfIt) {
  Snapshot s;
  s.show_time = false;
  RigidPrimitive bar;
  bar.kind = RigidPrimitive::Kind::kBox;
  bar.half_extents = {1.5f, 0.1f, 0.1f};
  bar.pose.origin = {1.5f, 0, 0.5f};
  bar.color = {0.8f, 0.1f, 0.1f};
  s.rigid.push_back(bar);
  Vec3f lo{0, 0, 0}, hi{0, 0, 0};
  ASSERT_TRUE(CalcBodyBounds(s, &lo, &hi));
  s.floor = MakeFloor(lo, hi, {0, 0, 1});
  CameraSpec spec;
  spec.direction = {0.2f, 1, -0.5f};
  CameraRig rig(spec);
  const ViewCamera cam = rig.Resolve(s, 320.0f / 240.0f);
  Renderer r(320, 240);
  const Image& img = r.Render(s, cam);
  // The floor's centre, straight below the bar, shows the floor's fill (not the white background).
  const Vec3f c{f_mid(s.floor, 0), f_mid(s.floor, 1), s.floor.origin[2]};
  float px, py;
  ASSERT_TRUE(ProjectToPixel(cam, 320, 240, c, &px, &py));
  ASSERT_TRUE(px > 0 && px < 320 && py > 0 && py < 240);
  // Look a few pixels around (a grid line may pass through the centre).
  bool fill = false;
  for (int dy = -3; dy <= 3 && !fill; ++dy)
    for (int dx = -3; dx <= 3 && !fill; ++dx) {
      const auto* p = img.pixel(int(px) + dx, int(py) + dy);
      fill = std::abs(p[0] - 255 * s.floor.fill[0]) < 4 && std::abs(p[2] - 255 * s.floor.fill[2]) < 4 && p[2] < 250;
    }
  EXPECT_TRUE(fill) << "no floor colour at its centre's pixel (" << px << ", " << py << ")";
  // Every corner of the floor is inside the image.
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      Vec3f q;
      for (int k = 0; k < 3; ++k) q[k] = s.floor.origin[k] + a * s.floor.size_u * s.floor.u[k] + b * s.floor.size_v * s.floor.v[k];
      ASSERT_TRUE(ProjectToPixel(cam, 320, 240, q, &px, &py));
      EXPECT_TRUE(px >= 0 && px <= 320 && py >= 0 && py <= 240) << a << b << ": " << px << ", " << py;
    }
}

// ---- a camera for a body that grows ---------------------------------------------------------------

TEST(RenderCamera, FitCameraKeepsAGrowingBodyInViewAndNeverZoomsIn) {
  CameraRig rig(CameraSpec{});
  float last = 0;
  for (float length : {1.0f, 1.5f, 2.5f, 4.0f, 4.0f, 3.0f}) {  // grows, then is drawn back in
    Snapshot s;
    RigidPrimitive bar;
    bar.kind = RigidPrimitive::Kind::kBox;
    bar.half_extents = {0.5f * length, 0.05f, 0.01f};
    bar.pose.origin = {0.5f * length, 0, 0};
    s.rigid.push_back(bar);
    const ViewCamera cam = rig.Resolve(s, 16.0f / 9.0f);
    const float d = std::sqrt((cam.eye[0] - cam.target[0]) * (cam.eye[0] - cam.target[0]) +
                              (cam.eye[1] - cam.target[1]) * (cam.eye[1] - cam.target[1]) +
                              (cam.eye[2] - cam.target[2]) * (cam.eye[2] - cam.target[2]));
    EXPECT_GE(d, last * (1 - 1e-6f)) << "zoomed in at length " << length;
    last = d;
    for (float x : {0.0f, length})
      for (float y : {-0.05f, 0.05f}) {
        float px, py;
        ASSERT_TRUE(ProjectToPixel(cam, 1280, 720, {x, y, 0}, &px, &py));
        EXPECT_TRUE(px >= 0 && px <= 1280 && py >= 0 && py <= 720) << "length " << length << ": end (" << x << ", " << y
                                                                   << ") at pixel " << px << ", " << py;
      }
  }
}

}  // namespace
