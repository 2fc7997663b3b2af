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
