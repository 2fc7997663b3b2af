// ParamSet validation/canonical text, FileRecorder output (history.csv, summary.json) and
// RunScene status mapping, with specs and scenes built here (independent of the real scenes).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "run_output.hpp"
#include "scene.hpp"

namespace {

using namespace ale::scenes;
namespace fs = std::filesystem;
using T = ParamSpec::Type;

ParamSpec Spec(std::string name, T type, std::string def, std::string unit = "-") {
  ParamSpec p;
  p.name = std::move(name);
  p.type = type;
  p.default_value = std::move(def);
  p.unit = std::move(unit);
  p.meaning = "test parameter";
  return p;
}

std::vector<ParamSpec> Specs() {
  std::vector<ParamSpec> s;
  auto dt = Spec("dt", T::kReal, "1e-3", "s");
  dt.min = 0.0;
  dt.min_exclusive = true;
  dt.max = 1.0;
  s.push_back(dt);
  auto n = Spec("n", T::kInt, "4");
  n.min = 1;
  n.max = 100;
  n.max_exclusive = true;
  s.push_back(n);
  auto g = Spec("g", T::kVec3, "0,0,-9.81", "m/s^2");
  g.min = -100;
  g.max = 100;
  s.push_back(g);
  auto mode = Spec("mode", T::kChoice, "static");
  mode.choices = {"static", "dynamic"};
  s.push_back(mode);
  s.push_back(Spec("verbose", T::kBool, "no"));
  s.push_back(Spec("x", T::kReal, "0.1", "m"));
  return s;
}

ParamSet Make(const std::map<std::string, std::string>& o) { return ParamSet(Specs(), o); }

std::string ErrorOf(const std::map<std::string, std::string>& o) {
  try {
    Make(o);
  } catch (const ParameterError& e) {
    return e.what();
  }
  return "";
}

void ExpectRejected(const std::string& name, const std::string& value) {
  const std::string msg = ErrorOf({{name, value}});
  EXPECT_NE(msg, "") << name << "=" << value << " accepted";
  EXPECT_NE(msg.find("'" + name + "'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'" + value + "'"), std::string::npos) << msg;
}

std::string Resolved(const ParamSet& p, const std::string& name) {
  for (const auto& [k, v] : p.resolved()) {
    if (k == name) return v;
  }
  return "<missing>";
}

TEST(SceneParams, Defaults) {
  const ParamSet p = Make({});
  EXPECT_DOUBLE_EQ(p.real("dt"), 1e-3);
  EXPECT_EQ(p.integer("n"), 4);
  EXPECT_EQ(p.vec3("g"), Eigen::Vector3d(0, 0, -9.81));
  EXPECT_EQ(p.choice("mode"), "static");
  EXPECT_FALSE(p.boolean("verbose"));
  EXPECT_FALSE(p.was_set("dt"));
  ASSERT_EQ(p.resolved().size(), 6u);
  const char* order[] = {"dt", "n", "g", "mode", "verbose", "x"};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(p.resolved()[i].first, order[i]);
}

TEST(SceneParams, Overrides) {
  const ParamSet p = Make({{"dt", "2.5e-4"}, {"n", "+7"}, {"g", " 1, 2 ,3 "},
                           {"mode", "dynamic"}, {"verbose", "YES"}});
  EXPECT_EQ(p.real("dt"), 2.5e-4);
  EXPECT_EQ(p.integer("n"), 7);
  EXPECT_EQ(p.vec3("g"), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(p.choice("mode"), "dynamic");
  EXPECT_TRUE(p.boolean("verbose"));
  EXPECT_TRUE(p.was_set("dt"));
  EXPECT_FALSE(p.was_set("x"));
  for (const char* t : {"true", "1", "yes", "True"}) EXPECT_TRUE(Make({{"verbose", t}}).boolean("verbose"));
  for (const char* f : {"false", "0", "no", "NO"}) EXPECT_FALSE(Make({{"verbose", f}}).boolean("verbose"));
}

TEST(SceneParams, CanonicalText) {
  const ParamSet p = Make({{"dt", "0.10000"}, {"n", "007"}, {"g", "1e0,-0.5,2E1"},
                           {"verbose", "1"}, {"x", "0.1000000000000000055511151231257827"}});
  EXPECT_EQ(Resolved(p, "dt"), "0.1");
  EXPECT_EQ(Resolved(p, "n"), "7");
  EXPECT_EQ(Resolved(p, "g"), "1,-0.5,20");
  EXPECT_EQ(Resolved(p, "mode"), "static");
  EXPECT_EQ(Resolved(p, "verbose"), "true");
  EXPECT_EQ(Resolved(p, "x"), "0.1");
  // Shortest text that reads back exactly.
  for (double v : {0.1, 1.0 / 3.0, 1e-300, 123456.789, -2.5e-7, 9.81}) {
    const std::string s = FormatReal(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
    EXPECT_LE(s.size(), 24u) << s;
  }
  EXPECT_EQ(FormatReal(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(Resolved(Make({{"dt", "0.3333333333333333"}}), "dt"), "0.3333333333333333");
}

TEST(SceneParams, InvalidReals) {
  for (const char* v : {"abc", "", " ", "1e-3s", "1,2", "nan", "inf", "-inf", "1e400", "0x", "--1"}) {
    ExpectRejected("dt", v);
    ExpectRejected("x", v);
  }
}

TEST(SceneParams, RealRange) {
  EXPECT_EQ(ErrorOf({{"dt", "-1"}}), "parameter 'dt' = '-1' must be > 0 [s]");
  EXPECT_EQ(ErrorOf({{"dt", "0"}}), "parameter 'dt' = '0' must be > 0 [s]");
  EXPECT_EQ(ErrorOf({{"dt", "1"}}), "");  // inclusive max
  EXPECT_EQ(ErrorOf({{"dt", "1.0000001"}}), "parameter 'dt' = '1.0000001' must be <= 1 [s]");
  EXPECT_EQ(ErrorOf({{"dt", "1e-300"}}), "");
  EXPECT_EQ(ErrorOf({{"x", "-1e299"}}), "");  // default range is effectively unbounded
}

TEST(SceneParams, Ints) {
  for (const char* v : {"1.5", "1e2", "abc", "", "4x", "99999999999", "0x10"}) ExpectRejected("n", v);
  EXPECT_EQ(ErrorOf({{"n", "0"}}), "parameter 'n' = '0' must be >= 1");
  EXPECT_EQ(ErrorOf({{"n", "100"}}), "parameter 'n' = '100' must be < 100");
  EXPECT_EQ(ErrorOf({{"n", "99"}}), "");
}

TEST(SceneParams, Vec3) {
  for (const char* v : {"1,2", "1,2,3,4", "a,b,c", "1e400,0,0", "1,,3", "", "1;2;3", "1,2,nan"}) {
    ExpectRejected("g", v);
  }
  const std::string msg = ErrorOf({{"g", "0,-101,0"}});
  EXPECT_NE(msg.find("'g' = '0,-101,0'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("component y must be >= -100 [m/s^2]"), std::string::npos) << msg;
  EXPECT_EQ(ErrorOf({{"g", "100,-100,0"}}), "");
}

TEST(SceneParams, ChoicesAndBools) {
  const std::string msg = ErrorOf({{"mode", "quasi"}});
  EXPECT_NE(msg.find("'mode' = 'quasi'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("static, dynamic"), std::string::npos) << msg;
  ExpectRejected("mode", "Static");
  ExpectRejected("mode", "");
  for (const char* v : {"2", "on", "y", "", "truee"}) ExpectRejected("verbose", v);
}

TEST(SceneParams, UnknownName) {
  const std::string msg = ErrorOf({{"nosuchparam", "1"}});
  EXPECT_NE(msg.find("'nosuchparam'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("dt, n, g, mode, verbose, x"), std::string::npos) << msg;
}

TEST(SceneParams, MisuseIsALogicError) {
  const ParamSet p = Make({});
  EXPECT_THROW(p.real("nosuch"), std::logic_error);
  EXPECT_THROW(p.integer("dt"), std::logic_error);
  EXPECT_THROW(p.real("g"), std::logic_error);
  auto bad = Specs();
  bad[0].default_value = "-1";
  EXPECT_THROW(ParamSet(bad, {}), std::logic_error);
  bad = Specs();
  bad.push_back(bad[0]);
  EXPECT_THROW(ParamSet(bad, {}), std::logic_error);
}

// ---------------------------------------------------------------------------------------------

class SceneOutput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ale_test_scene_params_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  static std::vector<std::string> Lines(const fs::path& p) {
    std::ifstream in(p);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    return lines;
  }
  static nlohmann::json ReadJson(const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);  // throws if invalid
  }
  fs::path dir_;
};

TEST_F(SceneOutput, HistoryIsFlushedPerRow) {
  FileRecorder rec((dir_ / "sub").string());
  const fs::path h = dir_ / "sub" / "history.csv";
  rec.SetColumns({"t", "tip_z", "energy"});
  EXPECT_EQ(Lines(h), std::vector<std::string>{"t,tip_z,energy"});
  rec.Row({0.0, 0.1, -1.0 / 3.0});
  auto lines = Lines(h);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[1], "0,0.10000000000000001,-0.33333333333333331");
  rec.Row({1e-3, std::nan(""), -std::nan("")});
  rec.Row({2e-3, HUGE_VAL, -HUGE_VAL});
  lines = Lines(h);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[2], "0.001,nan,nan");
  EXPECT_EQ(lines[3], "0.002,inf,-inf");
  EXPECT_EQ(rec.rows(), 3);
  EXPECT_THROW(rec.Row({1.0}), std::logic_error);
  EXPECT_THROW(rec.SetColumns({"t"}), std::logic_error);
}

TEST_F(SceneOutput, ColumnChecks) {
  FileRecorder rec(dir_.string());
  EXPECT_THROW(rec.Row({1.0}), std::logic_error);
  EXPECT_THROW(rec.SetColumns({"time", "a"}), std::logic_error);
  EXPECT_THROW(rec.SetColumns({"t", "a", "a"}), std::logic_error);
  EXPECT_THROW(rec.SetColumns({"t", "a,b"}), std::logic_error);
  rec.SetColumns({"lambda", "u"});
  rec.Row({1, 2});
}

TEST_F(SceneOutput, SummaryJson) {
  FileRecorder rec(dir_.string());
  rec.SetColumns({"t", "a"});
  rec.Row({0.0, 1.0});
  rec.Row({0.5, std::nan("")});
  rec.AddSteps(3);
  rec.AddSteps(2);
  rec.AddNewtonIterations(11);
  rec.AddEvent({0.25, "insert", 12, "element 3 split"});
  rec.SetResult("err", 1e-9);
  rec.SetResult("err", 2e-9);
  rec.SetResultText("solver", "umfpack");
  rec.Progress(0.5, "not shown: no terminal");
  const ParamSet p = Make({{"dt", "0.5"}});
  RunSummary s;
  s.scene = "demo";
  s.parameters = p.resolved();
  s.status = "ok";
  s.wall_time_s = 1.25;
  s.cpu_time_s = 1.5;
  s.started_at = IsoTimeUtc(std::chrono::system_clock::now());
  s.command_line = ShellJoin({"ale_scene", "run", "demo", "--set", "dt=0.5", "it's"});
  rec.WriteSummary(s);
  EXPECT_FALSE(fs::exists(dir_ / "summary.json.tmp"));
  const auto j = ReadJson(dir_ / "summary.json");
  for (const char* k : {"scene", "parameters", "status", "message", "wall_time_s", "cpu_time_s", "steps",
                        "newton_iterations", "final", "events", "results", "started_at",
                        "command_line"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["scene"], "demo");
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["message"], "");
  EXPECT_EQ(j["steps"], 5);
  EXPECT_EQ(j["newton_iterations"], 11);
  EXPECT_EQ(j["wall_time_s"], 1.25);
  EXPECT_EQ(j["cpu_time_s"], 1.5);
  EXPECT_EQ(j["parameters"]["dt"], "0.5");
  EXPECT_EQ(j["parameters"]["g"], "0,0,-9.81");
  EXPECT_EQ(j["parameters"].size(), 6u);
  EXPECT_EQ(j["final"]["t"], 0.5);
  EXPECT_TRUE(j["final"]["a"].is_null());  // nan
  ASSERT_EQ(j["events"].size(), 1u);
  EXPECT_EQ(j["events"][0]["t"], 0.25);
  EXPECT_EQ(j["events"][0]["kind"], "insert");
  EXPECT_EQ(j["events"][0]["n_elements"], 12);
  EXPECT_EQ(j["events"][0]["detail"], "element 3 split");
  EXPECT_EQ(j["results"]["err"], 2e-9);
  EXPECT_EQ(j["results"]["solver"], "umfpack");
  EXPECT_EQ(j["command_line"], "ale_scene run demo --set dt=0.5 'it'\\''s'");
  const std::string t = j["started_at"];
  EXPECT_EQ(t.size(), 24u) << t;  // 2024-05-01T12:34:56.789Z
  EXPECT_EQ(t.back(), 'Z');
}

TEST_F(SceneOutput, StaleOutputsRemoved) {
  fs::create_directories(dir_);
  for (const char* f : {"history.csv", "summary.json", "summary.json.tmp"}) {
    std::ofstream(dir_ / f) << "old\n";
  }
  FileRecorder rec(dir_.string());
  EXPECT_FALSE(fs::exists(dir_ / "history.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "summary.json"));
  EXPECT_FALSE(fs::exists(dir_ / "summary.json.tmp"));
}

// ---------------------------------------------------------------------------------------------

class FakeScene : public Scene {
 public:
  enum class Mode { kOk, kThrow, kParamError, kLoopUntilStop };
  explicit FakeScene(Mode m) : mode_(m) {}
  std::string name() const override { return "fake"; }
  std::string summary() const override { return "test scene"; }
  std::vector<ParamSpec> params() const override { return Specs(); }
  void Run(const ParamSet& p, Recorder& rec) override {
    rec.SetColumns({"t", "y"});
    const double dt = p.real("dt");
    for (int i = 0; i < 1000000; ++i) {
      if (rec.StopRequested()) return;
      rec.Row({i * dt, 2.0 * i});
      rec.AddSteps(1);
      rec.Progress(i / 10.0, "step");
      if (mode_ == Mode::kThrow && i == 2) throw std::runtime_error("Newton diverged at t=0.002");
      if (mode_ == Mode::kParamError) throw ParameterError("parameter 'n' must be even here");
      if (mode_ == Mode::kLoopUntilStop && i == 5) ++stop_after_;
      if (mode_ == Mode::kOk && i == 9) break;
    }
    rec.SetResult("done", 1);
  }
  int stop_after_ = 0;

 private:
  Mode mode_;
};

TEST_F(SceneOutput, RunSceneStatuses) {
  const ParamSet p = Make({});
  {
    FakeScene sc(FakeScene::Mode::kOk);
    const auto r = RunScene(sc, p, {(dir_ / "ok").string(), false, {}, "cmd"});
    EXPECT_EQ(r.status, "ok");
    EXPECT_EQ(r.exit_code, 0);
    EXPECT_TRUE(r.summary_written);
    const auto j = ReadJson(dir_ / "ok" / "summary.json");
    EXPECT_EQ(j["status"], "ok");
    EXPECT_EQ(j["steps"], 10);
    EXPECT_EQ(j["final"]["y"], 18.0);
    EXPECT_EQ(j["results"]["done"], 1.0);
    EXPECT_EQ(j["command_line"], "cmd");
    EXPECT_EQ(Lines(dir_ / "ok" / "history.csv").size(), 11u);
  }
  {
    FakeScene sc(FakeScene::Mode::kThrow);
    const auto r = RunScene(sc, p, {(dir_ / "fail").string(), false, {}, "cmd"});
    EXPECT_EQ(r.status, "failed");
    EXPECT_EQ(r.exit_code, 1);
    const auto j = ReadJson(dir_ / "fail" / "summary.json");
    EXPECT_EQ(j["status"], "failed");
    EXPECT_EQ(j["message"], "Newton diverged at t=0.002");
    EXPECT_EQ(j["steps"], 3);
    EXPECT_EQ(Lines(dir_ / "fail" / "history.csv").size(), 4u);
  }
  {
    FakeScene sc(FakeScene::Mode::kParamError);
    const auto r = RunScene(sc, p, {(dir_ / "perr").string(), false, {}, "cmd"});
    EXPECT_EQ(r.status, "failed");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(ReadJson(dir_ / "perr" / "summary.json")["status"], "failed");
  }
  {
    FakeScene sc(FakeScene::Mode::kLoopUntilStop);
    const auto r =
        RunScene(sc, p, {(dir_ / "int").string(), false, [&] { return sc.stop_after_ > 0; }, "c"});
    EXPECT_EQ(r.status, "interrupted");
    EXPECT_EQ(r.exit_code, 130);
    const auto j = ReadJson(dir_ / "int" / "summary.json");
    EXPECT_EQ(j["status"], "interrupted");
    EXPECT_EQ(j["steps"], 6);
  }
  {
    // Output directory below a regular file: cannot be created -> failed, exit 1, no throw.
    std::ofstream(dir_ / "file") << "x";
    FakeScene sc(FakeScene::Mode::kOk);
    const auto r = RunScene(sc, p, {(dir_ / "file" / "sub").string(), false, {}, "c"});
    EXPECT_EQ(r.status, "failed");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_FALSE(r.summary_written);
    EXPECT_NE(r.message.find("cannot create output directory"), std::string::npos) << r.message;
  }
}

TEST(SceneDescribe, JsonShape) {
  FakeScene sc(FakeScene::Mode::kOk);
  const auto j = nlohmann::json::parse(DescribeJson(sc));
  EXPECT_EQ(j["scene"], "fake");
  EXPECT_EQ(j["summary"], "test scene");
  ASSERT_EQ(j["parameters"].size(), 6u);
  const auto& dt = j["parameters"][0];
  EXPECT_EQ(dt["name"], "dt");
  EXPECT_EQ(dt["type"], "real");
  EXPECT_EQ(dt["default"], "1e-3");
  EXPECT_EQ(dt["unit"], "s");
  EXPECT_EQ(dt["min"], 0.0);
  EXPECT_EQ(dt["max"], 1.0);
  EXPECT_EQ(dt["min_exclusive"], true);
  EXPECT_EQ(dt["max_exclusive"], false);
  EXPECT_TRUE(j["parameters"][5]["min"].is_null());  // unbounded
  EXPECT_EQ(j["parameters"][3]["choices"], (nlohmann::json{"static", "dynamic"}));
  EXPECT_EQ(j["parameters"][4]["type"], "bool");
  for (const auto& q : j["parameters"]) {
    for (const char* k : {"name", "type", "default", "unit", "meaning", "min", "max", "choices"}) {
      EXPECT_TRUE(q.contains(k)) << k;
    }
  }
}

}  // namespace
