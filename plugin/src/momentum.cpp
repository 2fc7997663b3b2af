#include "ale/momentum.hpp"

#include <Eigen/Geometry>

#include "ale/quadrature.hpp"

namespace ale {
namespace {

// Σ over the quadrature points of every element of every body of w · f(body, X, r, ṙ).
template <class F>
void Integrate(const Model& m, F&& f) {
  const GaussRule1D& g = GaussLegendre(4);
  for (int b = 0; b < m.num_bodies(); ++b) {
    const BoxMesh& mesh = m.mesh(b);
    const double W = mesh.spec().width, H = mesh.spec().height;
    const double rho = m.element(b).material().rho;
    const double dx = W / mesh.nx(), dy = H / mesh.ny();
    for (int l = 0; l + 1 < mesh.num_layers(); ++l) {
      const double h1 = m.q()[m.body_offset(b) + mesh.layer_coordinate(l)];
      const double h2 = m.q()[m.body_offset(b) + mesh.layer_coordinate(l + 1)];
      const double dh = h2 - h1;
      for (int ix = 0; ix < mesh.nx(); ++ix)
        for (int iy = 0; iy < mesh.ny(); ++iy)
          for (size_t i = 0; i < g.points.size(); ++i)
            for (size_t j = 0; j < g.points.size(); ++j)
              for (size_t k = 0; k < g.points.size(); ++k) {
                // Inside the cell (a hair off the faces so the element lookup is unambiguous).
                const Vec3 X((ix + 0.5 * (1 + g.points[i])) * dx, (iy + 0.5 * (1 + g.points[j])) * dy,
                             h1 + 0.5 * (1 + g.points[k]) * dh);
                const double w = rho * g.weights[i] * g.weights[j] * g.weights[k] * 0.125 * dx * dy * dh;
                f(w, m.Position(b, X), m.Velocity(b, X));
              }
    }
  }
}

}  // namespace

Vec3 CalcLinearMomentum(const Model& model) {
  Vec3 p = Vec3::Zero();
  Integrate(model, [&](double w, const Vec3&, const Vec3& v) { p += w * v; });
  return p;
}

Vec3 CalcAngularMomentum(const Model& model, const Vec3& about) {
  Vec3 L = Vec3::Zero();
  Integrate(model, [&](double w, const Vec3& r, const Vec3& v) { L += w * (r - about).cross(v); });
  return L;
}

}  // namespace ale
