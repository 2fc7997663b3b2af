// Input validation (errors.hpp contract): bad input throws ale::InvalidArgument whose what()
// names the parameter and contains its value.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <regex>
#include <sstream>
#include <string>

#include "ale/element.hpp"
#include "ale/errors.hpp"
#include "ale/material.hpp"
#include "ale/model.hpp"
#include "ale_test_util.hpp"

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
const ale::Material kGood{2e11, 0.3, 7800};

std::string Lower(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

// The message mentions `v` in some usual decimal form (any precision 1..17) or as nan/inf.
bool ContainsValue(const std::string& msg, double v) {
  const std::string m = Lower(msg);
  if (std::isnan(v)) return m.find("nan") != std::string::npos;
  if (std::isinf(v)) return m.find("inf") != std::string::npos;
  for (int p = 1; p <= 17; ++p) {
    std::ostringstream os;
    os.precision(p);
    os << v;
    if (msg.find(os.str()) != std::string::npos) return true;
  }
  return false;
}

bool ContainsWord(const std::string& msg, const std::string& name) {
  return std::regex_search(msg, std::regex("(^|[^A-Za-z0-9_])" + name + "([^A-Za-z0-9_]|$)"));
}

// Runs f, expects ale::InvalidArgument mentioning `name` and `value`.
void ExpectInvalid(const std::function<void()>& f, const std::string& name, double value, const std::string& ctx) {
  try {
    f();
    ADD_FAILURE() << ctx << ": no exception";
  } catch (const ale::InvalidArgument& ex) {
    const std::string msg = ex.what();
    EXPECT_TRUE(ContainsWord(msg, name)) << ctx << ": message lacks parameter name '" << name << "': " << msg;
    EXPECT_TRUE(ContainsValue(msg, value)) << ctx << ": message lacks value " << value << ": " << msg;
  } catch (const std::exception& ex) {
    ADD_FAILURE() << ctx << ": wrong exception type: " << ex.what();
  }
}

}  // namespace

TEST(Validation, SolidElementRejectsBadSection) {
  for (double v : {0.0, -0.25, kNaN, kInf}) {
    ExpectInvalid([&] { ale::SolidElement(v, 0.1, kGood); }, "a", v, "SolidElement(a)");
    ExpectInvalid([&] { ale::SolidElement(0.2, v, kGood); }, "b", v, "SolidElement(b)");
  }
  EXPECT_NO_THROW(ale::SolidElement(0.2, 0.1, kGood));
}

TEST(Validation, MaterialRejectsBadParameters) {
  struct Bad {
    ale::Material m;
    const char* name;
    double value;
  };
  const Bad bad[] = {
      {{0.0, 0.3, 7800}, "E", 0.0},      {{-1e9, 0.3, 7800}, "E", -1e9},   {{kNaN, 0.3, 7800}, "E", kNaN},
      {{2e11, 0.3, 0.0}, "rho", 0.0},    {{2e11, 0.3, -1.0}, "rho", -1.0}, {{2e11, 0.3, kNaN}, "rho", kNaN},
      {{2e11, 0.5, 7800}, "nu", 0.5},    {{2e11, -1.0, 7800}, "nu", -1.0}, {{2e11, 0.7, 7800}, "nu", 0.7},
      {{2e11, kNaN, 7800}, "nu", kNaN},
  };
  for (const Bad& b : bad) {
    ExpectInvalid([&] { b.m.Validate(); }, b.name, b.value, std::string("Material::Validate ") + b.name);
    ExpectInvalid([&] { ale::SolidElement(0.2, 0.1, b.m); }, b.name, b.value,
                  std::string("SolidElement(material) ") + b.name);
  }
  EXPECT_NO_THROW(kGood.Validate());
  EXPECT_NO_THROW((ale::Material{2e11, 0.0, 7800}.Validate()));
  EXPECT_NO_THROW((ale::Material{2e11, -0.5, 7800}.Validate()));
  EXPECT_NO_THROW((ale::Material{2e11, 0.499, 7800}.Validate()));
}

TEST(Validation, OptionsRejectBadQuadratureAndDamping) {
  for (int n : {0, 11, -3}) {
    ale::ElementOptions o;
    o.quadrature = n;
    ExpectInvalid([&] { o.Validate(); }, "quadrature", n, "ElementOptions::Validate quadrature");
    ExpectInvalid([&] { ale::SolidElement(0.2, 0.1, kGood, o); }, "quadrature", n, "SolidElement(options)");
  }
  for (double d : {-1e-3, kNaN}) {
    ale::ElementOptions o;
    o.stiffness_damping = d;
    ExpectInvalid([&] { o.Validate(); }, "stiffness_damping", d, "ElementOptions::Validate damping");
    ExpectInvalid([&] { ale::SolidElement(0.2, 0.1, kGood, o); }, "stiffness_damping", d, "SolidElement(options)");
  }
  for (int n : {1, 10}) {
    ale::ElementOptions o;
    o.quadrature = n;
    EXPECT_NO_THROW(o.Validate());
  }
}

TEST(Validation, MakeFixedLengthRejectsNonPositiveLength) {
  const ale::SolidElement el(0.2, 0.1, kGood);
  for (double c : {0.0, -0.5, kNaN}) ExpectInvalid([&] { el.MakeFixedLength(c); }, "c", c, "MakeFixedLength");
  EXPECT_NO_THROW(el.MakeFixedLength(0.5));
}

TEST(Validation, AleStateRejectsInvertedMaterialInterval) {
  const ale::SolidElement el(0.2, 0.1, kGood);
  ale::Vec98 q;
  q.head<96>() = Eigen::Map<const ale::Vec96>(ale_test::BoxNodalVectors(0.2, 0.1, 0.7, 0.3).data());
  q(ale::kH1) = 0.3;
  q(ale::kH2) = 1.0;
  EXPECT_NO_THROW(ale::SolidElement::ValidateState(q, "test"));
  for (double h2 : {0.3, 0.1}) {
    ale::Vec98 bad = q;
    bad(ale::kH2) = h2;
    ExpectInvalid([&] { ale::SolidElement::ValidateState(bad, "test"); }, "h2", h2, "ValidateState(h2 <= h1)");
    ExpectInvalid(
        [&] {
          ale::Vec98 f;
          el.CalcAleElasticForce(bad, &f, nullptr);
        },
        "h2", h2, "CalcAleElasticForce(h2 <= h1)");
  }
}

TEST(Validation, AleStateRejectsNonFiniteCoordinate) {
  const ale::SolidElement el(0.2, 0.1, kGood);
  ale::Vec98 q;
  q.head<96>() = Eigen::Map<const ale::Vec96>(ale_test::BoxNodalVectors(0.2, 0.1, 0.7, 0.3).data());
  q(ale::kH1) = 0.3;
  q(ale::kH2) = 1.0;
  for (int idx : {0, 50, ale::kH1, ale::kH2}) {
    for (double v : {kNaN, kInf}) {
      ale::Vec98 bad = q;
      bad(idx) = v;
      try {
        ale::SolidElement::ValidateState(bad, "test");
        ADD_FAILURE() << "no exception for q[" << idx << "] = " << v;
      } catch (const ale::InvalidArgument& ex) {
        EXPECT_TRUE(ContainsValue(ex.what(), v)) << ex.what();
        EXPECT_NE(std::string(ex.what()).find("test"), std::string::npos) << "message lacks `where`: " << ex.what();
      }
    }
  }
  ale::Vec98 bad = q;
  bad(7) = kNaN;
  EXPECT_THROW(
      {
        ale::Vec98 f;
        el.CalcAleElasticForce(bad, &f, nullptr);
      },
      ale::InvalidArgument);
}

// ---------------------------------------------------------------------------------------------
// Model, constraint and integrator entry points
// ---------------------------------------------------------------------------------------------
#include "ale/constraints.hpp"
#include "ale/generalized_alpha.hpp"
#include "ale/model.hpp"

namespace {
std::unique_ptr<ale::Model> TwoElementBar() {
  auto m = std::make_unique<ale::Model>();
  ale::BoxMeshSpec ms;
  ms.elements = 2;
  ale::BodyOptions bo;
  bo.material = kGood;
  m->AddBody(ms, bo);
  return m;
}
}  // namespace

TEST(Validation, ModelRejectsBadBodyFaceAndNode) {
  auto m = TwoElementBar();
  for (int b : {-1, 1, 7}) {
    ExpectInvalid([&] { m->mesh(b); }, "body", b, "mesh(body)");
    ExpectInvalid([&] { m->ClampLayer(b, 0); }, "body", b, "ClampLayer(body)");
    ExpectInvalid([&] { m->PinNode(b, 0); }, "body", b, "PinNode(body)");
    ExpectInvalid([&] { ale::RigidPlate::Attach(m.get(), b, 0); }, "body", b, "RigidPlate::Attach(body)");
  }
  for (int face : {-1, 3, 100}) {
    ExpectInvalid([&] { m->ClampLayer(0, face); }, "layer", face, "ClampLayer(face)");
    ExpectInvalid([&] { ale::RigidPlate::Attach(m.get(), 0, face); }, "layer", face, "RigidPlate::Attach(face)");
  }
  for (int node : {-1, 12, 1000}) ExpectInvalid([&] { m->PinNode(0, node); }, "node", node, "PinNode(node)");
  ExpectInvalid([&] { m->SetKind(-3, ale::CoordinateKind::kFixed); }, "coordinate", -3, "SetKind");
  ExpectInvalid([&] { m->AddExtraCoordinates(Eigen::VectorXd::Constant(2, kNaN)); }, "initial", kNaN,
                "AddExtraCoordinates");
  EXPECT_THROW(m->Prescribe(0, ale::Prescription()), ale::InvalidArgument);
  EXPECT_THROW(m->AddConstraint(nullptr), ale::InvalidArgument);
  EXPECT_THROW(m->AddLoad(nullptr), ale::InvalidArgument);
  EXPECT_NO_THROW(m->ClampLayer(0, 2));
}

TEST(Validation, ConstraintOnARemovedNodeIsRefused) {
  // A rigid plate attached to the tail face of a 2-element body, then moved into a model
  // rebuilt with one element (the node layer it was tied to no longer exists).
  auto big = TwoElementBar();
  auto plate = ale::RigidPlate::Attach(big.get(), 0, 2);
  ale::Model small;
  ale::BoxMeshSpec ms;
  ms.elements = 1;
  ale::BodyOptions bo;
  bo.material = kGood;
  small.AddBody(ms, bo);
  small.AddConstraint(std::move(plate));
  try {
    small.Finalize();
    ADD_FAILURE() << "no exception";
  } catch (const ale::InvalidArgument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("rigid_plate"), std::string::npos) << msg;
    EXPECT_NE(msg.find("removed node"), std::string::npos) << msg;
    EXPECT_NE(msg.find(std::to_string(small.num_coordinates())), std::string::npos) << msg;
  }
}

TEST(Validation, IntegratorRejectsBadTimesAndHistories) {
  auto m = TwoElementBar();
  m->ClampLayer(0, 0);
  m->Finalize();
  ale::GeneralizedAlpha ga(*m, ale::GeneralizedAlphaOptions());
  ExpectInvalid([&] { ga.Initialize(kNaN); }, "t0", kNaN, "Initialize");
  ga.Initialize(0.0);
  const int n = m->num_unknowns();
  const Eigen::VectorXd ok = Eigen::VectorXd::Zero(n), short_ = Eigen::VectorXd::Zero(n - 1), none(0);
  ExpectInvalid([&] { ga.Reset(0.0, short_, ok, none); }, "size", n - 1, "Reset(qdd)");
  ExpectInvalid([&] { ga.Reset(0.0, ok, short_, none); }, "size", n - 1, "Reset(a_pseudo)");
  ExpectInvalid([&] { ga.Reset(0.0, ok, ok, Eigen::VectorXd::Zero(3)); }, "size", 3, "Reset(lambda)");
  ExpectInvalid([&] { ga.Reset(kInf, ok, ok, none); }, "t", kInf, "Reset(t)");
  for (double h : {0.0, -1e-3, kNaN, kInf}) ExpectInvalid([&] { ga.Step(h); }, "h", h, "Step(h)");
  EXPECT_NO_THROW(ga.Reset(0.0, ok, ok, none));
  EXPECT_TRUE(ga.Step(1e-4).ok);
}

TEST(Validation, EnergiesOfAnUnfinalizedModelAreRefused) {
  // Before Finalize() the per-element tables do not exist: a clear error, not a crash.
  ale::Model m;
  ale::BoxMeshSpec ms;
  ale::BodyOptions bo;
  bo.material = ale::Material{2e11, 0.3, 7850};
  m.AddBody(ms, bo);
  EXPECT_THROW(m.CalcEnergies(), ale::InvalidArgument);
  EXPECT_THROW(m.CalcDampingPower(), ale::InvalidArgument);
  m.Finalize();
  EXPECT_NEAR(m.CalcEnergies().strain, 0.0, 1e-12);
}
