// Helpers shared by the element tests: an independent Gauss rule (Golub–Welsch, not the
// code under test), reference-data reader, box states, random rotations, norms.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ale/types.hpp"

namespace ale_test {

/// Node order of the headers and the peer data: (ξ,η,ζ) of node i.
inline const std::array<std::array<double, 3>, 8>& NodeSigns() {
  static const std::array<std::array<double, 3>, 8> s = {{{-1, -1, -1},
                                                          {1, -1, -1},
                                                          {1, 1, -1},
                                                          {-1, 1, -1},
                                                          {-1, -1, 1},
                                                          {1, -1, 1},
                                                          {1, 1, 1},
                                                          {-1, 1, 1}}};
  return s;
}

/// Independent Gauss–Legendre rule by Golub–Welsch (eigenvalues of the Jacobi matrix).
struct Rule {
  std::vector<double> x, w;
};
inline Rule IndependentGauss(int n) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
  for (int k = 1; k < n; ++k) {
    const double b = k / std::sqrt(4.0 * k * k - 1.0);
    J(k, k - 1) = J(k - 1, k) = b;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(J);
  Rule r;
  for (int i = 0; i < n; ++i) {
    r.x.push_back(es.eigenvalues()(i));
    const double v0 = es.eigenvectors()(0, i);
    r.w.push_back(2.0 * v0 * v0);
  }
  return r;
}

/// Whitespace-separated numbers of a peer data file.
inline std::vector<double> ReadNumbers(const std::string& file) {
  const std::string path = std::string(ALE_REFERENCE_DIR) + "/peer-ancf-hexa-3843/" + file;
  std::ifstream in(path);
  std::vector<double> v;
  if (!in) {
    ADD_FAILURE() << "cannot open " << path;
    return v;
  }
  std::string tok;
  while (in >> tok) v.push_back(std::stod(tok));
  return v;
}

/// Row-major rows x cols matrix from a data file (checked for size).
inline Eigen::MatrixXd ReadMatrix(const std::string& file, int rows, int cols) {
  const std::vector<double> v = ReadNumbers(file);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(rows, cols);
  if (static_cast<int>(v.size()) != rows * cols) {
    ADD_FAILURE() << file << ": " << v.size() << " numbers, expected " << rows * cols;
    return M;
  }
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) M(i, j) = v[static_cast<size_t>(i) * cols + j];
  return M;
}

template <class A>
double MaxAbs(const Eigen::MatrixBase<A>& m) {
  return m.cwiseAbs().maxCoeff();
}

/// max|x − ref| / max|ref|.
template <class A, class B>
double RelDiff(const Eigen::MatrixBase<A>& x, const Eigen::MatrixBase<B>& ref) {
  const double s = ref.cwiseAbs().maxCoeff();
  return (x - ref).cwiseAbs().maxCoeff() / (s > 0 ? s : 1.0);
}

/// Nodal vectors of the undeformed box [0,a] x [0,b] x [z0, z0+c] with r = X and slopes = I.
inline ale::Mat3x32 BoxNodalVectors(double a, double b, double c, double z0 = 0.0) {
  ale::Mat3x32 e = ale::Mat3x32::Zero();
  const auto& s = NodeSigns();
  for (int i = 0; i < 8; ++i) {
    e.col(4 * i + 0) << a * (1 + s[i][0]) / 2, b * (1 + s[i][1]) / 2, z0 + c * (1 + s[i][2]) / 2;
    e.col(4 * i + 1) = ale::Vec3::UnitX();
    e.col(4 * i + 2) = ale::Vec3::UnitY();
    e.col(4 * i + 3) = ale::Vec3::UnitZ();
  }
  return e;
}

/// Nodal vectors of r = r0 + G X (X = (x, y, z0 + local z)).
inline ale::Mat3x32 AffineNodalVectors(double a, double b, double c, double z0, const ale::Vec3& r0,
                                       const ale::Mat3& G) {
  ale::Mat3x32 e = BoxNodalVectors(a, b, c, z0);
  for (int i = 0; i < 8; ++i) {
    e.col(4 * i) = r0 + G * e.col(4 * i);
    for (int k = 0; k < 3; ++k) e.col(4 * i + 1 + k) = G.col(k);
  }
  return e;
}

/// Random perturbation: positions by amp·L (L = largest box side), slopes by amp.
inline void Perturb(ale::Mat3x32* e, double amp, double L, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int A = 0; A < 32; ++A) {
    const double s = (A % 4 == 0) ? amp * L : amp;
    for (int i = 0; i < 3; ++i) (*e)(i, A) += s * u(*rng);
  }
}

inline ale::Mat3 RandomRotation(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond qt(n(*rng), n(*rng), n(*rng), n(*rng));
  qt.normalize();
  return qt.toRotationMatrix();
}

/// St. Venant–Kirchhoff energy density from the deformation gradient (independent of the code).
inline double SvkDensity(const ale::Mat3& F, double lambda, double mu) {
  const ale::Mat3 Eg = 0.5 * (F.transpose() * F - ale::Mat3::Identity());
  const double tr = Eg.trace();
  return 0.5 * lambda * tr * tr + mu * (Eg.array() * Eg.array()).sum();
}

}  // namespace ale_test
