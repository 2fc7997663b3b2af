// A straight, unloaded beam sliding out of a hub at constant speed (issue 4's first check of
// the ALE machinery in a model): the exact motion is a steady, unstrained flow of material at
// speed v along the beam's axis. The hub layer's nodes are held fixed in space while its
// material coordinate is prescribed, h_hub(t) = h_hub(0) − v t, so the boundary element grows;
// every other layer is a material layer (fixed h) moving with the material. Because the
// interpolation reproduces the exact (linear in h) field at every t, the discrete solution must
// be exact: no strain, no acceleration, nodes moving at v. That exercises the variable mass
// matrix, its h rows and columns, F^a and their Jacobians inside the generalized-α solve.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "ale/generalized_alpha.hpp"
#include "ale/loads.hpp"
#include "ale/model.hpp"

namespace {

using ale::CoordinateKind;
using ale::Model;
using ale::Vec3;

constexpr double kL0 = 1.8, kW = 0.154, kH = 0.00952;  // seed example 4.3 section
constexpr double kRho = 2738.6, kE = 6.8335e10, kNu = 0.3;

struct Sliding {
  Model m;
  int hub_h = -1;
};

std::unique_ptr<Sliding> MakeSliding(int elements, double speed) {
  auto s = std::make_unique<Sliding>();
  ale::BoxMeshSpec ms;
  ms.length = kL0;
  ms.width = kW;
  ms.height = kH;
  ms.elements = elements;
  ms.placement.R.col(0) = Vec3::UnitY();
  ms.placement.R.col(1) = Vec3::UnitZ();
  ms.placement.R.col(2) = Vec3::UnitX();
  ale::BodyOptions bo;
  bo.material = {kE, kNu, kRho};
  s->m.AddBody(ms, bo);
  const ale::BoxMesh& mesh = s->m.mesh(0);
  // Hub (exit) layer: all 12 coordinates of its nodes held, material coordinate prescribed.
  for (int n : mesh.LayerNodes(0))
    for (int k = 0; k < 12; ++k) s->m.SetKind(mesh.node_coordinate(n, k), CoordinateKind::kFixed);
  s->hub_h = mesh.layer_coordinate(0);
  const double h0 = s->m.q()[s->hub_h];
  s->m.Prescribe(s->hub_h, [h0, speed](double t, double* q, double* v, double* a) {
    *q = h0 - speed * t;
    *v = -speed;
    *a = 0.0;
  });
  // Material layers move with the material: nodal velocities v e_X.
  for (int l = 1; l < mesh.num_layers(); ++l)
    for (int n : mesh.LayerNodes(l)) s->m.upd_v()[mesh.node_coordinate(n, 0)] = speed;
  s->m.Finalize();
  return s;
}

TEST(AleSliding, StraightBeamSlidingOutOfHubStaysUnstrained) {
  const double v = 0.1, dt = 0.01, t_end = 3.0;
  auto s = MakeSliding(3, v);
  Model& m = s->m;
  ale::GeneralizedAlphaOptions go;
  go.rho_inf = 0.9;
  ale::GeneralizedAlpha ga(m, go);
  ga.Initialize(0.0);
  EXPECT_GT(m.num_unknowns(), 0);
  double max_strain = 0.0, max_transverse = 0.0, max_x_err = 0.0, max_mass_err = 0.0, max_verr = 0.0;  // velocity error
  const double A = kW * kH;
  const int steps = static_cast<int>(std::lround(t_end / dt));
  for (int k = 1; k <= steps; ++k) {
    const ale::StepReport r = ga.Step(dt);
    ASSERT_TRUE(r.ok) << r.message;
    const double t = ga.time();
    const double L = kL0 + v * t;  // length outside the hub
    const ale::Energies e = m.CalcEnergies();
    max_strain = std::max(max_strain, e.strain);
    const Vec3 tip = m.Position(0, Vec3(0.5 * kW, 0.5 * kH, m.q()[m.mesh(0).layer_coordinate(m.mesh(0).num_layers() - 1)]));
    max_x_err = std::max(max_x_err, std::abs(tip.x() - L));
    max_transverse = std::max(max_transverse, std::max(std::abs(tip.y()), std::abs(tip.z())));
    max_mass_err = std::max(max_mass_err, std::abs(m.BodyMass(0) - kRho * A * L) / (kRho * A * L));
    // Material velocity (ṙ = S ė + S,h e ḣ) in the growing boundary element and at the tip: v e_X.
    const double h_hub = m.q()[s->hub_h];
    for (double frac : {0.05, 0.5}) {
      const double h = h_hub + frac * (m.q()[m.mesh(0).layer_coordinate(1)] - h_hub);
      max_verr = std::max(max_verr, (m.Velocity(0, Vec3(0.5 * kW, 0.5 * kH, h)) - Vec3(v, 0, 0)).norm());
    }
  }
  std::printf("sliding beam over %g s: max strain energy %.3e J, max |x_tip − L(t)| %.3e m, "
              "max transverse %.3e m, max |ṙ − v e_X| in the boundary element %.3e m/s, mass error %.1e\n",
              t_end, max_strain, max_x_err, max_transverse, max_verr, max_mass_err);
  // Reference: the exact motion (no strain, x_tip = L0 + v t, no acceleration). The kinetic
  // energy scale is ½ ρ A L v² ≈ 0.02 J; tolerances are round-off level relative to it.
  EXPECT_LT(max_strain, 1e-12);
  EXPECT_LT(max_x_err, 1e-10);
  EXPECT_LT(max_transverse, 1e-12);
  EXPECT_LT(max_verr, 1e-7);  // measured 1.5e-9 m/s (v = 0.1 m/s)
  EXPECT_LT(max_mass_err, 1e-13);  // mass outside the hub equals ρ·A·L(t)
  EXPECT_GT(m.last_ale_elements(), 0) << "the boundary element must take the ALE path";
}

// A strip pulled out of a frictionless guide by an axial force F at its tip, with the
// material coordinate of the guide (exit) layer FREE: its motion comes from the dynamics (the
// h row of the boundary element). Analytic result — momentum balance of the material outside
// the guide, whose inflowing mass already moves at the strip's speed u (a rigid translation of
// the material is an admissible virtual displacement of the ALE discretisation):
//   ρ A L u̇ = F,   L̇ = u,   L(0) = L0, u(0) = 0,
// integrated here independently with RK4 at 1e-4 s. The strip is stiff (EA = 1e8 N), so its
// elastic stretch (F L/EA ≈ 2e-7 m) is the model's only departure from the rigid result.
TEST(AleSliding, FreeMaterialCoordinateObeysMomentumBalance) {
  const double F = 10.0, dt = 1e-3, t_end = 0.5;
  Model m;
  ale::BoxMeshSpec ms;
  ms.length = kL0;
  ms.width = kW;
  ms.height = kH;
  ms.elements = 3;
  ms.placement.R.col(0) = Vec3::UnitY();
  ms.placement.R.col(1) = Vec3::UnitZ();
  ms.placement.R.col(2) = Vec3::UnitX();
  ale::BodyOptions bo;
  bo.material = {kE, kNu, kRho};
  m.AddBody(ms, bo);
  const ale::BoxMesh& mesh = m.mesh(0);
  for (int n : mesh.LayerNodes(0))
    for (int k = 0; k < 12; ++k) m.SetKind(mesh.node_coordinate(n, k), CoordinateKind::kFixed);
  const int hub = mesh.layer_coordinate(0);
  m.SetKind(hub, CoordinateKind::kFree);
  const double h_tip = m.q()[mesh.layer_coordinate(mesh.num_layers() - 1)];
  m.AddLoad(std::make_unique<ale::PointForce>(m, 0, Vec3(0.5 * kW, 0.5 * kH, h_tip), Vec3(F, 0, 0)));
  m.Finalize();
  ale::GeneralizedAlphaOptions go;
  go.rho_inf = 0.8;
  ale::GeneralizedAlpha ga(m, go);
  ga.Initialize(0.0);
  double L = kL0, u = 0.0, max_L = 0.0, max_u = 0.0;
  const double k = F / (kRho * kW * kH);
  const auto rhs = [k](double LL, double uu, double* dL, double* du) {
    *dL = uu;
    *du = k / LL;
  };
  const int steps = static_cast<int>(std::lround(t_end / dt));
  for (int s = 1; s <= steps; ++s) {
    const ale::StepReport r = ga.Step(dt);
    ASSERT_TRUE(r.ok) << r.message;
    for (int j = 0; j < 10; ++j) {  // RK4 reference
      const double h = dt / 10;
      double a1, b1, a2, b2, a3, b3, a4, b4;
      rhs(L, u, &a1, &b1);
      rhs(L + 0.5 * h * a1, u + 0.5 * h * b1, &a2, &b2);
      rhs(L + 0.5 * h * a2, u + 0.5 * h * b2, &a3, &b3);
      rhs(L + h * a3, u + h * b3, &a4, &b4);
      L += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
      u += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4);
    }
    const double L_model = h_tip - m.q()[hub], u_model = -m.v()[hub];
    max_L = std::max(max_L, std::abs(L_model - L) / L);
    max_u = std::max(max_u, std::abs(u_model - u));  // relative to u(t_end) below
  }
  max_u /= u;
  std::printf("free exit coordinate: L(%g s) = %.9f m (reference %.9f), max rel. error L %.2e, "
              "max |u − u_ref| / u(t_end) %.2e\n",
              t_end, h_tip - m.q()[hub], L, max_L, max_u);
  EXPECT_GT(L - kL0, 0.1) << "the strip must actually slide out";
  EXPECT_LT(max_L, 1e-5);  // measured ~4e-8 (elastic stretch + time discretisation)
  EXPECT_LT(max_u, 1e-3);  // the axial elastic waves (≈ F/√(EA ρA) = 5e-4 m/s) ride on u
}

}  // namespace
