// ParamSet: validation and resolution of scene parameters (defaults overridden by --set).
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "run_output.hpp"
#include "scene.hpp"

namespace ale::scenes {

namespace {

std::string Trim(const std::string& s) {
  const char* ws = " \t\r\n\f\v";
  const auto b = s.find_first_not_of(ws);
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

std::string Lower(std::string s) {
  for (char& c : s) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return s;
}

std::string UnitSuffix(const ParamSpec& spec) {
  if (spec.unit.empty() || spec.unit == "-") return {};
  return " [" + spec.unit + "]";
}

[[noreturn]] void Fail(const ParamSpec& spec, const std::string& value, const std::string& what) {
  throw ParameterError("parameter '" + spec.name + "' = '" + value + "' " + what + UnitSuffix(spec));
}

/// Full-string strtod parse (surrounding blanks allowed); finite values only.
bool ParseReal(const std::string& text, double& out) {
  const std::string t = Trim(text);
  if (t.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size()) return false;
  if (!std::isfinite(v)) return false;
  out = v;
  return true;
}

/// Optional sign and decimal digits only; must fit in int.
bool ParseInt(const std::string& text, int& out) {
  const std::string t = Trim(text);
  std::size_t i = 0;
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
  if (i == t.size()) return false;
  for (std::size_t k = i; k < t.size(); ++k) {
    if (t[k] < '0' || t[k] > '9') return false;
  }
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(t.c_str(), &end, 10);
  if (errno == ERANGE || end != t.c_str() + t.size()) return false;
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) return false;
  out = static_cast<int>(v);
  return true;
}

std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const auto p = s.find(',', start);
    parts.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return parts;
}

/// Empty string if v is admissible, else "must be > 0" etc.
std::string RangeViolation(const ParamSpec& spec, double v) {
  if (spec.min_exclusive ? !(v > spec.min) : !(v >= spec.min)) {
    return std::string("must be ") + (spec.min_exclusive ? "> " : ">= ") + FormatReal(spec.min);
  }
  if (spec.max_exclusive ? !(v < spec.max) : !(v <= spec.max)) {
    return std::string("must be ") + (spec.max_exclusive ? "< " : "<= ") + FormatReal(spec.max);
  }
  return {};
}

std::string JoinNames(const std::vector<ParamSpec>& specs) {
  std::string s;
  for (const auto& p : specs) {
    if (!s.empty()) s += ", ";
    s += p.name;
  }
  return s.empty() ? "none" : s;
}

/// Validates `value` against `spec`; returns the canonical text or throws ParameterError.
std::string Canonical(const ParamSpec& spec, const std::string& value) {
  using T = ParamSpec::Type;
  switch (spec.type) {
    case T::kReal: {
      double v = 0.0;
      if (!ParseReal(value, v)) Fail(spec, value, "is not a finite real number");
      const std::string r = RangeViolation(spec, v);
      if (!r.empty()) Fail(spec, value, r);
      return FormatReal(v);
    }
    case T::kInt: {
      int v = 0;
      if (!ParseInt(value, v)) Fail(spec, value, "is not an integer");
      const std::string r = RangeViolation(spec, v);
      if (!r.empty()) Fail(spec, value, r);
      return std::to_string(v);
    }
    case T::kVec3: {
      const auto parts = SplitCommas(value);
      double c[3] = {0, 0, 0};
      bool ok = parts.size() == 3;
      for (std::size_t i = 0; ok && i < 3; ++i) ok = ParseReal(parts[i], c[i]);
      if (!ok) Fail(spec, value, "must be three comma-separated finite numbers x,y,z");
      static const char* kAxis[3] = {"x", "y", "z"};
      for (int i = 0; i < 3; ++i) {
        const std::string r = RangeViolation(spec, c[i]);
        if (!r.empty()) Fail(spec, value, std::string("component ") + kAxis[i] + " " + r);
      }
      return FormatReal(c[0]) + "," + FormatReal(c[1]) + "," + FormatReal(c[2]);
    }
    case T::kChoice: {
      const std::string t = Trim(value);
      for (const auto& ch : spec.choices) {
        if (t == ch) return ch;
      }
      std::string list;
      for (const auto& ch : spec.choices) list += (list.empty() ? "" : ", ") + ch;
      Fail(spec, value, "must be one of: " + list);
    }
    case T::kBool: {
      const std::string t = Lower(Trim(value));
      if (t == "true" || t == "1" || t == "yes") return "true";
      if (t == "false" || t == "0" || t == "no") return "false";
      Fail(spec, value, "must be true/false/1/0/yes/no");
    }
  }
  throw std::logic_error("parameter '" + spec.name + "': unknown type");
}

}  // namespace

std::string FormatReal(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

const char* TypeName(ParamSpec::Type t) {
  switch (t) {
    case ParamSpec::Type::kReal: return "real";
    case ParamSpec::Type::kInt: return "int";
    case ParamSpec::Type::kVec3: return "vec3";
    case ParamSpec::Type::kChoice: return "choice";
    case ParamSpec::Type::kBool: return "bool";
  }
  return "unknown";
}

ParamSet::ParamSet(const std::vector<ParamSpec>& specs,
                   const std::map<std::string, std::string>& overrides)
    : specs_(specs) {
  std::set<std::string> names;
  for (const auto& spec : specs_) {
    if (spec.name.empty()) throw std::logic_error("scene parameter with an empty name");
    if (!names.insert(spec.name).second) {
      throw std::logic_error("scene parameter '" + spec.name + "' declared twice");
    }
    if (spec.type == ParamSpec::Type::kChoice && spec.choices.empty()) {
      throw std::logic_error("scene parameter '" + spec.name + "' has no choices");
    }
  }
  for (const auto& [name, value] : overrides) {
    if (!names.count(name)) {
      throw ParameterError("unknown parameter '" + name + "' = '" + value +
                           "' (valid: " + JoinNames(specs_) + ")");
    }
  }
  for (const auto& spec : specs_) {
    const auto it = overrides.find(spec.name);
    const bool given = it != overrides.end();
    std::string canon;
    if (given) {
      canon = Canonical(spec, it->second);
    } else {
      try {
        canon = Canonical(spec, spec.default_value);
      } catch (const ParameterError& e) {
        throw std::logic_error(std::string("invalid default: ") + e.what());
      }
    }
    values_[spec.name] = canon;
    set_[spec.name] = given;
    resolved_.emplace_back(spec.name, canon);
  }
}

const std::string& ParamSet::raw(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) throw std::logic_error("no scene parameter '" + name + "'");
  return it->second;
}

namespace {
const ParamSpec& FindSpec(const std::vector<ParamSpec>& specs, const std::string& name,
                          ParamSpec::Type want) {
  for (const auto& s : specs) {
    if (s.name == name) {
      if (s.type != want) {
        throw std::logic_error("scene parameter '" + name + "' is of type " + TypeName(s.type) +
                               ", not " + TypeName(want));
      }
      return s;
    }
  }
  throw std::logic_error("no scene parameter '" + name + "'");
}
}  // namespace

double ParamSet::real(const std::string& name) const {
  FindSpec(specs_, name, ParamSpec::Type::kReal);
  return std::strtod(raw(name).c_str(), nullptr);
}

int ParamSet::integer(const std::string& name) const {
  FindSpec(specs_, name, ParamSpec::Type::kInt);
  return static_cast<int>(std::strtol(raw(name).c_str(), nullptr, 10));
}

Eigen::Vector3d ParamSet::vec3(const std::string& name) const {
  FindSpec(specs_, name, ParamSpec::Type::kVec3);
  const auto parts = SplitCommas(raw(name));
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = std::strtod(parts.at(i).c_str(), nullptr);
  return v;
}

const std::string& ParamSet::choice(const std::string& name) const {
  FindSpec(specs_, name, ParamSpec::Type::kChoice);
  return raw(name);
}

bool ParamSet::boolean(const std::string& name) const {
  FindSpec(specs_, name, ParamSpec::Type::kBool);
  return raw(name) == "true";
}

bool ParamSet::was_set(const std::string& name) const {
  const auto it = set_.find(name);
  if (it == set_.end()) throw std::logic_error("no scene parameter '" + name + "'");
  return it->second;
}

}  // namespace ale::scenes
