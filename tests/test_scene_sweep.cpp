// `ale_scene sweep` (scenes/sweep.hpp) with the local executor: the study (grid order, seeded
// random samples and their distributions, study files), the validation of every point before
// anything is written, the sweep directory, the gathered table and plots, exit statuses, and an
// interrupted sweep resumed to the table of an uninterrupted one. The Slurm executor is tested
// against a real cluster in tests/slurm/.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "scene.hpp"
#include "sweep.hpp"
#include "sweep_test_util.hpp"

namespace {

namespace fs = std::filesystem;
namespace sw = ale::scenes::sweep;
using ale::scenes::ParameterError;
using ale::scenes::ParamSpec;
using ale_test::AleScene;
using ale_test::Csv;
using ale_test::ReadCsv;
using nlohmann::json;

bool Contains(const std::string& hay, const std::string& needle) { return hay.find(needle) != std::string::npos; }

std::unique_ptr<ale::scenes::Scene> SceneNamed(const std::string& name) {
  for (auto& s : ale::scenes::MakeAllScenes())
    if (s->name() == name) return std::move(s);
  ADD_FAILURE() << "no scene " << name;
  return nullptr;
}

ParamSpec RealSpec(const std::string& name) {
  ParamSpec p;
  p.name = name;
  return p;
}

ParamSpec IntSpec(const std::string& name) {
  ParamSpec p;
  p.name = name;
  p.type = ParamSpec::Type::kInt;
  return p;
}

sw::Axis RandomAxis(const ParamSpec& spec, const std::string& dist) {
  sw::Axis a;
  a.name = spec.name;
  a.dist = sw::ParseDistribution(dist, spec);
  return a;
}

// ---- the random stream ------------------------------------------------------------------------

// The stream is std::mt19937_64, whose output the C++ standard fixes (its 10000th value from the
// default seed is 9981545732273789042), and our transforms of it: so these values are those of
// any machine and library, and a change of a transform (which would change every random study)
// is seen.
TEST(SweepRandom, SeededSamplesAreFixedValues) {
  std::mt19937_64 standard;
  standard.discard(9999);
  EXPECT_EQ(standard(), 9981545732273789042ULL);

  const std::vector<sw::Axis> axes = {RandomAxis(RealSpec("u"), "uniform(-1,3)"),
                                      RandomAxis(RealSpec("n"), "normal(10,2)"),
                                      RandomAxis(RealSpec("l"), "loguniform(1e-3,1e3)"),
                                      RandomAxis(RealSpec("c"), "choice(a,b,c)"),
                                      RandomAxis(IntSpec("k"), "uniform(1,6)")};
  const auto s = sw::DrawSamples(axes, 3, 42);
  ASSERT_EQ(s.size(), 3u);
  // The same values come from an independent implementation of the generator and the transforms
  // (written in Python from the standard's definition of mt19937_64 and the formulas in
  // scenes/sweep_study.cpp; floats printed with repr, the shortest exact text as FormatReal).
  const std::vector<std::vector<std::string>> expected = {
      {"2.020622131818156", "11.434816248485795", "0.006571070123262792", "c", "3"},
      {"1.2982812164330557", "8.412199391382863", "0.21959643658186834", "b", "1"},
      {"1.7410851468899944", "10.910306436016002", "472.27060988534294", "a", "3"}};
  EXPECT_EQ(s, expected);
  // The same seed again gives the same values; another seed others.
  EXPECT_EQ(sw::DrawSamples(axes, 3, 42), s);
  EXPECT_NE(sw::DrawSamples(axes, 3, 43), s);
}

TEST(SweepRandom, DistributionsHaveTheirMomentsAndRanges) {
  const long n = 20000;
  const auto s = sw::DrawSamples({RandomAxis(RealSpec("u"), "uniform(2,4)"), RandomAxis(RealSpec("n"), "normal(-1,0.5)"),
                                  RandomAxis(RealSpec("l"), "loguniform(1,100)"), RandomAxis(IntSpec("k"), "uniform(-2,2)"),
                                  RandomAxis(RealSpec("c"), "choice(7,8,9)")},
                                 n, 5);
  double su = 0, sn = 0, snn = 0, sl = 0;
  std::map<std::string, long> k_count, c_count;
  for (const auto& x : s) {
    const double u = std::stod(x[0]), v = std::stod(x[1]), l = std::stod(x[2]);
    ASSERT_GE(u, 2.0);
    ASSERT_LE(u, 4.0);
    ASSERT_GE(l, 1.0);
    ASSERT_LE(l, 100.0);
    su += u, sn += v, snn += v * v, sl += std::log10(l);
    ++k_count[x[3]];
    ++c_count[x[4]];
  }
  // Means within 4 standard errors (the draws are fixed by the seed: not a flaky test).
  const double se = 1.0 / std::sqrt(static_cast<double>(n));
  EXPECT_NEAR(su / n, 3.0, 4 * (2 / std::sqrt(12.0)) * se);
  EXPECT_NEAR(sn / n, -1.0, 4 * 0.5 * se);
  EXPECT_NEAR(std::sqrt(snn / n - (sn / n) * (sn / n)), 0.5, 0.02);
  EXPECT_NEAR(sl / n, 1.0, 4 * (2 / std::sqrt(12.0)) * se);  // log10 of loguniform(1,100) is uniform(0,2)
  EXPECT_EQ(k_count.size(), 5u) << "integers -2..2";
  for (const auto& [v, c] : k_count) {
    EXPECT_TRUE(v == "-2" || v == "-1" || v == "0" || v == "1" || v == "2") << v;
    EXPECT_NEAR(c, n / 5.0, 4 * std::sqrt(n * 0.2 * 0.8)) << v;
  }
  EXPECT_EQ(c_count.size(), 3u);
  for (const auto& [v, c] : c_count) EXPECT_NEAR(c, n / 3.0, 4 * std::sqrt(n * (1 / 3.0) * (2 / 3.0))) << v;
}

TEST(SweepRandom, BadDistributionsNameTheParameterAndTheFix) {
  ParamSpec vec;
  vec.name = "gravity";
  vec.type = ParamSpec::Type::kVec3;
  const std::vector<std::pair<ParamSpec, std::string>> bad = {
      {RealSpec("E"), "uniform(2,1)"},     {RealSpec("E"), "normal(1,0)"},  {RealSpec("E"), "loguniform(0,1)"},
      {RealSpec("E"), "gauss(1,2)"},       {RealSpec("E"), "uniform(1)"},   {RealSpec("E"), "uniform(1,x)"},
      {RealSpec("E"), "1.5"},              {IntSpec("elements"), "uniform(1.5,3)"},
      {IntSpec("elements"), "normal(3,1)"}, {vec, "uniform(0,1)"},          {RealSpec("E"), "choice()"}};
  for (const auto& [spec, text] : bad) {
    try {
      sw::ParseDistribution(text, spec);
      ADD_FAILURE() << text << " accepted";
    } catch (const ParameterError& e) {
      EXPECT_TRUE(Contains(e.what(), "'" + spec.name + "'")) << e.what();
      EXPECT_TRUE(Contains(e.what(), text)) << e.what();
    }
  }
  // vec3 choices are separated by ';'.
  const auto d = sw::ParseDistribution("choice(0,0,-9.81;0,0,-1.62)", vec);
  EXPECT_EQ(d.choices, (std::vector<std::string>{"0,0,-9.81", "0,0,-1.62"}));
}

// ---- points ------------------------------------------------------------------------------------

TEST(SweepStudy, GridPointsVaryTheFirstAxisSlowestAndAreCanonical) {
  const auto sc = SceneNamed("pendulum");
  sw::Study st;
  st.scene = "pendulum";
  st.fixed = {{"elements", "1"}};
  st.grid = {{"t_end", {"0.5", "2e-1"}, {}}, {"damping", {"0", "0.25", "1"}, {}}};
  const auto pts = sw::ExpandPoints(st, *sc);
  ASSERT_EQ(pts.size(), 6u);
  const std::vector<std::pair<std::string, std::string>> want = {{"0.5", "0"}, {"0.5", "0.25"}, {"0.5", "1"},
                                                                 {"0.2", "0"}, {"0.2", "0.25"}, {"0.2", "1"}};
  for (std::size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(pts[i].index, static_cast<long>(i));
    ASSERT_EQ(pts[i].values.size(), 2u);
    EXPECT_EQ(pts[i].values[0], std::make_pair(std::string("t_end"), want[i].first));
    EXPECT_EQ(pts[i].values[1], std::make_pair(std::string("damping"), want[i].second));
    EXPECT_EQ(pts[i].overrides.at("elements"), "1");
    EXPECT_EQ(pts[i].overrides.at("t_end"), want[i].first);  // the run gets the canonical text
    EXPECT_EQ(pts[i].resolved.size(), sc->params().size());
  }
}

TEST(SweepStudy, EveryGridPointGetsTheSameSamples) {
  const auto sc = SceneNamed("pendulum");
  sw::Study st;
  st.grid = {{"elements", {"1", "2"}, {}}};
  sw::Axis r;
  r.name = "damping";
  r.dist.text = "uniform(0,1)";
  st.random = {r};
  st.samples = 3;
  st.seed = 11;
  const auto pts = sw::ExpandPoints(st, *sc);
  ASSERT_EQ(pts.size(), 6u);
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(pts[j].values[0].second, "1");
    EXPECT_EQ(pts[3 + j].values[0].second, "2");
    EXPECT_EQ(pts[j].values[1], pts[3 + j].values[1]) << "sample " << j;
  }
  EXPECT_NE(pts[0].values[1], pts[1].values[1]);
}

TEST(SweepStudy, BadPointsAreRefusedWithTheirIndex) {
  const auto sc = SceneNamed("pendulum");
  const auto refused = [&](const sw::Study& st, const std::vector<std::string>& words) {
    try {
      sw::ExpandPoints(st, *sc);
      ADD_FAILURE() << "accepted: " << words[0];
    } catch (const ParameterError& e) {
      for (const auto& w : words) EXPECT_TRUE(Contains(e.what(), w)) << "'" << w << "' missing: " << e.what();
    }
  };
  sw::Study st;
  st.grid = {{"damping", {"0", "-1"}, {}}};
  refused(st, {"point 1", "damping=-1", "'damping'", "'-1'"});  // ParamSet's range check
  st.grid = {{"nosuch", {"1"}, {}}};
  refused(st, {"unknown parameter 'nosuch'", "valid:"});
  st.grid = {{"damping", {"0"}, {}}, {"damping", {"1"}, {}}};
  refused(st, {"'damping'", "twice"});
  st.grid = {{"damping", {"0"}, {}}};
  st.fixed = {{"damping", "1"}};
  refused(st, {"'damping'", "fixed"});
  st = sw::Study();
  refused(st, {"nothing to sweep"});
  st.grid = {{"damping", {"0"}, {}}};
  st.samples = 2;
  refused(st, {"--samples"});
  st = sw::Study();
  sw::Axis r;
  r.name = "E";
  r.dist.text = "normal(1e6,1e6)";  // some samples are negative: E must be > 0
  st.random = {r};
  st.samples = 50;
  refused(st, {"point", "'E'", "must be > 0"});
}

TEST(SweepStudy, ProbeRunsTheScenesOwnChecksOfCombinedParameters) {
  const auto pendulum = SceneNamed("pendulum");
  sw::Study st;
  st.fixed = {{"t_end", "1e4"}};
  st.grid = {{"dt", {"1e-3", "1e-12"}, {}}};
  const auto pts = sw::ExpandPoints(st, *pendulum);  // each parameter is admissible alone
  ASSERT_EQ(pts.size(), 2u);
  const auto cols = sw::ProbePoint(*pendulum, pts[0]);
  EXPECT_TRUE(std::find(cols.begin(), cols.end(), "tip_z") != cols.end());
  try {
    sw::ProbePoint(*pendulum, pts[1]);
    ADD_FAILURE() << "dt = 1e-12 with t_end = 1e4 accepted";
  } catch (const ParameterError& e) {
    EXPECT_TRUE(Contains(e.what(), "point 1")) << e.what();
    EXPECT_TRUE(Contains(e.what(), "'dt'")) << e.what();
  }
  const auto deploy = SceneNamed("deploy");
  sw::Study d;
  d.grid = {{"L_min", {"0.2", "0.5"}, {}}};  // 0.5: a split would be undone by a merge
  const auto dp = sw::ExpandPoints(d, *deploy);
  EXPECT_NO_THROW(sw::ProbePoint(*deploy, dp[0]));
  EXPECT_THROW(sw::ProbePoint(*deploy, dp[1]), ParameterError);
}

TEST(SweepStudy, StudyFileKeysAndErrors) {
  sw::Study st;
  sw::ReadStudyJson(R"J({"description": "x", "scene": "pendulum", "set": {"elements": 2, "t_end": 0.5, "adaptive": true},
                        "grid": {"damping": [0, 0.25], "gravity": [[0, 0, -9.81], "0,0,-1.62"]},
                        "random": {"E": "uniform(1e6,2e6)"}, "samples": 4, "seed": 9,
                        "plot": ["final.tip_z", {"y": "results.energy_drift_max", "x": "E", "curves": "damping"}]})J",
                    "study.json", &st);
  EXPECT_EQ(st.scene, "pendulum");
  EXPECT_EQ(st.fixed.at("elements"), "2");
  EXPECT_EQ(st.fixed.at("t_end"), "0.5");
  EXPECT_EQ(st.fixed.at("adaptive"), "true");
  ASSERT_EQ(st.grid.size(), 2u);
  EXPECT_EQ(st.grid[0].name, "damping");  // in the file's order
  EXPECT_EQ(st.grid[0].values, (std::vector<std::string>{"0", "0.25"}));
  EXPECT_EQ(st.grid[1].values, (std::vector<std::string>{"0,0,-9.81", "0,0,-1.62"}));
  ASSERT_EQ(st.random.size(), 1u);
  EXPECT_EQ(st.random[0].dist.text, "uniform(1e6,2e6)");
  EXPECT_EQ(st.samples, 4);
  EXPECT_EQ(st.seed, 9u);
  ASSERT_EQ(st.plots.size(), 2u);
  EXPECT_EQ(st.plots[1].x, "E");
  EXPECT_EQ(st.plots[1].curves, "damping");

  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"J({"scene": "pendulum", "grid": {"damping": [0, 1]},})J", "not valid JSON"},
      {R"J({"scene": "pendulum", "gird": {"damping": [0, 1]}})J", "'gird': unknown key"},
      {R"J({"grid": {"damping": 0}})J", "'grid'.damping"},
      {R"J({"grid": {"damping": []}})J", "non-empty"},
      {R"J({"samples": 0})J", "'samples'"},
      {R"J({"seed": -1})J", "'seed'"},
      {R"J({"set": {"damping": {"a": 1}}})J", "'set'.damping"},
      {R"J([1, 2])J", "JSON object"},
      {R"J({"plot": [{"x": "damping"}]})J", "'plot'"}};
  for (const auto& [text, word] : bad) {
    sw::Study s;
    try {
      sw::ReadStudyJson(text, "bad.json", &s);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ParameterError& e) {
      EXPECT_TRUE(Contains(e.what(), "bad.json")) << e.what();
      EXPECT_TRUE(Contains(e.what(), word)) << "'" << word << "' missing: " << e.what();
    }
  }
}

// ---- the command -----------------------------------------------------------------------------

class SweepCli : public ::testing::Test {
 protected:
  ale_test::TempDir tmp_{"scene_sweep"};
  const fs::path& dir() const { return tmp_.path(); }
};

// A small 2 x 2 pendulum study: tenths of a second per point.
const std::vector<std::string> kSmall = {"sweep", "pendulum", "--set", "elements=1", "--set", "output_every=10",
                                         "--grid", "t_end=0.1,0.2", "--grid", "damping=0,0.5"};

std::vector<std::string> With(std::vector<std::string> a, const std::vector<std::string>& more) {
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

TEST_F(SweepCli, LocalSweepWritesPointsTableAndPlot) {
  const auto r = AleScene(With(kSmall, {"--out", "s", "--jobs", "2", "--plot", "final.tip_z:t_end:damping"}), dir());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_FALSE(Contains(r.err, "\r")) << "a progress bar without a terminal: " << r.err;
  const fs::path s = dir() / "s";
  // The manifest of point 2 (t_end = 0.2, damping = 0: the first grid varies slowest).
  const json p = json::parse(std::ifstream(s / "points" / "0002" / "point.json"));
  EXPECT_EQ(p["index"], 2);
  EXPECT_EQ(p["parameters"], json({{"t_end", "0.2"}, {"damping", "0"}}));
  EXPECT_EQ(p["resolved"]["elements"], "1");
  EXPECT_EQ(p["resolved"]["rho"], "7800");  // a default, resolved
  EXPECT_TRUE(Contains(p["command"], "run pendulum")) << p["command"];
  EXPECT_TRUE(Contains(p["command"], "--set t_end=0.2")) << p["command"];
  // Each point is the run that its command makes.
  const json sum = json::parse(std::ifstream(s / "points" / "0002" / "summary.json"));
  EXPECT_EQ(sum["status"], "ok");
  EXPECT_EQ(sum["parameters"], p["resolved"]);

  const Csv t = ReadCsv(s / "sweep.csv");
  ASSERT_EQ(t.rows.size(), 4u);
  const std::vector<std::string> head = {"point", "t_end", "damping", "status", "steps", "newton_iterations",
                                         "wall_time_s", "cpu_time_s", "final.t"};
  ASSERT_GE(t.columns.size(), head.size());
  EXPECT_EQ(std::vector<std::string>(t.columns.begin(), t.columns.begin() + head.size()), head);
  EXPECT_EQ(t.columns.back(), "message");
  for (const char* c : {"final.tip_z", "final.E_total", "results.energy_drift_max"})
    EXPECT_TRUE(std::find(t.columns.begin(), t.columns.end(), c) != t.columns.end()) << c;
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(t.at(i, "point"), std::to_string(i));
    EXPECT_EQ(t.at(i, "status"), "ok");
    const json si = json::parse(std::ifstream(s / "points" / ("000" + std::to_string(i)) / "summary.json"));
    EXPECT_EQ(std::stod(t.at(i, "final.tip_z")), si["final"]["tip_z"].get<double>());  // exact
    EXPECT_EQ(std::stol(t.at(i, "steps")), si["steps"].get<long>());
  }
  EXPECT_EQ(t.at(3, "t_end"), "0.2");
  EXPECT_EQ(t.at(3, "damping"), "0.5");
  EXPECT_EQ(t.at(0, "final.t"), "0.1");
  // The plot: a PNG (gnuplot-nox is a dependency of the project).
  const std::string png = ale_test::Slurp(s / "plots" / "final.tip_z_vs_t_end.png");
  ASSERT_GE(png.size(), 8u) << r.err;
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const std::string gp = ale_test::Slurp(s / "plots" / "final.tip_z_vs_t_end.gp");
  EXPECT_TRUE(Contains(gp, "title 'damping=0'") && Contains(gp, "title 'damping=0.5'")) << gp;

  // --collect gathers the same table again; a second sweep into the same directory is refused.
  const std::string before = ale_test::Slurp(s / "sweep.csv");
  EXPECT_EQ(AleScene({"sweep", "--collect", "s"}, dir()).status, 0);
  EXPECT_EQ(ale_test::Slurp(s / "sweep.csv"), before);
  const auto again = AleScene(With(kSmall, {"--out", "s"}), dir());
  EXPECT_EQ(again.status, 2);
  EXPECT_TRUE(Contains(again.err, "--resume s")) << again.err;
  // --resume of a sweep whose points are all ok recomputes nothing.
  const std::string summary = ale_test::Slurp(s / "points" / "0001" / "summary.json");
  EXPECT_EQ(AleScene({"sweep", "--resume", "s"}, dir()).status, 0);
  EXPECT_EQ(ale_test::Slurp(s / "points" / "0001" / "summary.json"), summary);
}

TEST_F(SweepCli, BadStudiesAndCommandLinesAreRefusedBeforeAnythingIsWritten) {
  std::ofstream(dir() / "broken.json") << R"J({"scene": "pendulum", "grid": {"damping": [0, 1]})J";
  std::ofstream(dir() / "typo.json") << R"J({"scene": "pendulum", "grid": {"dampnig": [0, 1]}})J";
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> words;
  };
  const std::vector<Case> cases = {
      {{"pendulum", "--grid", "nosuch=1,2"}, {"'nosuch'"}},
      {{"pendulum", "--grid", "damping=0,-1"}, {"point 1", "'damping'", "'-1'"}},
      {{"pendulum", "--set", "t_end=1e4", "--grid", "dt=1e-3,1e-12"}, {"point 1", "'dt'", "'t_end'"}},
      {{"deploy", "--grid", "L_min=0.2,0.5"}, {"point 1", "L_min", "0.5"}},
      {{"pendulum", "--random", "E=gauss(1,2)", "--samples", "2"}, {"'E'", "gauss"}},
      {{"pendulum", "--random", "E=uniform(1,2)"}, {"--samples"}},
      {{"pendulum", "--grid", "damping=0,1", "--set", "damping=2"}, {"'damping'", "fixed"}},
      {{"pendulum", "--grid", "damping=0,1", "--plot", "final.nosuch"}, {"final.nosuch", "tip_z"}},
      {{"pendulum", "--grid", "damping=0,1", "--plot", "final.tip_z:elements"}, {"'elements'", "not a swept"}},
      {{"pendulum"}, {"nothing to sweep"}},
      {{"nosuchscene", "--grid", "a=1"}, {"nosuchscene"}},
      {{"--study", "broken.json"}, {"broken.json", "not valid JSON"}},
      {{"--study", "typo.json"}, {"'dampnig'"}},
      {{"--study", "missing.json"}, {"missing.json"}},
      {{"helix", "--study", "typo.json"}, {"helix", "pendulum"}},
      {{"pendulum", "--grid", "damping=0,1", "--executor", "cloud"}, {"cloud"}},
      {{"pendulum", "--grid", "damping=0,1", "--jobs", "0"}, {"--jobs"}},
      {{"pendulum", "--grid", "damping=0,1", "--partition", "p"}, {"--partition", "slurm"}},
      {{"pendulum", "--grid", "damping=0,1", "--bogus"}, {"--bogus"}},
      {{"--resume", "o", "--grid", "damping=0,1"}, {"--grid", "--resume"}},
      {{"--resume", "nosuchdir"}, {"nosuchdir", "no sweep"}},
      {{"--collect", "nosuchdir"}, {"nosuchdir"}},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args{"sweep"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    if (c.args[0] != "--resume" && c.args[0] != "--collect") args.insert(args.end(), {"--out", "o"});
    const auto r = AleScene(args, dir());
    EXPECT_EQ(r.status, 2) << c.args[0] << " " << (c.args.size() > 1 ? c.args[1] : "") << ": " << r.err;
    for (const auto& w : c.words) EXPECT_TRUE(Contains(r.err, w)) << "'" << w << "' missing: " << r.err;
    EXPECT_FALSE(fs::exists(dir() / "o")) << c.args[0];
  }
}

TEST_F(SweepCli, ExampleStudiesAreValid) {
  for (const char* f : {"deploy_speed_nominal.json", "pendulum_random.json"}) {
    const fs::path study = fs::path(ALE_SOURCE_DIR) / "examples" / "studies" / f;
    const auto r = AleScene({"sweep", "--study", study.string(), "--dry-run", "--out", f}, dir());
    ASSERT_EQ(r.status, 0) << f << ": " << r.err;
    const json s = json::parse(std::ifstream(dir() / f / "sweep.json"));
    EXPECT_GE(s["points"].get<long>(), 4) << f;
    EXPECT_FALSE(s["plots"].empty()) << f;
    EXPECT_TRUE(fs::exists(dir() / f / "points" / "0003" / "point.json")) << f;
    EXPECT_FALSE(fs::exists(dir() / f / "points" / "0000" / "summary.json")) << "--dry-run ran a point";
  }
}

TEST_F(SweepCli, RandomSweepIsReproducibleFromItsSeed) {
  const std::vector<std::string> study = {"sweep", "pendulum", "--set", "elements=1", "--set", "t_end=0.01",
                                          "--random", "E=loguniform(1e6,4e6)", "--random", "elements=uniform(1,3)",
                                          "--samples", "5", "--seed", "3", "--dry-run"};
  ASSERT_EQ(AleScene(With(study, {"--out", "a"}), dir()).status, 2) << "elements is both fixed and random";
  std::vector<std::string> ok = study;
  ok.erase(ok.begin() + 2, ok.begin() + 4);  // without --set elements=1
  ASSERT_EQ(AleScene(With(ok, {"--out", "a"}), dir()).status, 0);
  ASSERT_EQ(AleScene(With(ok, {"--out", "b"}), dir()).status, 0);
  for (int i = 0; i < 5; ++i) {
    const std::string p = "points/000" + std::to_string(i) + "/point.json";
    const json a = json::parse(std::ifstream(dir() / "a" / p)), b = json::parse(std::ifstream(dir() / "b" / p));
    EXPECT_EQ(a["parameters"], b["parameters"]) << i;
    const int el = std::stoi(a["parameters"]["elements"].get<std::string>());
    EXPECT_TRUE(el >= 1 && el <= 3) << el;
    const double E = std::stod(a["parameters"]["E"].get<std::string>());
    EXPECT_TRUE(E >= 1e6 && E <= 4e6) << E;
  }
}

TEST_F(SweepCli, FailedPointGivesStatusOneAndIsNamed) {
  // dt = 0.5 with reuse_tangent = 5 inverts the pendulum's element at t = 1.31 (the scene
  // fails; full Newton and longer reuse happen to get through with a wrong energy); dt = 0.01
  // is fine.
  const auto r = AleScene({"sweep", "pendulum", "--set", "elements=1", "--set", "t_end=2", "--set", "reuse_tangent=5",
                           "--grid", "dt=0.01,0.5", "--out", "f"},
                          dir());
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_TRUE(Contains(r.err, "point 1 failed")) << r.err;
  EXPECT_TRUE(Contains(r.err, "--resume f")) << r.err;
  const Csv t = ReadCsv(dir() / "f" / "sweep.csv");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.at(0, "status"), "ok");
  EXPECT_EQ(t.at(1, "status"), "failed");
  EXPECT_TRUE(Contains(t.at(1, "message"), "inverted")) << t.at(1, "message");  // a message with commas, quoted
  EXPECT_EQ(AleScene({"sweep", "--collect", "f"}, dir()).status, 1);
}

TEST_F(SweepCli, ProgressBarOnATerminalOnly) {
  // `script` gives the sweep a pseudo-terminal.
  std::string cmd = "script -qec " + ale_test::ShQuote(ale_test::ShQuote(ALE_SCENE_BIN) + " sweep pendulum --set elements=1 "
                                                        "--set t_end=0.05 --grid damping=0,0.5 --out t") + " /dev/null";
  if (std::system("command -v script >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "no `script` (util-linux) for a pseudo-terminal";
  const auto r = ale_test::Shell(cmd, dir());
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_TRUE(Contains(r.out, "2/2")) << r.out;
  EXPECT_TRUE(Contains(r.out, "[#")) << r.out;
  EXPECT_TRUE(Contains(r.out, "2 ok")) << r.out;  // the closing line
}

// Nothing lost: a sweep interrupted with SIGINT stops its running points (they checkpoint) and
// exits with 130; --resume continues them from their checkpoints and leaves the finished ones
// alone, and the gathered table equals that of an uninterrupted sweep in every column but the
// wall and CPU times.
TEST_F(SweepCli, InterruptedSweepResumesToTheTableOfAnUninterruptedOne) {
  const std::vector<std::string> study = {"sweep", "pendulum", "--set", "elements=1", "--set", "output_every=10",
                                          "--grid", "t_end=0.1,3", "--grid", "damping=0,0.5", "--jobs", "2"};
  const fs::path out = dir() / "i";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_RDWR);
    ::dup2(devnull, 0), ::dup2(devnull, 1), ::dup2(devnull, 2);
    std::vector<std::string> a{ALE_SCENE_BIN};
    a.insert(a.end(), study.begin(), study.end());
    a.insert(a.end(), {"--out", out.string()});
    std::vector<char*> argv;
    for (auto& s : a) argv.push_back(s.data());
    argv.push_back(nullptr);
    ::execv(ALE_SCENE_BIN, argv.data());
    ::_exit(127);
  }
  // Wait (up to 60 s) until the long point 2 has written rows, then interrupt the sweep.
  for (int i = 0; i < 6000 && ale_test::HistoryRows(out / "points" / "0002" / "history.csv") < 5; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ::kill(pid, SIGINT);
  int raw = 0;
  ASSERT_EQ(::waitpid(pid, &raw, 0), pid);
  ASSERT_TRUE(WIFEXITED(raw));
  EXPECT_EQ(WEXITSTATUS(raw), 130);
  const Csv cut = ReadCsv(out / "sweep.csv");
  ASSERT_EQ(cut.rows.size(), 4u);
  EXPECT_EQ(cut.at(2, "status"), "interrupted");
  EXPECT_TRUE(fs::exists(out / "points" / "0002" / "checkpoint.bin"));
  std::map<int, std::string> finished;  // summaries of the points done before the interrupt
  for (int i = 0; i < 4; ++i)
    if (cut.at(i, "status") == "ok")
      finished[i] = ale_test::Slurp(out / "points" / ("000" + std::to_string(i)) / "summary.json");
  EXPECT_FALSE(finished.empty());

  const auto r = AleScene({"sweep", "--resume", out.string()}, dir());
  ASSERT_EQ(r.status, 0) << r.err;
  const json resumed = json::parse(std::ifstream(out / "points" / "0002" / "summary.json"));
  EXPECT_GT(resumed.value("resumed_from_t", -1.0), 0.0) << "point 2 was not continued from its checkpoint";
  for (const auto& [i, s] : finished)
    EXPECT_EQ(ale_test::Slurp(out / "points" / ("000" + std::to_string(i)) / "summary.json"), s) << "point " << i << " recomputed";

  const auto ref = AleScene(With(study, {"--out", "ref"}), dir());
  ASSERT_EQ(ref.status, 0) << ref.err;
  const Csv a = ReadCsv(out / "sweep.csv"), b = ReadCsv(dir() / "ref" / "sweep.csv");
  EXPECT_EQ(ale_test::DiffExceptTiming(a, b), "");
  EXPECT_NE(a.at(2, "wall_time_s"), "");
}

}  // namespace
