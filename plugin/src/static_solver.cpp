#include "ale/static_solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <vector>

#include "ale/errors.hpp"

namespace ale {

void StaticOptions::Validate() const {
  ThrowIfNot(load_steps >= 1 && load_steps <= 10000000, "ale::StaticOptions", "load_steps", load_steps,
             "must be in 1..1e7");
  ThrowIfNotPositive("ale::StaticOptions", "min_increment", min_increment);
  ThrowIfNotPositive("ale::StaticOptions", "max_increment", max_increment);
  ThrowIfNot(target_iterations >= 1, "ale::StaticOptions", "target_iterations", target_iterations, "must be >= 1");
  ThrowIfNot(max_cuts >= 0, "ale::StaticOptions", "max_cuts", max_cuts, "must be >= 0");
  ThrowIfNot(predictor_order >= 1 && predictor_order <= 4, "ale::StaticOptions", "predictor_order", predictor_order,
             "must be in 1..4");
  ThrowIfNot(intermediate_loosening >= 1.0 && intermediate_loosening <= 1e6, "ale::StaticOptions",
             "intermediate_loosening", intermediate_loosening, "must be in [1, 1e6]");
  ThrowIfNot(station_every >= 1, "ale::StaticOptions", "station_every", station_every, "must be >= 1");
  newton.Validate();
}

bool StaticOptions::IsStation(long increment, double lambda) const {
  return intermediate_loosening == 1.0 || increment % station_every == 0 || lambda >= 1.0 - 1e-14;
}

namespace {

// The linearised-strain stress of the mixed tangent is consistent only after an increment
// solved with the tangent of its own start, i.e. in full Newton: a modified Newton
// (reuse_tangent > 1) uses the standard tangent.
bool MixedTangent(const NewtonOptions& opt) { return opt.mixed_tangent && opt.reuse_tangent == 1; }

// The factorised iteration matrix shared by the Newton solves of a load stepping: a modified
// Newton (reuse_tangent > 1) keeps it across iterations and across load increments, since the
// tangent changes little from one increment to the next.
struct Tangent {
  bool valid = false;
  int pattern = -1;
  int uses = 0;          // solves with the current factorisation
  Eigen::VectorXd diag;  // diagonal of the last assembled matrix (Jacobi-scaled residual test)
};

// Newton at a fixed load factor; returns iterations (≥ 0) or −1 on failure (state untouched then).
// The tangent is assembled only where it is used: at the first iterate, and at later ones
// after the residual test has failed (the converged iterate costs a residual, not a tangent);
// the Jacobi-scaled test uses the diagonal of the last assembled tangent. With reuse_tangent = k
// a factorisation serves up to k solves; it is renewed early when the residual does not halve.
// `predicted` (may be null): the predictor's increment from the last converged state to *q, the
// first increment of a mixed-stress Newton.
int NewtonIterations(DaeSystem& sys, KktSolver& kkt, const NewtonOptions& opt, SparseMatrix& A, Tangent& tan,
                     Eigen::VectorXd* q, Eigen::VectorXd* mu, std::string* why) {
  const int n = sys.num_unknowns(), m = sys.num_multipliers();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd r, phi, qt = *q, mt = *mu;
  double scale = 0.0, inc = 1.0, last_res = 1e300;
  if (tan.pattern != sys.pattern_version()) tan.valid = false;
  for (int it = 0; it <= opt.max_iterations; ++it) {
    const bool fresh = !tan.valid || tan.uses >= opt.reuse_tangent;  // known before the residual
    const bool assemble = fresh && it == 0;
    sys.Evaluate(0.0, qt, zero, zero, mt, 0.0, 0.0, 1.0, &r, &phi, assemble ? &A : nullptr, &scale);
    if (!AllFinite(r) || !AllFinite(phi)) {
      *why = "non-finite residual";
      return -1;
    }
    if (assemble || tan.diag.size() != n) {
      if (!assemble) sys.Evaluate(0.0, qt, zero, zero, mt, 0.0, 0.0, 1.0, &r, &phi, &A, &scale);
      tan.diag = Diagonal(A, n);
      tan.valid = false;  // A now holds a matrix that is not factorised
    }
    NewtonCheck chk;
    chk.force_residual = r.norm() / std::max(scale, 1e-300);
    chk.jacobi_residual = JacobiScaledResidual(tan.diag, r, 1.0) / (1.0 + qt.lpNorm<Eigen::Infinity>());
    chk.constraint = m ? phi.lpNorm<Eigen::Infinity>() : 0.0;
    chk.increment = inc;
    chk.fresh_matrix = tan.uses <= 1;
    if (std::getenv("ALE_DEBUG_NEWTON"))
      std::fprintf(stderr, "  newton %d res %.3e jac %.3e con %.3e inc %.3e scale %.3e\n", it, chk.force_residual,
                   chk.jacobi_residual, chk.constraint, inc, scale);
    if (chk.Converged(opt, it)) {
      *q = qt;
      *mu = mt;
      return it;
    }
    if (it == opt.max_iterations) break;
    const double res = chk.jacobi_residual;
    const bool stalled = tan.valid && tan.uses > 0 && it > 0 && res > 0.5 * last_res;
    last_res = res;
    if (!tan.valid || tan.uses >= opt.reuse_tangent || stalled) {
      if (tan.valid || it > 0) {  // A holds an old (factorised, scaled) matrix: assemble at this iterate
        sys.Evaluate(0.0, qt, zero, zero, mt, 0.0, 0.0, 1.0, &r, &phi, &A, &scale);
        tan.diag = Diagonal(A, n);
      }
      kkt.set_threads(sys.threads());
      if (!kkt.Factorize(&A, n, sys.pattern_version(), sys.symmetric_tangent())) {
        *why = "singular iteration matrix";
        tan.valid = false;
        return -1;
      }
      tan.valid = true;
      tan.pattern = sys.pattern_version();
      tan.uses = 0;
    }
    ++tan.uses;
    Eigen::VectorXd b(n + m);
    b.head(n) = -r;
    b.tail(m) = -phi;
    const Eigen::VectorXd dx = kkt.Solve(b);
    if (!AllFinite(dx)) {
      *why = "non-finite Newton increment";
      return -1;
    }
    // Backtracking on the merit ‖r‖² + (w‖Φ‖)² (w: mean stiffness diagonal, so both terms are
    // forces): slender beams in absolute coordinates overshoot in their stiff axial direction.
    double alpha = 1.0;
    if (opt.line_search) {
      const double w = tan.diag.cwiseAbs().mean();
      const double merit0 = r.squaredNorm() + (m ? w * w * phi.squaredNorm() : 0.0);
      Eigen::VectorXd rt, pt;
      for (int k = 0; k < 4; ++k) {
        sys.Evaluate(0.0, qt + alpha * dx.head(n), zero, zero, mt + alpha * dx.tail(m), 0.0, 0.0, 1.0, &rt, &pt,
                     nullptr, nullptr);
        const double merit = rt.squaredNorm() + (m ? w * w * pt.squaredNorm() : 0.0);
        if (AllFinite(rt) && merit <= (1.0 - 1e-4 * alpha) * merit0) break;
        if (k == 3) {
          alpha = 1.0;  // no decrease found: take the full step (Newton may still converge)
          break;
        }
        alpha *= 0.5;
      }
    }
    qt += alpha * dx.head(n);
    mt += alpha * dx.tail(m);
    inc = alpha * dx.head(n).lpNorm<Eigen::Infinity>() / (1.0 + qt.lpNorm<Eigen::Infinity>());
    if (MixedTangent(opt)) {
      const Eigen::VectorXd d = alpha * dx.head(n);
      sys.SetTangentIncrement(&d);
    }
  }
  std::ostringstream os;
  os << "no convergence in " << opt.max_iterations << " iterations";
  *why = os.str();
  return -1;
}

int NewtonAt(DaeSystem& sys, KktSolver& kkt, const NewtonOptions& opt, SparseMatrix& A, Tangent& tan,
             const Eigen::VectorXd* predicted, Eigen::VectorXd* q, Eigen::VectorXd* mu, std::string* why) {
  if (MixedTangent(opt)) sys.SetTangentIncrement(predicted);
  const int iters = NewtonIterations(sys, kkt, opt, A, tan, q, mu, why);
  if (MixedTangent(opt)) sys.SetTangentIncrement(nullptr);
  return iters;
}

}  // namespace

StaticResult SolveStatic(DaeSystem& sys, const StaticOptions& opt) {
  opt.Validate();
  StaticResult res;
  KktSolver kkt(opt.newton.linear_solver);
  SparseMatrix A;  // kept across load steps: its pattern is copied once
  Tangent tangent;
  Eigen::VectorXd q, v, a;
  sys.GetState(&q, &v, &a);
  Eigen::VectorXd mu = Eigen::VectorXd::Zero(sys.num_multipliers());
  double lambda = 0.0;
  double dl = 1.0 / opt.load_steps;
  int consecutive_cuts = 0;
  Eigen::VectorXd q_prev = q, mu_prev = mu;
  double last_step = 0.0;
  std::vector<double> hist_l;  // converged states before the current one, oldest first (polynomial predictor)
  std::vector<Eigen::VectorXd> hist_q, hist_m;
  if (const StaticProgress* r = opt.resume) {
    const char* w = "ale::SolveStatic";
    const std::string un = "must equal the unknowns, " + std::to_string(q.size());
    const std::string mn = "must equal the multipliers, " + std::to_string(mu.size());
    ThrowIfNot(r->q_prev.size() == q.size(), w, "resume->q_prev size", static_cast<double>(r->q_prev.size()), un.c_str());
    ThrowIfNot(r->mu.size() == mu.size(), w, "resume->mu size", static_cast<double>(r->mu.size()), mn.c_str());
    ThrowIfNot(r->mu_prev.size() == mu.size(), w, "resume->mu_prev size", static_cast<double>(r->mu_prev.size()), mn.c_str());
    ThrowIfNot(r->lambda >= 0.0 && r->lambda <= 1.0, w, "resume->lambda", r->lambda, "must lie in [0, 1]");
    ThrowIfNotPositive(w, "resume->increment", r->increment);
    lambda = r->lambda;
    dl = r->increment;
    last_step = r->last_step;
    mu = r->mu;
    q_prev = r->q_prev;
    mu_prev = r->mu_prev;
    ThrowIfNot(r->history_q.size() == r->history_lambda.size() && r->history_mu.size() == r->history_lambda.size(), w,
               "resume->history_q size", static_cast<double>(r->history_q.size()),
               "must equal the sizes of history_lambda and history_mu");
    for (size_t i = 0; i < r->history_q.size(); ++i) {
      ThrowIfNot(r->history_q[i].size() == q.size(), w, "resume->history_q[i] size",
                 static_cast<double>(r->history_q[i].size()), un.c_str());
      ThrowIfNot(r->history_mu[i].size() == mu.size(), w, "resume->history_mu[i] size",
                 static_cast<double>(r->history_mu[i].size()), mn.c_str());
    }
    hist_l = r->history_lambda;
    hist_q = r->history_q;
    hist_m = r->history_mu;
    if (opt.predictor_order > 1 && hist_l.empty() && r->steps > 0) {  // a progress of the secant stepping
      hist_l.push_back(r->lambda - r->last_step);
      hist_q.push_back(r->q_prev);
      hist_m.push_back(r->mu_prev);
    }
    while (static_cast<int>(hist_l.size()) > (opt.predictor_order > 1 ? opt.predictor_order : 0)) {
      hist_l.erase(hist_l.begin());
      hist_q.erase(hist_q.begin());
      hist_m.erase(hist_m.begin());
    }
    res.steps = r->steps;
    res.newton_iterations = r->newton_iterations;
    res.cuts = r->cuts;
  }
  while (lambda < 1.0 - 1e-14) {
    if (opt.stop_requested && opt.stop_requested()) {
      res.message = "stopped on request";
      break;
    }
    double step = std::min(dl, 1.0 - lambda);
    if (!opt.adaptive) {  // fixed stepping: land on the grid of load_steps equal increments
      const double nominal = 1.0 / opt.load_steps;
      const double next = std::min(1.0, (std::floor(lambda / nominal + 1e-9) + 1.0) * nominal);
      step = std::min(step, next - lambda);
    }
    sys.SetLoadFactor(lambda + step);
    std::string why;
    // Predictor along the load path: the secant (extrapolating the last converged increment)
    // or a polynomial through more converged states — on smooth paths it saves most of the
    // iterations of a slender beam's large rotations.
    Eigen::VectorXd qt = q, mt = mu, predicted;
    const int k = std::min<int>(opt.predictor_order, static_cast<int>(hist_l.size()));
    if (k >= 2) {
      std::vector<double> x(k + 1);  // x[0]: the current state, x[i]: hist[size − i]
      x[0] = lambda;
      for (int i = 1; i <= k; ++i) x[i] = hist_l[hist_l.size() - i];
      const double target = lambda + step;
      qt.setZero();
      mt.setZero();
      for (int i = 0; i <= k; ++i) {
        double w = 1.0;
        for (int j = 0; j <= k; ++j)
          if (j != i) w *= (target - x[j]) / (x[i] - x[j]);
        qt += w * (i == 0 ? q : hist_q[hist_q.size() - i]);
        mt += w * (i == 0 ? mu : hist_m[hist_m.size() - i]);
      }
      predicted = qt - q;
    } else if (res.steps > 0 && last_step > 0.0) {
      const double w = step / last_step;
      predicted = w * (q - q_prev);
      qt += predicted;
      mt += w * (mu - mu_prev);
    }
    NewtonOptions nopt = opt.newton;
    if (!opt.IsStation(res.steps + 1, lambda + step)) {
      nopt.residual_tol *= opt.intermediate_loosening;
      nopt.increment_tol *= opt.intermediate_loosening;
    }
    int iters = NewtonAt(sys, kkt, nopt, A, tangent, predicted.size() ? &predicted : nullptr, &qt, &mt, &why);
    if (iters < 0 && res.steps > 0) {  // retry from the last converged state without the predictor
      res.newton_iterations += opt.newton.max_iterations;
      qt = q;
      mt = mu;
      iters = NewtonAt(sys, kkt, nopt, A, tangent, nullptr, &qt, &mt, &why);
    }
    if (iters < 0) {
      res.newton_iterations += opt.newton.max_iterations;
      ++res.cuts;
      if (++consecutive_cuts > opt.max_cuts || step * 0.5 < opt.min_increment) {
        std::ostringstream os;
        os << "statics failed at load factor " << lambda + step << " (increment " << step << "): " << why
           << "; last converged load factor " << lambda << ". Consider more load_steps.";
        res.message = os.str();
        sys.SetLoadFactor(lambda);
        sys.SetState(0.0, q, v, a);
        res.lambda = lambda;
        return res;
      }
      dl = 0.5 * step;
      continue;
    }
    consecutive_cuts = 0;
    if (opt.predictor_order > 1) {
      hist_l.push_back(lambda);
      hist_q.push_back(q);
      hist_m.push_back(mu);
      if (static_cast<int>(hist_l.size()) > opt.predictor_order) {
        hist_l.erase(hist_l.begin());
        hist_q.erase(hist_q.begin());
        hist_m.erase(hist_m.begin());
      }
    }
    q_prev = q;
    mu_prev = mu;
    last_step = step;
    q = qt;
    mu = mt;
    lambda += step;
    if (std::abs(lambda - 1.0) < 1e-12) lambda = 1.0;
    ++res.steps;
    res.newton_iterations += iters;
    sys.SetState(0.0, q, v, a);
    if (opt.on_step) opt.on_step(lambda, iters);
    if (opt.adaptive) {
      // Grow after easy steps, shrink after hard ones, keep in between. (Slender ANCF beams need
      // several iterations for any increment, so a rule that equilibrates at the target would
      // shrink the increments for ever.)
      double f = 1.0;
      if (iters <= opt.target_iterations / 2) f = 2.0;
      else if (iters <= opt.target_iterations) f = 1.25;
      else if (iters > 2 * opt.target_iterations) f = 0.5;
      dl = std::clamp(step * f, opt.min_increment, opt.max_increment);
    } else {
      dl = std::min(2.0 * step, 1.0 / opt.load_steps);  // grow back to the nominal increment after a cut
    }
    if (opt.on_progress) {
      StaticProgress p;
      p.lambda = lambda;
      p.increment = dl;
      p.last_step = last_step;
      p.steps = res.steps;
      p.newton_iterations = res.newton_iterations;
      p.cuts = res.cuts;
      p.mu = mu;
      p.q_prev = q_prev;
      p.mu_prev = mu_prev;
      p.history_lambda = hist_l;
      p.history_q = hist_q;
      p.history_mu = hist_m;
      opt.on_progress(p);
    }
  }
  res.lambda = lambda;
  res.converged = lambda >= 1.0;
  if (res.converged) res.message = "converged";
  return res;
}

}  // namespace ale
