// Bounds and tessellation of the neutral snapshot (no GL here).
#include "ale/render/snapshot.hpp"

#include <algorithm>
#include <cmath>

#include "ale/render/scale.hpp"

namespace ale::render {
namespace {

constexpr float kPi = 3.14159265358979f;

Vec3f Apply(const Pose& p, const Vec3f& v) {
  const auto& R = p.R;
  return {p.origin[0] + R[0] * v[0] + R[1] * v[1] + R[2] * v[2],
          p.origin[1] + R[3] * v[0] + R[4] * v[1] + R[5] * v[2],
          p.origin[2] + R[6] * v[0] + R[7] * v[1] + R[8] * v[2]};
}
Vec3f Rotate(const Pose& p, const Vec3f& v) {
  const auto& R = p.R;
  return {R[0] * v[0] + R[1] * v[1] + R[2] * v[2], R[3] * v[0] + R[4] * v[1] + R[5] * v[2],
          R[6] * v[0] + R[7] * v[1] + R[8] * v[2]};
}

void Grow(const Vec3f& p, Vec3f* lo, Vec3f* hi, bool* any) {
  for (int k = 0; k < 3; ++k) {
    (*lo)[k] = *any ? std::min((*lo)[k], p[k]) : p[k];
    (*hi)[k] = *any ? std::max((*hi)[k], p[k]) : p[k];
  }
  *any = true;
}

// Appends a vertex (local position and normal through the pose) and returns its index.
unsigned Vertex(TriangleMesh* m, const Pose& pose, const Vec3f& p, const Vec3f& n, const Rgb& c) {
  m->positions.push_back(Apply(pose, p));
  m->normals.push_back(Rotate(pose, n));
  m->colors.push_back(c);
  return static_cast<unsigned>(m->positions.size() - 1);
}

void Box(const RigidPrimitive& b, TriangleMesh* m) {
  const Vec3f& e = b.half_extents;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = -1; sign <= 1; sign += 2) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      Vec3f n{0, 0, 0};
      n[axis] = static_cast<float>(sign);
      unsigned idx[4];
      const float su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
      for (int c = 0; c < 4; ++c) {
        Vec3f p;
        p[axis] = sign * e[axis];
        p[u] = su[c] * e[u];
        p[v] = sv[c] * e[v];
        idx[c] = Vertex(m, b.pose, p, n, b.color);
      }
      m->triangles.push_back({idx[0], idx[1], idx[2]});
      m->triangles.push_back({idx[0], idx[2], idx[3]});
    }
}

void Cylinder(const RigidPrimitive& c, TriangleMesh* m) {
  constexpr int kSeg = 32;
  const float r = c.radius, h = c.half_length;
  for (int i = 0; i < kSeg; ++i) {
    const float a0 = 2 * kPi * i / kSeg, a1 = 2 * kPi * (i + 1) / kSeg;
    const Vec3f n0{std::cos(a0), 0, std::sin(a0)}, n1{std::cos(a1), 0, std::sin(a1)};
    const unsigned v0 = Vertex(m, c.pose, {r * n0[0], -h, r * n0[2]}, n0, c.color);
    const unsigned v1 = Vertex(m, c.pose, {r * n1[0], -h, r * n1[2]}, n1, c.color);
    const unsigned v2 = Vertex(m, c.pose, {r * n1[0], h, r * n1[2]}, n1, c.color);
    const unsigned v3 = Vertex(m, c.pose, {r * n0[0], h, r * n0[2]}, n0, c.color);
    m->triangles.push_back({v0, v1, v2});
    m->triangles.push_back({v0, v2, v3});
    for (int s = -1; s <= 1; s += 2) {  // caps
      const Vec3f n{0, static_cast<float>(s), 0};
      const unsigned a = Vertex(m, c.pose, {0, s * h, 0}, n, c.color);
      const unsigned b = Vertex(m, c.pose, {r * n0[0], s * h, r * n0[2]}, n, c.color);
      const unsigned d = Vertex(m, c.pose, {r * n1[0], s * h, r * n1[2]}, n, c.color);
      m->triangles.push_back({a, b, d});
    }
  }
}

void Sphere(const RigidPrimitive& s, TriangleMesh* m) {
  constexpr int kLat = 16, kLon = 32;
  const unsigned base = static_cast<unsigned>(m->positions.size());
  for (int i = 0; i <= kLat; ++i) {
    const float th = kPi * i / kLat;
    for (int j = 0; j <= kLon; ++j) {
      const float ph = 2 * kPi * j / kLon;
      const Vec3f n{std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
      Vertex(m, s.pose, {s.radius * n[0], s.radius * n[1], s.radius * n[2]}, n, s.color);
    }
  }
  for (int i = 0; i < kLat; ++i)
    for (int j = 0; j < kLon; ++j) {
      const unsigned a = base + i * (kLon + 1) + j, b = a + kLon + 1;
      m->triangles.push_back({a, b, b + 1});
      m->triangles.push_back({a, b + 1, a + 1});
    }
}

}  // namespace

void TessellatePrimitive(const RigidPrimitive& p, TriangleMesh* out, std::vector<Polyline>* lines) {
  using K = RigidPrimitive::Kind;
  switch (p.kind) {
    case K::kBox: Box(p, out); break;
    case K::kCylinder: Cylinder(p, out); break;
    case K::kSphere: Sphere(p, out); break;
    case K::kLine: lines->push_back({{Apply(p.pose, p.p0), Apply(p.pose, p.p1)}, p.color}); break;
    case K::kFrame:
      for (int k = 0; k < 3; ++k) {
        Vec3f tip{0, 0, 0};
        tip[k] = p.length;
        Rgb c{0, 0, 0};
        c[k] = 0.85f;
        lines->push_back({{p.pose.origin, Apply(p.pose, tip)}, c});
      }
      break;
  }
}

bool CalcBodyBounds(const Snapshot& s, Vec3f* lo, Vec3f* hi) {
  bool any = false;
  for (const auto& m : s.meshes)
    for (const auto& p : m.positions) Grow(p, lo, hi, &any);
  for (const auto& l : s.lines)
    for (const auto& p : l.points) Grow(p, lo, hi, &any);
  for (const auto& r : s.rigid) {
    TriangleMesh tm;
    std::vector<Polyline> pl;
    TessellatePrimitive(r, &tm, &pl);
    for (const auto& p : tm.positions) Grow(p, lo, hi, &any);
    for (const auto& l : pl)
      for (const auto& p : l.points) Grow(p, lo, hi, &any);
  }
  return any;
}

bool CalcBounds(const Snapshot& s, Vec3f* lo, Vec3f* hi) {
  bool any = CalcBodyBounds(s, lo, hi);
  if (s.floor.visible) {
    const Floor& f = s.floor;
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        Vec3f p;
        for (int k = 0; k < 3; ++k) p[k] = f.origin[k] + a * f.size_u * f.u[k] + b * f.size_v * f.v[k];
        Grow(p, lo, hi, &any);
      }
  }
  return any;
}

Floor MakeFloor(const Vec3f& lo, const Vec3f& hi, const Vec3f& vertical, float spacing, float extend) {
  const auto dot = [](const Vec3f& a, const Vec3f& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  Floor f;
  f.visible = true;
  Vec3f n = vertical;
  const float nn = std::sqrt(dot(n, n));
  n = nn > 0 ? Vec3f{n[0] / nn, n[1] / nn, n[2] / nn} : Vec3f{0, 0, 1};
  // u: the world axis least along n, made normal to it; v = n × u (a right-handed u, v, n).
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(n[i]) < std::abs(n[k])) k = i;
  Vec3f u{0, 0, 0};
  u[k] = 1;
  const float un = dot(u, n);
  for (int i = 0; i < 3; ++i) u[i] -= un * n[i];
  const float ul = std::sqrt(dot(u, u));
  for (int i = 0; i < 3; ++i) u[i] /= ul;
  f.u = u;
  f.v = {n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]};
  float lu = 1e30f, hu = -1e30f, lv = 1e30f, hv = -1e30f, ln = 1e30f, hn = -1e30f;
  for (int c = 0; c < 8; ++c) {
    const Vec3f p{c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]};
    lu = std::min(lu, dot(p, f.u)), hu = std::max(hu, dot(p, f.u));
    lv = std::min(lv, dot(p, f.v)), hv = std::max(hv, dot(p, f.v));
    ln = std::min(ln, dot(p, n)), hn = std::max(hn, dot(p, n));
  }
  const float span = std::max({hu - lu, hv - lv, 1e-6f});
  f.spacing = spacing > 0 ? spacing : static_cast<float>(NiceNumber(span / 10.0, true));
  // Grid lines on multiples of the spacing (through the world origin), a spacing of margin.
  const float s = f.spacing, m = 0.5f * s + std::max(0.0f, extend) * span;
  const float u0 = std::floor((lu - m) / s) * s, u1 = std::ceil((hu + m) / s) * s;
  const float v0 = std::floor((lv - m) / s) * s, v1 = std::ceil((hv + m) / s) * s;
  const float h = ln - 0.05f * std::max(span, hn - ln);
  for (int i = 0; i < 3; ++i) f.origin[i] = u0 * f.u[i] + v0 * f.v[i] + h * n[i];
  f.size_u = u1 - u0;
  f.size_v = v1 - v0;
  return f;
}

}  // namespace ale::render
