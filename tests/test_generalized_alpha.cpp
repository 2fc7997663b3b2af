// Generalized-α (plugin/src/generalized_alpha.cpp) against its linear theory, on a one-unknown
// DaeSystem: the oscillator m ẍ + c ẋ + k x = 0.
//
// ---------------------------------------------------------------------------------------------
// The method (Arnold & Brüls 2007 form of Chung & Hulbert 1993), step n → n+1, for the SDOF:
//   q̈_{n+1} = −(c v_{n+1} + k q_{n+1}) / m                       (equilibrium at t_{n+1})
//   (1 − α_m) a_{n+1} + α_m a_n = (1 − α_f) q̈_{n+1} + α_f q̈_n     (pseudo-acceleration a)
//   q_{n+1} = q_n + h v_n + h² ((½ − β) a_n + β a_{n+1})
//   v_{n+1} = v_n + h ((1 − γ) a_n + γ a_{n+1})
// Chung & Hulbert's one-parameter family (their Eqs. 17, 20, 25):
//   α_m = (2ρ∞ − 1)/(ρ∞ + 1),  α_f = ρ∞/(ρ∞ + 1),  γ = ½ − α_m + α_f,  β = ¼ (1 − α_m + α_f)².
// With q̈ = −ω² q the second line reads a_{n+1−α_m} = −ω² q_{n+1−α_f}: Chung–Hulbert's
// equilibrium with a in the role of their acceleration, so the displacement sequences agree.
//
// Amplification matrix, undamped (c = 0), Ω = ω h, state y = [Q, V, A] = [q, h v, h² a]
// (h² q̈_n = −Ω² Q_n is not independent). Insert the Q-update into the a-recurrence:
//   (1−α_m) A1 + α_m A0 = −(1−α_f) Ω² [Q0 + V0 + (½−β) A0 + β A1] − α_f Ω² Q0
//   ⇒ D A1 = −Ω² Q0 − (1−α_f) Ω² V0 − [α_m + (1−α_f)(½−β) Ω²] A0,  D = (1−α_m) + (1−α_f) β Ω².
// Writing A1 = a_q Q0 + a_v V0 + a_a A0 with
//   a_q = −Ω²/D,  a_v = −(1−α_f) Ω²/D,  a_a = −[α_m + (1−α_f)(½−β) Ω²]/D,
// the amplification matrix (y1 = T y0) is
//        | 1 + β a_q     1 + β a_v     ½ − β + β a_a |
//   T =  |   γ a_q       1 + γ a_v     1 − γ + γ a_a |
//        |    a_q           a_v             a_a      |
// At Ω = 0: eigenvalues 1, 1 and the spurious −α_m/(1−α_m); for Ω → ∞ all three tend to −ρ∞
// (the design condition of the family). The code below builds the same map in an equivalent,
// solve-based form that also covers damping: unknowns [Q1, V1, G1, A1] with G = h² q̈,
//   Q1 − β A1 = Q0 + V0 + (½ − β) A0,         V1 − γ A1 = V0 + (1 − γ) A0,
//   G1 + 2ζΩ V1 + Ω² Q1 = 0,                  (1 − α_m) A1 − (1 − α_f) G1 = α_f G0 − α_m A0,
// i.e. L y1 = R y0, T = L⁻¹ R (4 × 4; its extra eigenvalue is 0). The undamped 3 × 3 form above
// is cross-checked against it.
//
// Principal eigenvalue λ = |λ| e^{iΩ̄}: numerical period T̄ = 2π h/Ω̄, relative period error
// T̄/T − 1 = Ω/Ω̄ − 1, amplitude decay per (numerical) period 1 − |λ|^{2π/Ω̄}.
//
// Low-frequency expansion (derived here, not taken from the literature: sympy series of the
// characteristic polynomial det(T − λI) with λ = exp(iΩ + c3 Ω³ + c4 Ω⁴ + …)):
//   Ω̄ = Ω + Im(c3) Ω³ + O(Ω⁵),  Im(c3) = (9α_f² − 6α_fα_m − 6α_f − 3α_m² + 6α_m − 2)/24,
//   ln|λ| = c4 Ω⁴ + O(Ω⁶),     c4 = −(α_f − α_m)(α_f + α_m − 1)²/8, so
//   T̄/T − 1 = [1/12 + (α_f − α_m)(2 − 3α_f − α_m)/8] Ω² + O(Ω⁴)
//           = [1/12 + (3/8)(α_f − α_m)²] Ω² + O(Ω⁴)        on the Chung–Hulbert family,
//   ln|λ| per step = −(α_f − α_m)³ Ω⁴ / 2 + O(Ω⁶)          on the family,
// (trapezoidal rule, ρ∞ = 1: 1/12 and 0, the classical values). The test checks both the
// expansion against T's eigenvalues and the integrator against T.
// ---------------------------------------------------------------------------------------------
#include <gtest/gtest.h>

#include <functional>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "ale/errors.hpp"
#include "ale/generalized_alpha.hpp"

namespace {

using ale::GeneralizedAlpha;
using ale::GeneralizedAlphaOptions;
using ale::StepReport;
using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Vector4d;
using Eigen::VectorXd;

// ---------------------------------------------------------------------------------------------
// The oscillator as a DaeSystem: n = 1, no multipliers, A = [cM m + cC c + cK k].
// ---------------------------------------------------------------------------------------------
class Oscillator : public ale::DaeSystem {
 public:
  Oscillator(double m, double c, double k, double x0, double v0) : m_(m), c_(c), k_(k) {
    q_ = VectorXd::Constant(1, x0);
    v_ = VectorXd::Constant(1, v0);
    a_ = VectorXd::Zero(1);
  }
  int num_unknowns() const override { return 1; }
  int num_multipliers() const override { return 0; }
  void Evaluate(double t, const VectorXd& q, const VectorXd& v, const VectorXd& a, const VectorXd& /*lambda*/,
                double cM, double cC, double cK, VectorXd* r, VectorXd* phi, ale::SparseMatrix* A,
                double* force_scale) override {
    ++evaluations_;
    r->resize(1);
    (*r)[0] = m_ * a[0] + c_ * v[0] + k_ * q[0];
    phi->resize(0);
    if (A) {
      A->resize(1, 1);
      A->insert(0, 0) = cM * m_ + cC * c_ + cK * k_;
      A->makeCompressed();
    }
    // The magnitude of the forces in r at this state (relative tolerance).
    if (force_scale) *force_scale = std::abs(m_ * a[0]) + std::abs(c_ * v[0]) + std::abs(k_ * q[0]);
    if (Fails(t)) (*r)[0] = std::numeric_limits<double>::quiet_NaN();
  }
  int pattern_version() const override { return 1; }
  void GetState(VectorXd* q, VectorXd* v, VectorXd* a) const override {
    *q = q_;
    *v = v_;
    *a = a_;
  }
  void SetState(double t, const VectorXd& q, const VectorXd& v, const VectorXd& a) override {
    t_state_ = t;
    q_ = q;
    v_ = v;
    a_ = a;
  }
  void SetLoadFactor(double) override {}

  double x() const { return q_[0]; }
  double v() const { return v_[0]; }
  double a() const { return a_[0]; }
  long evaluations() const { return evaluations_; }

 protected:
  virtual bool Fails(double) { return false; }
  double t_state_ = 0.0;  // time of the last stored state: t − t_state_ is the step being tried

 private:
  double m_, c_, k_;
  VectorXd q_, v_, a_;
  long evaluations_ = 0;
};

/// Returns a NaN residual while the step tried exceeds `threshold`, `budget` times in all.
class FlakyOscillator : public Oscillator {
 public:
  FlakyOscillator(double threshold, int budget) : Oscillator(1, 0, 1, 1, 0), threshold_(threshold), budget_(budget) {}
  int nan_returned = 0;

 protected:
  bool Fails(double t) override {
    if (budget_ > 0 && t - t_state_ > threshold_) {
      --budget_;
      ++nan_returned;
      return true;
    }
    return false;
  }

 private:
  double threshold_;
  int budget_;
};

// ---------------------------------------------------------------------------------------------
// Theory
// ---------------------------------------------------------------------------------------------
struct Params {
  double am, af, gamma, beta;
};
// Chung & Hulbert 1993, Eqs. 17, 20, 25 (independent of GeneralizedAlphaParameters).
Params ChungHulbert(double rho) {
  Params p;
  p.am = (2 * rho - 1) / (rho + 1);
  p.af = rho / (rho + 1);
  p.gamma = 0.5 - p.am + p.af;
  p.beta = 0.25 * (1 - p.am + p.af) * (1 - p.am + p.af);
  return p;
}

/// y1 = T y0 for y = [q, h v, h² q̈, h² a], ω h = Omega, damping ratio zeta.
Matrix4d Amplification(double rho, double Omega, double zeta) {
  const Params p = ChungHulbert(rho);
  Matrix4d L = Matrix4d::Zero(), R = Matrix4d::Zero();
  L(0, 0) = 1, L(0, 3) = -p.beta, R(0, 0) = 1, R(0, 1) = 1, R(0, 3) = 0.5 - p.beta;
  L(1, 1) = 1, L(1, 3) = -p.gamma, R(1, 1) = 1, R(1, 3) = 1 - p.gamma;
  L(2, 0) = Omega * Omega, L(2, 1) = 2 * zeta * Omega, L(2, 2) = 1;
  L(3, 2) = -(1 - p.af), L(3, 3) = 1 - p.am, R(3, 2) = p.af, R(3, 3) = -p.am;
  return L.partialPivLu().solve(R);
}

/// The hand-derived undamped 3 × 3 matrix on [q, h v, h² a] (header comment).
Matrix3d Amplification3(double rho, double Omega) {
  const Params p = ChungHulbert(rho);
  const double W2 = Omega * Omega;
  const double D = (1 - p.am) + (1 - p.af) * p.beta * W2;
  const double aq = -W2 / D, av = -(1 - p.af) * W2 / D, aa = -(p.am + (1 - p.af) * (0.5 - p.beta) * W2) / D;
  Matrix3d T;
  T << 1 + p.beta * aq, 1 + p.beta * av, 0.5 - p.beta + p.beta * aa,  //
      p.gamma * aq, 1 + p.gamma * av, 1 - p.gamma + p.gamma * aa,     //
      aq, av, aa;
  return T;
}

std::vector<std::complex<double>> Eigenvalues(const Matrix4d& T) {
  Eigen::EigenSolver<Matrix4d> es(T, false);
  std::vector<std::complex<double>> v;
  for (int i = 0; i < 4; ++i) v.push_back(es.eigenvalues()[i]);
  return v;
}
double SpectralRadius(const Matrix4d& T) {
  double r = 0;
  for (const auto& l : Eigenvalues(T)) r = std::max(r, std::abs(l));
  return r;
}
/// The principal eigenvalue (largest imaginary part) of the undamped/damped low-frequency map.
std::complex<double> Principal(const Matrix4d& T) {
  std::complex<double> best(0, -1);
  for (const auto& l : Eigenvalues(T))
    if (l.imag() > best.imag()) best = l;
  return best;
}

struct Theory {
  double period_error;     ///< T̄/T − 1
  double decay_per_period; ///< 1 − |λ|^{2π/Ω̄}
};
Theory TheoryAt(double rho, double Omega) {
  const std::complex<double> l = Principal(Amplification(rho, Omega, 0.0));
  const double Wbar = std::arg(l);
  return {Omega / Wbar - 1.0, 1.0 - std::pow(std::abs(l), 2 * M_PI / Wbar)};
}
/// Leading terms of the low-frequency expansion (header comment).
double PeriodErrorCoefficient(double rho) {
  const Params p = ChungHulbert(rho);
  return 1.0 / 12.0 + (p.af - p.am) * (2 - 3 * p.af - p.am) / 8.0;
}
double LogModulusCoefficient(double rho) {
  const Params p = ChungHulbert(rho);
  return -(p.af - p.am) * (p.af + p.am - 1) * (p.af + p.am - 1) / 8.0;
}

// ---------------------------------------------------------------------------------------------
// Simulation: m = k = 1 (ω = 1, T = 2π), c = 2ζ, x0 = 1, v0 = 0, h = Ω.
// ---------------------------------------------------------------------------------------------
struct Trajectory {
  std::vector<Vector4d> y;  ///< [q, h v, h² q̈, h² a] after each step (y[0]: initial)
  long newton_iterations = 0, rejections = 0;
  bool ok = true;
};

Trajectory Simulate(double rho, double Omega, double zeta, long steps) {
  Oscillator osc(1.0, 2 * zeta, 1.0, 1.0, 0.0);
  GeneralizedAlphaOptions go;
  go.rho_inf = rho;
  GeneralizedAlpha ga(osc, go);
  ga.Initialize(0.0);
  const double h = Omega;
  Trajectory run;
  run.y.reserve(steps + 1);
  auto record = [&] {
    run.y.push_back(Vector4d(osc.x(), h * osc.v(), h * h * ga.accelerations()[0], h * h * ga.pseudo_accelerations()[0]));
  };
  record();
  for (long n = 0; n < steps; ++n) {
    const StepReport r = ga.Step(h);
    run.newton_iterations += r.newton_iterations;
    run.rejections += r.rejections;
    if (!r.ok) {
      run.ok = false;
      break;
    }
    record();
  }
  return run;
}

/// Period (in steps) from the zero crossings of x after `skip` steps: each crossing located
/// on the cubic through the four samples around it (linear interpolation alone leaves an
/// O(Ω²) error in each crossing time, ~1e-6 of the period over 50 periods at Ω = 0.3).
double MeasuredPeriodSteps(const Trajectory& run, long skip) {
  double first = -1, last = -1;
  long count = 0;
  for (size_t n = std::max<size_t>(skip, 1); n + 2 < run.y.size(); ++n) {
    const double a = run.y[n][0], b = run.y[n + 1][0];
    if ((a > 0) == (b > 0)) continue;
    const double f[4] = {run.y[n - 1][0], a, b, run.y[n + 2][0]};  // at s = −1, 0, 1, 2
    auto p = [&](double s) {
      return -f[0] * s * (s - 1) * (s - 2) / 6 + f[1] * (s + 1) * (s - 1) * (s - 2) / 2 -
             f[2] * (s + 1) * s * (s - 2) / 2 + f[3] * (s + 1) * s * (s - 1) / 6;
    };
    double s = a / (a - b), lo = 0, hi = 1;  // secant/bisection on [0, 1]
    for (int it = 0; it < 60; ++it) {
      const double ps = p(s);
      if ((ps > 0) == (a > 0)) lo = s; else hi = s;
      s = 0.5 * (lo + hi);
    }
    const double t = n + s;
    if (first < 0) first = t;
    last = t;
    ++count;
  }
  return 2.0 * (last - first) / (count - 1);
}

/// Modulus per step r of x_n = R rⁿ cos(θn + φ), from the exact envelope invariant
/// I_n = x_n² − x_{n+1} x_{n−1} = R² r^{2n} sin²θ.
double MeasuredModulus(const Trajectory& run, long skip) {
  auto I = [&](size_t n) { return run.y[n][0] * run.y[n][0] - run.y[n + 1][0] * run.y[n - 1][0]; };
  const size_t n1 = static_cast<size_t>(skip), n2 = run.y.size() - 2;
  return std::pow(I(n2) / I(n1), 0.5 / static_cast<double>(n2 - n1));
}

const double kRhos[] = {0.0, 0.5, 0.8, 1.0};
const double kOmegas[] = {0.05, 0.1, 0.3};

// ---------------------------------------------------------------------------------------------
TEST(GeneralizedAlphaTheory, ParametersAreChungHulbert) {
  for (double rho : {0.0, 0.25, 0.5, 0.8, 0.9, 1.0}) {
    const auto p = ale::GeneralizedAlphaParameters::FromRhoInf(rho);
    const Params q = ChungHulbert(rho);
    EXPECT_NEAR(p.alpha_m, q.am, 1e-15) << rho;
    EXPECT_NEAR(p.alpha_f, q.af, 1e-15) << rho;
    EXPECT_NEAR(p.gamma, q.gamma, 1e-15) << rho;
    EXPECT_NEAR(p.beta, q.beta, 1e-15) << rho;
  }
}

TEST(GeneralizedAlphaTheory, HandDerivedMatrixMatchesSolveForm) {
  // The 3 × 3 matrix of the header on [q, h v, h² a] vs the 4 × 4 solve form restricted to
  // consistent states (h² q̈ = −Ω² q).
  for (double rho : kRhos)
    for (double W : {0.05, 0.3, 2.0, 1e4}) {
      const Matrix4d T4 = Amplification(rho, W, 0.0);
      const Matrix3d T3 = Amplification3(rho, W);
      for (int j = 0; j < 3; ++j) {
        Vector4d y0 = Vector4d::Zero();
        const int idx[3] = {0, 1, 3};
        y0[idx[j]] = 1.0;
        if (j == 0) y0[2] = -W * W;
        const Vector4d y1 = T4 * y0;
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(y1[idx[i]], T3(i, j), 1e-12 * (1 + std::abs(T3(i, j)))) << rho << " " << W;
      }
    }
}

TEST(GeneralizedAlphaTheory, StateSequenceFollowsAmplificationMatrix) {
  // The integrator's [q, h v, h² q̈, h² a] after n steps = Tⁿ y0, damped and undamped,
  // including Ω = 1e4. Linear system: one Newton iteration per step.
  double worst = 0;
  for (double rho : kRhos)
    for (double W : {0.05, 0.1, 0.3, 1e4})
      for (double zeta : {0.0, 0.05}) {
        const long N = 300;
        const Trajectory run = Simulate(rho, W, zeta, N);
        ASSERT_TRUE(run.ok);
        EXPECT_EQ(run.rejections, 0);
        // One Newton iteration per step (linear system); at Ω = 1e4 the predictor is off by
        // O(Ω²) and the corrected q carries a round-off of ~Ω² ε ≈ 1e-8 relative, so a second
        // one is needed — and that round-off is residual_tol itself: the residual of an accepted
        // iterate was measured up to 0.93 residual_tol (ρ∞ = 0.5), so whether the confirming
        // iterate passes is decided by round-off, and a third iteration in some steps is no
        // error (measured per step: 0 to 2, 2 every step for ρ∞ = 1). Bound 3 per step there;
        // a wrong iteration matrix needs many more (or diverges).
        EXPECT_LE(run.newton_iterations, W < 1 ? N : 3 * N) << "rho " << rho << " Omega " << W;
        EXPECT_GE(run.newton_iterations, std::min(N, 20L)) << "rho " << rho << " Omega " << W;
        const Matrix4d T = Amplification(rho, W, zeta);
        Vector4d y = run.y[0];
        EXPECT_NEAR(y[2], -W * W, 1e-15 * (1 + W * W)) << "consistent initial acceleration";
        Vector4d scale = Vector4d::Zero();
        for (const auto& s : run.y) scale = scale.cwiseMax(s.cwiseAbs());
        double err = 0;
        for (long n = 1; n <= N; ++n) {
          y = T * y;
          for (int i = 0; i < 4; ++i) err = std::max(err, std::abs(run.y[n][i] - y[i]) / scale[i]);
        }
        worst = std::max(worst, err);
        // Round-off: ~1e-13 for Ω ≤ 0.3; ~Ω² ε per step at Ω = 1e4 (measured 1.4e-9, ρ∞ = 1).
        EXPECT_LT(err, W < 1 ? 1e-10 : 1e-7) << "rho " << rho << " Omega " << W << " zeta " << zeta;
      }
  std::printf("max |y_n − Tⁿ y0| / max|y| over all cases: %.2e\n", worst);
}

TEST(GeneralizedAlphaTheory, LowFrequencyExpansion) {
  // The derived coefficients against T's eigenvalues at Ω = 1e-2 (relative deviation O(Ω²)).
  for (double rho : kRhos) {
    const double W = 1e-2;
    const std::complex<double> l = Principal(Amplification(rho, W, 0.0));
    const double cT = (W / std::arg(l) - 1) / (W * W);
    EXPECT_NEAR(cT, PeriodErrorCoefficient(rho), 1e-3 * PeriodErrorCoefficient(rho)) << rho;
    const Params p = ChungHulbert(rho);
    EXPECT_NEAR(PeriodErrorCoefficient(rho), 1.0 / 12 + 0.375 * (p.af - p.am) * (p.af - p.am), 1e-15);
    const double c4 = std::log(std::abs(l)) / std::pow(W, 4);
    if (rho < 1) {
      EXPECT_NEAR(c4, LogModulusCoefficient(rho), 1e-3 * std::abs(LogModulusCoefficient(rho))) << rho;
      EXPECT_NEAR(LogModulusCoefficient(rho), -0.5 * std::pow(p.af - p.am, 3), 1e-15);
    } else {
      EXPECT_NEAR(std::abs(l), 1.0, 1e-15);
    }
    std::printf("rho_inf %.1f: period error / Ω² = %.6f (formula %.6f), ln|λ| / Ω⁴ = %.6f (formula %.6f)\n", rho,
                cT, PeriodErrorCoefficient(rho), c4, LogModulusCoefficient(rho));
  }
}

TEST(GeneralizedAlphaTheory, FreeVibrationPeriodErrorAndDecay) {
  // 50 periods of free vibration per case; measured period (zero crossings) and decay per
  // period (envelope invariant) vs the principal eigenvalue of T and vs the expansion.
  std::printf("%6s %6s | %13s %13s %13s | %13s %13s %13s\n", "rho", "Omega", "period err", "theory", "c·Ω²",
              "decay/period", "theory", "expansion");
  for (double rho : kRhos)
    for (double W : kOmegas) {
      const long per = std::lround(2 * M_PI / W);
      const Trajectory run = Simulate(rho, W, 0.0, 50 * per);
      ASSERT_TRUE(run.ok);
      const long skip = std::max(100L, 2 * per);
      const double Tsteps = MeasuredPeriodSteps(run, skip);
      const double perr = Tsteps * W / (2 * M_PI) - 1;
      const double r = MeasuredModulus(run, skip);
      const double decay = 1 - std::pow(r, Tsteps);
      const Theory th = TheoryAt(rho, W);
      const double exp_perr = PeriodErrorCoefficient(rho) * W * W;
      const double exp_decay = 1 - std::exp(LogModulusCoefficient(rho) * std::pow(W, 4) * 2 * M_PI / W);
      std::printf("%6.2f %6.2f | %13.6e %13.6e %13.6e | %13.6e %13.6e %13.6e\n", rho, W, perr, th.period_error,
                  exp_perr, decay, th.decay_per_period, exp_decay);
      EXPECT_NEAR(perr, th.period_error, 1e-4 * th.period_error + 1e-10) << rho << " " << W;
      EXPECT_NEAR(decay, th.decay_per_period, 1e-4 * th.decay_per_period + 1e-11) << rho << " " << W;
      // The expansion is the Ω → 0 limit: relative deviation O(Ω²); measured ≤ 1.9 Ω² (period,
      // ρ∞ = 0) and ≤ 3.5 Ω² (decay, ρ∞ = 0), much less for ρ∞ ≥ 0.5.
      EXPECT_NEAR(perr, exp_perr, 2.5 * W * W * exp_perr) << rho << " " << W;
      if (rho < 1) {
        EXPECT_NEAR(decay, exp_decay, 5.0 * W * W * exp_decay + 1e-12) << rho << " " << W;
      }
      EXPECT_GT(perr, 0.0) << "generalized-α lengthens the period";
    }
}

TEST(GeneralizedAlphaTheory, PeriodErrorIsSecondOrder) {
  for (double rho : kRhos)
    for (double W : {0.05, 0.1, 0.3}) {
      double e[2];
      for (int k = 0; k < 2; ++k) {
        const double Wk = W / (1 << k);
        const long per = std::lround(2 * M_PI / Wk);
        const Trajectory run = Simulate(rho, Wk, 0.0, 30 * per);
        e[k] = MeasuredPeriodSteps(run, std::max(100L, 2 * per)) * Wk / (2 * M_PI) - 1;
      }
      const double ratio = e[0] / e[1];
      const double theory = TheoryAt(rho, W).period_error / TheoryAt(rho, W / 2).period_error;
      std::printf("rho_inf %.1f Omega %.2f -> %.3f: period error ratio %.4f (theory %.4f)\n", rho, W, W / 2, ratio,
                  theory);
      // 4 (1 + O(Ω²)): measured 3.986..4.000 at Ω = 0.05, 3.946.. at 0.1, 3.63.. at 0.3 (ρ∞ = 0
      // has the largest O(Ω⁴) term); bound 4 ± 8 Ω², and the theory's own ratio to 1e-3.
      EXPECT_NEAR(ratio, 4.0, 8 * W * W) << rho << " " << W;
      EXPECT_NEAR(ratio, theory, 1e-3 * theory) << rho << " " << W;
    }
}

TEST(GeneralizedAlphaTheory, NoAmplitudeDecayForRhoInfOne) {
  // ρ∞ = 1 is the trapezoidal rule: |λ| = 1 and ½ k x² + ½ m v² is conserved exactly.
  for (double W : {0.05, 0.1, 0.3, 1e4}) {
    const long per = W < 1 ? std::lround(2 * M_PI / W) : 2;
    const long periods = 50;
    const Trajectory run = Simulate(1.0, W, 0.0, periods * per);
    ASSERT_TRUE(run.ok);
    double worst = 0;
    const double e0 = 0.5 * run.y[0][0] * run.y[0][0];
    for (const auto& y : run.y) {
      const double v = y[1] / W;
      worst = std::max(worst, std::abs(0.5 * y[0] * y[0] + 0.5 * v * v - e0) / e0);
    }
    std::printf("rho_inf 1, Omega %g: max relative energy change over %ld periods %.2e\n", W, periods, worst);
    EXPECT_LT(worst / periods, 1e-10);
    if (W < 1) {
      const double decay = 1 - std::pow(MeasuredModulus(run, 2 * per), MeasuredPeriodSteps(run, 2 * per));
      EXPECT_LT(std::abs(decay), 1e-10) << W;
    }
  }
}

TEST(GeneralizedAlphaTheory, HighFrequencyLimitIsRhoInf) {
  const double W = 1e4;
  for (double rho : kRhos) {
    const double sr = SpectralRadius(Amplification(rho, W, 0.0));
    // Measured from the integrator: mean contraction of the state over steps 100..300.
    const Trajectory run = Simulate(rho, W, 0.0, 300);
    ASSERT_TRUE(run.ok);
    auto norm = [&](int n) { return Eigen::Vector3d(run.y[n][0], run.y[n][1], run.y[n][3]).norm(); };
    const double measured = rho > 0 ? std::pow(norm(300) / norm(100), 1.0 / 200) : std::pow(norm(10) / norm(0), 0.1);
    std::printf("rho_inf %.1f: spectral radius of T at Omega = 1e4: %.6f, integrator contraction per step %.6f\n",
                rho, sr, measured);
    // |λ| − ρ∞ = O(Ω^(−2/3)) (the three roots meet at −ρ∞ and split like a 3-Jordan block
    // perturbed by 1/Ω²): measured +2.2e-3 (ρ∞ = 0), +1.7e-3 (0.5, 0.8), 0 (1).
    EXPECT_NEAR(sr, rho, 3e-3) << rho;
    EXPECT_NEAR(std::abs(Eigen::EigenSolver<Matrix3d>(Amplification3(rho, 1e6), false).eigenvalues().cwiseAbs().maxCoeff()), rho, 3e-4)
        << rho << " at Omega = 1e6";
    if (rho > 0) {
      EXPECT_NEAR(measured, rho, 0.01 * rho + 1e-12) << rho;
    } else {
      EXPECT_LT(norm(10), 1e-12 * norm(0)) << "asymptotic annihilation";
    }
  }
  // and every eigenvalue of T stays inside the unit disc in between (unconditional stability)
  for (double rho : kRhos)
    for (double lw = -3; lw <= 5; lw += 0.25) EXPECT_LE(SpectralRadius(Amplification(rho, std::pow(10, lw), 0)), 1 + 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Step rejection and options
// ---------------------------------------------------------------------------------------------
TEST(GeneralizedAlphaSteps, NewtonFailureIsRetriedWithHalfStep) {
  const double h = 0.1;
  FlakyOscillator sys(0.075, 1);  // NaN once, for the step of 0.1
  GeneralizedAlphaOptions go;
  go.rho_inf = 0.8;
  GeneralizedAlpha ga(sys, go);
  ga.Initialize(0.0);
  const StepReport r = ga.Step(h);
  EXPECT_TRUE(r.ok) << r.message;
  EXPECT_EQ(sys.nan_returned, 1);
  EXPECT_EQ(r.rejections, 1);
  EXPECT_EQ(r.substeps, 2);
  EXPECT_DOUBLE_EQ(r.h_used, 0.5 * h);
  EXPECT_NEAR(ga.time(), h, 1e-15);

  // Same state as two clean half steps.
  Oscillator ref(1, 0, 1, 1, 0);
  GeneralizedAlpha gr(ref, go);
  gr.Initialize(0.0);
  ASSERT_TRUE(gr.Step(0.5 * h).ok);
  ASSERT_TRUE(gr.Step(0.5 * h).ok);
  EXPECT_NEAR(sys.x(), ref.x(), 1e-15);
  EXPECT_NEAR(sys.v(), ref.v(), 1e-15);
  EXPECT_NEAR(ga.pseudo_accelerations()[0], gr.pseudo_accelerations()[0], 1e-14);

  // The next step is taken whole again.
  const StepReport r2 = ga.Step(h);
  EXPECT_TRUE(r2.ok);
  EXPECT_EQ(r2.rejections, 0);
  EXPECT_EQ(r2.substeps, 1);
  EXPECT_NEAR(ga.time(), 2 * h, 1e-15);
}

TEST(GeneralizedAlphaSteps, RepeatedFailuresHalveFurther) {
  const double h = 0.1;
  FlakyOscillator sys(0.03, 1000);  // every try above 0.03 fails: 0.1 and 0.05 fail, 0.025 works
  GeneralizedAlphaOptions go;
  GeneralizedAlpha ga(sys, go);
  ga.Initialize(0.0);
  const StepReport r = ga.Step(h);
  EXPECT_TRUE(r.ok) << r.message;
  EXPECT_GE(r.rejections, 2);
  EXPECT_DOUBLE_EQ(r.h_used, 0.025);
  EXPECT_GE(r.substeps, 4);
  EXPECT_NEAR(ga.time(), h, 1e-15);
  std::printf("threshold 0.03, h = 0.1: %d rejections, %d sub-steps, smallest %.4g\n", r.rejections, r.substeps,
              r.h_used);
}

TEST(GeneralizedAlphaSteps, PersistentFailureKeepsLastState) {
  FlakyOscillator sys(0.0, 1000000);  // every step fails
  GeneralizedAlphaOptions go;
  go.max_halvings = 3;
  GeneralizedAlpha ga(sys, go);
  ga.Initialize(0.0);
  const double x0 = sys.x(), v0 = sys.v();
  const StepReport r = ga.Step(0.1);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.rejections, go.max_halvings + 1);
  EXPECT_NE(r.message.find("non-finite residual"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("halvings"), std::string::npos) << r.message;
  EXPECT_EQ(ga.time(), 0.0);
  EXPECT_EQ(sys.x(), x0);
  EXPECT_EQ(sys.v(), v0);
}

TEST(GeneralizedAlphaSteps, OptionsOutOfRangeThrow) {
  Oscillator sys(1, 0, 1, 1, 0);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto expect_throw = [&](const GeneralizedAlphaOptions& o, const std::string& name) {
    try {
      GeneralizedAlpha ga(sys, o);
      ADD_FAILURE() << "no exception for " << name;
    } catch (const ale::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  for (double r : {-0.01, 1.01, nan, inf, -inf}) {
    GeneralizedAlphaOptions o;
    o.rho_inf = r;
    expect_throw(o, "rho_inf");
  }
  for (int m : {-1, 61}) {
    GeneralizedAlphaOptions o;
    o.max_halvings = m;
    expect_throw(o, "max_halvings");
  }
  for (int m : {0, 1001}) {
    GeneralizedAlphaOptions o;
    o.newton.max_iterations = m;
    expect_throw(o, "max_iterations");
  }
  for (double t : {0.0, -1e-8, nan}) {
    GeneralizedAlphaOptions o;
    o.newton.residual_tol = t;
    expect_throw(o, "residual_tol");
    o = GeneralizedAlphaOptions();
    o.newton.increment_tol = t;
    expect_throw(o, "increment_tol");
    o = GeneralizedAlphaOptions();
    o.newton.constraint_tol = t;
    expect_throw(o, "constraint_tol");
  }
  for (int k : {0, 1001}) {
    GeneralizedAlphaOptions o;
    o.newton.reuse_tangent = k;
    expect_throw(o, "reuse_tangent");
  }
  // Boundaries are admissible.
  for (double r : {0.0, 1.0}) {
    GeneralizedAlphaOptions o;
    o.rho_inf = r;
    EXPECT_NO_THROW(GeneralizedAlpha(sys, o));
  }
  // Bad step sizes.
  GeneralizedAlpha ga(sys, GeneralizedAlphaOptions());
  ga.Initialize(0.0);
  for (double h : {0.0, -0.1, nan, inf}) EXPECT_THROW(ga.Step(h), ale::InvalidArgument) << h;
  EXPECT_EQ(ga.time(), 0.0);
}


/// Fails (NaN residual) for any try longer than `threshold` that reaches into (t_a, t_b); records
/// the longest step tried after the window.
class WindowFlakyOscillator : public Oscillator {
 public:
  WindowFlakyOscillator(double threshold, double ta, double tb)
      : Oscillator(1, 0, 1, 1, 0), threshold_(threshold), ta_(ta), tb_(tb) {}
  double longest_after_window = 0.0;

 protected:
  bool Fails(double t) override {
    const double h = t - t_state_;
    if (t_state_ >= tb_) longest_after_window = std::max(longest_after_window, h);
    return h > threshold_ && t > ta_ && t_state_ < tb_;
  }

 private:
  double threshold_, ta_, tb_;
};

TEST(GeneralizedAlphaSteps, SubStepGrowsBackAfterAFailureWindow) {
  // Steps longer than 0.05 fail only while they reach into (0.2, 0.3). One Step(1.6): the
  // sub-step must come back to well above 0.05 after the window (without growth it would stay
  // at 0.05 and need (1.6 − 0.3) / 0.05 = 26 more sub-steps).
  WindowFlakyOscillator sys(0.05, 0.2, 0.3);
  GeneralizedAlpha ga(sys, GeneralizedAlphaOptions());
  ga.Initialize(0.0);
  const StepReport r = ga.Step(1.6);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(ga.time(), 1.6, 1e-14);
  EXPECT_DOUBLE_EQ(r.h_used, 0.05);
  EXPECT_GE(sys.longest_after_window, 0.4 - 1e-9);
  EXPECT_LT(r.substeps, 20);
  std::printf("window failure: %d sub-steps, %d rejections, longest after window %.3g\n", r.substeps, r.rejections,
              sys.longest_after_window);
  // and the next call starts from the full step again
  const StepReport r2 = ga.Step(0.4);
  EXPECT_TRUE(r2.ok);
  EXPECT_EQ(r2.substeps, 1);
  EXPECT_EQ(r2.rejections, 0);
}

// Undamped unit oscillator x = cos t: the error-controlled run must track the exact solution
// to a level set by the tolerance, and a tighter tolerance must take more, smaller sub-steps.
struct ControlledRun {
  double max_error = 0.0;
  long substeps = 0;
  int error_rejections = 0;
};
ControlledRun RunControlled(double tol, double h_out) {
  Oscillator sys(1, 0, 1, 1, 0);
  GeneralizedAlphaOptions go;
  go.rho_inf = 1.0;
  go.error_control.enabled = true;
  go.error_control.rel_tol = tol;
  go.error_control.abs_tol = tol;
  GeneralizedAlpha ga(sys, go);
  ga.Initialize(0.0);
  ControlledRun run;
  for (int k = 1; k <= 10; ++k) {
    const StepReport r = ga.Step(h_out);
    EXPECT_TRUE(r.ok) << r.message;
    EXPECT_LE(r.max_error, 1.0);
    run.substeps += r.substeps;
    run.error_rejections += r.error_rejections;
    run.max_error = std::max(run.max_error, std::abs(sys.x() - std::cos(k * h_out)));
  }
  return run;
}

TEST(GeneralizedAlphaSteps, LocalErrorControlFollowsTheTolerance) {
  const ControlledRun loose = RunControlled(1e-5, 1.0), tight = RunControlled(1e-8, 1.0);
  std::printf("error control: tol 1e-5: %ld sub-steps, error %.3e; tol 1e-8: %ld sub-steps, error %.3e\n",
              loose.substeps, loose.max_error, tight.substeps, tight.max_error);
  // Phase error of the trapezoidal-type update: ω²h²/12 per unit time; with ε ≈ h³/12 ≤ tol,
  // h ≈ (12 tol)^(1/3): 0.049 (tol 1e-5) gives ~2e-3 after t = 10, 0.0049 (1e-8) ~2e-5.
  EXPECT_LT(loose.max_error, 1e-2);
  EXPECT_LT(tight.max_error, 1e-4);
  EXPECT_LT(tight.max_error, 0.1 * loose.max_error);
  EXPECT_GT(tight.substeps, 5 * loose.substeps);
  // Step(1.0) is far too long for either tolerance: the controller cut it, and the first
  // interval had to reject the whole step at least once.
  EXPECT_GT(loose.substeps, 10);
  EXPECT_GE(loose.error_rejections, 1);
}

TEST(GeneralizedAlphaSteps, ErrorControlOffLeavesFixedStepsUnchanged) {
  Oscillator a(1, 0, 1, 1, 0), b(1, 0, 1, 1, 0);
  GeneralizedAlphaOptions off;
  GeneralizedAlphaOptions loose = off;
  loose.error_control.rel_tol = 1e-20;  // tolerances are ignored while disabled
  GeneralizedAlpha ga(a, off), gb(b, loose);
  ga.Initialize(0.0);
  gb.Initialize(0.0);
  for (int k = 0; k < 50; ++k) {
    const StepReport ra = ga.Step(0.1), rb = gb.Step(0.1);
    ASSERT_EQ(ra.substeps, 1);
    ASSERT_EQ(rb.substeps, 1);
  }
  EXPECT_EQ(a.x(), b.x());
  EXPECT_EQ(a.v(), b.v());
}

TEST(GeneralizedAlphaSteps, StepSizeControlOptionsOutOfRangeThrow) {
  Oscillator sys(1, 0, 1, 1, 0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Bad {
    const char* name;
    std::function<void(ale::StepSizeControl&)> set;
  };
  const Bad bad[] = {{"rel_tol", [&](auto& c) { c.rel_tol = 0; }},   {"abs_tol", [&](auto& c) { c.abs_tol = nan; }},
                     {"safety", [&](auto& c) { c.safety = 1.5; }},   {"max_growth", [&](auto& c) { c.max_growth = 0.5; }},
                     {"min_shrink", [&](auto& c) { c.min_shrink = 1; }}};
  for (const auto& b : bad) {
    GeneralizedAlphaOptions o;
    b.set(o.error_control);
    try {
      GeneralizedAlpha ga(sys, o);
      ADD_FAILURE() << "no exception for " << b.name;
    } catch (const ale::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(b.name), std::string::npos) << e.what();
    }
  }
}

}  // namespace

TEST(GeneralizedAlphaSteps, ModifiedNewtonKeepsTheFactorisationAcrossSteps) {
  // A linear oscillator has a constant iteration matrix for a fixed h, so modified Newton
  // (reuse_tangent = k) must give the full-Newton states while factorising about once per k
  // solves, across step boundaries; a change of h or InvalidateTangent() forces a new one.
  const double h = 0.01;
  GeneralizedAlphaOptions full, modified;
  full.rho_inf = modified.rho_inf = 0.8;
  modified.newton.reuse_tangent = 10;
  Oscillator a(1, 0.1, 40, 1, 0), b(1, 0.1, 40, 1, 0);
  GeneralizedAlpha ga(a, full), gb(b, modified);
  ga.Initialize(0.0);
  gb.Initialize(0.0);
  const long fa0 = ga.factorizations(), fb0 = gb.factorizations();
  long solves = 0;
  for (int k = 0; k < 50; ++k) {
    ASSERT_TRUE(ga.Step(h).ok);
    const StepReport r = gb.Step(h);
    ASSERT_TRUE(r.ok);
    solves += r.newton_iterations;  // every iteration but the converged one solves once
  }
  const long fa = ga.factorizations() - fa0, fb = gb.factorizations() - fb0;
  std::printf("50 steps: full Newton %ld factorisations, reuse_tangent = 10: %ld (%ld iterations)\n", fa, fb, solves);
  EXPECT_NEAR(a.x(), b.x(), 1e-12);
  EXPECT_NEAR(a.v(), b.v(), 1e-12);
  EXPECT_EQ(fa, 50);
  EXPECT_LE(fb, 50 / 10 + 1);
  const long before = gb.factorizations();
  ASSERT_TRUE(gb.Step(0.5 * h).ok);  // another h: a new iteration matrix
  EXPECT_EQ(gb.factorizations(), before + 1);
  gb.InvalidateTangent();
  ASSERT_TRUE(gb.Step(0.5 * h).ok);
  EXPECT_EQ(gb.factorizations(), before + 2);
}

TEST(GeneralizedAlphaSteps, RestoredTangentRepeatsTheRunThatKeptIt) {
  // Modified Newton on the damped oscillator: a second integrator Reset to the first's state at
  // step 7 and given its kept tangent must repeat the next steps bit for bit, with the same
  // factorisation schedule (Reset alone keeps no tangent: the first step would refactorise).
  GeneralizedAlphaOptions o;
  o.rho_inf = 0.7;
  o.newton.reuse_tangent = 4;
  Oscillator a(1, 0.3, 400, 1, 0), b(1, 0.3, 400, 1, 0);
  GeneralizedAlpha ga(a, o), gb(b, o);
  ga.Initialize(0.0);
  gb.Initialize(0.0);
  const double h = 0.01;
  for (int k = 0; k < 7; ++k) ASSERT_TRUE(ga.Step(h).ok);
  const ale::KeptTangent kept = ga.kept_tangent();
  ASSERT_GE(kept.uses, 0);
  b.SetState(ga.time(), VectorXd::Constant(1, a.x()), VectorXd::Constant(1, a.v()), ga.accelerations());
  gb.Reset(ga.time(), ga.accelerations(), ga.pseudo_accelerations(), ga.lambda());
  EXPECT_EQ(gb.kept_tangent().uses, -1);  // Reset keeps nothing
  ASSERT_TRUE(gb.RestoreTangent(kept));
  EXPECT_EQ(gb.kept_tangent().uses, kept.uses);
  const long fa = ga.factorizations(), fb = gb.factorizations();
  for (int k = 0; k < 9; ++k) {
    const StepReport ra = ga.Step(h), rb = gb.Step(h);
    ASSERT_TRUE(ra.ok && rb.ok);
    EXPECT_EQ(ra.newton_iterations, rb.newton_iterations);
    EXPECT_EQ(a.x(), b.x()) << k;
    EXPECT_EQ(a.v(), b.v()) << k;
  }
  EXPECT_EQ(ga.factorizations() - fa, gb.factorizations() - fb);
  ale::KeptTangent bad = kept;
  bad.q = VectorXd::Zero(2);
  EXPECT_THROW(gb.RestoreTangent(bad), ale::InvalidArgument);
  EXPECT_EQ(gb.kept_tangent().uses, -1);
}

namespace {

// Hardening Duffing oscillator m q̈ + k q + κ q³ = 0: its iteration matrix cM m + cK (k + 3κ q²)
// changes by a factor of 4 over a swing of amplitude 1 (κ = k), so a factorisation kept from
// an earlier step is a poor one.
class Duffing : public ale::DaeSystem {
 public:
  int num_unknowns() const override { return 1; }
  int num_multipliers() const override { return 0; }
  void Evaluate(double, const VectorXd& q, const VectorXd&, const VectorXd& a, const VectorXd&, double cM, double,
                double cK, VectorXd* r, VectorXd* phi, ale::SparseMatrix* A, double* scale) override {
    const double x = q[0];
    r->resize(1);
    (*r)[0] = a[0] + 400 * x + 400 * x * x * x;
    phi->resize(0);
    if (A) {
      A->resize(1, 1);
      A->insert(0, 0) = cM + cK * (400 + 1200 * x * x);
      A->makeCompressed();
    }
    if (scale) *scale = std::abs(a[0]) + 400 * std::abs(x) + 400 * std::abs(x * x * x);
  }
  int pattern_version() const override { return 1; }
  void GetState(VectorXd* q, VectorXd* v, VectorXd* a) const override {
    *q = q_;
    *v = v_;
    *a = a_;
  }
  void SetState(double, const VectorXd& q, const VectorXd& v, const VectorXd& a) override {
    q_ = q, v_ = v, a_ = a;
  }
  void SetLoadFactor(double) override {}
  double x() const { return q_[0]; }

 private:
  VectorXd q_ = VectorXd::Constant(1, 1.0), v_ = VectorXd::Zero(1), a_ = VectorXd::Zero(1);
};

}  // namespace

TEST(GeneralizedAlphaSteps, ModifiedNewtonOnANonlinearSystemKeepsFullNewtonsAccuracy) {
  // 2 s (about 8 periods) at h = 2 ms: modified Newton with the factorisation kept across steps
  // (reuse_tangent = 5) must stay within the Newton tolerance of full Newton, not within the
  // much larger error of a half-converged iteration; it must also factorise less.
  GeneralizedAlphaOptions full, modified;
  full.rho_inf = modified.rho_inf = 1.0;
  modified.newton.reuse_tangent = 5;
  Duffing a, b;
  GeneralizedAlpha ga(a, full), gb(b, modified);
  ga.Initialize(0.0);
  gb.Initialize(0.0);
  double worst = 0.0;
  for (int k = 1; k <= 1000; ++k) {
    ASSERT_TRUE(ga.Step(2e-3 * k - ga.time()).ok);
    ASSERT_TRUE(gb.Step(2e-3 * k - gb.time()).ok);
    worst = std::max(worst, std::abs(a.x() - b.x()));
  }
  std::printf("Duffing, 1000 steps: max |q_modified - q_full| = %.2e; factorisations %ld (full) vs %ld\n", worst,
              ga.factorizations(), gb.factorizations());
  EXPECT_LT(worst, 1e-7);  // increment_tol 1e-9 (1 + |q|), amplified over 8 periods
  EXPECT_LT(gb.factorizations(), ga.factorizations() / 2);
}

TEST(GeneralizedAlphaSteps, CarriedMatrixJudgesItsFirstIncrementWithTheLastMeasuredRate) {
  // With a kept matrix the increment test needs the contraction rate θ; a sub-step's own θ is
  // known from its second increment on. The rate last measured is carried into the next
  // sub-steps (KeptTangent::theta), so that a first increment already below the tolerance ends
  // the step after one solve, as it does with a fresh matrix (before: always at least two).
  // Duffing at h = 2 ms with tolerances of 1e-4, which the first corrections meet (increments
  // ~2e-5, residuals ~1e-5 of the force scale): modified Newton (reuse 20) must then take about
  // one solve per step. Its iterates are converged to the tolerance asked, not beyond as full
  // Newton's quadratic step makes them (residual 1e-9): measured 2.0e-3 against a tightly
  // converged run over the 8 periods (full Newton at 1e-4: 3e-8), bound 1e-2 (a 1 % phase error
  // of the unit amplitude).
  GeneralizedAlphaOptions tight, full, modified;
  tight.rho_inf = full.rho_inf = modified.rho_inf = 1.0;
  tight.newton.residual_tol = tight.newton.increment_tol = 1e-12;
  full.newton.residual_tol = modified.newton.residual_tol = 1e-4;
  full.newton.increment_tol = modified.newton.increment_tol = 1e-4;
  modified.newton.reuse_tangent = 20;
  Duffing r, a, b;
  GeneralizedAlpha gr(r, tight), ga(a, full), gb(b, modified);
  gr.Initialize(0.0);
  ga.Initialize(0.0);
  gb.Initialize(0.0);
  double err_full = 0.0, err_mod = 0.0;
  long solves = 0;
  for (int k = 1; k <= 1000; ++k) {
    ASSERT_TRUE(gr.Step(2e-3 * k - gr.time()).ok);
    ASSERT_TRUE(ga.Step(2e-3 * k - ga.time()).ok);
    const StepReport rep = gb.Step(2e-3 * k - gb.time());
    ASSERT_TRUE(rep.ok);
    solves += rep.newton_iterations;
    err_full = std::max(err_full, std::abs(a.x() - r.x()));
    err_mod = std::max(err_mod, std::abs(b.x() - r.x()));
  }
  const ale::KeptTangent k = gb.kept_tangent();
  std::printf("Duffing, tolerances 1e-4: modified Newton (reuse 20) %.3f solves per step, last theta %.3g; "
              "error vs tight: modified %.2e, full Newton %.2e\n",
              solves / 1000.0, k.theta, err_mod, err_full);
  EXPECT_GT(k.theta, 0.0);
  EXPECT_LT(k.theta, 0.5);
  EXPECT_LT(solves, 1100);
  EXPECT_LT(err_mod, 1e-2);
}
