// Camera presets and the pinhole model (OpenGL conventions: right-handed view, depth −1..1).
#include "ale/render/camera.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ale::render {
namespace {

Vec3f Sub(const Vec3f& a, const Vec3f& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
float Dot(const Vec3f& a, const Vec3f& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3f Cross(const Vec3f& a, const Vec3f& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3f Normalized(const Vec3f& a) {
  const float n = std::sqrt(Dot(a, a));
  return n > 0 ? Vec3f{a[0] / n, a[1] / n, a[2] / n} : Vec3f{0, 0, 0};
}
constexpr float kDegToRad = 3.14159265358979f / 180.0f;

// Camera basis: s (right), u (up), f (forward).
void Basis(const ViewCamera& c, Vec3f* s, Vec3f* u, Vec3f* f) {
  *f = Normalized(Sub(c.target, c.eye));
  Vec3f up = c.up;
  if (std::abs(Dot(Normalized(up), *f)) > 0.999f) up = std::abs((*f)[2]) < 0.9f ? Vec3f{0, 0, 1} : Vec3f{0, 1, 0};
  *s = Normalized(Cross(*f, up));
  *u = Cross(*s, *f);
}

}  // namespace

CameraSpec::Preset ParseCameraPreset(const std::string& name) {
  if (name == "fit") return CameraSpec::Preset::kFit;
  if (name == "fixed") return CameraSpec::Preset::kFixed;
  if (name == "follow") return CameraSpec::Preset::kFollow;
  throw std::invalid_argument("camera preset '" + name + "' is not one of fit, fixed, follow");
}

ViewCamera CameraRig::Resolve(const Snapshot& s, float aspect) {
  ViewCamera c;
  c.up = spec_.up;
  c.fov_y_deg = spec_.fov_y_deg;
  if (spec_.preset == CameraSpec::Preset::kFixed) {
    c.eye = spec_.eye;
    c.target = spec_.target;
    return c;
  }
  Vec3f lo{-1, -1, -1}, hi{1, 1, 1};
  CalcBounds(s, &lo, &hi);
  const Vec3f centre{0.5f * (lo[0] + hi[0]), 0.5f * (lo[1] + hi[1]), 0.5f * (lo[2] + hi[2])};
  const float radius = std::max(1e-6f, 0.5f * std::sqrt(Dot(Sub(hi, lo), Sub(hi, lo))));
  const float half_y = 0.5f * spec_.fov_y_deg * kDegToRad;
  const float half_x = std::atan(std::tan(half_y) * aspect);
  const float fit = radius * spec_.margin / std::sin(std::min(half_x, half_y));
  if (spec_.preset == CameraSpec::Preset::kFit || distance_ == 0) distance_ = std::max(distance_, fit);
  const Vec3f dir = Normalized(spec_.direction);
  c.target = spec_.preset == CameraSpec::Preset::kFollow && s.has_focus ? s.focus : centre;
  c.eye = {c.target[0] - dir[0] * distance_, c.target[1] - dir[1] * distance_, c.target[2] - dir[2] * distance_};
  return c;
}

std::array<float, 16> ViewProjection(const ViewCamera& c, float aspect, float n, float f_far) {
  Vec3f s, u, f;
  Basis(c, &s, &u, &f);
  // View V (rows s, u, −f, translation −R·eye) then perspective P; M = P·V, column-major.
  const float t = 1.0f / std::tan(0.5f * c.fov_y_deg * kDegToRad);
  float V[4][4] = {{s[0], s[1], s[2], -Dot(s, c.eye)},
                   {u[0], u[1], u[2], -Dot(u, c.eye)},
                   {-f[0], -f[1], -f[2], Dot(f, c.eye)},
                   {0, 0, 0, 1}};
  float P[4][4] = {{t / aspect, 0, 0, 0},
                   {0, t, 0, 0},
                   {0, 0, (f_far + n) / (n - f_far), 2 * f_far * n / (n - f_far)},
                   {0, 0, -1, 0}};
  std::array<float, 16> M{};
  for (int r = 0; r < 4; ++r)
    for (int col = 0; col < 4; ++col) {
      float acc = 0;
      for (int k = 0; k < 4; ++k) acc += P[r][k] * V[k][col];
      M[col * 4 + r] = acc;
    }
  return M;
}

bool ProjectToPixel(const ViewCamera& c, int width, int height, const Vec3f& p, float* px, float* py) {
  Vec3f s, u, f;
  Basis(c, &s, &u, &f);
  const Vec3f d = Sub(p, c.eye);
  const float z = Dot(d, f);
  if (z <= 0) return false;
  const float t = 1.0f / std::tan(0.5f * c.fov_y_deg * kDegToRad);
  const float aspect = static_cast<float>(width) / height;
  const float nx = t / aspect * Dot(d, s) / z, ny = t * Dot(d, u) / z;
  *px = 0.5f * (nx + 1.0f) * width;
  *py = 0.5f * (1.0f - ny) * height;
  return true;
}

}  // namespace ale::render
