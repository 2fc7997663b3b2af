#include "snapshot_adapter.hpp"

#include <algorithm>
#include <cmath>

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

void AddToSnapshot(const BodySampling& s, SampleField field, double lo, double hi, render::Snapshot* snap) {
  render::TriangleMesh m;
  const auto& f = s.surface.field[static_cast<int>(field)];
  m.positions.reserve(s.surface.size());
  for (std::size_t i = 0; i < s.surface.size(); ++i) {
    m.positions.push_back(F(s.surface.position[i]));
    m.normals.push_back(F(s.surface.normal[i]));
    m.colors.push_back(render::MapColor(f[i], lo, hi));
  }
  for (const auto& t : s.triangles)
    m.triangles.push_back({static_cast<unsigned>(t[0]), static_cast<unsigned>(t[1]), static_cast<unsigned>(t[2])});
  snap->meshes.push_back(std::move(m));
  for (const auto& e : s.edges) {
    render::Polyline l;
    l.color = {0.1f, 0.1f, 0.1f};
    for (const auto& p : e) l.points.push_back(F(p));
    snap->lines.push_back(std::move(l));
  }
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
