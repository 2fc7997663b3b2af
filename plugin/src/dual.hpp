// Forward-mode dual number (value, derivative) used to differentiate element integrals with
// respect to the element length c exactly (private to the plug-in).
#pragma once

namespace ale::detail {

struct Dual {
  double v = 0.0;  // value
  double d = 0.0;  // derivative
  constexpr Dual() = default;
  constexpr Dual(double value, double deriv = 0.0) : v(value), d(deriv) {}  // NOLINT implicit from double
  Dual& operator+=(const Dual& o) { v += o.v; d += o.d; return *this; }
  Dual& operator-=(const Dual& o) { v -= o.v; d -= o.d; return *this; }
  Dual& operator*=(const Dual& o) { d = d * o.v + v * o.d; v *= o.v; return *this; }
};
inline Dual operator+(Dual x, const Dual& y) { return x += y; }
inline Dual operator-(Dual x, const Dual& y) { return x -= y; }
inline Dual operator-(const Dual& x) { return {-x.v, -x.d}; }
inline Dual operator*(const Dual& x, const Dual& y) { return {x.v * y.v, x.d * y.v + x.v * y.d}; }
inline Dual operator*(double s, const Dual& y) { return {s * y.v, s * y.d}; }
inline Dual operator*(const Dual& y, double s) { return {s * y.v, s * y.d}; }
inline Dual operator/(const Dual& x, const Dual& y) {
  const double inv = 1.0 / y.v;
  return {x.v * inv, (x.d - x.v * inv * y.d) * inv};
}
inline Dual operator/(const Dual& x, double s) { return {x.v / s, x.d / s}; }
inline Dual operator/(double s, const Dual& y) { return Dual(s) / y; }

inline double Value(double x) { return x; }
inline double Value(const Dual& x) { return x.v; }
inline double Deriv(double) { return 0.0; }
inline double Deriv(const Dual& x) { return x.d; }

}  // namespace ale::detail
