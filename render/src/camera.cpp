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
  if (name == "refit") return CameraSpec::Preset::kRefit;
  if (name == "corotating") return CameraSpec::Preset::kCorotating;
  throw std::invalid_argument("camera preset '" + name + "' is not one of fit, fixed, follow, refit, corotating");
}

namespace {

Vec3f Rotated(const std::array<float, 9>& R, const Vec3f& v) {
  return {R[0] * v[0] + R[1] * v[1] + R[2] * v[2], R[3] * v[0] + R[4] * v[1] + R[5] * v[2],
          R[6] * v[0] + R[7] * v[1] + R[8] * v[2]};
}

// Everything drawn, as points: mesh vertices, line points, rigid primitives' vertices, floor corners.
template <class F>
void ForEachPoint(const Snapshot& s, bool with_floor, F&& f) {
  for (const auto& m : s.meshes)
    for (const auto& p : m.positions) f(p);
  for (const auto& l : s.lines)
    for (const auto& p : l.points) f(p);
  for (const auto& r : s.rigid) {
    TriangleMesh tm;
    std::vector<Polyline> pl;
    TessellatePrimitive(r, &tm, &pl);
    for (const auto& p : tm.positions) f(p);
    for (const auto& l : pl)
      for (const auto& p : l.points) f(p);
  }
  if (with_floor && s.floor.visible) {
    const Floor& fl = s.floor;
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        Vec3f p;
        for (int k = 0; k < 3; ++k) p[k] = fl.origin[k] + a * fl.size_u * fl.u[k] + b * fl.size_v * fl.v[k];
        f(p);
      }
  }
}

}  // namespace

ViewCamera CameraRig::Resolve(const Snapshot& s, float aspect) {
  using P = CameraSpec::Preset;
  ViewCamera c;
  c.up = spec_.up;
  c.fov_y_deg = spec_.fov_y_deg;
  if (spec_.preset == P::kFixed) {
    c.eye = spec_.eye;
    c.target = spec_.target;
    return c;
  }
  Vec3f dir = Normalized(spec_.direction);
  if (spec_.preset == P::kCorotating && s.has_body_rotation) {
    dir = Normalized(Rotated(s.body_rotation, dir));
    c.up = Rotated(s.body_rotation, spec_.up);
  }
  // The corotating camera frames the bodies only: the floor, fixed in the world, turns under them.
  const bool with_floor = spec_.preset != P::kCorotating;
  Vec3f lo{-1, -1, -1}, hi{1, 1, 1};
  const bool any = with_floor ? CalcBounds(s, &lo, &hi) : CalcBodyBounds(s, &lo, &hi);
  if (spec_.preset == P::kFit && any) {
    for (int k = 0; k < 3; ++k) {
      union_lo_[k] = have_union_ ? std::min(union_lo_[k], lo[k]) : lo[k];
      union_hi_[k] = have_union_ ? std::max(union_hi_[k], hi[k]) : hi[k];
    }
    have_union_ = true;
    lo = union_lo_, hi = union_hi_;
  }
  const Vec3f centre{0.5f * (lo[0] + hi[0]), 0.5f * (lo[1] + hi[1]), 0.5f * (lo[2] + hi[2])};
  c.target = spec_.preset == P::kFollow && s.has_focus ? s.focus : centre;
  // Tight fit: the smallest distance d along −dir from the target at which every point p projects
  // inside the margin: |p·s| ≤ tan(half_x) (d + p·f) / margin, and the same with u, half_y.
  c.eye = {c.target[0] - dir[0], c.target[1] - dir[1], c.target[2] - dir[2]};  // orientation only
  Vec3f bs, bu, bf;
  Basis(c, &bs, &bu, &bf);
  const float half_y = 0.5f * spec_.fov_y_deg * kDegToRad;
  // The free part of the image: NDC x in [−1, 1 − 2 reserve_right], y in [−1, 1 − 2 reserve_top].
  const float rr = std::clamp(spec_.reserve_right, 0.0f, 0.5f), rt = std::clamp(spec_.reserve_top, 0.0f, 0.5f);
  const float tx = std::tan(half_y) * aspect * (1 - rr) / spec_.margin, ty = std::tan(half_y) * (1 - rt) / spec_.margin;
  float fit = 1e-6f, depth = 0;
  const auto add = [&](const Vec3f& p) {
    const Vec3f d = Sub(p, c.target);
    const float z = Dot(d, bf);
    fit = std::max({fit, std::abs(Dot(d, bs)) / tx - z, std::abs(Dot(d, bu)) / ty - z});
    depth = std::max(depth, -z);  // the eye must stay in front of everything
  };
  ForEachPoint(s, with_floor, add);
  if (spec_.preset == P::kFit)  // the union box's corners too: what earlier frames showed stays in view
    for (int k = 0; k < 8; ++k) add({k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]});
  fit = std::max(fit, 1.05f * depth + 1e-6f);
  if (spec_.preset == P::kRefit || (spec_.preset == P::kFollow && distance_ == 0) ||
      spec_.preset == P::kFit || spec_.preset == P::kCorotating)
    distance_ = spec_.preset == P::kRefit ? fit : std::max(distance_, fit);
  c.eye = {c.target[0] - dir[0] * distance_, c.target[1] - dir[1] * distance_, c.target[2] - dir[2] * distance_};
  // Centre the content in the free part: move eye and target right by rr and up by rt of the
  // half-extents seen at the target's distance (the content moves left and down in the image).
  const float ox = rr * std::tan(half_y) * aspect * distance_, oy = rt * std::tan(half_y) * distance_;
  for (int k = 0; k < 3; ++k) {
    const float o = ox * bs[k] + oy * bu[k];
    c.eye[k] += o;
    c.target[k] += o;
  }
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
