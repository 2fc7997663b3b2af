#include "ale/generalized_alpha.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "ale/errors.hpp"

namespace ale {

namespace {
constexpr int kMaxBackoff = 256;  // sub-steps
}  // namespace
namespace {

// Newton in Δq: Δq̇ = γ' Δq, Δq̈ = β' Δq (the equations are divided by β').
void IterationCoefficients(const GeneralizedAlphaParameters& P, double h, double* beta_p, double* gamma_p) {
  *beta_p = (1.0 - P.alpha_m) / (h * h * P.beta * (1.0 - P.alpha_f));
  *gamma_p = P.gamma / (h * P.beta);
}

}  // namespace

void GeneralizedAlphaOptions::Validate() const {
  ThrowIfNotFinite("ale::GeneralizedAlphaOptions", "rho_inf", rho_inf);
  ThrowIfNot(rho_inf >= 0.0 && rho_inf <= 1.0, "ale::GeneralizedAlphaOptions", "rho_inf", rho_inf,
             "must lie in [0, 1]");
  ThrowIfNot(max_halvings >= 0 && max_halvings <= 60, "ale::GeneralizedAlphaOptions", "max_halvings", max_halvings,
             "must be in 0..60");
  newton.Validate();
  error_control.Validate();
}

void StepSizeControl::Validate() const {
  const char* w = "ale::StepSizeControl";
  ThrowIfNotPositive(w, "rel_tol", rel_tol);
  ThrowIfNotPositive(w, "abs_tol", abs_tol);
  ThrowIfNot(safety > 0.0 && safety <= 1.0, w, "safety", safety, "must lie in (0, 1]");
  ThrowIfNot(max_growth >= 1.0 && max_growth <= 10.0, w, "max_growth", max_growth, "must lie in [1, 10]");
  ThrowIfNot(min_shrink > 0.0 && min_shrink < 1.0, w, "min_shrink", min_shrink, "must lie in (0, 1)");
}

GeneralizedAlphaParameters GeneralizedAlphaParameters::FromRhoInf(double r) {
  GeneralizedAlphaParameters p;
  p.alpha_m = (2.0 * r - 1.0) / (r + 1.0);
  p.alpha_f = r / (r + 1.0);
  p.gamma = 0.5 - p.alpha_m + p.alpha_f;
  p.beta = 0.25 * (p.gamma + 0.5) * (p.gamma + 0.5);
  return p;
}

GeneralizedAlpha::GeneralizedAlpha(DaeSystem& system, const GeneralizedAlphaOptions& options)
    : sys_(system), opt_(options), kkt_(options.newton.linear_solver) {
  opt_.Validate();
  p_ = GeneralizedAlphaParameters::FromRhoInf(opt_.rho_inf);
}

void GeneralizedAlpha::Initialize(double t0) {
  ThrowIfNotFinite("ale::GeneralizedAlpha::Initialize", "t0", t0);
  t_ = t0;
  kept_.uses = -1;  // the factorisation below is not an iteration matrix
  Eigen::VectorXd a0;
  sys_.GetState(&q_, &v_, &a0);
  const int n = sys_.num_unknowns(), m = sys_.num_multipliers();
  const Eigen::VectorXd zero_a = Eigen::VectorXd::Zero(n), zero_l = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd r, phi;
  sys_.Evaluate(t_, q_, v_, zero_a, zero_l, 1.0, 0.0, 0.0, &r, &phi, &A_, nullptr);
  kkt_.set_threads(sys_.threads());
  if (!kkt_.Factorize(&A_, n, sys_.pattern_version(), sys_.symmetric_tangent())) {
    throw ComputationError("ale::GeneralizedAlpha::Initialize: the mass matrix (with constraints) is singular at t = " +
                           std::to_string(t0) + "; check that every free coordinate carries mass or is constrained");
  }
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n + m);
  b.head(n) = -r;
  const Eigen::VectorXd x = kkt_.Solve(b);
  qdd_ = x.head(n);
  lambda_ = x.tail(m);
  a_ = qdd_;
  sys_.SetState(t_, q_, v_, qdd_);
}

void GeneralizedAlpha::Reset(double t, const Eigen::VectorXd& qdd, const Eigen::VectorXd& a_pseudo,
                             const Eigen::VectorXd& lambda) {
  const char* w = "ale::GeneralizedAlpha::Reset";
  kept_.uses = -1;
  ThrowIfNotFinite(w, "t", t);
  const int n = sys_.num_unknowns(), m = sys_.num_multipliers();
  ThrowIfNot(qdd.size() == n, w, "qdd size", static_cast<double>(qdd.size()), ("must equal the unknowns, " + std::to_string(n)).c_str());
  ThrowIfNot(a_pseudo.size() == n, w, "a_pseudo size", static_cast<double>(a_pseudo.size()),
             ("must equal the unknowns, " + std::to_string(n)).c_str());
  ThrowIfNot(lambda.size() == m, w, "lambda size", static_cast<double>(lambda.size()),
             ("must equal the multipliers, " + std::to_string(m)).c_str());
  ThrowIfNot(qdd.allFinite() && a_pseudo.allFinite() && lambda.allFinite(), w, "history", std::numeric_limits<double>::quiet_NaN(),
             "is not finite (qdd, a_pseudo or lambda)");
  t_ = t;
  Eigen::VectorXd dummy;
  sys_.GetState(&q_, &v_, &dummy);
  qdd_ = qdd;
  a_ = a_pseudo;
  lambda_ = lambda;
}

bool GeneralizedAlpha::FactorizeAt(double t1, double h, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                   const Eigen::VectorXd& qdd, const Eigen::VectorXd& lam, bool assemble) {
  const int n = sys_.num_unknowns();
  if (assemble) {
    double beta_p, gamma_p, scale = 0.0;
    IterationCoefficients(p_, h, &beta_p, &gamma_p);
    Eigen::VectorXd r, phi;
    sys_.Evaluate(t1, q, v, qdd, lam, 1.0, gamma_p / beta_p, 1.0 / beta_p, &r, &phi, &A_, &scale);
    diag_ = Diagonal(A_, n);
  }
  kept_.uses = -1;
  kkt_.set_threads(sys_.threads());
  if (!kkt_.Factorize(&A_, n, sys_.pattern_version(), sys_.symmetric_tangent())) return false;
  kept_.uses = 0;
  kept_.t = t1;
  kept_.h = h;
  kept_.q = q;
  kept_.v = v;
  kept_.qdd = qdd;
  kept_.lambda = lam;
  factor_pattern_ = sys_.pattern_version();
  return true;
}

KeptTangent GeneralizedAlpha::kept_tangent() const {
  if (kept_.uses >= 0 && factor_pattern_ == sys_.pattern_version() && kept_.q.size() == sys_.num_unknowns()) return kept_;
  KeptTangent none;
  none.backoff_steps = kept_.backoff_steps;
  none.backoff_length = kept_.backoff_length;
  none.theta = kept_.theta;
  return none;
}

bool GeneralizedAlpha::RestoreTangent(const KeptTangent& k) {
  kept_.uses = -1;
  const char* who = "ale::GeneralizedAlpha::RestoreTangent";
  ThrowIfNot(k.backoff_steps >= 0 && k.backoff_steps <= kMaxBackoff, who, "backoff_steps", k.backoff_steps,
             "must be in 0..256");
  ThrowIfNot(k.backoff_length >= 1 && k.backoff_length <= kMaxBackoff, who, "backoff_length", k.backoff_length,
             "must be in 1..256");
  ThrowIfNot(k.theta >= 0.0 && std::isfinite(k.theta), who, "theta", k.theta, "must be finite and >= 0");
  kept_.backoff_steps = k.backoff_steps;
  kept_.backoff_length = k.backoff_length;
  kept_.theta = k.theta;
  if (k.uses < 0 || opt_.newton.reuse_tangent <= 1) return false;
  const char* w = "ale::GeneralizedAlpha::RestoreTangent";
  const int n = sys_.num_unknowns(), m = sys_.num_multipliers();
  const std::string un = "must equal the unknowns, " + std::to_string(n);
  ThrowIfNot(k.q.size() == n, w, "q size", static_cast<double>(k.q.size()), un.c_str());
  ThrowIfNot(k.v.size() == n, w, "v size", static_cast<double>(k.v.size()), un.c_str());
  ThrowIfNot(k.qdd.size() == n, w, "qdd size", static_cast<double>(k.qdd.size()), un.c_str());
  ThrowIfNot(k.lambda.size() == m, w, "lambda size", static_cast<double>(k.lambda.size()),
             ("must equal the multipliers, " + std::to_string(m)).c_str());
  ThrowIfNotPositive(w, "h", k.h);
  const bool ok = FactorizeAt(k.t, k.h, k.q, k.v, k.qdd, k.lambda, true);
  sys_.SetState(t_, q_, v_, qdd_);  // the evaluation above was at another iterate
  if (ok) kept_.uses = k.uses;
  return ok;
}

bool GeneralizedAlpha::TryStep(double h, int* iterations, std::string* why, double* error) {
  *error = 0.0;
  *iterations = 0;
  const auto& P = p_;
  const int n = sys_.num_unknowns(), m = sys_.num_multipliers();
  const double t1 = t_ + h;
  // Predictor with q̈_{n+1} = q̈_n.
  Eigen::VectorXd qdd = qdd_;
  Eigen::VectorXd a = (P.alpha_f * qdd_ + (1.0 - P.alpha_f) * qdd - P.alpha_m * a_) / (1.0 - P.alpha_m);
  Eigen::VectorXd v = v_ + h * ((1.0 - P.gamma) * a_ + P.gamma * a);
  Eigen::VectorXd q = q_ + h * v_ + h * h * ((0.5 - P.beta) * a_ + P.beta * a);
  Eigen::VectorXd lam = lambda_;
  // Mixed-stress tangent (full Newton only): the predictor is the first increment.
  const bool mixed = opt_.newton.mixed_tangent && opt_.newton.reuse_tangent == 1;
  struct ClearOnExit {
    DaeSystem* sys;
    ~ClearOnExit() {
      if (sys) sys->SetTangentIncrement(nullptr);
    }
  } clear_on_exit{mixed ? &sys_ : nullptr};
  if (mixed) {
    const Eigen::VectorXd dq0 = q - q_;
    sys_.SetTangentIncrement(&dq0);
  }
  // Newton in Δq: Δq̇ = γ' Δq, Δq̈ = β' Δq; the equations are divided by β'.
  double beta_p, gamma_p;
  IterationCoefficients(P, h, &beta_p, &gamma_p);
  const double cM = 1.0, cC = gamma_p / beta_p, cK = 1.0 / beta_p;
  Eigen::VectorXd r, phi;
  double scale = 0.0, inc = 1.0, prev_inc = 0.0;
  // A factorisation kept from an earlier step of the same size serves on (modified Newton);
  // otherwise since_factor = reuse_tangent forces one first. (Step(h) takes t_end − t as the
  // last sub-step, which differs from h by round-off: "the same size" allows for that.)
  const bool can_carry = opt_.newton.reuse_tangent > 1 && kept_.uses >= 0 && std::abs(kept_.h - h) <= 1e-12 * h &&
                         factor_pattern_ == sys_.pattern_version() && diag_.size() == n;
  const bool carry = can_carry && kept_.backoff_steps == 0;
  if (can_carry && !carry) --kept_.backoff_steps;
  int since_factor = carry ? kept_.uses : opt_.newton.reuse_tangent;
  // The back-off (generalized_alpha.hpp): settled on every exit of a sub-step that carried a matrix in.
  struct Backoff {
    KeptTangent* k;
    bool carried, stale = false, done = false;
    void Settle(bool served) {
      if (!carried || done) return;
      done = true;
      if (served && !stale) {
        k->backoff_length = std::max(1, k->backoff_length / 2);
      } else {
        k->backoff_steps = k->backoff_length;
        k->backoff_length = std::min(kMaxBackoff, 2 * k->backoff_length);
      }
    }
    ~Backoff() { Settle(false); }
  } backoff{&kept_, carry};
  struct KeepUses {  // records the solves made with the factorisation on every exit
    int* since;
    int* out;
    ~KeepUses() { *out = *since; }
  } keep_uses{&since_factor, &kept_.uses};
  double last_res = 1e300;
  bool fresh = true;  // the last increment was solved with a matrix formed at its own iterate
  bool fresh_in_step = false;  // a matrix has been formed in this sub-step
  for (int it = 0; it <= opt_.newton.max_iterations; ++it) {
    const bool refactor = since_factor >= opt_.newton.reuse_tangent;
    // The iteration matrix is assembled at the first iterate, and at later ones only once the
    // convergence test has failed: the converged iterate costs a residual, not a tangent (the
    // Jacobi-scaled test then uses the diagonal of the last assembled matrix).
    const bool assemble = refactor && it == 0;
    sys_.Evaluate(t1, q, v, qdd, lam, cM, cC, cK, &r, &phi, assemble ? &A_ : nullptr, &scale);
    *iterations = it;
    if (!AllFinite(r) || !AllFinite(phi)) {
      *why = "non-finite residual";
      return false;
    }
    NewtonCheck chk;
    chk.force_residual = r.norm() / std::max(scale, 1e-300);
    if (assemble || diag_.size() != n) {
      if (!assemble) sys_.Evaluate(t1, q, v, qdd, lam, cM, cC, cK, &r, &phi, &A_, &scale);
      diag_ = Diagonal(A_, n);
    }
    chk.jacobi_residual = JacobiScaledResidual(diag_, r, cK) / (1.0 + q.lpNorm<Eigen::Infinity>());
    chk.constraint = m ? phi.lpNorm<Eigen::Infinity>() : 0.0;
    // Modified Newton converges linearly, at the rate θ = |Δ_k| / |Δ_{k−1}| of two increments
    // with the same matrix: the error left in the iterate after Δ_k is about θ/(1 − θ) |Δ_k|
    // (Hairer & Wanner, Solving ODEs II, IV.8, simplified Newton); the increment test takes that
    // estimate, but never less than the increment itself, as for a fresh matrix (tried: the
    // estimate alone let modified Newton drift 1.4e-4 from full Newton on a Duffing oscillator
    // and 0.24 m on `spinup` by t = 6 s at the default tolerances), and θ ≥ 1 means not
    // converging. θ is measured from the second increment of a sub-step on; the first increment of a carried matrix is judged with
    // the rate last measured with a kept matrix, inflated as θ^0.8 (RADAU5's η_old^0.8: the
    // matrix has aged by a step), when that rate was well below the stall threshold ½; otherwise
    // it waits for this sub-step's θ. (The estimate does not make modified Newton match full
    // Newton on `spinup`, whose spin-up amplifies tolerance-level differences ~1e6 between
    // t = 6 and 7.5 s: docs/benchmarks.md.)
    const bool measured = !fresh && it >= 2 && prev_inc > 0.0;
    if (measured) kept_.theta = inc / prev_inc;
    const bool estimated = !fresh && !measured && it == 1 && kept_.theta > 0.0 && kept_.theta < 0.5;
    const double theta = measured ? kept_.theta : estimated ? std::pow(kept_.theta, 0.8) : 1.0;
    chk.increment = fresh ? inc : theta < 1.0 ? inc * std::max(1.0, theta / (1.0 - theta)) : 1e300;
    chk.fresh_matrix = fresh;
    const double res = chk.force_residual;
    if (chk.Converged(opt_.newton, it)) {
      backoff.Settle(true);  // the matrix served (a local-error rejection is not its doing)
      if (opt_.error_control.enabled) {
        // e ≈ (β − 1/6) h² (q̈_{n+1} − q̈_n): local error of the displacement update.
        const StepSizeControl& ec = opt_.error_control;
        const double c = std::abs(P.beta - 1.0 / 6.0) * h * h;
        double eps = 0.0;
        for (int i = 0; i < n; ++i)
          eps = std::max(eps, c * std::abs(qdd[i] - qdd_[i]) / (ec.abs_tol + ec.rel_tol * std::abs(q[i])));
        *error = eps;
        if (!(eps <= 1.0)) {
          std::ostringstream os;
          os << "local error " << eps << " x tolerance";
          *why = os.str();
          return false;
        }
      }
      t_ = t1;
      q_ = q;
      v_ = v;
      qdd_ = qdd;
      a_ = a;
      lambda_ = lam;
      sys_.SetState(t_, q_, v_, qdd_);
      return true;
    }
    if (it == opt_.newton.max_iterations) break;
    if (refactor && !assemble) {
      sys_.Evaluate(t1, q, v, qdd, lam, cM, cC, cK, &r, &phi, &A_, &scale);
      diag_ = Diagonal(A_, n);
    }
    if (!refactor && it > 0 && (res > 0.5 * last_res || (measured && theta >= 0.5))) {
      // modified Newton stalls (the residual does not halve, or the increments shrink by less
      // than half): refactorise now
      if (carry && !fresh_in_step) backoff.stale = true;
      sys_.Evaluate(t1, q, v, qdd, lam, cM, cC, cK, &r, &phi, &A_, &scale);
      since_factor = opt_.newton.reuse_tangent;
    }
    last_res = res;
    if (since_factor >= opt_.newton.reuse_tangent) {
      if (!FactorizeAt(t1, h, q, v, qdd, lam, false)) {
        *why = "singular iteration matrix";
        since_factor = -1;  // nothing valid to keep
        return false;
      }
      since_factor = 0;
      fresh_in_step = true;
    }
    fresh = since_factor == 0;
    ++since_factor;
    Eigen::VectorXd b(n + m);
    b.head(n) = -cK * r;
    b.tail(m) = -phi;
    const Eigen::VectorXd dx = kkt_.Solve(b);
    if (!AllFinite(dx)) {
      *why = "non-finite Newton increment";
      return false;
    }
    const auto dq = dx.head(n);
    if (mixed) {
      const Eigen::VectorXd d = dq;
      sys_.SetTangentIncrement(&d);
    }
    q += dq;
    v += gamma_p * dq;
    qdd += beta_p * dq;
    a += (1.0 - P.alpha_f) / (1.0 - P.alpha_m) * beta_p * dq;
    lam += beta_p * dx.tail(m);
    prev_inc = fresh ? 0.0 : inc;  // θ is measured between increments of one stale matrix
    inc = dq.lpNorm<Eigen::Infinity>() / (1.0 + q.lpNorm<Eigen::Infinity>());
  }
  std::ostringstream os;
  os << "Newton did not converge in " << opt_.newton.max_iterations << " iterations";
  *why = os.str();
  return false;
}

StepReport GeneralizedAlpha::Step(double h) {
  ThrowIfNotPositive("ale::GeneralizedAlpha::Step", "h", h);
  const StepSizeControl& ec = opt_.error_control;
  StepReport rep;
  const double t_end = t_ + h;
  const double h_floor = std::ldexp(h, -opt_.max_halvings);  // smallest sub-step tried
  double hs = ec.enabled && h_next_ > 0.0 ? std::min(h, std::max(h_next_, h_floor)) : h;
  int level = 0, good_in_a_row = 0;
  rep.h_used = h;
  while (t_ < t_end - 1e-12 * h) {
    const double left = t_end - t_;
    double step = std::min(hs, left);
    // With error control the rest of the interval is cut into equal sub-steps (no sliver at the end).
    if (ec.enabled && step < left) step = left / std::ceil(left / step * (1.0 - 1e-12));
    int iters = 0;
    double err = 0.0;
    std::string why;
    const Eigen::VectorXd q0 = q_, v0 = v_, qdd0 = qdd_, a0 = a_, l0 = lambda_;
    bool ok = TryStep(step, &iters, &why, &err);
    rep.newton_iterations += iters;
    const bool error_reject = !ok && err > 1.0;
    if (ok && opt_.check_health) {
      const std::string sick = sys_.DiagnoseState(t_);
      if (!sick.empty()) {
        ok = false;
        why = sick;
      }
    } else if (!ok && !error_reject) {
      const std::string sick = sys_.DiagnoseState(t_ + step);  // the last Newton iterate
      if (!sick.empty()) why += "; " + sick;
    }
    if (ok) {
      ++rep.substeps;
      rep.h_used = std::min(rep.h_used, step);
      rep.max_error = std::max(rep.max_error, err);
      if (ec.enabled) {
        const double f = err > 0.0 ? ec.safety * std::cbrt(1.0 / err) : ec.max_growth;
        h_next_ = step * std::clamp(f, ec.min_shrink, ec.max_growth);
        hs = std::min(h, std::max(h_next_, h_floor));
      } else if (level > 0 && ++good_in_a_row == 2) {  // grow back after two good sub-steps
        hs *= 2.0;
        --level;
        good_in_a_row = 0;
      }
      continue;
    }
    ++rep.rejections;
    good_in_a_row = 0;
    q_ = q0, v_ = v0, qdd_ = qdd0, a_ = a0, lambda_ = l0;
    sys_.SetState(t_, q_, v_, qdd_);
    if (error_reject) {
      ++rep.error_rejections;
      const double shrunk = step * std::max(ec.min_shrink, ec.safety * std::cbrt(1.0 / err));
      if (shrunk >= h_floor * (1.0 - 1e-12)) {
        hs = shrunk;
        h_next_ = shrunk;
        continue;
      }
      std::ostringstream os;
      os << "time step failed at t = " << t_ << ": the local error (" << err << " x tolerance at h = " << step
         << ") needs a sub-step below h / 2^" << opt_.max_halvings
         << ". Loosen the error tolerances or allow more halvings.";
      rep.message = os.str();
      rep.ok = false;
      return rep;
    }
    if ((!ec.enabled && ++level > opt_.max_halvings) || step * 0.5 < h_floor * (1.0 - 1e-12)) {
      std::ostringstream os;
      os << "time step failed at t = " << t_ << " after " << opt_.max_halvings << " halvings (h = " << step
         << "): " << why << ". Consider a smaller dt or more damping (rho_inf < 1).";
      rep.message = os.str();
      rep.ok = false;
      return rep;
    }
    hs = 0.5 * step;
    if (ec.enabled) h_next_ = hs;
  }
  rep.ok = true;
  return rep;
}

}  // namespace ale
