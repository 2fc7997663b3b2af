// The study of `ale_scene sweep`: reading a study file, random distributions over a seeded
// std::mt19937_64 stream, expanding grid × samples into points, and validating each point with
// the scene's own checks (ParamSet, then a probe of Scene::Run up to its first step).
//
// Reproducibility: std::mt19937_64's output is fixed by the C++ standard, but the std::
// distributions are not (each library may transform the stream differently), so the transforms
// are written here: 53-bit uniforms, Marsaglia's polar method for normals, rejection for
// integers. They use +, -, *, /, sqrt (exact in IEEE arithmetic) and the C library's log and exp
// (normal, loguniform). This file is compiled with -ffp-contract=off (scenes/CMakeLists.txt), so
// no FMA contraction makes a value depend on the processor.
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "run_output.hpp"
#include "scene.hpp"
#include "sweep.hpp"

namespace ale::scenes::sweep {

namespace {

using Json = nlohmann::ordered_json;

std::string Trim(const std::string& s) {
  const char* ws = " \t\r\n\f\v";
  const auto b = s.find_first_not_of(ws);
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(ws) - b + 1);
}

bool ParseNumber(const std::string& text, double* out) {
  const std::string t = Trim(text);
  if (t.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

/// The spec of `name`; an unknown name is refused by ParamSet itself, with its message.
const ParamSpec& SpecOf(const std::vector<ParamSpec>& specs, const std::string& name, const std::string& value) {
  for (const auto& s : specs)
    if (s.name == name) return s;
  ParamSet(specs, {{name, value}});  // throws "unknown parameter 'name' = 'value' (valid: ...)"
  throw std::logic_error("unknown parameter accepted: " + name);
}

std::string PointLabel(const Point& p) {
  std::string s = "point " + std::to_string(p.index) + " (";
  for (std::size_t i = 0; i < p.values.size(); ++i) s += (i ? ", " : "") + p.values[i].first + "=" + p.values[i].second;
  return s + ")";
}

/// A study-file value as the text a parameter takes: strings as they are, numbers in their
/// shortest exact form, booleans, and [x, y, z] for vec3 parameters.
std::string ScalarText(const Json& v, const std::string& where) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer()) return v.dump();
  if (v.is_number()) return FormatReal(v.get<double>());
  if (v.is_array() && v.size() == 3 && v[0].is_number() && v[1].is_number() && v[2].is_number())
    return ScalarText(v[0], where) + "," + ScalarText(v[1], where) + "," + ScalarText(v[2], where);
  throw ParameterError(where + " = " + v.dump() + ": expected a number, a string, true/false or [x, y, z]");
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Random stream and distributions
// ---------------------------------------------------------------------------------------------

double Stream::Uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double Stream::StandardNormal() {
  // Marsaglia's polar method: (u, v) uniform in the unit disc, u sqrt(-2 ln s / s) is N(0, 1).
  for (;;) {
    const double u = 2.0 * Uniform01() - 1.0;
    const double v = 2.0 * Uniform01() - 1.0;
    const double s = u * u + v * v;
    if (s > 0.0 && s < 1.0) return u * std::sqrt(-2.0 * std::log(s) / s);
  }
}

std::uint64_t Stream::Below(std::uint64_t n) {
  if (n <= 1) return 0;
  // Reject the lowest 2^64 mod n outputs, so that x mod n is exactly uniform.
  const std::uint64_t threshold = (0 - n) % n;
  std::uint64_t x;
  do x = engine_();
  while (x < threshold);
  return x % n;
}

std::vector<std::string> SplitValues(const std::string& list, ParamSpec::Type type, const std::string& what) {
  const char sep = type == ParamSpec::Type::kVec3 ? ';' : ',';
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const auto p = list.find(sep, start);
    const std::string v = Trim(list.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (v.empty()) {
      throw ParameterError(what + " '" + list + "': empty value (separate values by '" + std::string(1, sep) + "'" +
                           (sep == ';' ? ", since a vec3 value has commas: 0,0,-9.81;0,0,-1.62" : "") + ")");
    }
    out.push_back(v);
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}

Distribution ParseDistribution(const std::string& text, const ParamSpec& spec) {
  using T = ParamSpec::Type;
  Distribution d;
  d.text = Trim(text);
  const std::string where = "random parameter '" + spec.name + "' = '" + text + "'";
  const auto open = d.text.find('(');
  if (open == std::string::npos || d.text.back() != ')') {
    throw ParameterError(where + ": expected uniform(a,b), normal(mu,sigma), loguniform(a,b) or choice(v1,v2,...)");
  }
  const std::string kind = Trim(d.text.substr(0, open));
  const std::string args = d.text.substr(open + 1, d.text.size() - open - 2);
  if (kind == "choice") {
    d.kind = Distribution::Kind::kChoice;
    d.choices = SplitValues(args, spec.type, where + ": choice");
    return d;
  }
  if (spec.type != T::kReal && spec.type != T::kInt) {
    throw ParameterError(where + ": parameter '" + spec.name + "' is of type " + TypeName(spec.type) +
                         ", so only choice(v1,v2,...) applies");
  }
  const auto parts = SplitValues(args, T::kReal, where);
  double x[2];
  if (parts.size() != 2 || !ParseNumber(parts[0], &x[0]) || !ParseNumber(parts[1], &x[1])) {
    throw ParameterError(where + ": " + kind + "() takes two finite numbers, e.g. " + kind + "(1,2)");
  }
  d.a = x[0];
  d.b = x[1];
  if (kind == "uniform") {
    d.kind = Distribution::Kind::kUniform;
    if (!(d.a < d.b)) throw ParameterError(where + ": uniform(a,b) needs a < b");
    if (spec.type == T::kInt) {
      if (d.a != std::floor(d.a) || d.b != std::floor(d.b) || std::fabs(d.a) > 1e9 || std::fabs(d.b) > 1e9)
        throw ParameterError(where + ": '" + spec.name + "' is an integer: uniform(a,b) needs integers a < b (drawn from a..b)");
      d.integer = true;
    }
  } else if (kind == "normal") {
    d.kind = Distribution::Kind::kNormal;
    if (!(d.b > 0)) throw ParameterError(where + ": normal(mu,sigma) needs sigma > 0");
  } else if (kind == "loguniform") {
    d.kind = Distribution::Kind::kLogUniform;
    if (!(d.a > 0 && d.a < d.b)) throw ParameterError(where + ": loguniform(a,b) needs 0 < a < b");
  } else {
    throw ParameterError(where + ": unknown distribution '" + kind +
                         "' (uniform(a,b), normal(mu,sigma), loguniform(a,b), choice(v1,v2,...))");
  }
  if (spec.type == T::kInt && !d.integer) {
    throw ParameterError(where + ": '" + spec.name + "' is an integer: use uniform(a,b) (integers a..b) or choice(...)");
  }
  return d;
}

std::vector<std::vector<std::string>> DrawSamples(const std::vector<Axis>& random, long n, std::uint64_t seed) {
  Stream s(seed);
  std::vector<std::vector<std::string>> out(static_cast<std::size_t>(n));
  for (auto& sample : out) {
    for (const Axis& ax : random) {
      const Distribution& d = ax.dist;
      switch (d.kind) {
        case Distribution::Kind::kUniform:
          if (d.integer) {
            const auto k = static_cast<long long>(s.Below(static_cast<std::uint64_t>(d.b - d.a) + 1));
            sample.push_back(std::to_string(static_cast<long long>(d.a) + k));
          } else {
            sample.push_back(FormatReal(d.a + (d.b - d.a) * s.Uniform01()));
          }
          break;
        case Distribution::Kind::kNormal: sample.push_back(FormatReal(d.a + d.b * s.StandardNormal())); break;
        case Distribution::Kind::kLogUniform: {
          const double la = std::log(d.a), lb = std::log(d.b);
          sample.push_back(FormatReal(std::exp(la + (lb - la) * s.Uniform01())));
          break;
        }
        case Distribution::Kind::kChoice: sample.push_back(d.choices[s.Below(d.choices.size())]); break;
      }
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Study file
// ---------------------------------------------------------------------------------------------

void ReadStudyJson(const std::string& text, const std::string& origin, Study* study) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::parse_error& e) {
    throw ParameterError("study file '" + origin + "' is not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw ParameterError("study file '" + origin + "': expected a JSON object {\"scene\": ..., \"grid\": {...}}");
  const std::string kKeys = "scene, set, grid, random, samples, seed, plot, description";
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = it.key();
    const Json& v = it.value();
    const std::string where = "study file '" + origin + "': '" + key + "'";
    if (key == "description") continue;
    if (key == "scene") {
      if (!v.is_string()) throw ParameterError(where + " must be a scene name (a string)");
      study->scene = v.get<std::string>();
    } else if (key == "set") {
      if (!v.is_object()) throw ParameterError(where + " must be an object {\"name\": value, ...}");
      for (auto p = v.begin(); p != v.end(); ++p) study->fixed[p.key()] = ScalarText(p.value(), where + "." + p.key());
    } else if (key == "grid") {
      if (!v.is_object()) throw ParameterError(where + " must be an object {\"name\": [v1, v2, ...], ...}");
      for (auto p = v.begin(); p != v.end(); ++p) {
        const std::string w = where + "." + p.key();
        if (!p.value().is_array() || p.value().empty()) throw ParameterError(w + " must be a non-empty list [v1, v2, ...]");
        Axis ax;
        ax.name = p.key();
        for (const auto& x : p.value()) ax.values.push_back(ScalarText(x, w));
        study->grid.push_back(ax);
      }
    } else if (key == "random") {
      if (!v.is_object()) throw ParameterError(where + " must be an object {\"name\": \"uniform(a,b)\", ...}");
      for (auto p = v.begin(); p != v.end(); ++p) {
        if (!p.value().is_string())
          throw ParameterError(where + "." + p.key() + " must be a distribution text such as \"uniform(0.1,0.2)\"");
        Axis ax;
        ax.name = p.key();
        ax.dist.text = p.value().get<std::string>();
        study->random.push_back(ax);
      }
    } else if (key == "samples" || key == "seed") {
      if (!v.is_number_integer() || v.get<long long>() < (key == "samples" ? 1 : 0))
        throw ParameterError(where + " = " + v.dump() + " must be an integer " + (key == "samples" ? ">= 1" : ">= 0"));
      if (key == "samples") study->samples = v.get<long>();
      else study->seed = v.get<std::uint64_t>();
    } else if (key == "plot") {
      const Json list = v.is_array() ? v : Json::array({v});
      for (const auto& p : list) {
        PlotSpec ps;
        if (p.is_string()) {
          ps.y = p.get<std::string>();
        } else if (p.is_object() && p.contains("y") && p["y"].is_string()) {
          for (auto q = p.begin(); q != p.end(); ++q) {
            if ((q.key() != "y" && q.key() != "x" && q.key() != "curves") || !q.value().is_string())
              throw ParameterError(where + ": plot key '" + q.key() + "' (a plot has the strings y, x, curves)");
          }
          ps.y = p["y"].get<std::string>();
          ps.x = p.value("x", "");
          ps.curves = p.value("curves", "");
        } else {
          throw ParameterError(where + " = " + p.dump() + ": a plot is \"final.COLUMN\" or {\"y\": ..., \"x\": ..., \"curves\": ...}");
        }
        study->plots.push_back(ps);
      }
    } else {
      throw ParameterError(where + ": unknown key (valid: " + kKeys + ")");
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Points
// ---------------------------------------------------------------------------------------------

std::vector<Point> ExpandPoints(const Study& study, const Scene& scene) {
  const std::vector<ParamSpec> specs = scene.params();
  // Every name swept once, and not also fixed.
  std::set<std::string> swept;
  for (const auto* axes : {&study.grid, &study.random}) {
    for (const Axis& ax : *axes) {
      SpecOf(specs, ax.name, ax.values.empty() ? ax.dist.text : ax.values[0]);
      if (!swept.insert(ax.name).second) throw ParameterError("parameter '" + ax.name + "' is swept twice (give one --grid or --random for it)");
      if (study.fixed.count(ax.name))
        throw ParameterError("parameter '" + ax.name + "' is both swept and fixed to '" + study.fixed.at(ax.name) +
                             "' (--set); drop one of them");
    }
  }
  if (swept.empty()) throw ParameterError("nothing to sweep: give --grid NAME=V1,V2,... or --random NAME=DIST(...) (or a study file)");
  if (!study.random.empty() && study.samples < 1)
    throw ParameterError("random parameters need the number of samples: --samples N (N >= 1)");
  if (study.random.empty() && study.samples > 0)
    throw ParameterError("--samples " + std::to_string(study.samples) + " without a random parameter (--random NAME=DIST(...))");

  std::vector<Axis> random = study.random;
  for (Axis& ax : random) ax.dist = ParseDistribution(ax.dist.text, SpecOf(specs, ax.name, ax.dist.text));
  double count = std::max(1L, study.samples);
  for (const Axis& ax : study.grid) {
    if (ax.values.empty()) throw ParameterError("grid parameter '" + ax.name + "' has no values");
    count *= static_cast<double>(ax.values.size());
  }
  if (count > 1e6) throw ParameterError("the study has " + FormatReal(count) + " points (at most 1e6): use fewer values or samples");
  const long n_samples = std::max(1L, study.samples);
  const auto samples = random.empty() ? std::vector<std::vector<std::string>>(1) : DrawSamples(random, n_samples, study.seed);

  std::vector<Point> points;
  const long n = static_cast<long>(count);
  for (long i = 0; i < n; ++i) {
    Point p;
    p.index = i;
    // Grid index g = i / samples, its first axis varying slowest; sample j = i % samples.
    long g = i / n_samples;
    std::vector<std::pair<std::string, std::string>> typed(study.grid.size());
    for (std::size_t k = study.grid.size(); k-- > 0;) {
      const auto m = static_cast<long>(study.grid[k].values.size());
      typed[k] = {study.grid[k].name, study.grid[k].values[static_cast<std::size_t>(g % m)]};
      g /= m;
    }
    const auto& sample = samples[static_cast<std::size_t>(i % n_samples)];
    for (std::size_t k = 0; k < random.size(); ++k) typed.emplace_back(random[k].name, sample[k]);
    p.overrides = study.fixed;
    for (const auto& [k, v] : typed) p.overrides[k] = v;
    p.values = typed;
    ParamSet ps;
    try {
      ps = ParamSet(specs, p.overrides);
    } catch (const ParameterError& e) {
      throw ParameterError(PointLabel(p) + ": scene '" + scene.name() + "': " + e.what());
    }
    p.resolved = ps.resolved();
    // The canonical text (as summary.json has it) for the point's values and the run's --set.
    for (auto& [k, v] : p.values) {
      for (const auto& [rk, rv] : p.resolved)
        if (rk == k) v = rv;
    }
    for (auto& [k, v] : p.overrides) {
      for (const auto& [rk, rv] : p.resolved)
        if (rk == k) v = rv;
    }
    points.push_back(std::move(p));
  }
  return points;
}

namespace {

/// Asks the scene to stop before its first step and keeps nothing but the column names.
class ProbeRecorder : public Recorder {
 public:
  void SetColumns(const std::vector<std::string>& names) override { columns = names; }
  void Row(const std::vector<double>&) override {}
  void AddEvent(const Event&) override {}
  void Progress(double, const std::string&) override {}
  void AddSteps(long) override {}
  void AddNewtonIterations(long) override {}
  void SetResult(const std::string&, double) override {}
  void SetResultText(const std::string&, const std::string&) override {}
  bool StopRequested() const override { return true; }
  std::vector<std::string> columns;
};

}  // namespace

std::vector<std::string> ProbePoint(Scene& scene, const Point& point) {
  const ParamSet ps(scene.params(), point.overrides);
  ProbeRecorder rec;
  try {
    scene.Run(ps, rec);
  } catch (const ParameterError& e) {
    throw ParameterError(PointLabel(point) + ": scene '" + scene.name() + "': " + e.what());
  } catch (const std::exception&) {
    // A failure of the computation itself (not of the parameters): the run will report it.
  }
  return rec.columns;
}

bool IsTimingColumn(const std::string& name) {
  const std::string suffix = "_time_s";
  return name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace ale::scenes::sweep
