// End-to-end tests of the `ale_scene` command line (public contract): list, describe, and the
// rejection of bad command lines / parameters with exit status 2.  Scene and parameter names
// are discovered from `list` and `describe`, never hard-coded.  No scene is run to completion.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scene.hpp"

#ifndef ALE_SCENE_BIN
#error "ALE_SCENE_BIN must be defined (tests/CMakeLists.txt)"
#endif

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Result {
  int status = -1;
  std::string out, err;
};

class SceneCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ale_test_scene_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  /// Runs ale_scene with `args` in the temp dir; stdout/stderr go to files (not a terminal).
  Result Run(const std::vector<std::string>& args) const {
    std::string cmd = "cd " + Quote(dir_.string()) + " && " + Quote(ALE_SCENE_BIN);
    for (const auto& a : args) cmd += " " + Quote(a);
    cmd += " >" + Quote((dir_ / "stdout.txt").string()) + " 2>" +
           Quote((dir_ / "stderr.txt").string()) + " </dev/null";
    const int raw = std::system(cmd.c_str());
    Result r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = Slurp(dir_ / "stdout.txt");
    r.err = Slurp(dir_ / "stderr.txt");
    return r;
  }

  std::vector<std::string> SceneNames() const {
    const Result r = Run({"list"});
    EXPECT_EQ(r.status, 0) << r.err;
    std::vector<std::string> names;
    std::istringstream in(r.out);
    for (std::string line; std::getline(in, line);) {
      if (line.empty()) continue;
      names.push_back(line.substr(0, line.find("  ")));
    }
    return names;
  }

  json Describe(const std::string& scene) const {
    const Result r = Run({"describe", scene});
    EXPECT_EQ(r.status, 0) << r.err;
    return json::parse(r.out);
  }

  /// First (scene, parameter) pair whose parameter has the given type; false if none.
  bool FindParam(const std::string& type, std::string& scene, json& param) const {
    for (const auto& s : SceneNames()) {
      const json d = Describe(s);
      for (const auto& p : d["parameters"]) {
        if (p["type"] == type) {
          scene = s;
          param = p;
          return true;
        }
      }
    }
    return false;
  }

  fs::path dir_;
};

bool Contains(const std::string& hay, const std::string& needle) {
  return hay.find(needle) != std::string::npos;
}

TEST_F(SceneCli, HelpAndUsage) {
  Result r = Run({"--help"});
  EXPECT_EQ(r.status, 0);
  EXPECT_TRUE(Contains(r.out, "usage")) << r.out;
  r = Run({});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "usage")) << r.err;
  r = Run({"frobnicate"});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "frobnicate")) << r.err;
}

TEST_F(SceneCli, ListMatchesRegistry) {
  const Result r = Run({"list"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto names = SceneNames();
  ASSERT_GE(names.size(), 1u) << "no scene registered";
  const auto scenes = ale::scenes::MakeAllScenes();
  ASSERT_EQ(scenes.size(), names.size());
  std::set<std::string> unique;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    EXPECT_EQ(scenes[i]->name(), names[i]);
    EXPECT_TRUE(unique.insert(names[i]).second) << "duplicate scene " << names[i];
    EXPECT_FALSE(Contains(names[i], " ")) << names[i];
    // Every default is valid and canonicalizes without error.
    EXPECT_NO_THROW(ale::scenes::ParamSet(scenes[i]->params(), {})) << names[i];
  }
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST_F(SceneCli, DescribeEveryScene) {
  const auto names = SceneNames();
  ASSERT_GE(names.size(), 1u);
  for (const auto& name : names) {
    const json j = Describe(name);
    EXPECT_EQ(j["scene"], name);
    EXPECT_TRUE(j["summary"].is_string());
    ASSERT_TRUE(j["parameters"].is_array()) << name;
    bool threads = false;  // issue 7: every scene takes `threads` (element loop, OpenMP)
    for (const auto& p : j["parameters"]) threads = threads || p["name"] == "threads";
    EXPECT_TRUE(threads) << name << " has no 'threads' parameter";
    for (const auto& p : j["parameters"]) {
      for (const char* k : {"name", "type", "default", "unit", "meaning", "min", "max", "choices"}) {
        EXPECT_TRUE(p.contains(k)) << name << ": " << k;
      }
      const std::set<std::string> types = {"real", "int", "vec3", "choice", "bool"};
      EXPECT_TRUE(types.count(p["type"].get<std::string>())) << p.dump();
    }
  }
}

TEST_F(SceneCli, DescribeUnknownScene) {
  const Result r = Run({"describe", "nosuchscene"});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "nosuchscene")) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_EQ(Run({"describe"}).status, 2);
}

TEST_F(SceneCli, RunUnknownSceneOrParameter) {
  Result r = Run({"run", "nosuchscene"});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "nosuchscene")) << r.err;
  const auto names = SceneNames();
  ASSERT_GE(names.size(), 1u);
  r = Run({"run", names[0], "--set", "nosuchparam=1"});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "'nosuchparam'")) << r.err;
  // Rejected before anything is written.
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(SceneCli, RunMalformedReal) {
  std::string scene;
  json p;
  if (!FindParam("real", scene, p)) GTEST_SKIP() << "no scene has a real parameter";
  const std::string name = p["name"];
  Result r = Run({"run", scene, "--set", name + "=abc", "--out", "o"});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "'" + name + "'")) << r.err;
  EXPECT_TRUE(Contains(r.err, "'abc'")) << r.err;
  r = Run({"run", scene, "--set=" + name + "=1e400", "--out", "o"});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "'" + name + "'")) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "o"));
}

TEST_F(SceneCli, RunOutOfRange) {
  for (const auto& s : SceneNames()) {
    const json d = Describe(s);
    for (const auto& p : d["parameters"]) {
      if ((p["type"] != "real" && p["type"] != "int") || p["min"].is_null()) continue;
      const double lo = p["min"];
      const std::string name = p["name"];
      const double below = lo - std::max(1.0, std::fabs(lo));
      char buf[64];
      if (p["type"] == "int") {
        std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(below));
      } else {
        std::snprintf(buf, sizeof buf, "%.17g", below);
      }
      const std::string bad = buf;
      const Result r = Run({"run", s, "--set", name + "=" + bad, "--out", "o"});
      EXPECT_EQ(r.status, 2) << s << " " << name << "=" << bad;
      EXPECT_TRUE(Contains(r.err, "'" + name + "'")) << r.err;
      EXPECT_FALSE(fs::exists(dir_ / "o"));
      return;
    }
  }
  GTEST_SKIP() << "no bounded real/int parameter";
}

TEST_F(SceneCli, RunBadCommandLines) {
  const auto names = SceneNames();
  ASSERT_GE(names.size(), 1u);
  const std::string& s = names[0];
  Result r = Run({"run", s, "--set", "noequalsign"});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "noequalsign")) << r.err;
  EXPECT_EQ(Run({"run", s, "--set"}).status, 2);
  EXPECT_EQ(Run({"run", s, "--set", "=1"}).status, 2);
  EXPECT_EQ(Run({"run", s, "--out"}).status, 2);
  EXPECT_EQ(Run({"run", s, "--bogus"}).status, 2);
  EXPECT_EQ(Run({"run", s, s}).status, 2);
  EXPECT_EQ(Run({"run"}).status, 2);
  EXPECT_EQ(Run({"list", "extra"}).status, 2);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}


// Every parameter of every scene: a malformed or out-of-range value is refused (ParameterError,
// which the runner turns into exit status 2) by a message that names the parameter and the
// value. In process over the registry (fast); the CLI path is checked once per type below.
std::vector<std::string> BadValues(const ale::scenes::ParamSpec& p) {
  using T = ale::scenes::ParamSpec::Type;
  std::vector<std::string> bad;
  switch (p.type) {
    case T::kReal: bad = {"abc", "1.2.3", "nan", "", "1e400", "0x", "1e", "--1"}; break;
    case T::kInt: bad = {"1.5", "x", "99999999999999999999", "", "1e3", "+"}; break;
    case T::kVec3: bad = {"1,2", "1,2,3,4", "a,b,c", "1,,2", "inf,0,0", ",,"}; break;
    case T::kBool: bad = {"maybe", "2", ""}; break;
    case T::kChoice: bad = {"no_such_choice", ""}; break;
  }
  if ((p.type == T::kReal || p.type == T::kInt) && p.min > -1e300) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", p.min - std::max(1.0, std::fabs(p.min)));
    if (p.type == T::kInt) std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(p.min) - 1);
    bad.push_back(buf);
  }
  return bad;
}

TEST(SceneParamsAudit, EveryParameterRejectsBadValues) {
  int checked = 0;
  for (const auto& sc : ale::scenes::MakeAllScenes()) {
    const auto specs = sc->params();
    for (const auto& p : specs) {
      for (const auto& v : BadValues(p)) {
        try {
          ale::scenes::ParamSet ps(specs, {{p.name, v}});
          ADD_FAILURE() << sc->name() << " " << p.name << "='" << v << "' accepted";
        } catch (const ale::scenes::ParameterError& e) {
          const std::string msg = e.what();
          EXPECT_TRUE(Contains(msg, "'" + p.name + "'")) << sc->name() << ": " << msg;
          EXPECT_TRUE(Contains(msg, "'" + v + "'")) << sc->name() << ": " << msg;
        }
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 100);
}

TEST_F(SceneCli, BadValueOfEachTypeExitsWithStatusTwo) {
  const std::map<std::string, std::string> bad = {
      {"real", "1.2.3"}, {"int", "1.5"}, {"vec3", "1,2"}, {"bool", "maybe"}, {"choice", "no_such_choice"}};
  for (const auto& [type, v] : bad) {
    std::string scene;
    json p;
    if (!FindParam(type, scene, p)) continue;
    const std::string name = p["name"];
    const Result r = Run({"run", scene, "--set", name + "=" + v, "--out", "o"});
    EXPECT_EQ(r.status, 2) << scene << " " << name << "=" << v << ": " << r.err;
    EXPECT_TRUE(Contains(r.err, "'" + name + "'")) << r.err;
    EXPECT_TRUE(Contains(r.err, "'" + v + "'")) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "o"));
}

// Combinations that are admissible one by one but not together: exit status 2, the summary
// records the failure, the message names the parameters and their values.
TEST_F(SceneCli, InconsistentParameterCombinations) {
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> words;
  };
  const std::vector<Case> cases = {
      {{"deploy", "--set", "L_min=0.5"}, {"L_min", "nominal", "L_max", "0.5"}},         // split undone by a merge
      {{"deploy", "--set", "nominal=0.95"}, {"nominal", "0.95"}},                          // nominal > L_max
      {{"deploy", "--set", "elements=10"}, {"L_start", "elements", "0.18"}},              // merged at once
      {{"retract", "--set", "elements=4"}, {"L_start", "elements", "0.75"}},              // merge split at once
      {{"retract", "--set", "L_start=0.8", "--set", "elements=2"}, {"L_start", "0.8"}},   // nothing to retract
      {{"deploy", "--set", "L_start=4"}, {"L_start", "L_total", "4"}},
      {{"pendulum", "--set", "dt=1e-12", "--set", "t_end=1e4"}, {"dt", "t_end", "1e-12"}},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args{"run"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    args.insert(args.end(), {"--out", "o"});
    const Result r = Run(args);
    EXPECT_EQ(r.status, 2) << c.args[0] << " " << c.args[2] << ": " << r.err;
    for (const auto& w : c.words) EXPECT_TRUE(Contains(r.err, w)) << "'" << w << "' missing: " << r.err;
    const json sum = json::parse(std::ifstream(dir_ / "o" / "summary.json"));
    EXPECT_EQ(sum["status"], "failed");
    EXPECT_FALSE(std::string(sum["message"]).empty());
  }
}

// Poisson's ratio at the incompressible limit and dt = 0 are refused by the range checks.
TEST_F(SceneCli, PoissonRatioAndTimeStepLimits) {
  for (const std::string bad : {"nu=0.5", "nu=-1", "dt=0", "dt=-1e-3", "E=0", "rho=-1", "thickness=0"}) {
    const Result r = Run({"run", "deploy", "--set", bad, "--out", "o"});
    EXPECT_EQ(r.status, 2) << bad << ": " << r.err;
    EXPECT_TRUE(Contains(r.err, "'" + bad.substr(0, bad.find('=')) + "'")) << r.err;
    EXPECT_TRUE(Contains(r.err, "'" + bad.substr(bad.find('=') + 1) + "'")) << r.err;
  }
}


// Nothing lost: a run stopped by SIGTERM (or SIGINT) part-way exits with 130, leaves a valid
// summary.json with status "interrupted", and a history.csv whose every line is a complete
// row (flushed row by row), as many as the summary counts.
TEST_F(SceneCli, InterruptKeepsCompleteHistoryAndValidSummary) {
  for (int sig : {SIGTERM, SIGINT}) {
    const fs::path out = dir_ / ("o" + std::to_string(sig));
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const int devnull = ::open("/dev/null", O_RDWR);
      ::dup2(devnull, 0), ::dup2(devnull, 1), ::dup2(devnull, 2);
      const std::string o = out.string();
      ::execl(ALE_SCENE_BIN, ALE_SCENE_BIN, "run", "pendulum", "--set", "t_end=1000", "--set", "output_every=1",
              "--out", o.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    // Wait (up to 60 s) for a few rows, then stop it.
    const fs::path hist = out / "history.csv";
    for (int i = 0; i < 6000; ++i) {
      std::ifstream in(hist);
      int lines = 0;
      for (std::string l; std::getline(in, l);) ++lines;
      if (lines >= 5) break;
      ::usleep(10000);
    }
    ::kill(pid, sig);
    int raw = 0;
    ASSERT_EQ(::waitpid(pid, &raw, 0), pid);
    ASSERT_TRUE(WIFEXITED(raw)) << "killed by signal " << (WIFSIGNALED(raw) ? WTERMSIG(raw) : 0);
    EXPECT_EQ(WEXITSTATUS(raw), 130);
    const json sum = json::parse(std::ifstream(out / "summary.json"));
    EXPECT_EQ(sum["status"], "interrupted");
    EXPECT_FALSE(fs::exists(out / "summary.json.tmp"));
    std::ifstream in(hist);
    std::string header;
    ASSERT_TRUE(std::getline(in, header));
    const auto cols = std::count(header.begin(), header.end(), ',') + 1;
    long rows = 0;
    for (std::string l; std::getline(in, l); ++rows) {
      EXPECT_EQ(std::count(l.begin(), l.end(), ',') + 1, cols) << "row " << rows << ": " << l;
      EXPECT_NO_THROW(std::stod(l.substr(0, l.find(','))));
    }
    EXPECT_GE(rows, 4);
    EXPECT_EQ(sum["history_rows"].get<long>(), rows);
    EXPECT_LT(sum["final"]["t"].get<double>(), 1000.0);
  }
}

}  // namespace
