// The Simbody-bridge scenes end to end: free_spin conserves angular momentum and energy (ρ∞ = 1),
// spinup stays bounded and follows an independent assumed-mode model with centrifugal
// stiffening (tests/assumed_mode_beam.hpp), and the couplings hold at every recorded step.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "assumed_mode_beam.hpp"
#include "scene_test_util.hpp"

namespace {

namespace fs = std::filesystem;

class SceneBridge : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ale_test_scene_bridge_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

double MaxAbs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

TEST_F(SceneBridge, FreeSpinConservesAngularMomentumAndEnergy) {
  // 0.5 s = 5 periods of the first bending mode (61 rad/s) of the pre-bent 2 m strip. Nothing
  // external acts: Lz and, with ρ∞ = 1 (no numerical dissipation), the total energy are
  // invariants of the exact solution; generalized-α conserves neither exactly. Measured at
  // dt = 1 ms over 2 s: Lz drift 3.5e-6 relative, energy drift 8e-6 relative. Bounds 3e-5.
  const auto r = ale_test::RunSceneInDir("free_spin", {{"t_end", "0.5"}}, dir_);
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  const double Lz0 = r.summary["results"]["Lz0"], E0 = r.summary["results"]["E_total0"];
  EXPECT_GT(Lz0, 1.0);
  const std::vector<double> Lz = r.history.column("Lz"), E = r.history.column("E_total");
  const std::vector<double> hub_rate = r.history.column("hub_rate");
  double dL = 0, dE = 0;
  for (size_t i = 0; i < Lz.size(); ++i) {
    dL = std::max(dL, std::abs(Lz[i] - Lz0) / Lz0);
    dE = std::max(dE, std::abs(E[i] - E0) / E0);
  }
  std::printf("free_spin 0.5 s: Lz drift %.2e, energy drift %.2e (relative)\n", dL, dE);
  EXPECT_LT(dL, 3e-5);
  EXPECT_LT(dE, 3e-5);
  // The beam's vibration exchanges angular momentum with the hub: the hub rate does vary.
  const auto [lo, hi] = std::minmax_element(hub_rate.begin(), hub_rate.end());
  EXPECT_GT(*hi - *lo, 0.1);
  // the couplings hold at every step (the summary's maximum covers all steps, not only rows)
  EXPECT_LT(MaxAbs(r.history.column("coupling_error")), 1e-9);
  EXPECT_LT(double(r.summary["results"]["max_coupling_error_m"]), 1e-9);
  EXPECT_LT(double(r.summary["results"]["max_coupling_slope_error"]), 1e-9);
}

TEST_F(SceneBridge, SpinUpStaysBoundedAndFollowsTheAssumedModeModel) {
  // Kane, Ryan & Banerjee (1987): Ω_s = 6 rad/s exceeds the first chordwise frequency
  // (3.8 rad/s), so a model without geometric stiffening diverges; with it the tip deflection
  // stays bounded. The reference is the assumed-mode model with centrifugal stiffening
  // (tests/assumed_mode_beam.hpp, 4 cantilever modes, RK4) — an independent small-deflection
  // model; the ANCF solid is fully nonlinear. The peak tip deflection is 0.57 m on a 10 m beam
  // (measured: 0.5736 m against 0.5743 m, largest difference over the run 0.8 mm); bounds 2 %
  // of the peak, 3 % for the whole history.
  const auto r = ale_test::RunSceneInDir("spinup", {{"output_every", "1"}}, dir_);
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  const std::vector<double> t = r.history.column("t"), v = r.history.column("tip_chordwise");
  ale_test::AssumedModeBeam ref;  // L = 10, EI = 1.4e4, ρA = 1.2 (the scene's defaults)
  const double Om = 6, T = 15;
  const auto rate = [&](double tt, double* w, double* a) {
    const double k = 2 * M_PI / T;
    *w = tt <= T ? Om / T * (tt - std::sin(k * tt) / k) : Om;
    *a = tt <= T ? Om / T * (1 - std::cos(k * tt)) : 0.0;
  };
  const std::vector<double> v_ref = ref.TipDeflection(rate, t);
  double peak = 0, peak_ref = 0, err = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    peak = std::max(peak, std::abs(v[i]));
    peak_ref = std::max(peak_ref, std::abs(v_ref[i]));
    err = std::max(err, std::abs(v[i] - v_ref[i]));
  }
  std::printf("spinup: peak |tip_chordwise| %.4f m (assumed modes %.4f m), max difference %.4f m\n", peak, peak_ref, err);
  EXPECT_GT(peak_ref, 0.05);
  EXPECT_NEAR(peak, peak_ref, 0.02 * peak_ref);
  EXPECT_LT(err, 0.03 * peak_ref);
  // Without the stiffening term the same reference model diverges: the bound above is not vacuous.
  ale_test::AssumedModeBeam soft;
  soft.stiffening = false;
  const std::vector<double> v_soft = soft.TipDeflection(rate, {20.0});
  EXPECT_GT(std::abs(v_soft[0]), 10 * peak_ref);
  // the couplings hold at every step (the summary's maximum covers all steps, not only rows)
  EXPECT_LT(MaxAbs(r.history.column("coupling_error")), 1e-9);
  EXPECT_LT(double(r.summary["results"]["max_coupling_error_m"]), 1e-9);
  EXPECT_LT(double(r.summary["results"]["max_coupling_slope_error"]), 1e-9);
}

TEST_F(SceneBridge, ModifiedNewtonOnASpinningBodyBacksOffInsteadOfStalling) {
  // spinup to t = 8 s (hub at 0.06 rad per step by then): a factorisation kept across steps is
  // a step's rotation out of date, and modified Newton used to stall on it (21 rejected
  // sub-steps, 5403 iterations against full Newton's 1700, 1.15x its run time). The back-off
  // (ale::GeneralizedAlpha: a carried matrix that stalls makes the next sub-steps start fresh)
  // keeps every step whole, and the motion equals full Newton's to the Newton tolerance until
  // the spin-up's amplification of such differences sets in after 6 s (docs/benchmarks.md).
  // measured: 800 steps, 2264 iterations (full Newton 1700), tips within 8e-9 m up to 6 s
  const std::map<std::string, std::string> full{{"t_end", "8"}, {"reuse_tangent", "1"}, {"output_every", "10"}};
  auto reuse = full;
  reuse["reuse_tangent"] = "5";
  const auto a = ale_test::RunSceneInDir("spinup", full, dir_ / "full");
  const auto b = ale_test::RunSceneInDir("spinup", reuse, dir_ / "reuse");
  ASSERT_EQ(a.outcome.status, "ok") << a.outcome.message;
  ASSERT_EQ(b.outcome.status, "ok") << b.outcome.message;
  const long ia = a.summary["newton_iterations"].get<long>(), ib = b.summary["newton_iterations"].get<long>();
  std::printf("spinup to 8 s: full Newton %ld steps %ld iterations; reuse_tangent=5 %ld steps %ld iterations\n",
              a.outcome.steps, ia, b.outcome.steps, ib);
  EXPECT_EQ(b.outcome.steps, 800);  // no sub-step rejected
  EXPECT_LT(ib, 2 * ia);
  const auto t = a.history.column("t");
  const auto ya = a.history.column("tip_y"), yb = b.history.column("tip_y");
  const auto ca = a.history.column("tip_chordwise"), cb = b.history.column("tip_chordwise");
  ASSERT_EQ(ya.size(), yb.size());
  double worst = 0.0;
  for (size_t i = 0; i < t.size(); ++i)
    if (t[i] <= 6.0 + 1e-9) worst = std::max({worst, std::abs(ya[i] - yb[i]), std::abs(ca[i] - cb[i])});
  std::printf("  largest tip difference up to 6 s: %.2e m\n", worst);
  EXPECT_LT(worst, 1e-6);
}

TEST_F(SceneBridge, ThreadsDoNotChangeTheResults) {
  // The element loop runs in colour groups in a fixed order (ale::Model::SetThreads), so two
  // threads must reproduce one thread bit for bit through the bridge (crane: strip, payload,
  // slewing boom; free_spin: a bent beam on a free hub).
  const std::map<std::string, std::string> one{{"t_end", "0.3"}, {"threads", "1"}, {"output_every", "1"}};
  auto two = one;
  two["threads"] = "2";
  for (const char* scene : {"crane", "free_spin"}) {
    const auto a = ale_test::RunSceneInDir(scene, one, dir_ / (std::string(scene) + "1"));
    const auto b = ale_test::RunSceneInDir(scene, two, dir_ / (std::string(scene) + "2"));
    ASSERT_EQ(a.outcome.status, "ok") << scene << ": " << a.outcome.message;
    ASSERT_EQ(b.outcome.status, "ok") << scene << ": " << b.outcome.message;
    ASSERT_EQ(a.history.rows.size(), b.history.rows.size()) << scene;
    EXPECT_EQ(a.history.rows, b.history.rows) << scene;
    EXPECT_EQ(a.summary["events"], b.summary["events"]) << scene;
  }
}

TEST_F(SceneBridge, CraneGuideCarriesTheWeightAndMergesCleanly) {
  // After the hoisting speed has ramped up (t > 1.5 s) the payload rises at a constant speed and
  // swings by less than 0.03 rad, so the guide's vertical reaction on the strip is the weight
  // hanging below it, (m_p + ρ A ℓ(t)) g, to O(swing² + axial vibration). The
  // boundary element reaches L_min at t = 3.5 s and is merged (one "remove" event) by the
  // conservative remap (ale::VariableLengthBody): the strip's linear and angular momentum about
  // the guide are kept to round-off (bound 1e-12 N s and N m s on momenta of order 1 N s: 2.5 kg
  // of strip and 20 kg of payload at 0.5 m/s), its energy jump was measured at 1.3e-4 J (the
  // coarser mesh's discretisation; docs/variable_length.md): bound 1e-3 J.
  const auto r = ale_test::RunSceneInDir("crane", {{"t_end", "4"}}, dir_);
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  const double rhoA = 7850 * 0.05 * 0.005, m_p = 20, g = 9.81;
  const auto t = r.history.column("t"), len = r.history.column("length"), fy = r.history.column("guide_force_y");
  const auto mass = r.history.column("mass");
  // The merge at 3.5 s starts an axial vibration of the strip (its first axial mode, ≈ 500 Hz,
  // is not resolved by h = 5 ms). The rows in [3.5, 3.8] sample it at a phase that depends on
  // the sub-steps the step control takes after the merge, which round-off-level differences
  // change (measured peaks 2.0 % and 3.4 % of the weight in two builds whose forces differ by
  // 1e-10 before the merge): each of its rows gets a 5 % bound, every other row 1 % (measured
  // 0.3 % before the merge, 0.45–0.66 % after 3.8 s), and the mean from the merge to the end,
  // over several periods of the sampled vibration, 1 % as well: the strip still carries the
  // weight (measured 0.10 % and 0.22 %).
  double worst = 0, worst_merge = 0, mean_merge = 0;
  int rows_merge = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR(mass[i], rhoA * len[i], 1e-9) << "t = " << t[i];
    if (t[i] < 1.5) continue;
    const double W = (m_p + rhoA * len[i]) * g;
    const bool window = t[i] >= 3.5 && t[i] <= 3.8;
    double& w = window ? worst_merge : worst;
    w = std::max(w, std::abs(fy[i] - W) / W);
    if (t[i] >= 3.5) mean_merge += (fy[i] - W) / W, ++rows_merge;
  }
  ASSERT_GE(rows_merge, 8);
  mean_merge /= rows_merge;
  std::printf("crane: guide force vs hanging weight, max relative difference %.2e (%.2e after the merge, mean from it %.2e)\n",
              worst, worst_merge, mean_merge);
  EXPECT_LT(worst, 0.01);
  EXPECT_LT(worst_merge, 0.05);
  EXPECT_LT(std::abs(mean_merge), 0.01);
  int removes = 0;
  for (const auto& e : r.summary["events"])
    if (e["kind"] == "remove") ++removes;
  EXPECT_EQ(removes, 1);
  EXPECT_LT(double(r.summary["results"]["max_remesh_energy_jump_J"]), 1e-3);
  EXPECT_LT(double(r.summary["results"]["max_momentum_jump"]), 1e-12);
  EXPECT_LT(double(r.summary["results"]["max_angular_momentum_jump"]), 1e-12);
  // the couplings hold at every step (the summary's maximum covers all steps, not only rows)
  EXPECT_LT(MaxAbs(r.history.column("coupling_error")), 1e-9);
  EXPECT_LT(double(r.summary["results"]["max_coupling_error_m"]), 1e-9);
  EXPECT_LT(double(r.summary["results"]["max_coupling_slope_error"]), 1e-9);
}

TEST_F(SceneBridge, CraneMergeEnergyJumpVanishesWithTheMesh) {
  // The crane's merge keeps both momenta to round-off, but its energy jump (1.3e-4 J at the
  // defaults, L_max / L_min / nominal = 0.9 / 0.3 / 0.6 m) is not restored: the patch's state is
  // at a stationary point of the potential over the coordinates the remap may move (its
  // first-order change along the steepest direction is 5e-8 J per unit step against a 1.1e-4 J
  // excess), and the strip, hoisted almost rigidly under the payload's tension, has too little
  // deformation velocity to carry it. The excess is the strain energy of the coarser mesh at the
  // guide, where the strip is clamped by the guide and bends over sqrt(EI/T) ≈ 0.7 m (a boundary
  // layer three merged elements long): a discretisation difference, which must vanish with the
  // element length h like the cubic elements' bending-energy error. Measured (one run each): 1.3e-4,
  // 1.1e-5, 2.5e-7 J at h, h/2, h/4 — a factor 45 from h/2 to h/4; asserted: at least 8 (third
  // order), and below 1e-6 J at h/4, where the strip's kinetic energy from the slewing alone is
  // ≈ 0.26 J (2.9 kg at 0.42 m/s).
  const auto b = ale_test::RunSceneInDir(
      "crane", {{"L_max", "0.45"}, {"L_min", "0.15"}, {"nominal", "0.3"}, {"elements", "10"}, {"t_end", "2.05"}},
      dir_ / "half");
  const auto c = ale_test::RunSceneInDir(
      "crane", {{"L_max", "0.225"}, {"L_min", "0.075"}, {"nominal", "0.15"}, {"elements", "20"}, {"t_end", "1.3"}},
      dir_ / "quarter");
  ASSERT_EQ(b.outcome.status, "ok") << b.outcome.message;
  ASSERT_EQ(c.outcome.status, "ok") << c.outcome.message;
  for (const auto* r : {&b, &c}) {
    int removes = 0;
    for (const auto& e : r->summary["events"]) removes += e["kind"] == "remove";
    EXPECT_EQ(removes, 1);
    EXPECT_LT(double(r->summary["results"]["max_momentum_jump"]), 1e-12);
    EXPECT_LT(double(r->summary["results"]["max_angular_momentum_jump"]), 1e-12);
  }
  const double jb = b.summary["results"]["max_remesh_energy_jump_J"], jc = c.summary["results"]["max_remesh_energy_jump_J"];
  std::printf("crane merge energy jump: %.3e J (h/2), %.3e J (h/4), ratio %.1f\n", jb, jc, jb / jc);
  EXPECT_GT(jb / jc, 8.0);
  EXPECT_LT(jc, 1e-6);
}

TEST_F(SceneBridge, HubDeployOnAFreeHubConservesAngularMomentum) {
  // A free hub (J = 5 kg m², 1 rad/s) deploys the beam at 0.1 m/s: nothing external acts about
  // the pin, so L_z is conserved and the hub slows down as the beam's inertia grows. Independent
  // check: the beam stays nearly straight (tip deflection ~1e-3 m), so ω ≈ L_z0 / (J + I_beam(ℓ))
  // with the straight beam's I = ρ A ℓ³/3 + ρ ℓ W H³/12 (the section term is < 1e-5 of it).
  // Measured: L_z drift 2.1e-4 relative (the step after the split; see README), ω within 0.3 %.
  const auto r = ale_test::RunSceneInDir("hub_deploy", {{"t_end", "4"}}, dir_);
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  EXPECT_LT(double(r.summary["results"]["max_Lz_drift_rel"]), 5e-4);
  int inserts = 0;
  for (const auto& e : r.summary["events"])
    if (e["kind"] == "insert") ++inserts;
  EXPECT_EQ(inserts, 1);
  EXPECT_LT(double(r.summary["results"]["max_remesh_energy_jump_J"]), 1e-9);
  const double rhoA = 2738.6 * 0.154 * 0.00952, J = 5;
  const double Lz0 = r.summary["results"]["Lz0"];
  const auto len = r.history.column("length"), rate = r.history.column("hub_rate");
  for (size_t i = 0; i < len.size(); ++i) {
    const double w_rigid = Lz0 / (J + rhoA * std::pow(len[i], 3) / 3);
    EXPECT_NEAR(rate[i], w_rigid, 0.01 * w_rigid) << "length " << len[i];
  }
  EXPECT_LT(rate.back(), 0.8 * rate.front());
  // the couplings hold at every step (the summary's maximum covers all steps, not only rows)
  EXPECT_LT(MaxAbs(r.history.column("coupling_error")), 1e-9);
  EXPECT_LT(double(r.summary["results"]["max_coupling_error_m"]), 1e-9);
  EXPECT_LT(double(r.summary["results"]["max_coupling_slope_error"]), 1e-9);
}

}  // namespace
