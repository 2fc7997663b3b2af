// Exit (hub) frames (exit_frame.hpp): a body's boundary layer held by a moving frame while
// material flows through it. References are physics or independent computations: central
// differences of the prescribed values, the exact steady flow of an unstrained beam seen from a
// uniformly translating frame (Galilean invariance), the rotating-bar stretch of 1D elasticity,
// and the mass of the material outside the hub.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "ale/errors.hpp"
#include "ale/exit_frame.hpp"
#include "ale/generalized_alpha.hpp"
#include "ale/model.hpp"

namespace {

using ale::CoordinateKind;
using ale::ExitFrame;
using ale::FrameState;
using ale::Mat3;
using ale::Model;
using ale::Vec3;

Mat3 Rz(double th) { return Eigen::AngleAxisd(th, Vec3::UnitZ()).toRotationMatrix(); }
Mat3 Rx(double th) { return Eigen::AngleAxisd(th, Vec3::UnitX()).toRotationMatrix(); }

// A translating and tumbling frame, R = Rz(θ1) Rx(θ2), with its derivatives worked out by hand:
// ω = θ̇1 e_z + θ̇2 Rz e_x, α = θ̈1 e_z + θ̈2 Rz e_x + θ̇1 θ̇2 e_z × (Rz e_x).
FrameState Tumbling(double t) {
  const double t1 = 1.3 * t + 0.2 * t * t, w1 = 1.3 + 0.4 * t, a1 = 0.4;
  const double t2 = 0.5 * std::sin(3 * t), w2 = 1.5 * std::cos(3 * t), a2 = -4.5 * std::sin(3 * t);
  FrameState s;
  s.p = Vec3(0.3 * std::sin(2 * t), 0.1 * t * t, -0.2 * std::cos(t));
  s.v = Vec3(0.6 * std::cos(2 * t), 0.2 * t, 0.2 * std::sin(t));
  s.a = Vec3(-1.2 * std::sin(2 * t), 0.2, 0.2 * std::cos(t));
  s.R = Rz(t1) * Rx(t2);
  const Vec3 ex = Rz(t1) * Vec3::UnitX();
  s.omega = w1 * Vec3::UnitZ() + w2 * ex;
  s.alpha = a1 * Vec3::UnitZ() + a2 * ex + w1 * w2 * Vec3::UnitZ().cross(ex);
  return s;
}

// A beam of square section along +X from the hub layer 0 at x = 0 (h grows toward the tip).
struct BeamSpec {
  double L = 1.0, W = 0.02, H = 0.02;
  int elements = 2;
  ale::Material mat{2.1e11, 0.0, 7850.0};
};

std::unique_ptr<Model> MakeBeam(const BeamSpec& b) {
  auto m = std::make_unique<Model>();
  ale::BoxMeshSpec ms;
  ms.length = b.L;
  ms.width = b.W;
  ms.height = b.H;
  ms.elements = b.elements;
  ms.placement.R.col(0) = Vec3::UnitY();
  ms.placement.R.col(1) = Vec3::UnitZ();
  ms.placement.R.col(2) = Vec3::UnitX();
  ale::BodyOptions bo;
  bo.material = b.mat;
  m->AddBody(ms, bo);
  return m;
}

// Velocities of a rigid motion (translation V, rotation ω about the origin) plus a flow of
// speed u along +X: ṙ = V + u e_X + ω × r, slopes ω × r,k, on every coordinate the held layer
// does not prescribe (its axial slopes r,h are free and rotate with the body too).
void SetRigidVelocity(Model* m, const Vec3& V, const Vec3& omega, double u, int held_layer) {
  const ale::BoxMesh& mesh = m->mesh(0);
  for (int l = 0; l < mesh.num_layers(); ++l)
    for (int n : mesh.LayerNodes(l))
      for (int k = (l == held_layer ? 3 : 0); k < 4; ++k) {
        const int c = mesh.node_coordinate(n, 3 * k);
        const Vec3 w = omega.cross(Vec3(m->q().segment<3>(c)));
        m->upd_v().segment<3>(c) = k == 0 ? Vec3(V + u * Vec3::UnitX() + w) : w;
      }
}

TEST(ExitFrame, FrameDerivativesMatchCentralDifferences) {
  const ExitFrame spin = ExitFrame::Rotating(Vec3(0.1, -0.2, 0.3), Vec3(1, 2, 2), 3.0, 1.0, Vec3(0.5, 0, 0), Rx(0.4));
  const ExitFrame user = ExitFrame::FromCallback(Tumbling);
  const ExitFrame still = ExitFrame::Constant(Vec3(1, 2, 3), Rz(0.7));
  double worst = 0.0;
  for (double t : {0.05, 0.35, 0.7, 0.999, 1.5})
    for (const ExitFrame* f : {&spin, &user, &still}) worst = std::max(worst, ale::CheckExitFrameDerivatives(*f, t, 1e-5));
  std::printf("frame derivatives vs central differences (dt = 1e-5): worst %.2e\n", worst);
  EXPECT_LT(worst, 1e-8);  // O(dt²) = 1e-10 times third derivatives of order 10

  // Spin-up law: ω(T) = Ω, and the rotation angle equals ∫ω dt (Simpson, independent of the law's
  // closed-form angle); after T the rate is Ω.
  const double Omega = 3.0, T = 1.0;
  const ExitFrame s0 = ExitFrame::Rotating(Vec3::Zero(), Vec3::UnitZ(), Omega, T);
  EXPECT_NEAR(s0.At(T).omega.z(), Omega, 1e-14);
  EXPECT_NEAR(s0.At(0.0).omega.norm(), 0.0, 1e-14);
  EXPECT_NEAR(s0.At(0.0).alpha.norm(), 0.0, 1e-14);
  EXPECT_NEAR(s0.At(2.0).omega.z(), Omega, 1e-14);
  for (double t : {0.3, 1.0, 1.7}) {
    const int n = 2000;
    double integral = 0.0;
    for (int k = 0; k <= n; ++k) {
      const double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
      integral += w * s0.At(t * k / n).omega.z();
    }
    integral *= t / n / 3.0;
    const Mat3 R = s0.At(t).R;
    const double angle = std::atan2(R(1, 0), R(0, 0));
    EXPECT_NEAR(std::remainder(angle - integral, 2 * M_PI), 0.0, 1e-10) << "t = " << t;
  }
}

TEST(ExitFrame, HeldLayerPrescriptionsMatchCentralDifferences) {
  BeamSpec b;
  b.elements = 2;
  auto m = MakeBeam(b);
  const ale::BoxMesh& mesh = m->mesh(0);
  const int layer = 0;
  const double t_setup = 0.3;
  const Eigen::VectorXd q0 = m->q();
  ale::HoldLayerInFrame(*m, 0, layer, ExitFrame::FromCallback(Tumbling), t_setup);
  // Kinds: positions and in-face slopes prescribed, axial slopes and h untouched.
  for (int n : mesh.LayerNodes(layer)) {
    for (int k = 0; k < 9; ++k) EXPECT_EQ(m->kind(mesh.node_coordinate(n, k)), CoordinateKind::kPrescribed);
    for (int k = 9; k < 12; ++k) EXPECT_EQ(m->kind(mesh.node_coordinate(n, k)), CoordinateKind::kFree);
  }
  EXPECT_EQ(m->kind(mesh.layer_coordinate(layer)), CoordinateKind::kFixed);
  // No jump at set-up: at t_setup the prescription is q = p0 + R0 (R0ᵀ (q0 − p0)) (slopes
  // R0 R0ᵀ g), exact up to round-off: two 3 x 3 products (≤ 3 roundings per component each) and
  // R0's own departure from orthonormality (a product of two rotations, a few ε), i.e. ~6 ε
  // relative to the layer's largest entry (the unit slopes). Bound 16 ε |q0|∞; measured 1 ulp
  // (2.2e-16) with AVX2 and 2.8e-17 with SSE2. (It was 1e-15 = 4.5 ε, below that round-off.) A
  // wrong frame convention at set-up jumps by the layer's size or rotation, ≥ 1e-3.
  m->ApplyPrescriptions(t_setup);
  const double setup_jump = (m->q() - q0).cwiseAbs().maxCoeff();
  EXPECT_LE(setup_jump, 16 * std::numeric_limits<double>::epsilon() * std::max(1.0, q0.lpNorm<Eigen::Infinity>()));
  // The layer follows the frame rigidly: distances between its nodes and slope lengths keep.
  const auto nodes = mesh.LayerNodes(layer);
  const double d01 = (q0.segment<3>(mesh.node_coordinate(nodes[0], 0)) - q0.segment<3>(mesh.node_coordinate(nodes[3], 0))).norm();
  m->ApplyPrescriptions(1.7);
  const double d01_t = (m->q().segment<3>(mesh.node_coordinate(nodes[0], 0)) -
                        m->q().segment<3>(mesh.node_coordinate(nodes[3], 0))).norm();
  EXPECT_NEAR(d01_t, d01, 1e-14);
  // Derivatives against central differences of the prescribed values.
  const double dt = 1e-5;
  double worst_v = 0.0, worst_a = 0.0;
  for (double t : {0.0, 0.3, 0.8, 1.9}) {
    m->ApplyPrescriptions(t - dt);
    const Eigen::VectorXd qm = m->q(), vm = m->v();
    m->ApplyPrescriptions(t + dt);
    const Eigen::VectorXd qp = m->q(), vp = m->v();
    m->ApplyPrescriptions(t);
    for (int n : nodes)
      for (int k = 0; k < 9; ++k) {
        const int c = mesh.node_coordinate(n, k);
        worst_v = std::max(worst_v, std::abs((qp[c] - qm[c]) / (2 * dt) - m->v()[c]));
        worst_a = std::max(worst_a, std::abs((vp[c] - vm[c]) / (2 * dt) - m->a()[c]));
      }
  }
  std::printf("held layer: max |ṙ − FD| %.2e, max |r̈ − FD| %.2e\n", worst_v, worst_a);
  EXPECT_LT(worst_v, 1e-8);
  EXPECT_LT(worst_a, 1e-8);
}

TEST(ExitFrame, InvalidInputsAreRejectedWithTheValue) {
  BeamSpec b;
  auto m = MakeBeam(b);
  const auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const ale::InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  const ExitFrame still = ExitFrame::Constant();
  EXPECT_NE(message([&] { ale::HoldLayerInFrame(*m, 3, 0, still); }).find("body = 3"), std::string::npos);
  EXPECT_NE(message([&] { ale::HoldLayerInFrame(*m, 0, 7, still); }).find("layer = 7"), std::string::npos);
  EXPECT_NE(message([&] { ale::HoldLayerInFrame(*m, 0, -1, still); }).find("layer = -1"), std::string::npos);
  Mat3 S = Mat3::Identity();
  S(2, 2) = 1.1;
  EXPECT_NE(message([&] { ExitFrame::Constant(Vec3::Zero(), S); }).find("not orthonormal"), std::string::npos);
  EXPECT_NE(message([&] { ExitFrame::Constant(Vec3::Zero(), -Mat3::Identity()); }).find("det R = -1"),
            std::string::npos);
  EXPECT_NE(message([&] { ExitFrame::Rotating(Vec3::Zero(), Vec3::Zero(), 1.0); }).find("|axis| = 0"),
            std::string::npos);
  EXPECT_NE(message([&] { ExitFrame::Rotating(Vec3::Zero(), Vec3::UnitZ(), 1.0, -2.0); }).find("spin_up_time = -2"),
            std::string::npos);
  // A user frame whose R(t) drifts off orthonormality is caught when evaluated, naming t.
  const ExitFrame bad = ExitFrame::FromCallback([](double t) {
    FrameState s;
    s.R *= 1.0 + t;
    return s;
  });
  EXPECT_NO_THROW(bad.At(0.0));
  const std::string msg = message([&] { bad.At(0.5); });
  EXPECT_NE(msg.find("t = 0.5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not orthonormal"), std::string::npos) << msg;
  EXPECT_NE(message([&] { ale::HoldLayerInFrame(*m, 0, 0, bad, 0.5); }).find("not orthonormal"), std::string::npos);
}

// A seed-4.3 beam (h from the hub layer 0 at x = 0 to the tip) sliding out of a hub translating
// at constant velocity V at speed u: hub layer held in the translating frame, its h prescribed
// h0 − u t, every other layer a material layer moving at V + u e_X.
struct Sliding {
  std::unique_ptr<Model> m;
  int hub_h = -1;
  double h_tip = 0.0;
};
BeamSpec SeedSection() {
  BeamSpec b;
  b.L = 1.8, b.W = 0.154, b.H = 0.00952, b.elements = 3;
  b.mat = {6.8335e10, 0.3, 2738.6};
  return b;
}
Sliding MakeSliding(const BeamSpec& b, const ExitFrame& hub, const Vec3& V, const Vec3& omega, double u) {
  Sliding s;
  s.m = MakeBeam(b);
  const ale::BoxMesh& mesh = s.m->mesh(0);
  ale::HoldLayerInFrame(*s.m, 0, 0, hub);
  s.hub_h = mesh.layer_coordinate(0);
  s.h_tip = s.m->q()[mesh.layer_coordinate(mesh.num_layers() - 1)];
  const double h0 = s.m->q()[s.hub_h];
  s.m->Prescribe(s.hub_h, [h0, u](double t, double* q, double* v, double* a) { *q = h0 - u * t, *v = -u, *a = 0.0; });
  SetRigidVelocity(s.m.get(), V, omega, u, 0);
  s.m->Finalize();
  return s;
}
// Residual of the equations of motion at the current state with q̈ = 0: the force the beam would
// need to keep moving without acceleration (all of it spurious for the exact steady flow).
Eigen::VectorXd ResidualAtZeroAcceleration(Model& m, double t) {
  Eigen::VectorXd q, v, a, r, phi;
  m.GetState(&q, &v, &a);
  m.Evaluate(t, q, v, Eigen::VectorXd::Zero(q.size()), Eigen::VectorXd::Zero(m.num_multipliers()), 1, 0, 0, &r, &phi,
             nullptr, nullptr);
  return r;
}

// Galilean invariance: the unstrained straight beam sliding out of a hub at speed u, seen from a
// hub translating at constant velocity V (oblique to the beam), is the same steady flow plus the
// uniform velocity V: no strain, tip at V t + L(t) e_X, material velocity V + u e_X, and no
// spurious force: the residual at q̈ = 0 is the fixed hub's (V = 0) to round-off, and both are at
// the elastic round-off floor (~1e-12 E A, model.cpp). (q̈ itself is not a good measure: the
// in-face slopes carry a tiny inertia, ρ A L H²/12, and turn that round-off into 0.06 1/s².)
// The force bound is therefore 10x that documented floor, not the floor itself: the floor is the
// round-off of the elastic kernels (force noise ∝ E ε), which depends on their vectorisation
// (measured 2.1e-13 E A with AVX2, 2.5e-13 E A with SSE2; the bound was 1e-12 E A, 4.8x above
// it). A transport or frame term that is wrong or missing leaves at least ρ A |V| u = 0.24 N
// (ρ A |V|² = 1.4 N), more than 20x the new bound of 1e-11 E A = 1e-3 N.
TEST(ExitFrame, TranslatingExitIsGalileanInvariant) {
  const BeamSpec b = SeedSection();
  const double u = 0.1, dt = 0.01, t_end = 1.0, EA = b.mat.E * b.W * b.H;
  const Vec3 V(0.3, -0.2, 0.5);
  const ExitFrame translating = ExitFrame::FromCallback([V](double t) {
    FrameState s;
    s.p = V * t;
    s.v = V;
    return s;
  });
  Sliding moving = MakeSliding(b, translating, V, Vec3::Zero(), u);
  Sliding fixed = MakeSliding(b, ExitFrame::Constant(), Vec3::Zero(), Vec3::Zero(), u);
  Model& m = *moving.m;
  const ale::BoxMesh& mesh = m.mesh(0);
  const double r_invariance = (ResidualAtZeroAcceleration(m, 0.0) - ResidualAtZeroAcceleration(*fixed.m, 0.0)).cwiseAbs().maxCoeff();
  ale::GeneralizedAlphaOptions go;
  go.rho_inf = 0.9;
  ale::GeneralizedAlpha ga(m, go);
  ga.Initialize(0.0);
  const auto t0 = std::chrono::steady_clock::now();
  double max_strain = 0.0, max_tip = 0.0, max_force = 0.0, max_verr = 0.0;
  const int steps = static_cast<int>(std::lround(t_end / dt));
  for (int k = 0; k <= steps; ++k) {
    if (k > 0) {
      const ale::StepReport r = ga.Step(dt);
      ASSERT_TRUE(r.ok) << r.message;
    }
    const double t = ga.time(), L = b.L + u * t;
    max_strain = std::max(max_strain, m.CalcEnergies().strain);
    const Vec3 tip = m.Position(0, Vec3(0.5 * b.W, 0.5 * b.H, moving.h_tip));
    max_tip = std::max(max_tip, (tip - V * t - L * Vec3::UnitX()).norm());
    max_force = std::max(max_force, ResidualAtZeroAcceleration(m, t).cwiseAbs().maxCoeff());
    const double hh = m.q()[moving.hub_h];
    for (double frac : {0.05, 0.5}) {  // material velocity in the growing boundary element
      const double h = hh + frac * (m.q()[mesh.layer_coordinate(1)] - hh);
      max_verr = std::max(max_verr, (m.Velocity(0, Vec3(0.5 * b.W, 0.5 * b.H, h)) - V - u * Vec3::UnitX()).norm());
    }
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("translating exit V = (0.3, -0.2, 0.5) m/s, %d steps in %.2f s: max strain energy %.2e J, "
              "max tip error %.2e m, max |ṙ − V − u e_X| %.2e m/s, max |residual at q̈ = 0| %.2e N "
              "(E A = %.2e N), |r(V) − r(0)| at t = 0: %.2e N\n",
              steps, secs, max_strain, max_tip, max_verr, max_force, EA, r_invariance);
  // Same bounds as the fixed hub (test_ale_sliding): round-off relative to the flow.
  EXPECT_LT(max_strain, 1e-12);
  EXPECT_LT(max_tip, 1e-10);
  EXPECT_LT(max_verr, 1e-7);
  EXPECT_LT(max_force, 1e-11 * EA);  // 10x the elastic round-off floor (see above)
  EXPECT_LT(r_invariance, 1e-14 * EA);
}

// A bar clamped in a hub rotating at constant ω about Z (normal to the bar), no gravity, no
// deployment, starting unstretched from the rigid rotation v = ω × r. 1D elasticity of the
// rotating bar: N(x) = ρAω²(L² − x²)/2, so u(x) = ρω²(3L²x − x³)/(6E): tip stretch ρω²L³/(3E),
// midpoint u(L/2) = 11 ρω²L³/(48 E). ν = 0 makes the 3D solid's uniaxial stress state exactly
// the 1D bar's (no lateral contraction for the clamp to restrain), and u is cubic in x, which
// the cubic axial interpolation reproduces, so two elements suffice. The start excites the first
// axial mode (period 4L/c = 0.77 ms) with the static stretch as amplitude; generalized-α with
// ρ∞ = 0 and dt = 0.5 ms (ω_axial dt ≈ 4) annihilates it within a few steps. ω = 10 rad/s is
// well below the first in-plane bending frequency (≈ 105 rad/s): the Coriolis force of the axial
// transient then excites an in-plane bending wobble of only ~5e-6 m (∝ ω³ dt, measured; at
// ω = 100 rad/s it is 5 mm and its y²/2L shortens the radius by 10 % of the stretch).
// Tolerance 5e-3: the small-strain result neglects the stretch's own centrifugal load and the
// Green-strain term (relative O(ε_root) = 2e-6), the time discretisation of the centripetal
// acceleration is O((ω dt)²/12) = 2e-6, and the axial transient leaves ~1.2e-4 (measured); a
// wrong or missing term of the held layer's motion changes the stretch by order one.
TEST(ExitFrame, RotatingClampReachesCentrifugalStretch) {
  BeamSpec b;  // L = 1 m, 20 mm square steel bar, ν = 0
  const double omega = 10.0, dt = 5e-4, t_end = 0.1;
  auto m = MakeBeam(b);
  const ale::BoxMesh& mesh = m->mesh(0);
  ale::HoldLayerInFrame(*m, 0, 0, ExitFrame::Rotating(Vec3::Zero(), Vec3::UnitZ(), omega));
  SetRigidVelocity(m.get(), Vec3::Zero(), omega * Vec3::UnitZ(), 0.0, 0);
  m->Finalize();
  ale::GeneralizedAlphaOptions go;
  go.rho_inf = 0.0;
  ale::GeneralizedAlpha ga(*m, go);
  ga.Initialize(0.0);
  const double rho = b.mat.rho, E = b.mat.E, L = b.L;
  const double tip_ref = rho * omega * omega * L * L * L / (3 * E);
  const double mid_ref = 11.0 * rho * omega * omega * L * L * L / (48 * E);
  const double h_tip = m->q()[mesh.layer_coordinate(mesh.num_layers() - 1)];
  const auto t0 = std::chrono::steady_clock::now();
  const int steps = static_cast<int>(std::lround(t_end / dt));
  double tip_err = 0.0, mid_err = 0.0, max_lag = 0.0;
  for (int k = 1; k <= steps; ++k) {
    const ale::StepReport r = ga.Step(dt);
    ASSERT_TRUE(r.ok) << r.message;
    // In the hub frame (x along the hub's current X axis).
    const Mat3 Rt = Rz(omega * ga.time());
    const Vec3 tip = Rt.transpose() * m->Position(0, Vec3(0.5 * b.W, 0.5 * b.H, h_tip));
    const Vec3 mid = Rt.transpose() * m->Position(0, Vec3(0.5 * b.W, 0.5 * b.H, 0.5 * h_tip));
    max_lag = std::max(max_lag, std::abs(tip.y()));
    if (ga.time() < 0.02) continue;  // let the axial transient die out (≈ 26 axial periods)
    tip_err = std::max(tip_err, std::abs((tip.x() - L) - tip_ref) / tip_ref);
    mid_err = std::max(mid_err, std::abs((mid.x() - 0.5 * L) - mid_ref) / mid_ref);
  }
  EXPECT_EQ(m->last_ale_elements(), 0) << "no material flow: the fixed-length fast path";
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("rotating clamp ω = %g rad/s, %d steps in %.2f s: tip stretch ref %.4e m, max rel. error %.2e; "
              "midpoint ref %.4e m, max rel. error %.2e; max in-plane tip offset %.2e m\n",
              omega, steps, secs, tip_ref, tip_err, mid_ref, mid_err, max_lag);
  EXPECT_LT(tip_err, 5e-3);
  EXPECT_LT(mid_err, 5e-3);
  EXPECT_LT(max_lag, 5e-5);  // measured 5.3e-6 m: the Coriolis wobble above, not a lag of the hold
}

// A beam deploying at speed u through an exit rotating at ω about Z: the mass of the body (the
// material outside the hub) equals ρ A L(t), L(t) = L0 + u t, at every step, and the held layer
// stays on the frame.
TEST(ExitFrame, RotatingExitKeepsMassOutsideEqualToRhoALength) {
  const BeamSpec b = SeedSection();
  const double u = 0.1, omega = 0.5, dt = 0.01, t_end = 0.5;
  Sliding s = MakeSliding(b, ExitFrame::Rotating(Vec3::Zero(), Vec3::UnitZ(), omega), Vec3::Zero(),
                          omega * Vec3::UnitZ(), u);
  Model* m = s.m.get();
  const ale::BoxMesh& mesh = m->mesh(0);
  ale::GeneralizedAlphaOptions go;
  ale::GeneralizedAlpha ga(*m, go);
  ga.Initialize(0.0);
  const double A = b.W * b.H;
  const Vec3 s_node = m->q().segment<3>(mesh.node_coordinate(mesh.LayerNodes(0)[2], 0));
  double max_mass = 0.0, max_hold = 0.0;
  const int steps = static_cast<int>(std::lround(t_end / dt));
  for (int k = 1; k <= steps; ++k) {
    const ale::StepReport r = ga.Step(dt);
    ASSERT_TRUE(r.ok) << r.message;
    const double t = ga.time(), L = b.L + u * t;
    max_mass = std::max(max_mass, std::abs(m->BodyMass(0) - b.mat.rho * A * L) / (b.mat.rho * A * L));
    max_hold = std::max(max_hold, (Vec3(m->q().segment<3>(mesh.node_coordinate(mesh.LayerNodes(0)[2], 0))) -
                                   Rz(omega * t) * s_node).norm());
  }
  std::printf("rotating exit ω = %g rad/s deploying at %g m/s: max rel. mass error %.1e, held node off frame %.1e m\n",
              omega, u, max_mass, max_hold);
  EXPECT_LT(max_mass, 1e-13);
  EXPECT_LT(max_hold, 1e-14);
  EXPECT_GT(m->last_ale_elements(), 0);
}

}  // namespace
