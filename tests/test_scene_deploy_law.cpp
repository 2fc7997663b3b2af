// The deployment law of deploy/retract (issue 8): law=oscillating prescribes the exit's material
// coordinate h_hub(t) = L_start + A sin(2 pi t / T), so the length outside the hub follows it
// exactly, the mesh splits and merges in both directions, and the mass outside the hub is
// rho W H length at every step. Bad combinations exit with status 2 naming the parameters.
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

struct LawRun {
  ale::scenes::RunOutcome outcome;
  json summary;
  std::map<std::string, std::vector<double>> columns;
};

LawRun RunDeploy(const std::map<std::string, std::string>& set, const std::string& tag) {
  const fs::path dir = fs::temp_directory_path() / ("ale_law_" + std::to_string(::getpid()) + "_" + tag);
  fs::remove_all(dir);
  LawRun r;
  for (auto& sc : ale::scenes::MakeAllScenes()) {
    if (sc->name() != "deploy") continue;
    ale::scenes::RunOptions opt;
    opt.out_dir = dir.string();
    r.outcome = ale::scenes::RunScene(*sc, ale::scenes::ParamSet(sc->params(), set), opt);
  }
  r.summary = json::parse(std::ifstream(dir / "summary.json"));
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

/// Checks a law=oscillating run: length = L0 + A sin(2 pi t / T) and mass = rho W H length at
/// every row; returns the largest |energy jump| of its events and prints what was measured.
double CheckOscillatingRun(const LawRun& r, double L0, double A, double T) {
  const double rhoA = 2738.6 * 0.154 * 0.00952;
  const auto& t = r.columns.at("t");
  const auto& len = r.columns.at("length");
  const auto& mass = r.columns.at("mass");
  double len_err = 0, mass_err = 0, ekin_max = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    len_err = std::max(len_err, std::abs(len[i] - (L0 + A * std::sin(2 * M_PI * t[i] / T))));
    mass_err = std::max(mass_err, std::abs(mass[i] - rhoA * len[i]) / (rhoA * len[i]));
    ekin_max = std::max(ekin_max, r.columns.at("E_kin")[i]);
    EXPECT_TRUE(std::isfinite(r.columns.at("E_total")[i])) << "row " << i;
  }
  EXPECT_LT(len_err, 1e-12);
  EXPECT_LT(mass_err, 1e-12);
  int inserts = 0, removes = 0;
  double jump = 0, jump_insert = 0;
  for (const auto& e : r.summary["events"]) {
    const std::string d = e["detail"];
    const auto at = d.find("energy jump ");
    EXPECT_NE(at, std::string::npos) << d;
    const double j = std::abs(std::stod(d.substr(at + 12)));
    jump = std::max(jump, j);
    if (e["kind"] == "insert") ++inserts, jump_insert = std::max(jump_insert, j);
    if (e["kind"] == "remove") ++removes;
  }
  std::printf("law=oscillating: %zu rows, %d inserts, %d removes, max |energy jump| %.3e J (inserts %.3e J), max E_kin %.4g J, "
              "ratio %.3e; length error %.1e m, mass error %.1e\n",
              t.size(), inserts, removes, jump, jump_insert, ekin_max, jump / ekin_max, len_err, mass_err);
  EXPECT_GT(inserts, 0);
  EXPECT_GT(removes, 0);
  EXPECT_LT(jump_insert, 1e-9);  // a split is exact: the old field is represented on the finer mesh
  // Every split and merge keeps the beam's linear and angular momentum about the exit to
  // round-off (momenta up to ρAL·v ≈ 11 kg · 5.7 m/s ≈ 60 N s at the peak exit speed).
  EXPECT_LT(r.summary["results"]["max_momentum_jump"].get<double>(), 1e-11);
  EXPECT_LT(r.summary["results"]["max_angular_momentum_jump"].get<double>(), 1e-11);
  // A merge cannot carry the two-element field exactly (README, known limitations); the remap
  // restores the energy where a bounded change of the patch's velocity can. Measured
  // (2026-12-17): 2.5e-5 J = 2.0e-7 of the largest kinetic energy over 2.5 s, 3.6e-4 J = 2.9e-6
  // over the 1000 events of the stress run (the later merges, after 50 s, jump more). Bound 1e-5.
  EXPECT_LT(jump, 1e-5 * ekin_max);
  return jump;
}

// A few cycles: the length follows the law exactly, mass is conserved, both kinds of events.
TEST(DeployLaw, OscillatingLengthFollowsTheLawAndMassIsConserved) {
  const LawRun r = RunDeploy({{"law", "oscillating"}, {"law_amplitude", "0.9"}, {"law_period", "1"}, {"dt", "1e-2"},
                              {"t_end", "2.5"}, {"output_every", "1"}},
                             "short");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  EXPECT_EQ(r.summary["steps"].get<long>(), 250);
  CheckOscillatingRun(r, 1.8, 0.9, 1.0);
}

TEST(DeployLaw, BadCombinationsAreParameterErrors) {
  for (const auto& set : std::vector<std::map<std::string, std::string>>{
           {{"law", "oscillating"}},                                   // t_end = 0: no natural end
           {{"law", "oscillating"}, {"t_end", "1"}, {"law_amplitude", "2"}},  // below the tip element + L_min
           {{"law", "oscillating"}, {"t_end", "1"}, {"L_total", "2"}},        // beyond L_total
       }) {
    const LawRun r = RunDeploy(set, "bad");
    EXPECT_EQ(r.outcome.exit_code, 2) << r.outcome.message;
    EXPECT_NE(r.outcome.message.find("law"), std::string::npos) << r.outcome.message;
  }
}

// Stress (label "stress"): 1000 insert/remove events from 167 cycles of the oscillating law
// (length 0.9 .. 2.7 m, period 1 s, peak exit speed 5.7 m/s, dt = 1e-2 s, 17,000 steps).
TEST(DeployLawStress, ThousandInsertAndRemoveEvents) {
  const LawRun r = RunDeploy({{"law", "oscillating"}, {"law_amplitude", "0.9"}, {"law_period", "1"}, {"dt", "1e-2"},
                              {"t_end", "170"}, {"output_every", "1"}},
                             "stress");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  EXPECT_GE(r.summary["events"].size(), 1000u);
  CheckOscillatingRun(r, 1.8, 0.9, 1.0);
}

}  // namespace
