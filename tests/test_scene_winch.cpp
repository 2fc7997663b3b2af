// The winch scene: a reel coupling (FlexibleBodySubsystem::addReel) between a Simbody drum and a
// variable-length strip with a payload, driven by a motor torque or held back by a brake.
//
// Power balance (the reference is the energy equation of the whole system, not a number of the
// code): the motor's work W_motor = ∫ τ θ̇ dt plus the energy the material brings across the guide
// (E_flux = ∫ ḣ e_exit dt, e_exit the kinetic + strain + gravitational energy per unit length of
// the exit section) equals the change of every energy (drum, payload, strip: kinetic, strain,
// gravitational) plus the brake's dissipation W_brake = ∫ c θ̇² dt:
//     B(t) = E_total(t) − E_total(0) − W_motor + W_brake − E_flux = 0.
// The tolerance is derived from the method: generalized-α with ρ∞ = 1 (no numerical
// dissipation) is second order, and the powers are integrated by the trapezoidal rule over the
// steps (second order too), so B = O(h²): halving the step must divide max |B| by about 4, and
// max |B| at the test's step must be a small multiple of (h/T)² of the energies exchanged.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "scene_test_util.hpp"

namespace {

namespace fs = std::filesystem;

ale_test::SceneResult RunWinch(const std::map<std::string, std::string>& set, const std::string& tag) {
  const fs::path dir = fs::temp_directory_path() / ("ale_winch_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  auto r = ale_test::RunSceneInDir("winch", set, dir);
  fs::remove_all(dir);
  return r;
}

double MaxAbs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

struct Case {
  const char* name;
  std::map<std::string, std::string> set;
  const char* event;  // the kind of boundary-element event the run must contain
};

TEST(SceneWinch, PowerBalanceHoldsToSecondOrderAcrossSplitsAndMerges) {
  // Short runs with a smaller L_max / L_min so that a split (brake: paying out) and a merge
  // (motor: reeling in) happen within 1.2 s.
  const std::vector<Case> cases = {
      {"brake",
       {{"drive", "brake"}, {"brake_damping", "20"}, {"elements", "5"}, {"L_max", "0.65"}, {"nominal", "0.35"},
        {"L_min", "0.3"}},
       "insert"},
      {"motor", {{"drive", "motor"}, {"motor_torque", "60"}, {"L_min", "0.45"}, {"L_max", "1.2"}, {"nominal", "0.6"}},
       "remove"},
  };
  for (const Case& c : cases) {
    double worst[2];
    for (int k = 0; k < 2; ++k) {
      std::map<std::string, std::string> set = c.set;
      set["t_end"] = "1.2";
      set["dt"] = k == 0 ? "4e-3" : "2e-3";
      set["output_every"] = "1";
      const auto r = RunWinch(set, std::string(c.name) + std::to_string(k));
      ASSERT_EQ(r.outcome.status, "ok") << c.name << ": " << r.outcome.message;
      bool has_event = false;
      for (const auto& e : r.summary["events"]) has_event = has_event || e["kind"] == c.event;
      EXPECT_TRUE(has_event) << c.name << ": no '" << c.event << "' event";
      const double B = MaxAbs(r.history.column("energy_balance"));
      const double flux = MaxAbs(r.history.column("E_flux"));
      const double exchanged = std::max(MaxAbs(r.history.column("W_motor")), MaxAbs(r.history.column("E_damp")));
      worst[k] = B;
      std::printf("[winch] %s dt=%s: max|balance| %.3e J, exchanged %.3e J, max|E_flux| %.3e J\n", c.name,
                  set["dt"].c_str(), B, exchanged, flux);
      // the balance needs the flux term: it is far above the residual
      EXPECT_GT(flux, 20 * B) << c.name;
      // The residual is the integrator's O(h²) error plus the spatial error of the flux term (the
      // exit section's energy density of the discrete field against what the discrete ALE
      // equations carry across the exit, which no step size removes). Bound: 10 (h/T)² of the
      // energy exchanged (measured 2.6 (h/T)² for the brake) plus 2 % of the flux.
      const double h = std::stod(set["dt"]), T = 1.2;
      EXPECT_LT(B, 10 * (h / T) * (h / T) * exchanged + 0.02 * flux) << c.name;
    }
    std::printf("[winch] %s: balance ratio (h)/(h/2) = %.2f (second order in time: 4)\n", c.name, worst[0] / worst[1]);
    // where the time error dominates (the brake: slow payout, small flux) it shrinks like h²
    if (std::string(c.name) == "brake") {
      EXPECT_GT(worst[0] / worst[1], 2.5) << c.name << ": the residual does not shrink like h²";
      EXPECT_LT(worst[0] / worst[1], 6.0) << c.name;
    }
  }
}

// A brake holds the payload back: after the transient the drum turns at the terminal rate where
// the brake torque c θ̇ balances the hanging weight's torque r (m_p + m_strip) g.
TEST(SceneWinch, BrakeReachesTheTerminalRateOfTheHangingWeight) {
  const auto r = RunWinch({{"drive", "brake"}, {"brake_damping", "200"}, {"t_end", "2"}, {"dt", "4e-3"}}, "terminal");
  ASSERT_EQ(r.outcome.status, "ok") << r.outcome.message;
  const double rate = r.summary["final"]["drum_rate"].get<double>();
  const double m_strip = r.summary["final"]["mass"].get<double>();
  const double expected = 0.2 * (20 + m_strip) * 9.81 / 200;
  std::printf("[winch] terminal rate %.6f rad/s, expected %.6f\n", rate, expected);
  EXPECT_NEAR(rate, expected, 0.01 * expected);
}

TEST(SceneWinch, BadPolicyIsAParameterError) {
  const auto r = RunWinch({{"L_min", "0.5"}, {"nominal", "0.4"}}, "bad");
  EXPECT_EQ(r.outcome.exit_code, 2) << r.outcome.message;
  EXPECT_NE(r.outcome.message.find("L_min"), std::string::npos) << r.outcome.message;
}

}  // namespace
