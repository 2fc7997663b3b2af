// ale::Model assembly: the parallel element loop gives the same residual and iteration
// matrix, bit for bit, for every thread count (fixed-length and ALE elements).
#include <gtest/gtest.h>

#include "ale/model.hpp"

namespace {

struct Evaluation {
  Eigen::VectorXd r, phi;
  ale::SparseMatrix A;
  double scale = 0.0;
  int ale_elements = 0;
};

// A beam of 9 elements, 2 x 1 across (elements of a layer share nodes), one moving layer
// (so two elements take the ALE path), in a deformed, moving state.
std::unique_ptr<ale::Model> MakeModel() {
  auto m = std::make_unique<ale::Model>();
  ale::BoxMeshSpec ms;
  ms.length = 1.0;
  ms.width = 0.1;
  ms.height = 0.05;
  ms.elements = 9;
  ms.across_x = 2;
  ale::BodyOptions bo;
  bo.material = {2e9, 0.3, 1000};
  m->AddBody(ms, bo);
  m->ClampLayer(0, 0);
  m->SetKind(m->mesh(0).layer_coordinate(4), ale::CoordinateKind::kFree);
  m->SetGravity({0, 0, -9.81});
  m->Finalize();
  return m;
}

struct State {
  Eigen::VectorXd q, v, a;
};

State Perturbed(const ale::Model& m) {
  State s;
  m.GetState(&s.q, &s.v, &s.a);
  for (int i = 0; i < s.q.size(); ++i) {
    s.q[i] += 1e-3 * std::sin(1.0 + 0.7 * i);
    s.v[i] = 0.1 * std::cos(0.3 * i);
    s.a[i] = std::sin(0.11 * i);
  }
  return s;
}

Evaluation Evaluate(ale::Model& m, const State& s, int threads) {
  m.SetThreads(threads);
  const Eigen::VectorXd &q = s.q, &v = s.v, &a = s.a;
  Evaluation e;
  m.Evaluate(0.0, q, v, a, Eigen::VectorXd::Zero(m.num_multipliers()), 1.0, 0.3, 0.01, &e.r, &e.phi, &e.A, &e.scale);
  e.ale_elements = m.last_ale_elements();
  return e;
}

TEST(ModelThreads, ResidualAndIterationMatrixAreIndependentOfTheThreadCount) {
  auto m = MakeModel();
  EXPECT_GE(m->num_element_colors(), 2);
  const State s = Perturbed(*m);
  const Evaluation e1 = Evaluate(*m, s, 1);
  EXPECT_EQ(e1.ale_elements, 2 * 2);  // two layers of two elements next to the moving layer
  for (int threads : {2, 3, 4}) {
    const Evaluation et = Evaluate(*m, s, threads);
    ASSERT_EQ(et.r.size(), e1.r.size());
    EXPECT_EQ((et.r - e1.r).cwiseAbs().maxCoeff(), 0.0) << threads << " threads";
    ASSERT_EQ(et.A.nonZeros(), e1.A.nonZeros());
    double d = 0.0;
    for (long k = 0; k < e1.A.nonZeros(); ++k) d = std::max(d, std::abs(et.A.valuePtr()[k] - e1.A.valuePtr()[k]));
    EXPECT_EQ(d, 0.0) << threads << " threads";
    EXPECT_EQ(et.scale, e1.scale);
    EXPECT_EQ(et.ale_elements, e1.ale_elements);
  }
}

TEST(ModelThreads, RejectsABadThreadCount) {
  ale::Model m;
  EXPECT_THROW(m.SetThreads(0), std::invalid_argument);
}

}  // namespace

TEST(ModelEnergies, StrainEnergyOfTheLastResidualIsReusedOnlyAtItsCoordinates) {
  // CalcEnergies takes the fixed-length elements' strain energies formed with the forces of the
  // last residual-only Evaluate when the coordinates are still those; after a SetState to other
  // coordinates, or an Evaluate with the matrix, it forms them again. Each case equals a model
  // that never evaluated a residual, bit for bit.
  auto m = MakeModel(), ref = MakeModel();
  const State s1 = Perturbed(*m);
  State s2 = s1;
  for (int i = 0; i < s2.q.size(); ++i) s2.q[i] += 2e-3 * std::cos(0.4 * i);
  const Eigen::VectorXd mu = Eigen::VectorXd::Zero(m->num_multipliers());
  Eigen::VectorXd r, phi;
  double scale;
  const auto strain_at = [&](const State& s) {
    ref->SetState(0.0, s.q, s.v, s.a);
    return ref->CalcEnergies().strain;
  };
  m->Evaluate(0.0, s1.q, s1.v, s1.a, mu, 1.0, 0.0, 1.0, &r, &phi, nullptr, &scale);
  EXPECT_EQ(m->CalcEnergies().strain, strain_at(s1));
  m->SetState(0.0, s2.q, s2.v, s2.a);
  EXPECT_EQ(m->CalcEnergies().strain, strain_at(s2));
  EXPECT_NE(strain_at(s1), strain_at(s2));
  m->Evaluate(0.0, s1.q, s1.v, s1.a, mu, 1.0, 0.0, 1.0, &r, &phi, nullptr, &scale);
  ale::SparseMatrix A;
  m->Evaluate(0.0, s2.q, s2.v, s2.a, mu, 1.0, 0.0, 1.0, &r, &phi, &A, &scale);
  EXPECT_EQ(m->CalcEnergies().strain, strain_at(s2));
}
