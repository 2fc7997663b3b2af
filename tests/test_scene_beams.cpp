// The beam scenes (scenes/scene_beams.cpp) run end to end: in-process through RunScene (the
// same path as `ale_scene run`, writing history.csv / summary.json into a temp dir), and the
// parameter refusal through the ale_scene binary (exit status 2). Bounds are set from
// measured values (stated next to each); HelixStress runs only with the `stress` label.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "run_output.hpp"
#include "scene.hpp"
#include "scene_test_util.hpp"

#ifndef ALE_SCENE_BIN
#error "ALE_SCENE_BIN must be defined (tests/CMakeLists.txt)"
#endif

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Overrides = std::map<std::string, std::string>;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

using ale_test::History;
const auto& ReadHistory = ale_test::ReadHistoryCsv;

struct SceneRun {
  ale::scenes::RunOutcome outcome;
  json summary;
  History history;
  double seconds = 0;
};

class SceneBeams : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ale_test_scene_beams_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  /// Runs scene `name` in-process with `set` into dir_/`tag`.
  SceneRun RunInProcess(const std::string& name, const Overrides& set, const std::string& tag) {
    SceneRun r;
    auto scenes = ale::scenes::MakeAllScenes();
    ale::scenes::Scene* sc = nullptr;
    for (auto& s : scenes)
      if (s->name() == name) sc = s.get();
    if (!sc) {
      ADD_FAILURE() << "no scene " << name;
      return r;
    }
    const ale::scenes::ParamSet params(sc->params(), set);
    ale::scenes::RunOptions opt;
    opt.out_dir = (dir_ / tag).string();
    const auto t0 = std::chrono::steady_clock::now();
    r.outcome = ale::scenes::RunScene(*sc, params, opt);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.summary = json::parse(Slurp(dir_ / tag / "summary.json"));
    r.history = ReadHistory(dir_ / tag / "history.csv");
    return r;
  }

  struct Cli {
    int status = -1;
    std::string err;
  };
  Cli RunCli(const std::vector<std::string>& args) const {
    auto quote = [](const std::string& s) {
      std::string q = "'";
      for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      return q + "'";
    };
    std::string cmd = "cd " + quote(dir_.string()) + " && " + quote(ALE_SCENE_BIN);
    for (const auto& a : args) cmd += " " + quote(a);
    cmd += " >" + quote((dir_ / "stdout.txt").string()) + " 2>" + quote((dir_ / "stderr.txt").string()) + " </dev/null";
    const int raw = std::system(cmd.c_str());
    Cli c;
    c.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    c.err = Slurp(dir_ / "stderr.txt");
    return c;
  }

  fs::path dir_;
};

// ---------------------------------------------------------------------------------------------
// Pendulum (seed §4.2)
// ---------------------------------------------------------------------------------------------
// Energy bookkeeping with damping: the work done by the mass-proportional damping force
// (E_damp, trapezoidal integral of α q̇ᵀMq̇) closes the balance E_total + E_damp = E(0).
TEST_F(SceneBeams, DampedPendulumEnergyBalanceCloses) {
  const SceneRun r = RunInProcess(
      "pendulum", {{"elements", "1"}, {"dt", "1e-3"}, {"t_end", "0.5"}, {"rho_inf", "1"}, {"damping", "2"}}, "pd");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  const auto E = r.history.column("E_total"), W = r.history.column("E_damp"), K = r.history.column("E_kin");
  ASSERT_EQ(E.size(), W.size());
  double drift = 0;
  for (size_t i = 0; i < E.size(); ++i) drift = std::max(drift, std::abs(E[i] + W[i] - E[0] - W[0]));
  const double kmax = *std::max_element(K.begin(), K.end());
  std::printf("damped pendulum: E_damp(end) = %.4f J, max|E_total + E_damp - E(0)| = %.3e J (%.2e of max E_kin)\n",
              W.back(), drift, drift / kmax);
  EXPECT_GT(W.back(), 0.05 * kmax) << "damping must dissipate a visible part of the energy";
  // Without the damping work the balance would be off by W.back(); with it, by the time
  // discretisation only.
  EXPECT_LT(drift, 5e-5 * kmax);  // measured 6.3e-6
}

TEST_F(SceneBeams, PendulumEnergyDrift) {
  // 1 element, dt = 1e-3, t_end = 1, ρ∞ = 1, undamped.
  const SceneRun r = RunInProcess("pendulum", {{"elements", "1"}, {"dt", "1e-3"}, {"t_end", "1"}, {"rho_inf", "1"}},
                                  "p");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  const auto E = r.history.column("E_total"), K = r.history.column("E_kin");
  ASSERT_EQ(E.size(), 1001u);
  double drift = 0;
  for (double e : E) drift = std::max(drift, std::abs(e - E[0]));
  const double kmax = *std::max_element(K.begin(), K.end());
  const double rel = drift / kmax;
  std::printf("pendulum: max|E_total − E_total(0)| = %.4e J, max E_kin = %.4f J, ratio %.3e (%.2f s)\n", drift, kmax,
              rel, r.seconds);
  // The scene's own summary values agree with the history.
  EXPECT_NEAR(r.summary["results"]["energy_drift_max"].get<double>(), drift, 1e-12 + 1e-9 * drift);
  EXPECT_NEAR(r.summary["results"]["kinetic_energy_max"].get<double>(), kmax, 1e-9 * kmax);
  // Measured 2.17e-5 (1.70e-3 J of 78.07 J); bound ≈ 3x.
  EXPECT_LT(rel, 6.5e-5);
  EXPECT_GT(kmax, 10.0) << "the pendulum must actually swing";
}

// The same with the locking remedy (ElementOptions::locking, docs/locking.md): the decoupled law
// is hyperelastic (W = μ E:E + ½λ_t (E_xx + E_yy)² + μν E_hh²), so ρ∞ = 1 conserves the energy
// to the same order; the bound is PendulumEnergyDrift's.
TEST_F(SceneBeams, PendulumEnergyDriftWithTheLockingRemedy) {
  const SceneRun r = RunInProcess(
      "pendulum", {{"elements", "1"}, {"dt", "1e-3"}, {"t_end", "1"}, {"rho_inf", "1"}, {"locking", "decoupled"}}, "pl");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  const auto E = r.history.column("E_total"), K = r.history.column("E_kin");
  double drift = 0;
  for (double e : E) drift = std::max(drift, std::abs(e - E[0]));
  const double kmax = *std::max_element(K.begin(), K.end());
  std::printf("pendulum, locking=decoupled: max|E_total − E_total(0)| / max E_kin = %.3e\n", drift / kmax);
  EXPECT_LT(drift / kmax, 6.5e-5);
  EXPECT_GT(kmax, 10.0);
}

// `locking`: the plain element stays selectable (`none`), the remedy is the plain element at ν = 0
// (same history, bit for bit), and at ν = 0.3 the remedy is what brings the clamped cantilever to
// beam theory (Timoshenko with κ = 5/6, the scene's beam_theory_tip_uz; docs/locking.md: the plain
// element with 8 elements through 2 m x 0.1 m x 0.1 m is ≈ 1.9 % too stiff at ν = 0.3).
TEST_F(SceneBeams, LockingNoneIsThePlainElementAndTheRemedyReachesBeamTheory) {
  const auto tip = [](const SceneRun& r) { return r.history.column("tip_z").back(); };
  const SceneRun n0 = RunInProcess("cantilever", {{"locking", "none"}}, "ln0");
  const SceneRun d0 = RunInProcess("cantilever", {{"locking", "decoupled"}}, "ld0");
  ASSERT_EQ(n0.outcome.status, "ok");
  ASSERT_EQ(d0.outcome.status, "ok");
  EXPECT_EQ(n0.history.rows, d0.history.rows) << "at nu = 0 the remedy must be the plain element";
  const SceneRun n3 = RunInProcess("cantilever", {{"locking", "none"}, {"nu", "0.3"}}, "ln3");
  const SceneRun d3 = RunInProcess("cantilever", {{"nu", "0.3"}}, "ld3");  // default: decoupled
  ASSERT_EQ(d3.summary["parameters"]["locking"], "decoupled");
  const double beam = d3.summary["results"]["beam_theory_tip_uz"].get<double>();
  // tip_z − height/2 is the deflection of the centroid; the beam starts at z = H/2
  const double z0 = d3.history.column("tip_z").front();
  const double en = (tip(n3) - z0) / beam - 1, ed = (tip(d3) - z0) / beam - 1;
  std::printf("cantilever nu = 0.3, 8 elements: plain %+.3e, decoupled %+.3e vs Timoshenko\n", en, ed);
  EXPECT_LT(std::abs(ed), 5e-3);
  EXPECT_LT(en, -1e-2) << "the plain element should lock here (else this test does not see the remedy)";
}

TEST_F(SceneBeams, PendulumElementCountsAgree) {
  // tip_z histories of 1, 2, 4 elements vs 8 (t_end = 0.5, dt = 1e-3), relative to the
  // amplitude max|tip_z − tip_z(0)| of the 8-element run.
  std::map<int, std::vector<double>> z;
  for (int n : {8, 4, 2, 1}) {
    const SceneRun r = RunInProcess("pendulum", {{"elements", std::to_string(n)}, {"dt", "1e-3"}, {"t_end", "0.5"}},
                                    "p" + std::to_string(n));
    ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
    z[n] = r.history.column("tip_z");
    std::printf("  %d element(s): %.2f s\n", n, r.seconds);
  }
  const auto& ref = z[8];
  double amp = 0;
  for (double v : ref) amp = std::max(amp, std::abs(v - ref[0]));
  std::printf("pendulum tip_z amplitude (8 elements) %.4f m\n", amp);
  double last = 1e300;
  for (int n : {1, 2, 4}) {
    ASSERT_EQ(z[n].size(), ref.size());
    double d = 0;
    for (size_t i = 0; i < ref.size(); ++i) d = std::max(d, std::abs(z[n][i] - ref[i]));
    std::printf("  %d element(s): max |Δtip_z| = %.4e m = %.2f %% of the amplitude\n", n, d, 100 * d / amp);
    // measured 4.29 %, 3.22 %, 1.64 % for 1, 2, 4 elements
    EXPECT_LT(d / amp, 0.06) << n;
    EXPECT_LT(d, last) << n;
    last = d;
  }
  EXPECT_GT(amp, 0.3);
}

TEST_F(SceneBeams, PendulumStableForRhoInfRange) {
  // Every run: status ok, finite, E_total never above E(0) by more than a small tolerance,
  // and bounded below (no blow-up, no large dissipation in 1000 steps).
  for (const char* rho : {"0.5", "0.6", "0.7", "0.8", "0.9", "1"}) {
    const SceneRun r = RunInProcess("pendulum", {{"rho_inf", rho}, {"t_end", "1"}}, std::string("r") + rho);
    ASSERT_EQ(r.outcome.status, "ok") << rho << ": " << r.outcome.message;
    const auto E = r.history.column("E_total"), K = r.history.column("E_kin");
    const double kmax = *std::max_element(K.begin(), K.end());
    double up = -1e300, down = 0;
    for (double e : E) {
      up = std::max(up, e - E[0]);
      down = std::max(down, E[0] - e);
    }
    bool finite = true;
    for (const auto& row : r.history.rows)
      for (double x : row) finite = finite && std::isfinite(x);
    std::printf("rho_inf %-3s: max(E − E0) = %+.3e, max(E0 − E) = %.3e, relative to max E_kin %.3e / %.3e\n", rho, up,
                down, up / kmax, down / kmax);
    EXPECT_TRUE(finite) << rho;
    EXPECT_EQ(E.size(), 1001u) << rho;
    // Generalized-α is not strictly dissipative on this nonlinear system: the energy carries an
    // O(h²) error that oscillates with the swing (±1e-3 J here), also for ρ∞ < 1. Measured
    // max(E − E0)/E_kin,max = 4.9e-7 (ρ∞ 0.5) .. 6.7e-7 (0.8, 1); max(E0 − E)/E_kin,max =
    // 3.6e-5 (0.5) .. 2.2e-5 (1). Bounds ≈ 3x.
    EXPECT_LT(up, 2e-6 * kmax) << rho;
    EXPECT_LT(down, 1.1e-4 * kmax) << rho;
    if (std::string(rho) == "1") {
      EXPECT_LT(std::max(up, down), 6.5e-5 * kmax) << rho << ": the drift bound of PendulumEnergyDrift";
    }
  }
}

TEST_F(SceneBeams, PendulumQuadratureMatchesInvariant) {
  // Gauss 7 integrates the SVK force exactly, like the invariant tensors: same trajectory.
  const Overrides base = {{"t_end", "0.3"}};
  Overrides q = base, inv = base;
  q["elastic_path"] = "quadrature";
  q["quadrature"] = "7";
  inv["elastic_path"] = "invariant";
  const SceneRun a = RunInProcess("pendulum", q, "q7"), b = RunInProcess("pendulum", inv, "inv");
  ASSERT_EQ(a.outcome.status, "ok") << a.outcome.message;
  ASSERT_EQ(b.outcome.status, "ok") << b.outcome.message;
  double d = 0;
  for (const char* c : {"tip_x", "tip_y", "tip_z"}) {
    const auto x = a.history.column(c), y = b.history.column(c);
    ASSERT_EQ(x.size(), y.size());
    for (size_t i = 0; i < x.size(); ++i) d = std::max(d, std::abs(x[i] - y[i]));
  }
  std::printf("quadrature 7 vs invariant: max |Δtip| = %.3e m over %zu rows (%.2f s / %.2f s)\n", d,
              a.history.rows.size(), a.seconds, b.seconds);
  // measured ~1e-13 m; the brief's target 1e-8
  EXPECT_LT(d, 1e-8);
}

// Every linear solver backend gives the same trajectory (the pendulum's iteration matrix is
// symmetric positive definite, so `auto` takes CHOLMOD's Cholesky path).
TEST_F(SceneBeams, PendulumLinearSolversAgree) {
  const SceneRun ref = RunInProcess("pendulum", {{"t_end", "0.2"}, {"elements", "2"}}, "slu");
  ASSERT_EQ(ref.outcome.status, "ok") << ref.outcome.message;
  for (const char* ls : {"auto", "umfpack", "klu"}) {
    const SceneRun r = RunInProcess("pendulum", {{"t_end", "0.2"}, {"elements", "2"}, {"linear_solver", ls}}, ls);
    ASSERT_EQ(r.outcome.status, "ok") << ls << ": " << r.outcome.message;
    const auto x = ref.history.column("tip_z"), y = r.history.column("tip_z");
    ASSERT_EQ(x.size(), y.size());
    double d = 0;
    for (size_t i = 0; i < x.size(); ++i) d = std::max(d, std::abs(x[i] - y[i]));
    EXPECT_LT(d, 1e-9) << ls;
  }
}

// ---------------------------------------------------------------------------------------------
// Cantilever
// ---------------------------------------------------------------------------------------------
TEST_F(SceneBeams, CantileverDynamicOscillatesAboutStatic) {
  // Sudden tip load from rest: tip_z oscillates between 0 and ≈ 2 δ_static; its mean over
  // whole periods (from t = 0 to the last return to a local maximum near 0) ≈ δ_static.
  const SceneRun st = RunInProcess("cantilever", {{"mode", "static"}}, "static");
  ASSERT_EQ(st.outcome.status, "ok") << st.outcome.message;
  const double zs = st.history.column("tip_z").back();
  const SceneRun dy =
      RunInProcess("cantilever", {{"mode", "dynamic"}, {"dt", "5e-4"}, {"t_end", "0.1"}}, "dynamic");
  ASSERT_EQ(dy.outcome.status, "ok") << dy.outcome.message;
  const auto t = dy.history.column("t"), z = dy.history.column("tip_z");
  ASSERT_GT(z.size(), 100u);
  // last local maximum (z close to 0 again)
  size_t end = 0;
  for (size_t i = 1; i + 1 < z.size(); ++i)
    if (z[i] >= z[i - 1] && z[i] >= z[i + 1] && z[i] > 0.5 * zs) end = i;
  ASSERT_GT(end, 10u) << "no full period in the run";
  double integral = 0;
  for (size_t i = 0; i < end; ++i) integral += 0.5 * (z[i] + z[i + 1]) * (t[i + 1] - t[i]);
  const double mean = integral / (t[end] - t[0]);
  const double zmin = *std::min_element(z.begin(), z.end());
  std::printf("cantilever: static tip_z %.6e, dynamic mean over [0, %.4f] %.6e (%+.2f %%), min %.6e (%.3f x static); "
              "%.2f s + %.2f s\n",
              zs, t[end], mean, 100 * (mean / zs - 1), zmin, zmin / zs, st.seconds, dy.seconds);
  // measured: mean +0.74 % off (higher modes, numerical damping of ρ∞ = 0.9), peak 1.973 x static
  EXPECT_NEAR(mean / zs, 1.0, 0.03);
  EXPECT_NEAR(zmin / zs, 2.0, 0.1);
}

// ---------------------------------------------------------------------------------------------
// Parameter refusal (ale_scene binary): every bounded numeric parameter of every scene.
// ---------------------------------------------------------------------------------------------
TEST_F(SceneBeams, OutOfRangeParametersAreRefused) {
  const auto scenes = ale::scenes::MakeAllScenes();
  int checked = 0;
  for (const auto& sc : scenes) {
    const json d = json::parse(ale::scenes::DescribeJson(*sc));
    for (const auto& p : d["parameters"]) {
      const std::string type = p["type"], name = p["name"];
      if (type == "vec3") {
        for (const char* bad : {"1,2", "1,2,3,4", "a,b,c", "1;2;3", ""}) {
          const Cli r = RunCli({"run", sc->name(), "--set", name + "=" + bad, "--out", "o"});
          EXPECT_EQ(r.status, 2) << sc->name() << " " << name << "=" << bad;
          EXPECT_NE(r.err.find("'" + name + "'"), std::string::npos) << r.err;
          ++checked;
        }
        continue;
      }
      if (type != "real" && type != "int") continue;
      std::vector<double> bad;
      if (!p["min"].is_null()) {
        const double lo = p["min"];
        bad.push_back(lo - std::max(1.0, std::abs(lo)));
        if (p["min_exclusive"].get<bool>()) bad.push_back(lo);
      }
      if (!p["max"].is_null()) {
        const double hi = p["max"];
        bad.push_back(hi + std::max(1.0, std::abs(hi)));
        if (p["max_exclusive"].get<bool>()) bad.push_back(hi);
      }
      for (double v : bad) {
        char buf[64];
        if (type == "int") {
          std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v));
        } else {
          std::snprintf(buf, sizeof buf, "%.17g", v);
        }
        const Cli r = RunCli({"run", sc->name(), "--set", name + "=" + buf, "--out", "o"});
        EXPECT_EQ(r.status, 2) << sc->name() << " " << name << "=" << buf << ": " << r.err;
        EXPECT_NE(r.err.find("'" + name + "'"), std::string::npos) << r.err;
        ++checked;
      }
    }
  }
  EXPECT_FALSE(fs::exists(dir_ / "o")) << "no output for refused parameters";
  std::printf("%d refused values checked\n", checked);
  EXPECT_GT(checked, 30);
}

// ---------------------------------------------------------------------------------------------
// Helix (seed §4.1)
// ---------------------------------------------------------------------------------------------
double TipTorsionOverPi(const SceneRun& r) { return r.summary["final"]["tip_torsion"].get<double>() / M_PI; }

TEST_F(SceneBeams, HelixWithTheMixedTangentMatchesThePaperInHundredLoadSteps) {
  // The paper's 100 elements, λ 0 → 1 in 100 load steps with the mixed-stress tangent (the
  // scene's default). End torsion against the paper's 0.2556 π (seed §4.1, 1000 steps).
  const SceneRun r = RunInProcess("helix", {{"load_steps", "100"}}, "helix100");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  const double tw = TipTorsionOverPi(r);
  std::printf("helix, 100 load steps, mixed tangent: tip_torsion/pi %.6f (paper 0.2556), %ld steps, %ld Newton "
              "iterations, %.1f s\n",
              tw, r.outcome.steps, r.summary["newton_iterations"].get<long>(), r.seconds);
  EXPECT_DOUBLE_EQ(r.summary["final"]["lambda"].get<double>(), 1.0);
  EXPECT_NEAR(r.summary["results"]["final_torsion_over_pi"].get<double>(), tw, 1e-12);
  // measured 0.254089 (103 steps, 1417 iterations); bound ±0.01
  EXPECT_NEAR(tw, 0.2556, 0.01);
}

TEST_F(SceneBeams, HelixStandardAndMixedTangentsReachTheSameEquilibrium) {
  // Coarse (10 elements, 50 load steps) so that the standard tangent finishes in seconds: both
  // Newton variants solve the same residual, so their end states agree to the tolerance.
  // measured: standard 6501 iterations (139 steps with cuts), mixed 638 (54 steps);
  // torsion −0.932587482799 vs −0.932587482798. (The counts depend on round-off — 6040 and 594
  // with AVX2 — so only their order is asserted.)
  const SceneRun s = RunInProcess("helix", {{"elements", "10"}, {"load_steps", "50"}, {"tangent", "standard"}}, "std");
  const SceneRun m = RunInProcess("helix", {{"elements", "10"}, {"load_steps", "50"}, {"tangent", "mixed"}}, "mix");
  ASSERT_EQ(s.outcome.status, "ok") << s.outcome.message;
  ASSERT_EQ(m.outcome.status, "ok") << m.outcome.message;
  const long its = s.summary["newton_iterations"].get<long>(), itm = m.summary["newton_iterations"].get<long>();
  std::printf("helix, 10 elements: standard %ld iterations, mixed %ld; torsion/pi %.12f vs %.12f\n", its, itm,
              TipTorsionOverPi(s), TipTorsionOverPi(m));
  for (const char* c : {"tip_x", "tip_y", "tip_z"})
    EXPECT_NEAR(s.summary["final"][c].get<double>(), m.summary["final"][c].get<double>(), 1e-8) << c;
  EXPECT_NEAR(TipTorsionOverPi(s), TipTorsionOverPi(m), 1e-8);
  EXPECT_LT(itm, its);
}

TEST_F(SceneBeams, PendulumWithTheMixedTangentFollowsTheSameMotion) {
  // Generalized-α with the mixed-stress tangent (predictor = first increment) solves the same
  // residual per step: the motion agrees to the Newton tolerance. The run's CPU time is
  // reported and bounded by the wall time (one thread).
  const Overrides base = {{"elements", "4"}, {"t_end", "0.3"}};
  Overrides mixed = base;
  mixed["tangent"] = "mixed";
  const SceneRun s = RunInProcess("pendulum", base, "std"), m = RunInProcess("pendulum", mixed, "mix");
  ASSERT_EQ(s.outcome.status, "ok") << s.outcome.message;
  ASSERT_EQ(m.outcome.status, "ok") << m.outcome.message;
  for (const char* c : {"tip_x", "tip_z"})
    EXPECT_NEAR(s.summary["final"][c].get<double>(), m.summary["final"][c].get<double>(), 1e-9) << c;
  std::printf("pendulum 0.3 s: standard %ld, mixed %ld Newton iterations; CPU %.3f s, wall %.3f s\n",
              s.summary["newton_iterations"].get<long>(), m.summary["newton_iterations"].get<long>(),
              s.summary["cpu_time_s"].get<double>(), s.summary["wall_time_s"].get<double>());
  EXPECT_GT(s.summary["cpu_time_s"].get<double>(), 0.0);
  EXPECT_LE(s.summary["cpu_time_s"].get<double>(), s.summary["wall_time_s"].get<double>() * 1.05 + 0.01);
}

// The paper's setting (1000 load steps) with both tangents: minutes — stress label only.
class HelixStress : public SceneBeams {};

TEST_F(HelixStress, ReachesFullLoad) {
  // Named *Stress*: excluded from the default run; `ctest --test-dir build -L stress`.
  SceneRun r[2];
  const char* tangents[2] = {"mixed", "standard"};
  for (int k = 0; k < 2; ++k) {
    r[k] = RunInProcess("helix", {{"tangent", tangents[k]}, {"load_steps", "1000"}, {"output_every", "10"}}, tangents[k]);
    ASSERT_EQ(r[k].outcome.status, "ok") << r[k].outcome.message;
    const json& fin = r[k].summary["final"];
    const double tw = TipTorsionOverPi(r[k]);
    std::printf("helix, %s tangent: lambda %.6f, tip_torsion/pi %.9f (paper 0.2556), %ld steps, %ld iterations, "
                "%.1f s\n",
                tangents[k], fin["lambda"].get<double>(), tw, r[k].outcome.steps,
                r[k].summary["newton_iterations"].get<long>(), r[k].seconds);
    EXPECT_DOUBLE_EQ(fin["lambda"].get<double>(), 1.0);
    EXPECT_NEAR(r[k].summary["results"]["final_torsion_over_pi"].get<double>(), tw, 1e-12);
    // measured 0.254089 (100 elements, 1000 load steps); bound ±0.01
    EXPECT_NEAR(tw, 0.2556, 0.01);
  }
  EXPECT_NEAR(TipTorsionOverPi(r[0]), TipTorsionOverPi(r[1]), 1e-8);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Axially moving beam (seed §4.3): deploy and retract with boundary elements
// ---------------------------------------------------------------------------------------------
namespace {
constexpr double kDepA = 0.154 * 0.00952, kDepRho = 2738.6, kDepE = 6.8335e10;
constexpr double kDepI = 0.154 * 0.00952 * 0.00952 * 0.00952 / 12.0;

// Worst relative deviation of the tip's oscillation periods (from zero crossings before t_max)
// from 2π/ω, ω = 1.8751² √(EI/(ρ A L⁴)) √κ at the length L(t) = L0 + v t at mid-period.
double WorstPeriodError(const std::vector<double>& t, const std::vector<double>& z, double t_max, double L0, double v,
                        double kappa, size_t* periods) {
  std::vector<double> crossings;
  for (size_t i = 1; i < t.size() && t[i] < t_max; ++i)
    if ((z[i - 1] < 0) != (z[i] < 0)) crossings.push_back(t[i - 1] + (t[i] - t[i - 1]) * z[i - 1] / (z[i - 1] - z[i]));
  double worst = 0;
  *periods = crossings.size() < 3 ? 0 : crossings.size() - 2;
  for (size_t k = 2; k < crossings.size(); ++k) {
    const double T = crossings[k] - crossings[k - 2], tm = 0.5 * (crossings[k] + crossings[k - 2]);
    const double Lm = L0 + v * tm;
    const double w = 1.8751 * 1.8751 * std::sqrt(kDepE * kDepI / (kDepRho * kDepA * Lm * Lm * Lm * Lm)) * std::sqrt(kappa);
    worst = std::max(worst, std::abs(T * w / (2 * M_PI) - 1));
  }
  return worst;
}
}  // namespace

TEST_F(SceneBeams, DeployOscillatesAtCantileverFrequencyAndSplitsSmoothly) {
  const SceneRun r =
      RunInProcess("deploy", {{"t_end", "3.2"}, {"dt", "2e-3"}, {"output_every", "1"}}, "deploy");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  const auto t = r.history.column("t"), z = r.history.column("tip_transverse"), L = r.history.column("length"),
             n = r.history.column("n_elements"), mass = r.history.column("mass");
  // Mass outside the hub = ρ A L(t) at every row.
  double mass_err = 0;
  for (size_t i = 0; i < t.size(); ++i) mass_err = std::max(mass_err, std::abs(mass[i] / (kDepRho * kDepA * L[i]) - 1));
  EXPECT_LT(mass_err, 1e-12);
  // One split at L = 1.8 + 0.9 − 0.6 ... i.e. when the boundary element reaches L_max = 0.9 (t = 3 s).
  const auto& ev = r.summary["events"];
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0]["kind"], "insert");
  EXPECT_EQ(ev[0]["n_elements"], 4);
  EXPECT_NEAR(ev[0]["t"].get<double>(), 3.0, 2.5e-3);
  // Energy and position are continuous across the split (new nodes come from the interpolation).
  EXPECT_LT(r.summary["results"]["max_energy_jump"].get<double>(), 1e-9);  // measured 2e-15 J
  double max_dz = 0, dz_event = 0;
  for (size_t i = 1; i < t.size(); ++i) {
    const double d = std::abs(z[i] - z[i - 1]);
    if (n[i] != n[i - 1]) dz_event = std::max(dz_event, d);
    else max_dz = std::max(max_dz, d);
  }
  EXPECT_LE(dz_event, 1.5 * max_dz) << "tip jumps at the split";
  // Oscillation period against the first cantilever frequency of the current length.
  // Reference: ω1(L) = 1.8751² √(EI/(ρ A L⁴)) (Euler–Bernoulli), corrected by the model's
  // static stiffness ratio κ = P_model/P_beam (from the pre-load that produced δ0; with
  // locking=none ν = 0.3 makes the ANCF solid stiffer: Poisson locking), ω = ω1 √κ. Tolerance 4 %, the sum of: the
  // difference between the static (tip-load) and the first-mode stiffness ratio (≈ 1 %), the
  // length change during a period (v T / L ≈ 2 %, to first order removed by taking L at
  // mid-period), the axial-speed effect v/(ω L) < 0.5 % and the 3-element discretisation of the
  // mode shape (≈ 0.5 %). Measured: 2.7 % worst (the first periods).
  const double kappa = r.summary["results"]["preload_force"].get<double>() /
                       r.summary["results"]["preload_force_beam_theory"].get<double>();
  size_t periods = 0;
  const double worst = WorstPeriodError(t, z, 2.9, 1.8, 0.1, kappa, &periods);
  ASSERT_GE(periods, 4u);
  std::printf("deploy: stiffness ratio %.4f, %zu periods, worst period error vs cantilever %.3e, mass err %.1e\n",
              kappa, periods, worst, mass_err);
  EXPECT_LT(worst, 0.04);
  // With the locking remedy (locking=decoupled, the scene's default; docs/locking.md) the model's
  // static stiffness is beam theory's and the periods match ω1(L) itself, uncorrected: the
  // accuracy the remedy is for, 1.5 % per cycle (the plain element: κ = 1.09, 5–7 % here).
  const double worst_beam = WorstPeriodError(t, z, 2.9, 1.8, 0.1, 1.0, &periods);
  std::printf("deploy: worst period error vs the Euler–Bernoulli cantilever (kappa = 1) %.3e\n", worst_beam);
  EXPECT_NEAR(kappa, 1.0, 5e-3);
  EXPECT_LT(worst_beam, 0.015);
}

TEST_F(SceneBeams, RetractMergesBoundaryElement) {
  const SceneRun r = RunInProcess("retract", {{"t_end", "3.2"}, {"dt", "2e-3"}, {"output_every", "1"}}, "retract");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  const auto t = r.history.column("t"), L = r.history.column("length"), mass = r.history.column("mass"),
             Es = r.history.column("E_strain"), n = r.history.column("n_elements"),
             z = r.history.column("tip_transverse");
  // Oscillation at the first cantilever frequency of the current length (same reference and
  // 4 % tolerance as the deploy test; the pre-load's stiffness ratio κ for the 3 m beam).
  {
    const double kappa = r.summary["results"]["preload_force"].get<double>() /
                         r.summary["results"]["preload_force_beam_theory"].get<double>();
    size_t periods = 0;
    const double worst = WorstPeriodError(t, z, 2.95, 3.0, -0.1, kappa, &periods);
    std::printf("retract: stiffness ratio %.4f, %zu periods, worst period error vs cantilever %.3e\n", kappa,
                periods, worst);
    ASSERT_GE(periods, 1u);
    EXPECT_LT(worst, 0.04);
    // the remedy (default): beam theory's stiffness and periods, as in the deploy test
    const double worst_beam = WorstPeriodError(t, z, 2.95, 3.0, -0.1, 1.0, &periods);
    std::printf("retract: worst period error vs the Euler–Bernoulli cantilever (kappa = 1) %.3e\n", worst_beam);
    EXPECT_NEAR(kappa, 1.0, 5e-3);
    EXPECT_LT(worst_beam, 0.015);
  }
  double mass_err = 0;
  for (size_t i = 0; i < t.size(); ++i) mass_err = std::max(mass_err, std::abs(mass[i] / (kDepRho * kDepA * L[i]) - 1));
  EXPECT_LT(mass_err, 1e-12);
  const auto& ev = r.summary["events"];
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0]["kind"], "remove");
  EXPECT_EQ(ev[0]["n_elements"], 4);
  EXPECT_NEAR(ev[0]["t"].get<double>(), 3.0, 2.5e-3);
  // The merge drops a node layer: the field of the two old exit elements is remapped onto one
  // (ale::VariableLengthBody: energy-norm projection of the positions, mass-weighted projection
  // of the velocities with the body's linear and angular momentum about the exit kept). Momenta:
  // round-off, bound 1e-12 N s (the beam carries ρAL·0.1 m/s ≈ 1.2 N s). Energy: at ν = 0.3 the
  // coarser mesh locks more and is stiffer, so the remapped state holds more strain energy;
  // measured 4.4e-4 J of 0.06 J, bound 2e-3 J (docs/variable_length.md).
  const double jump = r.summary["results"]["max_energy_jump"].get<double>();
  std::printf("retract: merge energy jump %.3e J, momentum jumps %.2e N s, %.2e N m s, mass err %.1e\n", jump,
              r.summary["results"]["max_momentum_jump"].get<double>(),
              r.summary["results"]["max_angular_momentum_jump"].get<double>(), mass_err);
  EXPECT_LT(jump, 2e-3);
  EXPECT_LT(r.summary["results"]["max_momentum_jump"].get<double>(), 1e-12);
  EXPECT_LT(r.summary["results"]["max_angular_momentum_jump"].get<double>(), 1e-12);
  size_t ie = 0;
  for (size_t i = 1; i < t.size(); ++i)
    if (n[i] != n[i - 1]) ie = i;
  ASSERT_GT(ie, 0u);
  // No strain-energy spike after the merge: 0.02 s later E_strain exceeds its value before the
  // merge by less than 10 % of the total energy (the unrelaxed merge added 0.029 J, half of it).
  // Not a ratio of E_strain alone: the bending vibration itself moves E_strain by ~1e-3 J in
  // 0.02 s, in a direction that depends on where in the cycle the merge falls (with the locking
  // remedy it falls on the rising part: 1.67e-3 -> 2.56e-3 J, E_total continuous to 1e-5 J).
  const auto Et = r.history.column("E_total");
  for (size_t i = ie; i < t.size(); ++i)
    if (t[i] > t[ie] + 0.02) {
      EXPECT_LT(Es[i] - Es[ie - 1], 0.1 * Et[ie - 1]) << "the spike must ring down";
      break;
    }
}

// slide: the free exit material coordinate follows the momentum balance ρ A L u̇ = F, L̇ = u.
// The scene integrates that balance itself (sensors length_ref, result
// max_length_error_vs_momentum_balance); those are the code under test, so the reference here is
// this test's own RK4 from the scene's resolved parameters, at the recorded times.
TEST_F(SceneBeams, SlideFollowsMomentumBalance) {
  const SceneRun r = RunInProcess("slide", {{"t_end", "0.3"}}, "slide");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  const auto par = [&](const char* k) { return std::stod(r.summary["parameters"][k].get<std::string>()); };
  const double k = par("force") / (par("rho") * par("width") * par("thickness"));  // F / (ρ A)
  const auto t = r.history.column("t"), L = r.history.column("length"), Lr = r.history.column("length_ref");
  ASSERT_GT(t.size(), 10u);
  double Lx = par("L_start"), ux = 0.0, tx = 0.0, err = 0.0;
  for (size_t i = 0; i < t.size(); ++i) {
    while (tx < t[i] - 1e-12) {  // RK4 of L L̈ = F/(ρA) at steps ≤ 1e-5 s
      const double h = std::min(1e-5, t[i] - tx);
      const auto f = [k](double LL, double uu, double* dL, double* du) { *dL = uu, *du = k / LL; };
      double a1, b1, a2, b2, a3, b3, a4, b4;
      f(Lx, ux, &a1, &b1);
      f(Lx + 0.5 * h * a1, ux + 0.5 * h * b1, &a2, &b2);
      f(Lx + 0.5 * h * a2, ux + 0.5 * h * b2, &a3, &b3);
      f(Lx + h * a3, ux + h * b3, &a4, &b4);
      Lx += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
      ux += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4);
      tx += h;
    }
    err = std::max(err, std::abs(L[i] - Lx) / Lx);
  }
  const double err_scene = r.summary["results"]["max_length_error_vs_momentum_balance"].get<double>();
  std::printf("slide: max relative length error %.2e (scene's own reference %.2e), L(t_end) %.6f m\n", err, err_scene,
              L.back());
  EXPECT_GT(L.back() - L.front(), 0.05);
  EXPECT_LT(err, 1e-5);  // measured 2e-8 (elastic stretch + time discretisation)
  // and the scene's own reference and result agree with it
  EXPECT_LT(err_scene, 1e-5);
  EXPECT_NEAR(Lr.back(), Lx, 1e-9 * Lx);
}
