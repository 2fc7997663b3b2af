// An independent reference for the spin-up of a cantilever on a rotating hub: the classical
// assumed-mode model with geometric (centrifugal) stiffening (Kane, Ryan & Banerjee 1987; e.g.
// Shabana, Dynamics of Multibody Systems, ch. 5). Chordwise deflection v(x,t) = Σ φ_i(x) q_i(t)
// in the hub frame with the clamped–free Euler–Bernoulli modes φ_i; hub angle θ(t) prescribed:
//   M q̈ + [K + θ̇² (G − M)] q = −θ̈ b,
//   M_ij = ∫ρA φ_i φ_j,  K_ij = ∫EI φ_i'' φ_j'',  G_ij = ∫ ρA ((r+L)² − (r+x)²)/2 φ_i' φ_j',
//   b_i = ∫ ρA (r + x) φ_i,
// (hub radius r; Coriolis coupling with the axial displacement neglected: second order).
// Integrated by classical RK4 with a small fixed step. Nothing here uses the library.
#pragma once

#include <cmath>
#include <functional>
#include <vector>

#include <Eigen/Dense>

namespace ale_test {

struct AssumedModeBeam {
  double L = 10, EI = 1.4e4, rhoA = 1.2, r = 0;
  int modes = 4;
  bool stiffening = true;  ///< false: drop G (the linear model that diverges above ω₁)

  static double Beta(int i) {
    static const double b[] = {1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349, 14.1371683910, 17.2787595320};
    return b[i];
  }
  // φ_i(x) and its derivatives (k = 0, 1, 2) of the clamped–free mode, normalised to φ(L) = 2.
  double Phi(int i, double x, int k) const {
    const double be = Beta(i) / L;
    const double s = (std::cosh(Beta(i)) + std::cos(Beta(i))) / (std::sinh(Beta(i)) + std::sin(Beta(i)));
    const double z = be * x;
    const double p = std::pow(be, k);
    switch (k) {
      case 0: return std::cosh(z) - std::cos(z) - s * (std::sinh(z) - std::sin(z));
      case 1: return p * (std::sinh(z) + std::sin(z) - s * (std::cosh(z) - std::cos(z)));
      default: return p * (std::cosh(z) + std::cos(z) - s * (std::sinh(z) + std::sin(z)));
    }
  }

  Eigen::MatrixXd M, K, G;
  Eigen::VectorXd b;

  void Assemble() {
    M.setZero(modes, modes);
    K.setZero(modes, modes);
    G.setZero(modes, modes);
    b.setZero(modes);
    // composite Gauss–Legendre, 5 points on 200 cells: far beyond the modes' resolution
    const double gp[5] = {-0.9061798459, -0.5384693101, 0.0, 0.5384693101, 0.9061798459};
    const double gw[5] = {0.2369268851, 0.4786286705, 0.5688888889, 0.4786286705, 0.2369268851};
    const int cells = 200;
    for (int c = 0; c < cells; ++c)
      for (int g = 0; g < 5; ++g) {
        const double x = L * (c + 0.5 * (1 + gp[g])) / cells, w = gw[g] * 0.5 * L / cells;
        for (int i = 0; i < modes; ++i) {
          b[i] += w * rhoA * (r + x) * Phi(i, x, 0);
          for (int j = 0; j < modes; ++j) {
            M(i, j) += w * rhoA * Phi(i, x, 0) * Phi(j, x, 0);
            K(i, j) += w * EI * Phi(i, x, 2) * Phi(j, x, 2);
            G(i, j) += w * rhoA * 0.5 * ((r + L) * (r + L) - (r + x) * (r + x)) * Phi(i, x, 1) * Phi(j, x, 1);
          }
        }
      }
  }

  /// Tip chordwise deflection v(L, t) at the times `ts` for hub rate w(t) and acceleration a(t).
  std::vector<double> TipDeflection(const std::function<void(double, double*, double*)>& rate,
                                    const std::vector<double>& ts, double h = 1e-3) {
    Assemble();
    const Eigen::MatrixXd Minv = M.inverse();
    Eigen::VectorXd y = Eigen::VectorXd::Zero(2 * modes);
    const auto f = [&](double t, const Eigen::VectorXd& s) {
      double w, a;
      rate(t, &w, &a);
      Eigen::VectorXd d(2 * modes);
      d.head(modes) = s.tail(modes);
      d.tail(modes) = Minv * (-(K + w * w * ((stiffening ? G : Eigen::MatrixXd::Zero(modes, modes)) - M)) * s.head(modes) - a * b);
      return d;
    };
    std::vector<double> out;
    double t = 0;
    for (double target : ts) {
      while (t < target - 1e-12) {
        const double hh = std::min(h, target - t);
        const Eigen::VectorXd k1 = f(t, y), k2 = f(t + hh / 2, y + hh / 2 * k1), k3 = f(t + hh / 2, y + hh / 2 * k2),
                              k4 = f(t + hh, y + hh * k3);
        y += hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
        t += hh;
      }
      double v = 0;
      for (int i = 0; i < modes; ++i) v += Phi(i, L, 0) * y[i];
      out.push_back(v);
    }
    return out;
  }
};

}  // namespace ale_test
