// libFuzzer target for the scene-parameter parser (scenes/params.cpp): the input is read as
// NAME=VALUE lines applied to a fixed list of specs of every type. Anything but a ParameterError
// (a crash, a sanitizer report, a logic_error, a value outside its declared range, a canonical
// text that does not read back to itself) is a bug.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "scene.hpp"

namespace {

using ale::scenes::ParamSet;
using ale::scenes::ParameterError;
using ale::scenes::ParamSpec;

std::vector<ParamSpec> Specs() {
  std::vector<ParamSpec> v;
  auto add = [&](const char* name, ParamSpec::Type t, const char* def, double lo, double hi, bool lo_ex) {
    ParamSpec s;
    s.name = name;
    s.type = t;
    s.default_value = def;
    s.unit = "m";
    s.min = lo;
    s.max = hi;
    s.min_exclusive = lo_ex;
    if (t == ParamSpec::Type::kChoice) s.choices = {"static", "dynamic", "a b"};
    v.push_back(s);
  };
  add("dt", ParamSpec::Type::kReal, "1e-3", 0.0, 10.0, true);
  add("nu", ParamSpec::Type::kReal, "0.3", -0.999999, 0.499999, false);
  add("free", ParamSpec::Type::kReal, "0", -1e300, 1e300, false);
  add("elements", ParamSpec::Type::kInt, "4", 1, 2000, false);
  add("offset", ParamSpec::Type::kInt, "0", -2147483648.0, 2147483647.0, false);
  add("gravity", ParamSpec::Type::kVec3, "0,0,-9.81", -1e300, 1e300, false);
  add("mode", ParamSpec::Type::kChoice, "static", -1e300, 1e300, false);
  add("adaptive", ParamSpec::Type::kBool, "false", -1e300, 1e300, false);
  return v;
}

void Check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::vector<ParamSpec> specs = Specs();
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::map<std::string, std::string> overrides;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    const auto eq = line.find('=');
    if (eq != std::string::npos && eq > 0) overrides[line.substr(0, eq)] = line.substr(eq + 1);
    start = end + 1;
  }
  ParamSet ps;
  try {
    ps = ParamSet(specs, overrides);
  } catch (const ParameterError& e) {
    Check(std::string(e.what()).find("parameter") != std::string::npos);
    return 0;
  }
  // Accepted: every value is admissible, and the canonical texts are a fixed point.
  const double dt = ps.real("dt"), nu = ps.real("nu");
  Check(std::isfinite(dt) && dt > 0.0 && dt <= 10.0);
  Check(nu >= -0.999999 && nu <= 0.499999);
  Check(std::isfinite(ps.real("free")));
  Check(ps.integer("elements") >= 1 && ps.integer("elements") <= 2000);
  const auto g = ps.vec3("gravity");
  Check(g.allFinite());
  const std::string& mode = ps.choice("mode");
  Check(mode == "static" || mode == "dynamic" || mode == "a b");
  (void)ps.boolean("adaptive");
  std::map<std::string, std::string> canon(ps.resolved().begin(), ps.resolved().end());
  const ParamSet again(specs, canon);
  Check(again.resolved() == ps.resolved());
  Check(again.real("dt") == dt && again.vec3("gravity") == g);
  return 0;
}
