// State health checks (health.hpp): non-finite entries and inverted elements are found and
// named with time, element and cause; the integrator reports them in its failure message.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <string>

#include "ale/errors.hpp"
#include "ale/generalized_alpha.hpp"
#include "ale/health.hpp"
#include "ale/model.hpp"

namespace {

using ale::HealthIssue;

// A 3-element steel bar along the global Z axis (the default placement), free.
std::unique_ptr<ale::Model> Bar() {
  auto m = std::make_unique<ale::Model>();
  ale::BoxMeshSpec ms;
  ms.length = 1.0;
  ms.width = 0.1;
  ms.height = 0.1;
  ms.elements = 3;
  ale::BodyOptions bo;
  bo.material = ale::Material{2e11, 0.3, 7800};
  m->AddBody(ms, bo);
  m->Finalize();
  return m;
}

TEST(Health, ReferenceStateIsHealthy) {
  const auto m = Bar();
  const HealthIssue h = ale::CheckHealth(*m);
  EXPECT_TRUE(h.ok()) << h.Describe(0.0);
  EXPECT_EQ(m->DiagnoseState(0.0), "");
}

TEST(Health, MirroredBodyIsReportedAsInverted) {
  // The mirror image x -> -x of every nodal vector (positions and slopes): F = diag(-1, 1, 1) F0,
  // det F = -1 at every point (a reflection, which no rotation reaches).
  auto m = Bar();
  const ale::BoxMesh& mesh = m->mesh(0);
  for (int n = 0; n < mesh.num_nodes(); ++n)
    for (int k = 0; k < 4; ++k) m->upd_q()[mesh.node_coordinate(n, 3 * k)] *= -1.0;
  const HealthIssue h = ale::CheckHealth(*m);
  ASSERT_EQ(h.cause, HealthIssue::Cause::kInvertedElement);
  EXPECT_EQ(h.body, 0);
  EXPECT_EQ(h.element, 0);
  EXPECT_NEAR(h.value, -1.0, 1e-12);
  const std::string msg = m->DiagnoseState(0.25);
  EXPECT_NE(msg.find("t = 0.25"), std::string::npos) << msg;
  EXPECT_NE(msg.find("element 0"), std::string::npos) << msg;
  EXPECT_NE(msg.find("inverted"), std::string::npos) << msg;
  EXPECT_NE(msg.find("det F = -1"), std::string::npos) << msg;
}

TEST(Health, CompressedToZeroVolumeIsInverted) {
  // All nodes of the last layer moved onto the first layer's plane: the last element has
  // zero (then negative) axial stretch.
  auto m = Bar();
  const ale::BoxMesh& mesh = m->mesh(0);
  for (int n : mesh.LayerNodes(3)) m->upd_q()[mesh.node_coordinate(n, 2)] -= 0.5;  // z: 1.0 -> 0.5 < 2/3
  const HealthIssue h = ale::CheckHealth(*m, 3);
  ASSERT_EQ(h.cause, HealthIssue::Cause::kInvertedElement) << h.Describe(0.0);
  EXPECT_EQ(h.element, 2);
}

TEST(Health, NonFiniteCoordinateAndVelocityAreNamed) {
  auto m = Bar();
  const ale::BoxMesh& mesh = m->mesh(0);
  const int c = mesh.node_coordinate(mesh.LayerNodes(3)[0], 1);
  m->upd_q()[c] = std::numeric_limits<double>::quiet_NaN();
  HealthIssue h = ale::CheckHealth(*m);
  ASSERT_EQ(h.cause, HealthIssue::Cause::kNonFiniteCoordinate);
  EXPECT_EQ(h.coordinate, c);
  EXPECT_EQ(h.element, 2);
  EXPECT_NE(h.Describe(1.5).find("non-finite coordinate"), std::string::npos) << h.Describe(1.5);
  m = Bar();
  m->upd_v()[5] = std::numeric_limits<double>::infinity();
  h = ale::CheckHealth(*m);
  ASSERT_EQ(h.cause, HealthIssue::Cause::kNonFiniteVelocity);
  EXPECT_EQ(h.coordinate, 5);
  EXPECT_EQ(h.element, 0);
  EXPECT_THROW(ale::CheckHealth(*m, 0), ale::InvalidArgument);
}

TEST(Health, IntegratorFailureNamesTheCause) {
  // A NaN velocity makes every residual non-finite: the step fails after its halvings, and the
  // message carries the diagnosis (time, element, cause).
  auto m = Bar();
  m->upd_v()[7] = std::numeric_limits<double>::quiet_NaN();
  ale::GeneralizedAlphaOptions go;
  go.max_halvings = 2;
  ale::GeneralizedAlpha ga(*m, go);
  ga.Initialize(0.0);
  const ale::StepReport r = ga.Step(1e-3);
  ASSERT_FALSE(r.ok);
  // (the NaN has spread from the velocity into the trial coordinates by then)
  EXPECT_NE(r.message.find("non-finite"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("element 0"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("t = "), std::string::npos) << r.message;
}

}  // namespace
