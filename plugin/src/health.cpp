#include <Eigen/Dense>

#include "ale/health.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "ale/errors.hpp"
#include "ale/quadrature.hpp"
#include "ale/shape_functions.hpp"

namespace ale {

const char* CauseName(HealthIssue::Cause c) {
  switch (c) {
    case HealthIssue::Cause::kNone: return "ok";
    case HealthIssue::Cause::kNonFiniteCoordinate: return "non-finite coordinate";
    case HealthIssue::Cause::kNonFiniteVelocity: return "non-finite velocity";
    case HealthIssue::Cause::kInvertedElement: return "inverted element";
  }
  return "unknown";
}

std::string HealthIssue::Describe(double t) const {
  if (ok()) return {};
  std::ostringstream os;
  os.precision(6);
  os << "at t = " << t << ": ";
  if (cause == Cause::kInvertedElement) {
    os << "body " << body << " element " << element << " is inverted: det F = " << value
       << " at material point (" << point.x() << ", " << point.y() << ", " << point.z() << ")";
  } else {
    os << CauseName(cause) << " " << coordinate << " = " << value;
    if (element >= 0) os << " (body " << body << " element " << element << ")";
  }
  return os.str();
}

namespace {

// First element of `body` that uses local coordinate `local`, or −1.
int ElementOf(const BoxMesh& mesh, int local) {
  for (int e = 0; e < mesh.num_elements(); ++e)
    for (int c : mesh.element_coordinates(e))
      if (c == local) return e;
  return -1;
}

bool NonFinite(const Model& m, const Eigen::VectorXd& x, HealthIssue::Cause cause, HealthIssue* out) {
  for (int i = 0; i < x.size(); ++i) {
    if (std::isfinite(x[i])) continue;
    out->cause = cause;
    out->coordinate = i;
    out->value = x[i];
    for (int b = 0; b < m.num_bodies(); ++b) {
      const int local = i - m.body_offset(b);
      if (local >= 0 && local < m.mesh(b).num_coordinates()) {
        out->body = b;
        out->element = ElementOf(m.mesh(b), local);
      }
    }
    return true;
  }
  return false;
}

}  // namespace

HealthIssue CheckHealth(const Model& m, int points) {
  ThrowIfNot(points >= kMinQuadrature && points <= kMaxQuadrature, "ale::CheckHealth", "points", points,
             "must be in 1..10");
  HealthIssue issue;
  if (NonFinite(m, m.q(), HealthIssue::Cause::kNonFiniteCoordinate, &issue)) return issue;
  if (NonFinite(m, m.v(), HealthIssue::Cause::kNonFiniteVelocity, &issue)) return issue;
  const GaussRule1D& g = GaussLegendre(points);
  // The shape gradients ∂S/∂X at the points depend only on the element's dimensions (a, b, its
  // length c): evaluated once per distinct length (a beam's equal elements share them), then
  // F = Σ_A e_A ⊗ ∂S_A/∂X per element, from its nodal vectors.
  std::vector<Mat32x3> D(g.points.size() * g.points.size() * g.points.size());
  double D_for[3] = {std::nan(""), std::nan(""), std::nan("")};
  for (int b = 0; b < m.num_bodies(); ++b) {
    const BoxMesh& mesh = m.mesh(b);
    const double a = mesh.element_a(), bb = mesh.element_b();
    const int off = m.body_offset(b);
    const auto H = [&](int l) { return m.q()[off + mesh.layer_coordinate(l)]; };
    for (int iz = 0; iz + 1 < mesh.num_layers(); ++iz) {
      const double h1 = H(iz), h2 = H(iz + 1), c = h2 - h1;
      const bool turned = !(c > 0.0);  // material interval turned over: no element there
      if (!turned && !(a == D_for[0] && bb == D_for[1] && c == D_for[2])) {
        size_t k = 0;
        for (double zk : g.points)
          for (double yk : g.points)
            for (double xk : g.points)
              D[k++] = EvaluateShape(a, bb, 0.0, c, 0.5 * (xk + 1.0) * a, 0.5 * (yk + 1.0) * bb, 0.5 * (zk + 1.0) * c).D;
        D_for[0] = a, D_for[1] = bb, D_for[2] = c;
      }
      for (int iy = 0; iy < mesh.ny(); ++iy)
        for (int ix = 0; ix < mesh.nx(); ++ix) {
          Mat3x32 e;
          if (!turned) {
            const auto dofs = mesh.element_coordinates(mesh.element(ix, iy, iz));
            for (int A = 0; A < 32; ++A) e.col(A) = m.q().segment<3>(off + dofs[3 * A]);
          }
          size_t k = 0;
          for (double zk : g.points)
            for (double yk : g.points)
              for (double xk : g.points) {
                const Vec3 X((ix + 0.5 * (xk + 1.0)) * a, (iy + 0.5 * (yk + 1.0)) * bb, h1 + 0.5 * (zk + 1.0) * c);
                const double J = turned ? std::numeric_limits<double>::quiet_NaN() : (e * D[k]).determinant();
                ++k;
                if (!(J > 0.0)) {
                  issue.cause = HealthIssue::Cause::kInvertedElement;
                  issue.body = b;
                  issue.element = mesh.element(ix, iy, iz);
                  issue.point = X;
                  issue.value = J;
                  return issue;
                }
              }
        }
    }
  }
  return issue;
}

std::string Model::DiagnoseState(double t) const { return CheckHealth(*this, 2).Describe(t); }

}  // namespace ale
