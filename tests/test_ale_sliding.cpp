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

std::unique_ptr<Sliding> MakeSliding(int elements, double speed, double rho_inf) {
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
  (void)rho_inf;
  return s;
}

TEST(AleSliding, StraightBeamSlidingOutOfHubStaysUnstrained) {
  const double v = 0.1, dt = 0.01, t_end = 3.0;
  auto s = MakeSliding(3, v, 0.9);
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

}  // namespace
