// Statics (SolveStatic on a Model) against beam theory and exact solutions, on a cantilever
// built directly: a box body along +X (placement R = [e_Y, e_Z, e_X]: width along Y, height
// along Z), clamped at x = 0 (ClampLayer(0, 0)), ν = 0 (no Poisson locking, and the
// St. Venant–Kirchhoff uniaxial response is exact, see AxialStretch*).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/SparseLU>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "ale/constraints.hpp"
#include "ale/errors.hpp"
#include "ale/loads.hpp"
#include "ale/model.hpp"
#include "ale/static_solver.hpp"

namespace {

using ale::Model;
using ale::StaticOptions;
using ale::StaticResult;
using ale::Vec3;

constexpr double kL = 2.0, kW = 0.1, kH = 0.1, kE = 2e11, kRho = 7850;
constexpr double kA = kW * kH;
constexpr double kI = kW * kH * kH * kH / 12.0;  // square section: I_y = I_z
constexpr double kG = kE / 2.0;                   // ν = 0
constexpr double kKappa = 5.0 / 6.0;

std::unique_ptr<Model> MakeBeam(int elements, bool clamp = true) {
  auto m = std::make_unique<Model>();
  ale::BoxMeshSpec ms;
  ms.length = kL;
  ms.width = kW;
  ms.height = kH;
  ms.elements = elements;
  ms.placement.R.col(0) = Vec3::UnitY();
  ms.placement.R.col(1) = Vec3::UnitZ();
  ms.placement.R.col(2) = Vec3::UnitX();
  ale::BodyOptions bo;
  bo.material = ale::Material{kE, 0.0, kRho};
  m->AddBody(ms, bo);
  if (clamp) m->ClampLayer(0, 0);
  return m;
}

/// Frees the axial slopes r_h of the root nodes again: the clamp of 3D elasticity (u = 0 on
/// the face fixes r, r_x, r_y there, not ∂r/∂h). ClampLayer fixes all 12, which also forces
/// zero axial and transverse-shear strain at the root nodes.
void FreeRootAxialSlopes(Model* m) {
  const ale::BoxMesh& mesh = m->mesh(0);
  for (int node : mesh.LayerNodes(0))
    for (int k = 9; k < 12; ++k) m->SetKind(m->body_offset(0) + mesh.node_coordinate(node, k), ale::CoordinateKind::kFree);
}

Vec3 TipCentroid() { return Vec3(0.5 * kW, 0.5 * kH, kL); }
Vec3 TipPosition(const Model& m) { return m.Position(0, TipCentroid()); }

void AddTipForce(Model* m, const Vec3& F) { m->AddLoad(std::make_unique<ale::PointForce>(*m, 0, TipCentroid(), F)); }

StaticResult Solve(Model* m, int steps, bool adaptive = false, std::vector<int>* iterations = nullptr) {
  m->Finalize();
  StaticOptions so;
  so.load_steps = steps;
  so.adaptive = adaptive;
  if (iterations) so.on_step = [iterations](double, int it) { iterations->push_back(it); };
  return SolveStatic(*m, so);
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// ---------------------------------------------------------------------------------------------
TEST(Statics, TipForceConvergesToTimoshenko) {
  // δ = P L³/(3EI) + P L/(κ G A), κ = 5/6; P L²/EI = 2.4e-3: linear range.
  const double P = 1000.0;
  const double bending = P * kL * kL * kL / (3 * kE * kI), shear = P * kL / (kKappa * kG * kA);
  const double theory = bending + shear;
  std::printf("Timoshenko tip deflection %.6e m (bending %.6e, shear %.6e)\n", theory, bending, shear);
  std::printf("%9s | %14s %12s | %14s %12s | %8s\n", "elements", "ClampLayer", "rel. error", "face clamp",
              "rel. error", "time[s]");
  std::vector<double> errs[2];
  for (int n : {4, 8, 16, 32}) {
    const auto t0 = std::chrono::steady_clock::now();
    double uz[2];
    for (int variant = 0; variant < 2; ++variant) {
      auto m = MakeBeam(n);
      if (variant == 1) FreeRootAxialSlopes(m.get());
      AddTipForce(m.get(), Vec3(0, 0, -P));
      const StaticResult r = Solve(m.get(), 1);
      ASSERT_TRUE(r.converged) << r.message;
      const Vec3 tip = TipPosition(*m);
      uz[variant] = -tip.z();
      const double err = std::abs(uz[variant] - theory) / theory;
      errs[variant].push_back(err);
      EXPECT_NEAR(tip.y(), 0.0, 1e-12);
    }
    std::printf("%9d | %14.6e %12.4e | %14.6e %12.4e | %8.3f\n", n, uz[0], errs[0].back(), uz[1], errs[1].back(),
                Seconds(t0));
  }
  // ClampLayer now fixes r, r_x, r_y only (the face clamp); both variants coincide. Measured:
  // 1.7e-5, 6.5e-6, 5.2e-7, 5.7e-6 — already at the level where the 3D solid and Timoshenko's
  // κ = 5/6 differ, so not monotone. (With r_h fixed too, the errors were 1.37e-1, 5.37e-2,
  // 2.33e-2, 1.09e-2: first order, a stiff boundary layer one element long.)
  for (int v = 0; v < 2; ++v)
    for (double e : errs[v]) EXPECT_LT(e, 5e-5);
}

TEST(Statics, AxialStretchExactUniaxial) {
  // ν = 0, SVK: S = E (λ² − 1)/2 along X, no lateral stress or strain; first Piola stress λ S,
  // so the end force P = E A λ (λ² − 1)/2 (reference area) for the stretch λ. The
  // homogeneous stretch lies in the discrete space when (a) the load is the consistent load
  // of a uniform end traction and (b) the root does not constrain r_h (it is λ e_X there):
  // (a) the consistent load of a uniform traction t on the end face is ∫ Nᵀ t dA; the face
  //     functions (serendipity-type position part PQ/16, x/y-slope parts ∝ (ξ² − 1)) give
  //     ¼ A t to each corner position and −/+ a A t / 24 to the x (y) slopes; a point force
  //     at the centroid gives ¼ F and −/+ a F/16, corner forces only positions. Hence
  //     2/3 of P at the centroid + 1/12 of P at each corner reproduces it exactly.
  // (b) root nodes: positions and in-plane slopes fixed, r_h free.
  const double Pmag = 2e7;  // ~1 % strain
  // λ from λ³ − λ − 2P/(EA) = 0 (Newton from 1).
  double lam = 1.0;
  for (int i = 0; i < 50; ++i) lam -= (lam * lam * lam - lam - 2 * Pmag / (kE * kA)) / (3 * lam * lam - 1);
  const double exact = (lam - 1) * kL, linear = Pmag * kL / (kE * kA);
  std::printf("stretch %.10f: exact elongation %.9e m, linear PL/EA %.9e m (%.3f %% apart)\n", lam, exact, linear,
              100 * (linear - exact) / exact);
  for (int n : {1, 4}) {
    auto m = MakeBeam(n);
    FreeRootAxialSlopes(m.get());
    const Vec3 F(Pmag, 0, 0);
    m->AddLoad(std::make_unique<ale::PointForce>(*m, 0, TipCentroid(), (2.0 / 3.0) * F));
    for (double x : {0.0, kW})
      for (double y : {0.0, kH}) m->AddLoad(std::make_unique<ale::PointForce>(*m, 0, Vec3(x, y, kL), F / 12.0));
    const StaticResult r = Solve(m.get(), 2);
    ASSERT_TRUE(r.converged) << r.message;
    const double u = TipPosition(*m).x() - kL;
    const double rel = std::abs(u - exact) / exact;
    // Uniform: every corner moves by the same amount.
    double spread = 0;
    for (double x : {0.0, kW})
      for (double y : {0.0, kH}) spread = std::max(spread, std::abs(m->Position(0, Vec3(x, y, kL)).x() - kL - u));
    std::printf("  %d element(s), uniform-traction load: elongation %.12e, rel. error %.2e, face spread %.1e m\n", n, u,
                rel, spread);
    EXPECT_LT(rel, 1e-6);  // measured ~1e-11
    EXPECT_LT(spread, 1e-9 * exact);
    EXPECT_NEAR(TipPosition(*m).y(), 0.0, 1e-12);
    EXPECT_NEAR(TipPosition(*m).z(), 0.0, 1e-12);
  }
  // The plain cantilever with a centroid point force deviates by the local deformation under
  // the point load, which grows with refinement (a point load on a 3D continuum has no finite
  // limit): measured +3.0e-3, +6.7e-3, +1.5e-2 for 4, 8, 16 elements. Reported, bounded loosely.
  std::printf("  clamped root, centroid point force:\n");
  for (int n : {4, 8, 16}) {
    auto m = MakeBeam(n);
    AddTipForce(m.get(), Vec3(Pmag, 0, 0));
    const StaticResult r = Solve(m.get(), 2);
    ASSERT_TRUE(r.converged) << r.message;
    const double u = TipPosition(*m).x() - kL;
    const double rel = (u - exact) / exact;
    std::printf("  %2d elements: elongation %.9e, rel. deviation from exact %+.3e\n", n, u, rel);
    EXPECT_GT(rel, 0.0) << n;  // the point load is locally softer than a uniform traction
    EXPECT_LT(rel, 0.05) << n;
  }
}

TEST(Statics, PureEndMomentThroughRigidPlate) {
  // M about +Y bends the beam in the X–Z plane toward −Z: tip u_z = −M L²/(2EI),
  // rotation θ = M L/(EI) = 1.2e-3. Curvature is constant: the exact linear solution (plane
  // sections, u_X = −κ z X, u_Z = κ X²/2) lies in the element space — but it has axial
  // strain −κ z at the root, which ClampLayer (r_h = e_X fixed) forbids.
  const double M = 1000.0;
  const double theory = M * kL * kL / (2 * kE * kI), theta_th = M * kL / (kE * kI);
  std::printf("M L²/(2EI) = %.9e m, M L/(EI) = %.9e\n", theory, theta_th);
  double last = 1e300;
  for (int variant = 0; variant < 2; ++variant)
    for (int n : {1, 2, 4, 8, 16}) {
      auto m = MakeBeam(n);
      if (variant == 1) FreeRootAxialSlopes(m.get());
      auto plate = ale::RigidPlate::Attach(m.get(), 0, m->mesh(0).num_layers() - 1);
      const int d = plate->directors_index();
      m->AddLoad(std::make_unique<ale::PlateMoment>(d, Vec3(0, M, 0)));
      m->AddConstraint(std::move(plate));
      const StaticResult r = Solve(m.get(), 1);
      ASSERT_TRUE(r.converged) << r.message;
      const double uz = -TipPosition(*m).z();
      const double rel = (uz - theory) / theory;
      const double cerr = m->ConstraintErrors(0.0).lpNorm<Eigen::Infinity>();
      const Vec3 d3 = m->q().segment<3>(d + 6);  // plate normal, initially e_X
      const double theta = std::atan2(-d3.z(), d3.x());
      std::printf("  %-10s %2d elements: tip u_z %.9e (rel. %+.3e), plate rotation %.9e (rel. %+.3e), |Φ|∞ %.1e\n",
                  variant ? "face clamp" : "ClampLayer", n, uz, rel, theta, theta / theta_th - 1, cerr);
      EXPECT_LT(cerr, 1e-9) << n;
      if (variant == 0) {
        // measured rel. −4.8e-1, −2.3e-1, −9.2e-2, −3.6e-2, −1.56e-2 for 1..16 elements
        EXPECT_LT(std::abs(rel), last) << n;
        last = std::abs(rel);
        if (n == 16) {
          EXPECT_LT(std::abs(rel), 0.025);
        }
      } else {
        // exact up to the geometric nonlinearity (circular arc: −θ²/12 ≈ −1.2e-7)
        EXPECT_LT(std::abs(rel), 1e-5) << n;
        EXPECT_LT(std::abs(theta / theta_th - 1), 1e-5) << n;
      }
    }
}

TEST(Statics, LargeRotationPureMomentIsACircle) {
  // θ = M L/EI = π/2: the beam bends into a quarter circle of radius R = EI/M (elastica;
  // the SVK solid's moment–curvature relation differs by O((H/R)²), H/R = 0.0785). Face
  // clamp (see FreeRootAxialSlopes), else the root boundary layer adds ~3.6 % at 8 elements.
  const double theta = M_PI / 2, M = theta * kE * kI / kL, R = kE * kI / M;
  auto m = MakeBeam(8);
  FreeRootAxialSlopes(m.get());
  auto plate = ale::RigidPlate::Attach(m.get(), 0, m->mesh(0).num_layers() - 1);
  const int d = plate->directors_index();
  m->AddLoad(std::make_unique<ale::PlateMoment>(d, Vec3(0, M, 0)));
  m->AddConstraint(std::move(plate));
  const auto t0 = std::chrono::steady_clock::now();
  const StaticResult r = Solve(m.get(), 10);
  ASSERT_TRUE(r.converged) << r.message;
  const Vec3 tip = TipPosition(*m), d3 = m->q().segment<3>(d + 6);
  const double cerr = m->ConstraintErrors(0.0).lpNorm<Eigen::Infinity>();
  std::printf("quarter circle: tip (%.6f, %.6f) vs (%.6f, %.6f), plate angle %.6f vs %.6f, |Φ|∞ %.1e, %ld Newton "
              "iterations, %.2f s\n",
              tip.x(), tip.z(), R * std::sin(theta), -R * (1 - std::cos(theta)), std::atan2(-d3.z(), d3.x()), theta,
              cerr, r.newton_iterations, Seconds(t0));
  EXPECT_NEAR(tip.x(), R * std::sin(theta), 5e-3 * kL);
  EXPECT_NEAR(tip.z(), -R * (1 - std::cos(theta)), 5e-3 * kL);
  // measured (8 elements, face clamp): tip off by 4.9e-3 / 1.2e-3 m, angle +4.8e-3 rad
  EXPECT_NEAR(std::atan2(-d3.z(), d3.x()), theta, 1e-2);
  EXPECT_NEAR(tip.y(), 0.0, 1e-10);
  EXPECT_LT(cerr, 1e-9);
}

TEST(Statics, FixedAndAdaptiveSteppingAgree) {
  // Strongly nonlinear tip load: P L²/EI = 0.6 (tip deflection ≈ 0.3 L).
  const double P = 0.6 * kE * kI / (kL * kL);
  auto a = MakeBeam(8), b = MakeBeam(8);
  AddTipForce(a.get(), Vec3(0, 0, -P));
  AddTipForce(b.get(), Vec3(0, 0, -P));
  const StaticResult ra = Solve(a.get(), 10, false);
  const StaticResult rb = Solve(b.get(), 2, true);
  ASSERT_TRUE(ra.converged) << ra.message;
  ASSERT_TRUE(rb.converged) << rb.message;
  const double diff = (a->q() - b->q()).lpNorm<Eigen::Infinity>();
  std::printf("fixed: %d steps %ld iterations; adaptive: %d steps %ld iterations; tip (%.6f, %.6f); max |Δq| %.2e\n",
              ra.steps, ra.newton_iterations, rb.steps, rb.newton_iterations, TipPosition(*a).x(), TipPosition(*a).z(),
              diff);
  EXPECT_EQ(ra.steps, 10);
  EXPECT_DOUBLE_EQ(ra.lambda, 1.0);
  EXPECT_DOUBLE_EQ(rb.lambda, 1.0);
  EXPECT_LT(diff, 1e-8);
  EXPECT_LT(TipPosition(*a).z(), -0.15 * kL);  // measured −0.366 (0.18 L)
}

TEST(Statics, ImpossibleLoadFailsAndKeepsLastConvergedState) {
  // Axial compression beyond the SVK limit: with ν = 0 the uniaxial force E A λ(λ² − 1)/2 has
  // its largest compressive value E A/(3√3) at λ = 1/√3 — no (straight) equilibrium beyond.
  const double limit = kE * kA / (3 * std::sqrt(3.0));
  auto m = MakeBeam(4);
  AddTipForce(m.get(), Vec3(-2.5 * limit, 0, 0));
  m->Finalize();
  StaticOptions so;
  so.load_steps = 10;
  double last_lambda = 0;
  Eigen::VectorXd last_q = m->q();
  so.on_step = [&](double l, int) {
    last_lambda = l;
    last_q = m->q();
  };
  const auto t0 = std::chrono::steady_clock::now();
  const StaticResult r = SolveStatic(*m, so);
  std::printf("compression 2.5 x SVK limit: converged %d, lambda %.6f (x 2.5 = %.4f of the limit), %d cuts, %ld "
              "iterations, %.2f s\n  message: %s\n",
              r.converged, r.lambda, 2.5 * r.lambda, r.cuts, r.newton_iterations, Seconds(t0), r.message.c_str());
  EXPECT_FALSE(r.converged);
  EXPECT_LT(r.lambda, 1.0);
  EXPECT_GT(r.lambda, 0.0);
  EXPECT_FALSE(r.message.empty());
  EXPECT_NE(r.message.find("failed"), std::string::npos) << r.message;
  EXPECT_DOUBLE_EQ(r.lambda, last_lambda);
  EXPECT_EQ((m->q() - last_q).lpNorm<Eigen::Infinity>(), 0.0) << "state of the last converged increment";
  EXPECT_DOUBLE_EQ(m->load_factor(), r.lambda);
  // The load reached is close to the limit (the point load and the clamp make the end
  // regions non-uniform): measured 0.97 of it.
  EXPECT_GT(2.5 * r.lambda, 0.85);
  EXPECT_LT(2.5 * r.lambda, 1.1);
}

TEST(Statics, NewtonConvergesQuadratically) {
  // Linear-range load in one increment: at most 3 iterations.
  {
    auto m = MakeBeam(8);
    AddTipForce(m.get(), Vec3(0, 0, -1000.0));
    std::vector<int> its;
    const StaticResult r = Solve(m.get(), 1, false, &its);
    ASSERT_TRUE(r.converged);
    ASSERT_EQ(its.size(), 1u);
    std::printf("linear-range load, one increment: %d Newton iterations\n", its[0]);
    // 3 is what the convergence test fixes, not a recorded count: the second increment is the
    // square of the geometric nonlinearity P L²/EI = 2.4e-3 times the deflection (~3e-9 of
    // 1 + |q|, above increment_tol = 1e-9), the third is at round-off.
    EXPECT_LE(its[0], 3);
  }
  // The residual sequence of a full Newton on a nonlinear load (P L²/EI = 0.1 in one step),
  // with the model's own tangent: order estimate log(r_{k+1}/r_k)/log(r_k/r_{k−1}) ≈ 2.
  // Measured 1.0e-1, 1.2, 7.4e-3, 1.3e-7, then 4.3e-12 (AVX2; 3.6e-12 with SSE2): the round-off
  // floor of the elastic forces (quadratic convergence alone would give ~4e-17), which depends on
  // the instruction set.
  // So the iteration stops 10x below the solvers' residual_tol = 1e-8 (not at 1e-11, 2.3x above
  // that floor), and the order is estimated from residuals above it only (the floor's own
  // "order", 0.94, is not Newton's).
  const double kConverged = 0.1 * StaticOptions().newton.residual_tol;
  auto m = MakeBeam(8);
  AddTipForce(m.get(), Vec3(0, 0, -0.1 * kE * kI / (kL * kL)));
  m->Finalize();
  m->SetLoadFactor(1.0);
  Eigen::VectorXd q, v, a;
  m->GetState(&q, &v, &a);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(q.size()), mu = Eigen::VectorXd::Zero(0);
  std::vector<double> res;
  for (int it = 0; it < 8; ++it) {
    Eigen::VectorXd r, phi;
    ale::SparseMatrix A;
    double scale = 0;
    m->Evaluate(0.0, q, zero, zero, mu, 0.0, 0.0, 1.0, &r, &phi, &A, &scale);
    res.push_back(r.norm() / scale);
    if (res.back() < kConverged) break;
    Eigen::SparseLU<ale::SparseMatrix> lu;
    lu.compute(A);
    ASSERT_EQ(lu.info(), Eigen::Success);
    q -= lu.solve(r);
  }
  std::printf("Newton residuals (relative):");
  for (double x : res) std::printf(" %.2e", x);
  std::printf("\n");
  double best_order = 0;
  for (size_t k = 2; k < res.size(); ++k) {
    if (res[k] < kConverged) break;  // at or near the round-off floor
    const double p = std::log(res[k] / res[k - 1]) / std::log(res[k - 1] / res[k - 2]);
    std::printf("  order estimate at iteration %zu: %.2f\n", k, p);
    best_order = std::max(best_order, p);
  }
  EXPECT_GT(best_order, 1.7);
  EXPECT_LT(res.back(), kConverged);
  // (This was EXPECT_LE(res.size(), 8u), which the loop bound makes always true.) Quadratic
  // convergence from the measured sequence takes 4 solves; the residuals above the floor are
  // fixed by the mathematics, so at most one more solve, i.e. 6 evaluations.
  EXPECT_LE(res.size(), 6u);
}

}  // namespace

TEST(Statics, MixedStressNewtonReachesTheSameEquilibriumInFewerIterations) {
  // A pure end moment rolls the beam into a full circle (θ = M L / EI = 2π), the helix's
  // difficulty in small: linear increments of rotating elements stretch the stiff axial
  // direction, and the standard tangent takes that stretch's huge axial force into its
  // geometric stiffness. The mixed-stress tangent (Magisano et al. 2017) does not; the
  // residual, hence the equilibrium, is the same. Modified Newton (reuse_tangent) must also
  // reach it.
  const double M = 2 * M_PI * kE * kI / kL;
  struct Run {
    StaticResult r;
    Eigen::VectorXd q;
  };
  const auto run = [&](bool mixed, int reuse) {
    auto m = MakeBeam(8);
    FreeRootAxialSlopes(m.get());
    auto plate = ale::RigidPlate::Attach(m.get(), 0, m->mesh(0).num_layers() - 1);
    m->AddLoad(std::make_unique<ale::PlateMoment>(plate->directors_index(), Vec3(0, M, 0)));
    m->AddConstraint(std::move(plate));
    m->Finalize();
    StaticOptions so;
    so.load_steps = 8;
    so.newton.mixed_tangent = mixed;
    so.newton.reuse_tangent = reuse;
    Run out{SolveStatic(*m, so), m->q()};
    std::printf("  %-8s reuse %d: converged %d, %d steps, %d cuts, %ld Newton iterations, tip (%.6f, %.6f)\n",
                mixed ? "mixed" : "standard", reuse, out.r.converged, out.r.steps, out.r.cuts,
                out.r.newton_iterations, TipPosition(*m).x(), TipPosition(*m).z());
    return out;
  };
  // measured: standard 96 iterations, mixed 62, modified Newton 437 (its iterations are chord
  // steps; the mixed tangent applies to full Newton only)
  const Run standard = run(false, 1), mixed = run(true, 1), modified = run(false, 3);
  ASSERT_TRUE(standard.r.converged) << standard.r.message;
  ASSERT_TRUE(mixed.r.converged) << mixed.r.message;
  ASSERT_TRUE(modified.r.converged) << modified.r.message;
  EXPECT_LT((mixed.q - standard.q).lpNorm<Eigen::Infinity>(), 1e-8 * kL);
  EXPECT_LT((modified.q - standard.q).lpNorm<Eigen::Infinity>(), 1e-8 * kL);
  EXPECT_LT(mixed.r.newton_iterations, standard.r.newton_iterations);
}

namespace {

// r(q) = q + q³ − g(λ) per unknown, with g chosen so that the equilibrium path is the
// polynomial q_i(λ) = s_i (λ + λ²): a nonlinear system whose path a predictor of order ≥ 2
// extrapolates exactly (to round-off), while the secant does not.
class PolynomialPath : public ale::DaeSystem {
 public:
  explicit PolynomialPath(int n) : q_(Eigen::VectorXd::Zero(n)), s_(Eigen::VectorXd::LinSpaced(n, 1.0, 2.0)) {}
  int num_unknowns() const override { return static_cast<int>(q_.size()); }
  int num_multipliers() const override { return 0; }
  void Evaluate(double, const Eigen::VectorXd& q, const Eigen::VectorXd&, const Eigen::VectorXd&,
                const Eigen::VectorXd&, double, double, double cK, Eigen::VectorXd* r, Eigen::VectorXd* phi,
                ale::SparseMatrix* A, double* scale) override {
    const Eigen::VectorXd p = s_ * (lambda_ + lambda_ * lambda_);
    const Eigen::VectorXd g = p + p.cwiseProduct(p).cwiseProduct(p);
    *r = q + q.cwiseProduct(q).cwiseProduct(q) - g;
    phi->resize(0);
    if (A) {
      A->resize(q.size(), q.size());
      std::vector<Eigen::Triplet<double>> t;
      for (int i = 0; i < q.size(); ++i) t.emplace_back(i, i, cK * (1.0 + 3.0 * q[i] * q[i]));
      A->setFromTriplets(t.begin(), t.end());
    }
    if (scale) *scale = g.norm() + 1.0;
  }
  int pattern_version() const override { return 0; }
  void GetState(Eigen::VectorXd* q, Eigen::VectorXd* v, Eigen::VectorXd* a) const override {
    *q = q_;
    *v = Eigen::VectorXd::Zero(q_.size());
    *a = *v;
  }
  void SetState(double, const Eigen::VectorXd& q, const Eigen::VectorXd&, const Eigen::VectorXd&) override { q_ = q; }
  void SetLoadFactor(double f) override { lambda_ = f; }
  Eigen::VectorXd Exact(double l) const { return s_ * (l + l * l); }

 private:
  Eigen::VectorXd q_, s_;
  double lambda_ = 0.0;
};

}  // namespace

TEST(Statics, PolynomialPredictorExtrapolatesAPolynomialPathExactly) {
  // From the third increment on, the quadratic and cubic predictors land on the equilibrium
  // (Newton accepts the predicted state without an iteration); the secant needs iterations at
  // every increment. All reach the same equilibrium at λ = 1.
  for (int order : {1, 2, 3}) {
    PolynomialPath sys(5);
    StaticOptions so;
    so.load_steps = 8;
    so.predictor_order = order;
    std::vector<int> its;
    so.on_step = [&](double, int it) { its.push_back(it); };
    const StaticResult r = SolveStatic(sys, so);
    ASSERT_TRUE(r.converged) << r.message;
    Eigen::VectorXd q, v, a;
    sys.GetState(&q, &v, &a);
    std::printf("  predictor order %d: iterations per increment", order);
    for (int it : its) std::printf(" %d", it);
    std::printf("; |q - exact| %.1e\n", (q - sys.Exact(1.0)).lpNorm<Eigen::Infinity>());
    EXPECT_LT((q - sys.Exact(1.0)).lpNorm<Eigen::Infinity>(), 1e-9);
    ASSERT_EQ(its.size(), 8u);
    for (size_t k = 2; k < its.size(); ++k) {
      if (order == 1) EXPECT_GE(its[k], 1) << k;
      else EXPECT_EQ(its[k], 0) << k;
    }
  }
}

TEST(Statics, LooserIntermediateIncrementsReachTheSameStations) {
  // The full circle of the mixed-tangent test, 16 increments: with the tolerances of every
  // other increment loosened 1e4-fold (a station every 2nd increment), the states at the
  // stations equal those of the fully converged stepping to the Newton tolerance, and the
  // stepping takes no more iterations. Order 3 predictor in both.
  const double M = 2 * M_PI * kE * kI / kL;
  std::vector<Eigen::VectorXd> at_station[2];
  long iterations[2] = {0, 0};
  for (int loose = 0; loose < 2; ++loose) {
    auto m = MakeBeam(8);
    FreeRootAxialSlopes(m.get());
    auto plate = ale::RigidPlate::Attach(m.get(), 0, m->mesh(0).num_layers() - 1);
    m->AddLoad(std::make_unique<ale::PlateMoment>(plate->directors_index(), Vec3(0, M, 0)));
    m->AddConstraint(std::move(plate));
    m->Finalize();
    StaticOptions so;
    so.load_steps = 16;
    so.newton.mixed_tangent = true;
    so.predictor_order = 3;
    so.station_every = 2;
    so.intermediate_loosening = loose ? 1e4 : 1.0;
    int count = 0;
    so.on_step = [&](double, int) {
      if (++count % 2 == 0) at_station[loose].push_back(m->q());
    };
    const StaticResult r = SolveStatic(*m, so);
    ASSERT_TRUE(r.converged) << r.message;
    iterations[loose] = r.newton_iterations;
  }
  ASSERT_EQ(at_station[0].size(), at_station[1].size());
  double worst = 0.0;
  for (size_t k = 0; k < at_station[0].size(); ++k)
    worst = std::max(worst, (at_station[0][k] - at_station[1][k]).lpNorm<Eigen::Infinity>());
  std::printf("full circle, 16 increments: %ld iterations converging all, %ld with looser intermediate ones; "
              "stations differ by %.1e m\n", iterations[0], iterations[1], worst);
  EXPECT_LT(worst, 1e-8 * kL);
  EXPECT_LE(iterations[1], iterations[0]);
}

TEST(Statics, ContinuationOptionsAreValidated) {
  PolynomialPath sys(2);
  StaticOptions so;
  so.predictor_order = 5;
  EXPECT_THROW(SolveStatic(sys, so), ale::InvalidArgument);
  so.predictor_order = 0;
  EXPECT_THROW(SolveStatic(sys, so), ale::InvalidArgument);
  so.predictor_order = 2;
  so.intermediate_loosening = 0.5;
  EXPECT_THROW(SolveStatic(sys, so), ale::InvalidArgument);
  so.intermediate_loosening = 10;
  so.station_every = 0;
  EXPECT_THROW(SolveStatic(sys, so), ale::InvalidArgument);
}
