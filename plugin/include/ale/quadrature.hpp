// Gauss–Legendre rules on [-1, 1] and their tensor products on the parent cube.
#pragma once

#include <vector>

namespace ale {

struct GaussRule1D {
  std::vector<double> points;
  std::vector<double> weights;
};

/// Gauss–Legendre rule with n points (1 <= n <= 10), exact for polynomials of degree 2n−1.
/// Nodes from Newton's method on the Legendre polynomial, to round-off.
const GaussRule1D& GaussLegendre(int n);

constexpr int kMinQuadrature = 1;
constexpr int kMaxQuadrature = 10;

}  // namespace ale
