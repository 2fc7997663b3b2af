// Parent functions of seed Eq. 3 and their derivatives, written from the factored form
// n_i0 = P Q / 16, n_i1 = u P / 32, n_i2 = v P / 32, n_i3 = w P / 32, with
// P = (1+ξiξ)(1+ηiη)(1+ζiζ), Q = 2 + ξiξ + ηiη + ζiζ − ξ² − η² − ζ²,
// u = ξi(ξ²−1), v = ηi(η²−1), w = ζi(ζ²−1).
#include "ale/shape_functions.hpp"

#include <cmath>

#include "ale/errors.hpp"
#include "shape_detail.hpp"

namespace ale {
namespace {
constexpr double kNodeXi[8] = {-1, 1, 1, -1, -1, 1, 1, -1};
constexpr double kNodeEta[8] = {-1, -1, 1, 1, -1, -1, 1, 1};
constexpr double kNodeZeta[8] = {-1, -1, -1, -1, 1, 1, 1, 1};
}  // namespace

std::array<double, 3> NodeParametric(int node) {
  ThrowIfNot(node >= 0 && node < kNodes, "ale::NodeParametric", "node", node, "must be in 0..7");
  return {kNodeXi[node], kNodeEta[node], kNodeZeta[node]};
}

ParentBasis EvaluateParentBasis(double xi, double eta, double zeta) {
  ParentBasis r;
  for (int i = 0; i < 8; ++i) {
    const double xs = kNodeXi[i], ys = kNodeEta[i], zs = kNodeZeta[i];
    const double X = 1 + xs * xi, Y = 1 + ys * eta, Z = 1 + zs * zeta;
    const double P = X * Y * Z;
    const double Px = xs * Y * Z, Py = ys * X * Z, Pz = zs * X * Y;
    const double Pxz = xs * zs * Y, Pyz = ys * zs * X, Pxy = xs * ys * Z;
    // P is linear in each variable: Pxx = Pyy = Pzz = 0.
    const double Q = 2 + xs * xi + ys * eta + zs * zeta - xi * xi - eta * eta - zeta * zeta;
    const double Qx = xs - 2 * xi, Qy = ys - 2 * eta, Qz = zs - 2 * zeta;  // Qxx = Qyy = Qzz = −2
    const int A0 = 4 * i, A1 = A0 + 1, A2 = A0 + 2, A3 = A0 + 3;
    // position function
    r.n[A0] = P * Q / 16;
    r.n_xi[A0] = (Px * Q + P * Qx) / 16;
    r.n_eta[A0] = (Py * Q + P * Qy) / 16;
    r.n_zeta[A0] = (Pz * Q + P * Qz) / 16;
    r.n_xi_zeta[A0] = (Pxz * Q + Px * Qz + Pz * Qx) / 16;
    r.n_eta_zeta[A0] = (Pyz * Q + Py * Qz + Pz * Qy) / 16;
    r.n_zeta_zeta[A0] = (2 * Pz * Qz - 2 * P) / 16;
    r.n_xi_xi[A0] = (2 * Px * Qx - 2 * P) / 16;
    r.n_eta_eta[A0] = (2 * Py * Qy - 2 * P) / 16;
    r.n_xi_eta[A0] = (Pxy * Q + Px * Qy + Py * Qx) / 16;
    // x-slope
    const double u = xs * (xi * xi - 1), ux = 2 * xs * xi, uxx = 2 * xs;
    r.n[A1] = u * P / 32;
    r.n_xi[A1] = (ux * P + u * Px) / 32;
    r.n_eta[A1] = u * Py / 32;
    r.n_zeta[A1] = u * Pz / 32;
    r.n_xi_zeta[A1] = (ux * Pz + u * Pxz) / 32;
    r.n_eta_zeta[A1] = u * Pyz / 32;
    r.n_zeta_zeta[A1] = 0;
    r.n_xi_xi[A1] = (uxx * P + 2 * ux * Px) / 32;
    r.n_eta_eta[A1] = 0;
    r.n_xi_eta[A1] = (ux * Py + u * Pxy) / 32;
    // y-slope
    const double v = ys * (eta * eta - 1), vy = 2 * ys * eta, vyy = 2 * ys;
    r.n[A2] = v * P / 32;
    r.n_xi[A2] = v * Px / 32;
    r.n_eta[A2] = (vy * P + v * Py) / 32;
    r.n_zeta[A2] = v * Pz / 32;
    r.n_xi_zeta[A2] = v * Pxz / 32;
    r.n_eta_zeta[A2] = (vy * Pz + v * Pyz) / 32;
    r.n_zeta_zeta[A2] = 0;
    r.n_xi_xi[A2] = 0;
    r.n_eta_eta[A2] = (vyy * P + 2 * vy * Py) / 32;
    r.n_xi_eta[A2] = (vy * Px + v * Pxy) / 32;
    // h-slope
    const double w = zs * (zeta * zeta - 1), wz = 2 * zs * zeta, wzz = 2 * zs;
    r.n[A3] = w * P / 32;
    r.n_xi[A3] = w * Px / 32;
    r.n_eta[A3] = w * Py / 32;
    r.n_zeta[A3] = (wz * P + w * Pz) / 32;
    r.n_xi_zeta[A3] = (wz * Px + w * Pxz) / 32;
    r.n_eta_zeta[A3] = (wz * Py + w * Pyz) / 32;
    r.n_zeta_zeta[A3] = (wzz * P + 2 * wz * Pz) / 32;
    r.n_xi_xi[A3] = 0;
    r.n_eta_eta[A3] = 0;
    r.n_xi_eta[A3] = w * Pxy / 32;
  }
  return r;
}

MaterialPointShape EvaluateShape(double a, double b, double h1, double h2, double x, double y, double h) {
  ThrowIfNotPositive("ale::EvaluateShape", "a", a);
  ThrowIfNotPositive("ale::EvaluateShape", "b", b);
  ThrowIfNotFinite("ale::EvaluateShape", "h1", h1);
  ThrowIfNotFinite("ale::EvaluateShape", "h2", h2);
  ThrowIfNot(h2 > h1, "ale::EvaluateShape", "h2", h2, "must exceed h1 (element length h2 − h1 must be positive)");
  const double c = h2 - h1;
  const double xi = 2 * x / a - 1, eta = 2 * y / b - 1, zeta = (2 * h - h1 - h2) / c;
  const ParentBasis p = EvaluateParentBasis(xi, eta, zeta);
  detail::ShapeAt<double> s;
  detail::EvaluateShapeAt(p, a, b, c, zeta, true, &s);
  MaterialPointShape r;
  for (int A = 0; A < 32; ++A) {
    r.S[A] = s.S[A];
    for (int k = 0; k < 3; ++k) r.D(A, k) = s.D[A][k];
    for (int j = 0; j < 2; ++j) {
      r.S_h[j][A] = s.S_h[j][A];
      for (int k = 0; k < 3; ++k) r.D_h[j](A, k) = s.D_h[j][A][k];
    }
    for (int p2 = 0; p2 < 3; ++p2) r.S_hh[p2][A] = s.S_hh[p2][A];
  }
  return r;
}

}  // namespace ale
