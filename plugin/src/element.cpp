// SolidElement: construction, validation and the per-length tables of the fixed-length path.
#include "ale/element.hpp"

#include <cmath>

#include "ale/errors.hpp"
#include "ale/invariant_elastic.hpp"
#include "ale/quadrature.hpp"
#include "ale/shape_functions.hpp"
#include "shape_detail.hpp"

namespace ale {

void ElementOptions::Validate() const {
  ThrowIfNot(quadrature >= kMinQuadrature && quadrature <= kMaxQuadrature, "ale::ElementOptions", "quadrature",
             quadrature, "must be between 1 and 10 Gauss points per direction");
  ThrowIfNotFinite("ale::ElementOptions", "stiffness_damping", stiffness_damping);
  ThrowIfNot(stiffness_damping >= 0.0, "ale::ElementOptions", "stiffness_damping", stiffness_damping,
             "must be >= 0 (a Kelvin–Voigt damping time in seconds)");
  ThrowIfNot(locking == Locking::kNone || locking == Locking::kDecoupled, "ale::ElementOptions", "locking",
             static_cast<int>(locking), "is not an ale::Locking value (kNone = 0, kDecoupled = 1)");
}

SolidElement::SolidElement(double a, double b, const Material& material, const ElementOptions& options)
    : a_(a), b_(b), material_(material), options_(options) {
  ThrowIfNotPositive("ale::SolidElement", "a", a);
  ThrowIfNotPositive("ale::SolidElement", "b", b);
  material_.Validate();
  options_.Validate();
  unit_inertia_ = MakeUnitInertia();
}

void SolidElement::ValidateState(const Vec98& q, const char* where) {
  for (int i = 0; i < kElementDofs; ++i) {
    if (!std::isfinite(q[i])) {
      throw InvalidArgument(std::string(where) + ": coordinate q[" + std::to_string(i) +
                            "] = " + detail::FormatValue(q[i]) + " is not finite");
    }
  }
  ThrowIfNot(q[kH2] > q[kH1], where, "h2", q[kH2],
             ("must exceed h1 = " + detail::FormatValue(q[kH1]) + " (the element length h2 − h1 must be positive)").c_str());
}

void SolidElement::FillElasticTables(double c, int n, FixedLengthTables* t) const {
  t->c_ = c;
  const GaussRule1D& g = GaussLegendre(n);
  const int np = n * n * n;
  t->num_points_ = np;
  t->D_.resize(32, 3 * np);
  t->w_.resize(np);
  t->Q_.resize(528, np);
  const double jac = a_ * b_ * c / 8.0;
  detail::ShapeAt<double> s;
  int gp = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k, ++gp) {
        const ParentBasis p = EvaluateParentBasis(g.points[i], g.points[j], g.points[k]);
        detail::EvaluateShapeAt(p, a_, b_, c, g.points[k], false, &s);
        for (int A = 0; A < 32; ++A)
          for (int d = 0; d < 3; ++d) t->D_(A, 3 * gp + d) = s.D[A][d];
        t->w_[gp] = g.weights[i] * g.weights[j] * g.weights[k] * jac;
        int row = 0;
        for (int A = 0; A < 32; ++A)
          for (int B = 0; B <= A; ++B, ++row)
            t->Q_(row, gp) = s.D[A][0] * s.D[B][0] + s.D[A][1] * s.D[B][1] + s.D[A][2] * s.D[B][2];
      }
  const int nblk = (np + 7) / 8;
  t->Dv_.setZero(nblk * 3 * 32 * 8);
  t->wv_.setZero(nblk * 8);
  for (int g = 0; g < np; ++g) {
    const int blk = g / 8, lane = g % 8;
    t->wv_[g] = t->w_[g];
    for (int k = 0; k < 3; ++k)
      for (int A = 0; A < 32; ++A) t->Dv_[((blk * 3 + k) * 32 + A) * 8 + lane] = t->D_(A, 3 * g + k);
  }
}

std::shared_ptr<const FixedLengthTables> SolidElement::MakeFixedLength(double c) const {
  ThrowIfNotPositive("ale::SolidElement::MakeFixedLength", "c", c);
  auto t = std::make_shared<FixedLengthTables>();
  FillElasticTables(c, options_.quadrature, t.get());
  const double jac = a_ * b_ * c / 8.0;
  detail::ShapeAt<double> s;
  // Mass integrals: the integrand Sᵀ S is of degree ≤ 6 per direction, exact with 4 points.
  const GaussRule1D& g4 = GaussLegendre(4);
  t->M00_.setZero();
  t->m0_.setZero();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) {
        const ParentBasis p = EvaluateParentBasis(g4.points[i], g4.points[j], g4.points[k]);
        detail::EvaluateShapeAt(p, a_, b_, c, g4.points[k], false, &s);
        const double w = g4.weights[i] * g4.weights[j] * g4.weights[k] * jac * material_.rho;
        const Eigen::Map<const Vec32> S(s.S.data());
        t->M00_.noalias() += w * S * S.transpose();
        t->m0_ += w * S;
      }
  if (options_.elastic_path == ElasticPath::kInvariant) {
    t->invariant_ = std::make_shared<InvariantElastic>(a_, b_, c, material_, InvariantElastic::kExactQuadrature,
                                                       options_.locking);
  }
  return t;
}

}  // namespace ale
