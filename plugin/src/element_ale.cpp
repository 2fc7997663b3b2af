// The ALE part of the element: elastic rows and columns for h1, h2 (seed Eqs. 9, 15–18),
// the compact inertia integrals behind the variable mass matrix (Eq. 8), the additional
// inertial force F^a (Eqs. 10, 20–24) and gravity (Eq. 11).
//
// Every integral is evaluated on Gauss points fixed in the parent element, so at fixed nodal
// vectors it depends on h1, h2 only through c = h2 − h1: ∂/∂h1 = −∂/∂c, ∂/∂h2 = +∂/∂c.
// The ∂/∂c are exact: the integrals are evaluated once more with c a dual number.
#include <array>
#include <mutex>

#include <Eigen/Dense>

#include "ale/element.hpp"
#include "ale/errors.hpp"
#include "ale/invariant_elastic.hpp"
#include "ale/quadrature.hpp"
#include "dual.hpp"
#include "shape_detail.hpp"
#include "simd.hpp"

namespace ale {
namespace {

using detail::Dual;
constexpr double kCj[2] = {-1.0, 1.0};  // ∂c/∂h1, ∂c/∂h2

// Parent basis at every point of the n-point tensor rule (built once per n).
struct ParentRule {
  std::vector<ParentBasis> basis;
  std::vector<double> weight, zeta;
};
const ParentRule& GetParentRule(int n) {
  static std::array<ParentRule, kMaxQuadrature + 1> rules;
  static std::array<std::once_flag, kMaxQuadrature + 1> once;
  std::call_once(once[n], [n] {
    const GaussRule1D& g = GaussLegendre(n);
    ParentRule& r = rules[n];
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          r.basis.push_back(EvaluateParentBasis(g.points[i], g.points[j], g.points[k]));
          r.weight.push_back(g.weights[i] * g.weights[j] * g.weights[k]);
          r.zeta.push_back(g.points[k]);
        }
  });
  return rules[n];
}

template <class T>
using M3 = std::array<std::array<T, 3>, 3>;

// F^e rows (96 nodal + 2 material) of seed Eq. 9 for scalar type T of c; in double also the
// strain energy and the h-rows' derivatives with respect to the nodal vectors.
// D: the law is Locking::kDecoupled's (material.hpp), a template parameter so that the plain
// element's instantiation is its code before the remedy, operation for operation.
template <class T, bool D>
void AleElasticRows(double a, double b, const Material& m, const ElasticLaw& law, int n, const Mat3x32& e_abs,
                    const T& c, std::array<T, 98>* f, double* energy, Eigen::Matrix<double, 2, 96>* dfh_de) {
  const double lambda = m.Lambda(), mu = m.Mu();
  const ParentRule& rule = GetParentRule(n);
  // Positions relative to the first node: same F, less cancellation (see element_elastic.cpp).
  Mat3x32 e = e_abs;
  for (int A = 0; A < 32; A += 4) e.col(A) -= e_abs.col(0);
  f->fill(T(0.0));
  if (energy) *energy = 0.0;
  if (dfh_de) dfh_de->setZero();
  detail::ShapeAt<T> s;
  for (size_t g = 0; g < rule.basis.size(); ++g) {
    detail::EvaluateShapeAt(rule.basis[g], a, b, c, rule.zeta[g], true, &s);
    const T w = rule.weight[g] * (a * b / 8.0) * c;
    M3<T> F{}, dF[2]{};
    for (int A = 0; A < 32; ++A)
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) {
          F[i][k] += e(i, A) * s.D[A][k];
          dF[0][i][k] += e(i, A) * s.D_h[0][A][k];
          dF[1][i][k] += e(i, A) * s.D_h[1][A][k];
        }
    M3<T> E{}, S{}, P{};
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < 3; ++l) {
        T v = T(0.0);
        for (int i = 0; i < 3; ++i) v += F[i][k] * F[i][l];
        E[k][l] = 0.5 * (v - T(k == l ? 1.0 : 0.0));
      }
    const T trE = E[0][0] + E[1][1] + E[2][2];
    if constexpr (D) {  // Locking::kDecoupled (material.hpp)
      const T trt = E[0][0] + E[1][1];
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) S[k][l] = 2.0 * mu * E[k][l];
      S[0][0] += law.lambda_t * trt;
      S[1][1] += law.lambda_t * trt;
      S[2][2] += law.kappa_h * E[2][2];
    } else {
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) S[k][l] = 2.0 * mu * E[k][l] + T(k == l ? 1.0 : 0.0) * lambda * trE;
    }
    for (int i = 0; i < 3; ++i)
      for (int l = 0; l < 3; ++l) {
        T v = T(0.0);
        for (int k = 0; k < 3; ++k) v += F[i][k] * S[k][l];
        P[i][l] = w * v;
      }
    for (int A = 0; A < 32; ++A)
      for (int i = 0; i < 3; ++i) {
        T v = T(0.0);
        for (int l = 0; l < 3; ++l) v += P[i][l] * s.D[A][l];
        (*f)[3 * A + i] += v;
      }
    for (int j = 0; j < 2; ++j) {  // S : (Fᵀ F,hj)
      T v = T(0.0);
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l)
          for (int i = 0; i < 3; ++i) v += S[k][l] * F[i][k] * dF[j][i][l];
      (*f)[96 + j] += w * v;
    }
    if constexpr (std::is_same_v<T, double>) {
      if (energy) {
        double EE = 0.0;
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l) EE += E[k][l] * E[k][l];
        if constexpr (D) {
          const double trt = E[0][0] + E[1][1];
          *energy += w * (0.5 * law.lambda_t * trt * trt + 0.5 * law.kappa_h * E[2][2] * E[2][2] + mu * EE);
        } else {
          *energy += w * (0.5 * lambda * trE * trE + mu * EE);
        }
      }
      if (dfh_de) {
        // ∂F_hj/∂e_A = w [F Σ_j D_A + F,hj S D_A + F S D_A,hj], Σ_j = C : sym(Fᵀ F,hj).
        const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Fm(&F[0][0]), Sm(&S[0][0]);
        for (int j = 0; j < 2; ++j) {
          const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> dFm(&dF[j][0][0]);
          const Mat3 FtdF = Fm.transpose() * dFm;
          const Mat3 sym = 0.5 * (FtdF + FtdF.transpose());
          Mat3 Sig;
          if constexpr (D) {
            Sig = 2.0 * mu * sym;
            const double trt = sym(0, 0) + sym(1, 1);
            Sig(0, 0) += law.lambda_t * trt;
            Sig(1, 1) += law.lambda_t * trt;
            Sig(2, 2) += law.kappa_h * sym(2, 2);
          } else {
            Sig = lambda * sym.trace() * Mat3::Identity() + 2.0 * mu * sym;
          }
          const Mat3 X = w * (Fm * Sig + dFm * Sm);
          const Mat3 Y = w * (Fm * Sm);
          for (int A = 0; A < 32; ++A) {
            const Vec3 DA(s.D[A][0], s.D[A][1], s.D[A][2]);
            const Vec3 DhA(s.D_h[j][A][0], s.D_h[j][A][1], s.D_h[j][A][2]);
            dfh_de->row(j).segment<3>(3 * A) += (X * DA + Y * DhA).transpose();
          }
        }
      }
    }
  }
}

}  // namespace

void SolidElement::CalcAleElasticForce(const Vec98& q, Vec98* f, Mat98* K) const {
  ValidateState(q, "ale::SolidElement::CalcAleElasticForce");
  if (options_.stiffness_damping != 0.0) {
    throw InvalidArgument(
        "ale::SolidElement::CalcAleElasticForce: stiffness_damping = " +
        detail::FormatValue(options_.stiffness_damping) +
        " is not supported on elements whose material coordinates move; use mass-proportional damping there");
  }
  const Mat3x32 e = NodalVectors(q);
  const double c = q[kH2] - q[kH1];
  const int n = AleQuadrature();
  std::array<double, 98> fv;
  Eigen::Matrix<double, 2, 96> dfh_de;
  const ElasticLaw law = ElasticLaw::Of(material_, options_.locking);
  if (law.decoupled)
    AleElasticRows<double, true>(a_, b_, material_, law, n, e, c, &fv, nullptr, K ? &dfh_de : nullptr);
  else
    AleElasticRows<double, false>(a_, b_, material_, law, n, e, c, &fv, nullptr, K ? &dfh_de : nullptr);
  *f = Eigen::Map<const Vec98>(fv.data());
  if (!K) return;
  // Nodal block: the fixed-length tangent at the current c (tables rebuilt into thread-local storage).
  thread_local FixedLengthTables tables;
  FillElasticTables(c, n, &tables);
  Vec96 f96;
  Mat96 K96;
  {
    // Use the quadrature kernel even when the element's path is the invariant one: the invariant
    // tensors belong to a fixed length (a length that moves would rebuild them every call).
    SolidElement quad(*this);
    quad.options_.elastic_path = ElasticPath::kQuadrature;
    quad.CalcElasticForceAndTangent(tables, e, nullptr, &f96, &K96, nullptr);
  }
  K->topLeftCorner<96, 96>() = K96;
  K->bottomLeftCorner<2, 96>() = dfh_de;
  // h columns: d/dc of all rows.
  std::array<Dual, 98> fd;
  if (law.decoupled)
    AleElasticRows<Dual, true>(a_, b_, material_, law, n, e, Dual(c, 1.0), &fd, nullptr, nullptr);
  else
    AleElasticRows<Dual, false>(a_, b_, material_, law, n, e, Dual(c, 1.0), &fd, nullptr, nullptr);
  for (int r = 0; r < 98; ++r) {
    (*K)(r, kH1) = -fd[r].d;
    (*K)(r, kH2) = fd[r].d;
  }
}

int SolidElement::AleQuadrature() const {
  // The invariant path integrates exactly; an element whose length moves would have to rebuild
  // its tensors at every evaluation, so it integrates exactly by Gauss quadrature instead: both
  // paths then compute the same integrals.
  return options_.elastic_path == ElasticPath::kInvariant ? InvariantElastic::kExactQuadrature : options_.quadrature;
}

double SolidElement::CalcAleStrainEnergy(const Vec98& q) const {
  ValidateState(q, "ale::SolidElement::CalcAleStrainEnergy");
  std::array<double, 98> fv;
  double U = 0.0;
  const ElasticLaw law = ElasticLaw::Of(material_, options_.locking);
  if (law.decoupled)
    AleElasticRows<double, true>(a_, b_, material_, law, AleQuadrature(), NodalVectors(q), q[kH2] - q[kH1], &fv, &U,
                                 nullptr);
  else
    AleElasticRows<double, false>(a_, b_, material_, law, AleQuadrature(), NodalVectors(q), q[kH2] - q[kH1], &fv, &U,
                                  nullptr);
  return U;
}

// The tables' dependence on c is a power per entry. With X = h1 + (1 + ζ) c / 2, every shape
// quantity is a monomial in c (EvaluateShapeAt): S ∝ c^κ, S,h ∝ c^(κ−1), S,hh ∝ c^(κ−2), with
// κ(A) = 1 for the axial-slope functions (σ = c) and 0 for the others, and the weight of a point
// ∝ c. So X_AB(c) = c^(e_AB) X_AB(1), e_AB = κ(A) + κ(B) + 1 + (powers of the two factors):
// exact, and d/dc X_AB = e_AB X_AB(c) / c. The tables of unit length are integrated once per
// element (a, b, ρ); a call then scales them (≈ 33 k multiplications instead of the quadrature's
// 9 M flop).
struct SolidElement::UnitInertia {
  std::once_flag once;
  InertiaTables t;
};

std::shared_ptr<SolidElement::UnitInertia> SolidElement::MakeUnitInertia() { return std::make_shared<UnitInertia>(); }

namespace {
inline int Kappa(int A) { return A % 4 == 3 ? 1 : 0; }
// value = c^e u, derivative = e c^(e−1) u for every entry; base: the powers of c of the two
// factors and the weight.
void ScaleTable(const Mat32& u, int base, const double* pw, Mat32* x, Mat32* dx) {
  for (int B = 0; B < 32; ++B)
    for (int A = 0; A < 32; ++A) {
      const int e = base + Kappa(A) + Kappa(B);
      (*x)(A, B) = pw[e] * u(A, B);
      (*dx)(A, B) = e * pw[e - 1] * u(A, B);
    }
}
void ScaleVector(const Vec32& u, int base, const double* pw, Vec32* x, Vec32* dx) {
  for (int A = 0; A < 32; ++A) {
    const int e = base + Kappa(A);
    (*x)[A] = pw[e] * u[A];
    (*dx)[A] = e * pw[e - 1] * u[A];
  }
}
}  // namespace

InertiaTables SolidElement::CalcInertiaTables(double c) const {
  ThrowIfNotPositive("ale::SolidElement::CalcInertiaTables", "c", c);
  if (!unit_inertia_) return IntegrateInertiaTables(c);  // (an element made before the tables' first use)
  std::call_once(unit_inertia_->once, [&] { unit_inertia_->t = IntegrateInertiaTables(1.0); });
  const InertiaTables::Set& u = unit_inertia_->t.value;
  // pw[e + 4] = c^e, e = −4 .. 4 (the derivative of c^(−3) needs c^(−4))
  double pw_store[9];
  double* const pw = pw_store + 4;
  pw[0] = 1.0;
  for (int e = 1; e <= 4; ++e) pw[e] = pw[e - 1] * c;
  const double ic = 1.0 / c;
  for (int e = -1; e >= -4; --e) pw[e] = pw[e + 1] * ic;
  InertiaTables t;
  t.c = c;
  InertiaTables::Set &v = t.value, &d = t.d_dc;
  // exponents: S 0, S,h −1, S,hh −2, the weight +1
  ScaleTable(u.M00, 1, pw, &v.M00, &d.M00);
  for (int j = 0; j < 2; ++j) {
    ScaleTable(u.M0[j], 0, pw, &v.M0[j], &d.M0[j]);
    for (int k = 0; k < 2; ++k) ScaleTable(u.Mhh[j][k], -1, pw, &v.Mhh[j][k], &d.Mhh[j][k]);
    for (int p = 0; p < 3; ++p) ScaleTable(u.Mh_hh[j][p], -2, pw, &v.Mh_hh[j][p], &d.Mh_hh[j][p]);
    ScaleVector(u.mh[j], 0, pw, &v.mh[j], &d.mh[j]);
  }
  for (int p = 0; p < 3; ++p) ScaleTable(u.M0hh[p], -1, pw, &v.M0hh[p], &d.M0hh[p]);
  ScaleVector(u.m0, 1, pw, &v.m0, &d.m0);
  return t;
}

InertiaTables SolidElement::IntegrateInertiaTables(double c) const {
  // Integrands are of degree ≤ 6 per direction: 4 points are exact.
  const ParentRule& rule = GetParentRule(4);
  const int np = static_cast<int>(rule.basis.size());
  // Columns per point: value and d/dc of S, S,h1, S,h2, S,h1h1, S,h1h2, S,h2h2.
  std::array<Eigen::Matrix<double, 32, 64>, 6> U, Ud;
  Eigen::Matrix<double, 64, 1> w, wd;
  detail::ShapeAt<Dual> s;
  const Dual cd(c, 1.0);
  for (int g = 0; g < np; ++g) {
    detail::EvaluateShapeAt(rule.basis[g], a_, b_, cd, rule.zeta[g], true, &s);
    const Dual wg = rule.weight[g] * (a_ * b_ / 8.0) * material_.rho * cd;
    w[g] = wg.v;
    wd[g] = wg.d;
    for (int A = 0; A < 32; ++A) {
      const Dual* vals[6] = {&s.S[A], &s.S_h[0][A], &s.S_h[1][A], &s.S_hh[0][A], &s.S_hh[1][A], &s.S_hh[2][A]};
      for (int k = 0; k < 6; ++k) {
        U[k](A, g) = vals[k]->v;
        Ud[k](A, g) = vals[k]->d;
      }
    }
  }
  InertiaTables t;
  t.c = c;
  // X = U_u diag(w) U_vᵀ and its c-derivative by the product rule.
  const auto integrate = [&](int u, int v, Mat32* X, Mat32* dX) {
    const Eigen::Matrix<double, 32, 64> Uw = U[u] * w.asDiagonal();
    X->noalias() = Uw * U[v].transpose();
    dX->noalias() = U[u] * wd.asDiagonal() * U[v].transpose();
    dX->noalias() += (Ud[u] * w.asDiagonal()) * U[v].transpose();
    dX->noalias() += Uw * Ud[v].transpose();
  };
  integrate(0, 0, &t.value.M00, &t.d_dc.M00);
  for (int j = 0; j < 2; ++j) {
    integrate(0, 1 + j, &t.value.M0[j], &t.d_dc.M0[j]);
    for (int k = 0; k < 2; ++k) integrate(1 + j, 1 + k, &t.value.Mhh[j][k], &t.d_dc.Mhh[j][k]);
    for (int p = 0; p < 3; ++p) integrate(1 + j, 3 + p, &t.value.Mh_hh[j][p], &t.d_dc.Mh_hh[j][p]);
  }
  for (int p = 0; p < 3; ++p) integrate(0, 3 + p, &t.value.M0hh[p], &t.d_dc.M0hh[p]);
  t.value.m0 = U[0] * w;
  t.d_dc.m0 = U[0] * wd + Ud[0] * w;
  for (int j = 0; j < 2; ++j) {
    t.value.mh[j] = U[1 + j] * w;
    t.d_dc.mh[j] = U[1 + j] * wd + Ud[1 + j] * w;
  }
  return t;
}

namespace {

// M = s A ⊗ I3 in the nodal block (M(3a+i, 3b+j) = δ_ij s A(a,b)) and zero in the h rows and
// columns: every column written once, the xyz interleave in registers (instead of a zero fill of
// the 98 x 98 matrix and 3072 scattered stores).
void SetKroneckerI3(const Mat32& A, double s, Mat98* M) {
  constexpr int L = simd::kLanes;
  using V = simd::Vec<L>;
  const V zero = simd::Splat<L>(0.0);
  for (int b = 0; b < 32; ++b)
    for (int j = 0; j < 3; ++j) {
      double* col = M->data() + 98 * (3 * b + j);
      for (int a = 0; a < 32; a += L) {
        const V x = s * simd::LoadU<L>(A.data() + 32 * b + a);
        const V v[3] = {j == 0 ? x : zero, j == 1 ? x : zero, j == 2 ? x : zero};
        simd::Interleave3<L>(v, col + 3 * a);
      }
      col[96] = col[97] = 0.0;
    }
  M->rightCols<2>().setZero();
}

// Σ_AB X_AB u_A·v_B for 3 x 32 u, v.
inline double Contract(const Mat32& X, const Mat3x32& u, const Mat3x32& v) { return (u.transpose() * v).cwiseProduct(X).sum(); }

// (M v) for the table set `s` (value or d/dc): returns the 98-vector.
Vec98 MassTimes(const InertiaTables::Set& s, const Mat3x32& e, const Vec98& v) {
  const Mat3x32 ve = Eigen::Map<const Mat3x32>(v.data());
  Vec98 r;
  Eigen::Map<Mat3x32> re(r.data());
  re.noalias() = ve * s.M00.transpose();
  for (int j = 0; j < 2; ++j) re.noalias() += v[96 + j] * (e * s.M0[j].transpose());
  for (int j = 0; j < 2; ++j) {
    double x = (e * s.M0[j].transpose()).cwiseProduct(ve).sum();
    for (int k = 0; k < 2; ++k) x += v[96 + k] * Contract(s.Mhh[j][k], e, e);
    r[96 + j] = x;
  }
  return r;
}

// F^a for the table set `s` (value or d/dc).
Vec98 InertialForce(const InertiaTables::Set& s, const Mat3x32& e, const Mat3x32& ed, const double hd[2]) {
  const double wp[3] = {hd[0] * hd[0], 2.0 * hd[0] * hd[1], hd[1] * hd[1]};
  const Mat32 A = hd[0] * s.M0[0] + hd[1] * s.M0[1];
  const Mat32 B = wp[0] * s.M0hh[0] + wp[1] * s.M0hh[1] + wp[2] * s.M0hh[2];
  Vec98 r;
  Eigen::Map<Mat3x32> re(r.data());
  re.noalias() = 2.0 * ed * A.transpose() + e * B.transpose();
  for (int j = 0; j < 2; ++j) {
    double x = 0.0;
    for (int k = 0; k < 2; ++k) x += 2.0 * hd[k] * Contract(s.Mhh[j][k], e, ed);
    for (int p = 0; p < 3; ++p) x += wp[p] * Contract(s.Mh_hh[j][p], e, e);
    r[96 + j] = x;
  }
  return r;
}

}  // namespace

void SolidElement::CalcMassMatrix(const InertiaTables& t, const Vec98& q, Mat98* M) const {
  const Mat3x32 e = NodalVectors(q);
  SetKroneckerI3(t.value.M00, 1.0, M);
  for (int j = 0; j < 2; ++j) {
    const Mat3x32 col = e * t.value.M0[j].transpose();
    M->col(96 + j).head<96>() = Eigen::Map<const Vec96>(col.data());
    M->row(96 + j).head<96>() = M->col(96 + j).head<96>().transpose();
    for (int k = 0; k < 2; ++k) (*M)(96 + j, 96 + k) = Contract(t.value.Mhh[j][k], e, e);
  }
}

void SolidElement::CalcMassTimesVectorJacobian(const InertiaTables& t, const Vec98& q, const Vec98& v,
                                               Mat98* J) const {
  const Mat3x32 e = NodalVectors(q);
  const Mat3x32 ve = Eigen::Map<const Mat3x32>(v.data());
  const auto& s = t.value;
  // nodal rows, nodal columns: Σ_j v_hj M0[j] ⊗ I
  SetKroneckerI3(v[96] * s.M0[0] + v[97] * s.M0[1], 1.0, J);
  // h rows, nodal columns
  for (int j = 0; j < 2; ++j) {
    Mat3x32 d = ve * s.M0[j];
    for (int k = 0; k < 2; ++k) d += v[96 + k] * (e * (s.Mhh[j][k] + s.Mhh[j][k].transpose()));
    J->row(96 + j).head<96>() = Eigen::Map<const Vec96>(d.data()).transpose();
  }
  // h columns: ∂/∂h_k = c_k ∂/∂c
  const Vec98 dMv = MassTimes(t.d_dc, e, v);
  J->col(kH1) = kCj[0] * dMv;
  J->col(kH2) = kCj[1] * dMv;
}

void SolidElement::CalcInertialForce(const InertiaTables& t, const Vec98& q, const Vec98& qdot, Vec98* Fa,
                                     Mat98* dFa_dq, Mat98* dFa_dqdot) const {
  const Mat3x32 e = NodalVectors(q);
  const Mat3x32 ed = NodalVectors(qdot);
  const double hd[2] = {qdot[kH1], qdot[kH2]};
  if (hd[0] == 0.0 && hd[1] == 0.0) {  // the nodes are material points: no ALE term (seed §2.1)
    Fa->setZero();
    if (dFa_dq) dFa_dq->setZero();
    if (dFa_dqdot) {
      dFa_dqdot->setZero();
      // F^a is quadratic in ḣ: only its ḣ-derivative survives, 2 ė M0[j]ᵀ and the h-row terms.
      for (int j = 0; j < 2; ++j) {
        const Mat3x32 col = 2.0 * ed * t.value.M0[j].transpose();
        dFa_dqdot->col(96 + j).head<96>() = Eigen::Map<const Vec96>(col.data());
        for (int k = 0; k < 2; ++k) (*dFa_dqdot)(96 + k, 96 + j) = 2.0 * Contract(t.value.Mhh[k][j], e, ed);
      }
    }
    return;
  }
  const auto& s = t.value;
  *Fa = InertialForce(s, e, ed, hd);
  const double wp[3] = {hd[0] * hd[0], 2.0 * hd[0] * hd[1], hd[1] * hd[1]};
  const double dwp[2][3] = {{2.0 * hd[0], 2.0 * hd[1], 0.0}, {0.0, 2.0 * hd[0], 2.0 * hd[1]}};
  if (dFa_dq) {
    SetKroneckerI3(wp[0] * s.M0hh[0] + wp[1] * s.M0hh[1] + wp[2] * s.M0hh[2], 1.0, dFa_dq);
    for (int j = 0; j < 2; ++j) {
      Mat3x32 d = Mat3x32::Zero();
      for (int k = 0; k < 2; ++k) d += 2.0 * hd[k] * (ed * s.Mhh[j][k].transpose());
      for (int p = 0; p < 3; ++p) d += wp[p] * (e * (s.Mh_hh[j][p] + s.Mh_hh[j][p].transpose()));
      dFa_dq->row(96 + j).head<96>() = Eigen::Map<const Vec96>(d.data()).transpose();
    }
    const Vec98 dF = InertialForce(t.d_dc, e, ed, hd);
    dFa_dq->col(kH1) = kCj[0] * dF;
    dFa_dq->col(kH2) = kCj[1] * dF;
  }
  if (dFa_dqdot) {
    SetKroneckerI3(hd[0] * s.M0[0] + hd[1] * s.M0[1], 2.0, dFa_dqdot);
    for (int j = 0; j < 2; ++j) {
      Mat3x32 d = Mat3x32::Zero();
      for (int k = 0; k < 2; ++k) d += 2.0 * hd[k] * (e * s.Mhh[j][k]);
      dFa_dqdot->row(96 + j).head<96>() = Eigen::Map<const Vec96>(d.data()).transpose();
    }
    for (int j = 0; j < 2; ++j) {  // columns ḣ_j
      const Mat3x32 col = 2.0 * ed * s.M0[j].transpose() +
                          e * (dwp[j][0] * s.M0hh[0] + dwp[j][1] * s.M0hh[1] + dwp[j][2] * s.M0hh[2]).transpose();
      dFa_dqdot->col(96 + j).head<96>() = Eigen::Map<const Vec96>(col.data());
      for (int r = 0; r < 2; ++r) {
        double x = 2.0 * Contract(s.Mhh[r][j], e, ed);
        for (int p = 0; p < 3; ++p) x += dwp[j][p] * Contract(s.Mh_hh[r][p], e, e);
        (*dFa_dqdot)(96 + r, 96 + j) = x;
      }
    }
  }
}

void SolidElement::CalcGravityForce(const InertiaTables& t, const Vec98& q, const Vec3& g, Vec98* Q,
                                    Mat98* dQ_dq) const {
  const Mat3x32 e = NodalVectors(q);
  Eigen::Map<Mat3x32> Qe(Q->data());
  Qe.noalias() = g * t.value.m0.transpose();
  for (int j = 0; j < 2; ++j) (*Q)[96 + j] = g.dot(e * t.value.mh[j]);
  if (!dQ_dq) return;
  dQ_dq->setZero();
  for (int j = 0; j < 2; ++j)
    for (int A = 0; A < 32; ++A) dQ_dq->row(96 + j).segment<3>(3 * A) = t.value.mh[j][A] * g.transpose();
  Vec98 dQ;
  Eigen::Map<Mat3x32> dQe(dQ.data());
  dQe.noalias() = g * t.d_dc.m0.transpose();
  for (int j = 0; j < 2; ++j) dQ[96 + j] = g.dot(e * t.d_dc.mh[j]);
  dQ_dq->col(kH1) = kCj[0] * dQ;
  dQ_dq->col(kH2) = kCj[1] * dQ;
}

double SolidElement::CalcKineticEnergy(const InertiaTables& t, const Vec98& q, const Vec98& qdot) const {
  return 0.5 * qdot.dot(MassTimes(t.value, NodalVectors(q), qdot));
}

double SolidElement::CalcGravityPotential(const InertiaTables& t, const Vec98& q, const Vec3& g) const {
  return -g.dot(NodalVectors(q) * t.value.m0);
}

}  // namespace ale
