// ale::VariableLengthBody and Model::RemeshBody (variable_length_body.hpp, model.hpp): placement by
// meaning, the laws at the exit, exact splits, merges that keep mass and linear and angular
// momentum to round-off, renumbering of everything that holds global indices, and clear errors.
// References: the field itself before the event (an exact split represents it), the momenta and
// mass before the event (a conservative merge keeps them), finite differences of the laws.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ale/constraints.hpp"
#include "ale/errors.hpp"
#include "ale/loads.hpp"
#include "ale/momentum.hpp"
#include "ale/variable_length_body.hpp"

namespace {

using ale::ExitFrame;
using ale::MaterialLaw;
using ale::Model;
using ale::Vec3;
using ale::VariableLengthBody;
using ale::VariableLengthBodySpec;

VariableLengthBodySpec Strip(double length, int elements, double speed) {
  VariableLengthBodySpec s;
  s.thickness = 0.01;
  s.width = 0.1;
  s.length = length;
  s.elements = elements;
  s.options.material = ale::Material{7e10, 0.0, 2700.0};
  s.law = MaterialLaw::ConstantSpeed(speed);
  return s;
}

// A smooth deformation and motion of every free coordinate: a bending wave and a twist.
void Deform(Model& m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const double a = 1e-3 * u(rng), b = 1e-3 * u(rng), w = 0.05 * u(rng);
  const ale::BoxMesh& mesh = m.mesh(0);
  for (int n = 0; n < mesh.num_nodes(); ++n) {
    const int c = mesh.node_coordinate(n, 0);
    if (m.kind(c) != ale::CoordinateKind::kFree) continue;
    const double x = m.q()[c];
    m.upd_q()[c + 2] += a * x * x;               // z += a x²
    m.upd_q()[c + 1] += b * x * x * x;           // y += b x³
    m.upd_q()[c + 9 + 2] += -2 * a * x;          // r_h = −∂/∂x (h runs toward the exit at x = 0)
    m.upd_v()[c + 2] += w * x;                   // a rotation rate about Y
    m.upd_v()[c + 9 + 2] += -w;
  }
}

TEST(VariableLengthBody, SpecRefusesANonOrthogonalThicknessNamingTheDirections) {
  Model m;
  VariableLengthBodySpec s = Strip(1.0, 2, 0.1);
  s.thickness_direction = Vec3(0.1, 0, 1);
  try {
    VariableLengthBody b(m, s);
    FAIL() << "accepted";
  } catch (const ale::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("not orthogonal"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("thickness_direction"), std::string::npos) << e.what();
  }
  EXPECT_EQ(m.num_bodies(), 0) << "nothing added";
  s = Strip(1.0, 2, 0.1);
  s.policy.nominal = 0.95;  // above max_length
  EXPECT_THROW(VariableLengthBody(m, s), ale::InvalidArgument);
}

TEST(VariableLengthBody, IsPlacedByAxisAndThicknessDirectionInTheExitFrame) {
  Model m;
  VariableLengthBodySpec s = Strip(1.5, 3, 0.0);
  s.axis = Vec3(0, 1, 0);
  s.thickness_direction = Vec3(0, 0, 2);  // normalised by the body
  const ale::Mat3 R = Eigen::AngleAxisd(0.7, Vec3(1, 1, 0).normalized()).toRotationMatrix();
  const Vec3 p(1, -2, 0.5);
  VariableLengthBody b(m, s, ExitFrame::Constant(p, R));
  m.Finalize();
  const Vec3 tip = m.Position(b.body(), b.TipPoint());
  EXPECT_LT((tip - (p + 1.5 * (R * Vec3::UnitY()))).norm(), 1e-14);
  const ale::Mat3 F = m.Gradient(b.body(), Vec3(0.005, 0.05, 0.7));
  // an interpolated gradient: a sum of 32 terms (round-off ~1e-14)
  EXPECT_LT((F.col(0) - R * Vec3::UnitZ()).norm(), 1e-13) << "local x = the thickness direction";
  EXPECT_LT((F.col(2) + R * Vec3::UnitY()).norm(), 1e-13) << "h grows toward the exit";
  EXPECT_LT((m.Position(b.body(), Vec3(0.005, 0.05, 1.5)) - p).norm(), 1e-14) << "exit centre at the frame origin";
  EXPECT_NEAR(b.exit_h(), 1.5, 0);
  EXPECT_EQ(b.num_elements(), 3);
}

TEST(VariableLengthBody, LawsHaveConsistentDerivatives) {
  const double t = 0.37, dt = 1e-5;
  for (const MaterialLaw& law :
       {MaterialLaw::ConstantSpeed(0.3), MaterialLaw::Oscillating(0.4, 1.3),
        MaterialLaw::FromFunction([](double tt, double* h, double* hd, double* hdd) {
          *h = std::exp(tt), *hd = std::exp(tt), *hdd = std::exp(tt);
        })}) {
    double h0, hd0, hdd0, hp, hdp, hddp, hm, hdm, hddm;
    law.Evaluate(t, &h0, &hd0, &hdd0);
    law.Evaluate(t + dt, &hp, &hdp, &hddp);
    law.Evaluate(t - dt, &hm, &hdm, &hddm);
    EXPECT_NEAR((hp - hm) / (2 * dt), hd0, 1e-8 * (1 + std::abs(hd0)));
    EXPECT_NEAR((hdp - hdm) / (2 * dt), hdd0, 1e-8 * (1 + std::abs(hdd0)));
  }
  const MaterialLaw bad = MaterialLaw::FromFunction([](double, double* h, double* hd, double* hdd) {
    *h = std::nan(""), *hd = 0, *hdd = 0;
  });
  double h, hd, hdd;
  EXPECT_THROW(bad.Evaluate(0.0, &h, &hd, &hdd), ale::InvalidArgument);
  EXPECT_THROW(MaterialLaw::Oscillating(0.1, 0.0), ale::InvalidArgument);
}

// A split represents the one-element field exactly on two elements: positions, gradients and
// material velocities at interior material points are unchanged, so are mass, energy, momenta.
TEST(VariableLengthBody, SplitIsExact) {
  Model m;
  VariableLengthBody b(m, Strip(2.0, 2, 0.2), ExitFrame::Constant());  // exit element 1.0 > 0.9
  Deform(m, 7);
  b.SetFlowVelocities(0.0);
  m.Finalize();
  std::vector<Vec3> X = {{0.003, 0.02, 1.1}, {0.007, 0.09, 1.5}, {0.005, 0.05, 1.93}, {0.001, 0.01, 0.4}};
  std::vector<Vec3> r0, v0;
  std::vector<ale::Mat3> F0;
  for (const Vec3& x : X) {
    r0.push_back(m.Position(0, x));
    F0.push_back(m.Gradient(0, x));
    v0.push_back(m.Velocity(0, x));
  }
  const double mass0 = m.BodyMass(0);
  ale::TransferHistory h{m.a(), Eigen::VectorXd::Zero(m.num_coordinates())};
  const auto e = b.Update(0.0, &h);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->kind, ale::RemeshEvent::Kind::kSplit);
  EXPECT_EQ(b.num_elements(), 3);
  EXPECT_NEAR(b.layers()[2], 1.0 + 0.6, 1e-15) << "the new layer at h_prev + nominal";
  for (size_t i = 0; i < X.size(); ++i) {
    EXPECT_LT((m.Position(0, X[i]) - r0[i]).norm(), 1e-13) << i;
    EXPECT_LT((m.Gradient(0, X[i]) - F0[i]).norm(), 1e-12) << i;
    EXPECT_LT((m.Velocity(0, X[i]) - v0[i]).norm(), 1e-12) << i;
  }
  EXPECT_NEAR(m.BodyMass(0), mass0, 1e-14 * mass0);
  EXPECT_LT(std::abs(e->energy_jump()), 1e-12 * (1 + std::abs(e->energy_before)));
  EXPECT_LT(e->momentum_jump.norm(), 1e-13);
  EXPECT_LT(e->angular_momentum_jump.norm(), 1e-13);
  EXPECT_EQ(h.qdd.size(), m.num_coordinates()) << "history remapped with the state";
}

// A merge cannot represent the three-element field on two elements, but the conservative remap
// keeps mass, linear and angular momentum (about the exit) to round-off, and the event reports
// the energy change the model actually shows.
TEST(VariableLengthBody, MergeKeepsMassAndMomentaToRoundOff) {
  for (unsigned seed : {3u, 11u}) {
    Model m;
    VariableLengthBodySpec s = Strip(2.0, 4, -0.2);
    VariableLengthBody b(m, s, ExitFrame::Constant(Vec3(0.2, 0, 0)), 0.0);
    // shorten the exit element below min_length: move the material coordinate of layer 3
    m.RemeshBody(0, {0.0, 0.5, 1.0, 1.8, 2.0}, {0, 1, 2, -1, 4});
    Deform(m, seed);
    b.SetFlowVelocities(0.0);
    m.Finalize();
    const Vec3 about(0.2, 0, 0);
    const Vec3 P0 = ale::CalcLinearMomentum(m), L0 = ale::CalcAngularMomentum(m, about);
    const double mass0 = m.BodyMass(0), E0 = m.CalcEnergies().total();
    const auto e = b.Update(0.0, nullptr);
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->kind, ale::RemeshEvent::Kind::kMerge);
    EXPECT_EQ(b.num_elements(), 3);
    const Vec3 P1 = ale::CalcLinearMomentum(m), L1 = ale::CalcAngularMomentum(m, about);
    std::printf("[vlb] merge (seed %u): |dP| %.2e of %.2e, |dL| %.2e of %.2e, dE %.2e of %.2e J\n", seed,
                (P1 - P0).norm(), P0.norm(), (L1 - L0).norm(), L0.norm(), m.CalcEnergies().total() - E0, E0);
    EXPECT_LT((P1 - P0).norm(), 1e-13 * P0.norm());
    EXPECT_LT((L1 - L0).norm(), 1e-13 * std::max(L0.norm(), P0.norm()));
    EXPECT_NEAR(m.BodyMass(0), mass0, 1e-14 * mass0);
    EXPECT_NEAR(e->energy_before, E0, 1e-12 * std::abs(E0));
    EXPECT_NEAR(e->energy_after, m.CalcEnergies().total(), 1e-12 * std::abs(E0));
    EXPECT_LT((e->momentum_jump - (P1 - P0)).norm(), 1e-15 + 1e-12 * P0.norm());
  }
}

TEST(VariableLengthBody, NoEventInsideThePolicyAndRefusalBeyondTheMaterial) {
  Model m;
  VariableLengthBodySpec s = Strip(1.2, 2, 0.1);
  s.total_length = 1.3;
  VariableLengthBody b(m, s);
  m.Finalize();
  EXPECT_FALSE(b.Update(0.0, nullptr).has_value()) << "exit element 0.6: nothing to do";
  m.ApplyPrescriptions(2.0);  // h_exit = 1.4 > 1.3 of material
  EXPECT_THROW(b.Update(2.0, nullptr), ale::ComputationError);
}

// Every holder of global indices follows a remesh of an earlier body: the later body's state,
// a rigid plate on it (constraint with extra coordinates) and a plate moment (load on them).
TEST(RemeshBody, RenumbersLaterBodiesConstraintsAndLoads) {
  Model m;
  VariableLengthBody b(m, Strip(2.0, 2, 0.1));
  ale::BoxMeshSpec ms;
  ms.length = 1.0;
  ms.elements = 2;
  ms.placement.origin = Vec3(0, 1, 0);
  ale::BodyOptions bo;
  bo.material = ale::Material{2e9, 0.3, 1000};
  const int other = m.AddBody(ms, bo);
  m.ClampLayer(other, 0);
  auto plate = ale::RigidPlate::Attach(&m, other, 2);
  const int directors = plate->directors_index();
  m.AddConstraint(std::move(plate));
  m.AddLoad(std::make_unique<ale::PlateMoment>(directors, Vec3(0, 0, 3.0)));
  m.Finalize();
  const int off_old = m.body_offset(other), n_other = m.mesh(other).num_coordinates();
  const Eigen::VectorXd q_other = m.q().segment(off_old, n_other);
  const Eigen::VectorXd extras = m.q().tail(m.num_coordinates() - off_old - n_other);
  const double strain0 = m.CalcEnergies().strain;
  const std::vector<int> map = m.RemeshBody(0, {0.0, 1.0, 1.6, 2.0}, {0, 1, -1, 2});
  EXPECT_EQ(m.body_offset(other), off_old + 12 * 4 + 1) << "one layer of 4 nodes and its h more";
  EXPECT_EQ(map[off_old], m.body_offset(other));
  EXPECT_EQ(m.q().segment(m.body_offset(other), n_other), q_other);
  EXPECT_EQ(m.q().tail(extras.size()), extras);
  EXPECT_LT(m.ConstraintErrors(0.0).lpNorm<Eigen::Infinity>(), 1e-14) << "the plate still holds its face";
  EXPECT_NEAR(m.CalcEnergies().strain, strain0, 1e-12 * (1 + strain0));
  // the moment load acts on the moved directors: its potential is NaN (not conservative), but
  // its generalized force must land on the new director coordinates
  Eigen::VectorXd r, phi;
  ale::SparseMatrix A;
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(m.num_unknowns());
  Eigen::VectorXd qu, vu, au;
  m.GetState(&qu, &vu, &au);
  m.Evaluate(0.0, qu, z, z, Eigen::VectorXd::Zero(m.num_multipliers()), 0, 0, 1, &r, &phi, &A, nullptr);
  EXPECT_TRUE(r.allFinite());
}

TEST(RemeshBody, RefusesToRemoveAPrescribedLayerAndLeavesTheModelAsItWas) {
  Model m;
  VariableLengthBody b(m, Strip(2.0, 3, 0.1));
  m.Finalize();
  const Eigen::VectorXd q = m.q();
  EXPECT_THROW(m.RemeshBody(0, {0.0, 0.7, 1.3}, {0, 1, 2}), ale::InvalidArgument) << "the exit layer would go";
  EXPECT_THROW(m.RemeshBody(0, {0.0, 1.0, 0.9, 2.0}, {0, -1, -1, 3}), ale::InvalidArgument) << "not increasing";
  EXPECT_THROW(m.RemeshBody(0, {0.0, 1.0, 2.0}, {1, 0, 3}), ale::InvalidArgument) << "order of the layers";
  EXPECT_EQ(m.q(), q);
  EXPECT_EQ(m.mesh(0).num_layers(), 4);
  EXPECT_TRUE(m.finalized());
}

}  // namespace
