// Stress tests (issue 8), all labelled "stress" by their suite name (tests/CMakeLists.txt):
// not in the default suite; run with `ctest --test-dir build -L stress`. Long runs, large steps,
// stiff materials and extreme deformation must either converge with physical bounds or end
// with status "failed" and a message (exit 1) — never crash, never hang, never lose output.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "run_output.hpp"
#include "scene.hpp"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct StressRun {
  ale::scenes::RunOutcome outcome;
  json summary;
  std::map<std::string, std::vector<double>> columns;
};

StressRun RunStressScene(const std::string& name, const std::map<std::string, std::string>& set, const std::string& tag) {
  const fs::path dir = fs::temp_directory_path() / ("ale_stress_" + std::to_string(::getpid()) + "_" + tag);
  fs::remove_all(dir);
  StressRun r;
  auto scenes = ale::scenes::MakeAllScenes();
  for (auto& sc : scenes) {
    if (sc->name() != name) continue;
    const ale::scenes::ParamSet params(sc->params(), set);
    ale::scenes::RunOptions opt;
    opt.out_dir = dir.string();
    r.outcome = ale::scenes::RunScene(*sc, params, opt);
  }
  std::ifstream sj(dir / "summary.json");
  r.summary = json::parse(sj);
  std::ifstream in(dir / "history.csv");
  std::string line;
  std::vector<std::string> names;
  if (std::getline(in, line)) {
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) names.push_back(c);
  }
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string c;
    for (std::size_t i = 0; i < names.size() && std::getline(ss, c, ','); ++i) r.columns[names[i]].push_back(std::stod(c));
  }
  fs::remove_all(dir);
  return r;
}

// A failure must be a clean one: status "failed", exit 1, a message, a summary.
void ExpectOkOrCleanFailure(const StressRun& r, const std::string& what) {
  if (r.outcome.status == "ok") return;
  EXPECT_EQ(r.outcome.status, "failed") << what;
  EXPECT_EQ(r.outcome.exit_code, 1) << what;
  EXPECT_FALSE(r.outcome.message.empty()) << what;
  EXPECT_TRUE(r.outcome.summary_written) << what;
  std::printf("%s: failed cleanly: %s\n", what.c_str(), r.outcome.message.c_str());
}

}  // namespace

// 10^5 steps of the undamped pendulum (1 element, dt = 1e-3, t_end = 100 s, rho_inf = 1):
// generalized-alpha with rho_inf = 1 conserves energy up to the Newton tolerance, so the drift
// must stay bounded: max |E_total - E_total(0)| <= 1e-3 max E_kin over the whole run.
TEST(SceneStress, PendulumHundredThousandSteps) {
  const StressRun r = RunStressScene("pendulum",
                         {{"elements", "1"}, {"dt", "1e-3"}, {"t_end", "100"}, {"rho_inf", "1"}, {"output_every", "100"}},
                         "pendulum");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  EXPECT_EQ(r.summary["steps"].get<long>(), 100000);
  const auto& E = r.columns.at("E_total");
  const auto& K = r.columns.at("E_kin");
  double drift = 0, kmax = 0;
  for (std::size_t i = 0; i < E.size(); ++i) drift = std::max(drift, std::abs(E[i] - E[0])), kmax = std::max(kmax, K[i]);
  std::printf("pendulum 1e5 steps: max |E - E0| = %.3e J, max E_kin = %.4f J, ratio %.3e\n", drift, kmax, drift / kmax);
  EXPECT_LT(drift, 1e-3 * kmax);
}

// Deployment at dt = 1.857e-4 s (10^5 steps to the full 3.657 m): the mass outside the hub is
// rho W H length at every row (mass conservation of the ALE mesh), and the splits are exact
// (energy jump below 1e-9 J; measured 2e-15 J at the default step).
TEST(SceneStress, DeployHundredThousandSteps) {
  const StressRun r = RunStressScene("deploy", {{"dt", "1.857e-4"}, {"output_every", "100"}}, "deploy");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  EXPECT_GE(r.summary["steps"].get<long>(), 99990);
  const double rhoA = 2738.6 * 0.154 * 0.00952;
  const auto& m = r.columns.at("mass");
  const auto& L = r.columns.at("length");
  double worst = 0;
  for (std::size_t i = 0; i < m.size(); ++i) worst = std::max(worst, std::abs(m[i] - rhoA * L[i]) / (rhoA * L[i]));
  EXPECT_LT(worst, 1e-9);
  EXPECT_GE(r.summary["events"].size(), 3u);
  EXPECT_LT(r.summary["results"]["max_energy_jump"].get<double>(), 1e-9);
  const auto& E = r.columns.at("E_total");
  for (double e : E) EXPECT_TRUE(std::isfinite(e));
  std::printf("deploy 1e5 steps: %zu events, max mass error %.2e, max energy jump %.3e J\n", r.summary["events"].size(),
              worst, r.summary["results"]["max_energy_jump"].get<double>());
}

// Large steps on a stiff material: a steel cantilever made 5000 times stiffer (E = 1e15 Pa)
// under a tip load, stepped at dt = 0.05 s (hundreds of its periods per step): converges (the
// generalized-alpha method is unconditionally stable) or reports a failure, never crashes.
TEST(SceneStress, LargeStepsOnAStiffMaterial) {
  for (const std::string dt : {"0.05", "1"}) {
    const StressRun r = RunStressScene("cantilever", {{"mode", "dynamic"}, {"E", "1e15"}, {"dt", dt}, {"t_end", "2"}, {"rho_inf", "0.5"}},
                           "stiff" + dt);
    ExpectOkOrCleanFailure(r, "stiff cantilever dt = " + dt);
    if (r.outcome.status == "ok") {
      // static deflection P L^3 / (3 E I) = 1000 * 8 / (3 * 1e15 * 8.33e-6) = 3.2e-7 m
      EXPECT_NEAR(r.columns.at("tip_z").back(), -3.2e-7, 1e-7);
    }
  }
}

// Extreme deformation: the helix beam (EI = 100 N m^2, L = 10 m) rolled up by a pure end
// moment M = 2 pi n EI / L into n = 3 and n = 10 full loops in few load steps. A pure moment
// bends the beam into a circle of radius EI / M: with n whole loops the tip returns to the root.
TEST(SceneStress, BeamBentIntoLoops) {
  for (int loops : {3, 10}) {
    const double M = 2 * M_PI * loops * 100.0 / 10.0;
    const StressRun r = RunStressScene("helix",
                           {{"moment", std::to_string(M)}, {"force", "0"}, {"elements", "40"}, {"load_steps", "20"},
                            {"adaptive", "true"}},
                           "loops" + std::to_string(loops));
    ExpectOkOrCleanFailure(r, std::to_string(loops) + " loops");
    if (r.outcome.status == "ok") {
      const double x = r.columns.at("tip_x").back(), y = r.columns.at("tip_y").back(), z = r.columns.at("tip_z").back();
      std::printf("%d loops: tip at (%.4f, %.4f, %.4f)\n", loops, x, y, z);
      EXPECT_LT(std::sqrt(x * x + y * y + z * z), 0.05 * 10.0);
    }
  }
}
