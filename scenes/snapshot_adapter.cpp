#include "snapshot_adapter.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "ale/render/colormap.hpp"

namespace ale::scenes {
namespace {
render::Vec3f F(const Vec3& v) { return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())}; }
}  // namespace

bool FieldExtent(const std::vector<BodySampling>& s, SampleField field, double* lo, double* hi) {
  bool any = false;
  for (const auto& b : s)
    for (double v : b.surface.field[static_cast<int>(field)]) {
      if (!std::isfinite(v)) continue;
      *lo = any ? std::min(*lo, v) : v;
      *hi = any ? std::max(*hi, v) : v;
      any = true;
    }
  return any;
}

bool FieldQuantiles(const std::vector<BodySampling>& s, SampleField field, double fraction, double* lo, double* hi) {
  if (fraction <= 0) return FieldExtent(s, field, lo, hi);
  std::vector<double> v;
  for (const auto& b : s)
    for (double x : b.surface.field[static_cast<int>(field)])
      if (std::isfinite(x)) v.push_back(x);
  if (v.empty()) return false;
  const auto at = [&](double q) {
    const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
    return v[k];
  };
  *lo = at(fraction);
  *hi = at(1.0 - fraction);
  return true;
}

namespace {
// Edge points are copies of surface points (surface_sampling.cpp): found again by their bits.
struct PointHash {
  std::size_t operator()(const Vec3& p) const {
    std::size_t h = 1469598103934665603ull;
    for (int k = 0; k < 3; ++k) {
      std::uint64_t b;
      const double x = p[k];
      std::memcpy(&b, &x, sizeof b);
      h = (h ^ b) * 1099511628211ull;
    }
    return h;
  }
};
struct PointEq {
  bool operator()(const Vec3& a, const Vec3& b) const { return a[0] == b[0] && a[1] == b[1] && a[2] == b[2]; }
};
}  // namespace

void AddToSnapshot(const BodySampling& s, SampleField field, double lo, double hi, render::Snapshot* snap, double warp) {
  render::TriangleMesh m;
  const auto& f = s.surface.field[static_cast<int>(field)];
  const bool warped = warp != 1.0;
  const auto Warp = [&](std::size_t i) {
    const Vec3& r = s.surface.position[i];
    return warped ? Vec3(s.surface.reference[i] + warp * (r - s.surface.reference[i])) : r;
  };
  m.positions.reserve(s.surface.size());
  for (std::size_t i = 0; i < s.surface.size(); ++i) {
    m.positions.push_back(F(Warp(i)));
    m.colors.push_back(render::MapColor(f[i], lo, hi));
  }
  for (const auto& t : s.triangles)
    m.triangles.push_back({static_cast<unsigned>(t[0]), static_cast<unsigned>(t[1]), static_cast<unsigned>(t[2])});
  if (!warped) {
    for (std::size_t i = 0; i < s.surface.size(); ++i) m.normals.push_back(F(s.surface.normal[i]));
  } else {
    // Normals of the warped surface: area-weighted triangle normals at each vertex, on the side
    // of the deformed surface's outward normal (each face grid has its own vertices, so the
    // box's edges stay sharp).
    std::vector<Vec3> n(s.surface.size(), Vec3::Zero());
    for (const auto& t : s.triangles) {
      const Vec3 a = Warp(t[0]), b = Warp(t[1]), c = Warp(t[2]);
      const Vec3 tn = (b - a).cross(c - a);
      for (int k = 0; k < 3; ++k) n[t[k]] += tn;
    }
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (n[i].dot(s.surface.normal[i]) < 0) n[i] = -n[i];
      m.normals.push_back(F(n[i].squaredNorm() > 0 ? Vec3(n[i].normalized()) : s.surface.normal[i]));
    }
  }
  snap->meshes.push_back(std::move(m));
  // Edges in a darker shade of the surface colour under them (a thin body seen edge-on keeps its
  // colour instead of turning into black lines), at the warped positions.
  std::unordered_map<Vec3, std::size_t, PointHash, PointEq> index;
  index.reserve(s.surface.size());
  for (std::size_t i = 0; i < s.surface.size(); ++i) index.emplace(s.surface.position[i], i);
  const render::TriangleMesh& mesh = snap->meshes.back();
  for (const auto& e : s.edges) {
    render::Polyline l;
    l.color = {0.1f, 0.1f, 0.1f};
    for (const auto& p : e) {
      const auto it = index.find(p);
      if (it == index.end()) {
        l.points.push_back(F(p));
        l.colors.push_back(l.color);
        continue;
      }
      l.points.push_back(mesh.positions[it->second]);
      const render::Rgb& c = mesh.colors[it->second];
      l.colors.push_back({0.45f * c[0], 0.45f * c[1], 0.45f * c[2]});
    }
    snap->lines.push_back(std::move(l));
  }
}

bool BestFitRotation(const std::vector<BodySampling>& s, Mat3* R) {
  Vec3 cr = Vec3::Zero(), c0 = Vec3::Zero();
  std::size_t n = 0;
  for (const auto& b : s)
    for (std::size_t i = 0; i < b.surface.size(); ++i) cr += b.surface.position[i], c0 += b.surface.reference[i], ++n;
  if (n < 3) return false;
  cr /= static_cast<double>(n);
  c0 /= static_cast<double>(n);
  Mat3 H = Mat3::Zero();  // Σ (r − c̄)(r_ref − c̄_ref)ᵀ
  for (const auto& b : s)
    for (std::size_t i = 0; i < b.surface.size(); ++i)
      H += (b.surface.position[i] - cr) * (b.surface.reference[i] - c0).transpose();
  const Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 sv = svd.singularValues();
  if (!(sv[1] > 1e-12 * sv[0])) return false;  // collinear points: no rotation about their line
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  *R = svd.matrixU() * D * svd.matrixV().transpose();
  return true;
}

render::HexGrid MakeHexGrid(const std::vector<BodySampling>& s) {
  render::HexGrid g;
  g.point_arrays.push_back({"reference", 3, {}});
  g.point_arrays.push_back({"displacement", 3, {}});
  for (int k = 0; k < kNumSampleFields; ++k) g.point_arrays.push_back({SampleFieldName(static_cast<SampleField>(k)), 1, {}});
  for (const auto& b : s) {
    const long base = static_cast<long>(g.points.size());
    for (std::size_t i = 0; i < b.volume.size(); ++i) {
      const Vec3& r = b.volume.position[i];
      const Vec3& r0 = b.volume.reference[i];
      g.points.push_back({r.x(), r.y(), r.z()});
      for (int c = 0; c < 3; ++c) {
        g.point_arrays[0].values.push_back(r0[c]);
        g.point_arrays[1].values.push_back(r[c] - r0[c]);
      }
      for (int k = 0; k < kNumSampleFields; ++k) g.point_arrays[2 + k].values.push_back(b.volume.field[k][i]);
    }
    for (const auto& h : b.hexahedra) {
      std::array<long, 8> c;
      for (int j = 0; j < 8; ++j) c[j] = base + h[j];
      g.hexahedra.push_back(c);
    }
  }
  return g;
}

}  // namespace ale::scenes
