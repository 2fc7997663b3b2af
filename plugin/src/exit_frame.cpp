// Exit (hub) frames and the layer held in one (see exit_frame.hpp).
#include "ale/exit_frame.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "ale/errors.hpp"
#include "ale/model.hpp"

namespace ale {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string Num(double x) { return detail::FormatValue(x); }

void ThrowIfNotFiniteVec(const char* where, const char* name, const Vec3& x, double t) {
  if (!x.allFinite())
    throw InvalidArgument(std::string(where) + ": " + name + " at t = " + Num(t) + " is not finite");
}

// Rotation angle θ, rate θ̇ and acceleration θ̈ of the spin-up law (exit_frame.hpp).
void SpinUp(double Omega, double T, double t, double* th, double* w, double* al) {
  if (T <= 0.0) {
    *th = Omega * t, *w = Omega, *al = 0.0;
  } else if (t <= 0.0) {
    *th = 0.0, *w = 0.0, *al = 0.0;
  } else if (t < T) {
    const double c = 2.0 * kPi / T;
    *th = Omega * (t * t / (2.0 * T) + (std::cos(c * t) - 1.0) / (c * c * T));
    *w = Omega * (t / T - std::sin(c * t) / (2.0 * kPi));
    *al = Omega / T * (1.0 - std::cos(c * t));
  } else {
    *th = Omega * (0.5 * T + (t - T)), *w = Omega, *al = 0.0;
  }
}

Vec3 Vee(const Mat3& S) { return 0.5 * Vec3(S(2, 1) - S(1, 2), S(0, 2) - S(2, 0), S(1, 0) - S(0, 1)); }

}  // namespace

void ThrowIfNotRotation(const char* where, const Mat3& R, double t) {
  if (!R.allFinite()) throw InvalidArgument(std::string(where) + ": R at t = " + Num(t) + " is not finite");
  const double err = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (err > 1e-9) {
    throw InvalidArgument(std::string(where) + ": R at t = " + Num(t) + " is not orthonormal: max|RᵀR − I| = " +
                          Num(err) + " (> 1e-9); give a rotation matrix, e.g. from a normalised quaternion");
  }
  const double det = R.determinant();
  if (det <= 0.0) {
    throw InvalidArgument(std::string(where) + ": R at t = " + Num(t) + " has det R = " + Num(det) +
                          " (a reflection); give a right-handed rotation");
  }
}

ExitFrame ExitFrame::Constant(const Vec3& p, const Mat3& R) {
  ThrowIfNotFiniteVec("ale::ExitFrame::Constant", "p", p, 0.0);
  ThrowIfNotRotation("ale::ExitFrame::Constant", R, 0.0);
  return ExitFrame([p, R](double) {
    FrameState s;
    s.p = p;
    s.R = R;
    return s;
  });
}

ExitFrame ExitFrame::Rotating(const Vec3& point, const Vec3& axis, double omega, double spin_up_time, const Vec3& p0,
                              const Mat3& R0) {
  const char* where = "ale::ExitFrame::Rotating";
  ThrowIfNotFiniteVec(where, "point", point, 0.0);
  ThrowIfNotFiniteVec(where, "p0", p0, 0.0);
  ThrowIfNotFiniteVec(where, "axis", axis, 0.0);
  ThrowIfNot(axis.norm() > 1e-12, where, "|axis|", axis.norm(), "must be positive (the rotation axis direction)");
  ThrowIfNotFinite(where, "omega", omega);
  ThrowIfNot(std::isfinite(spin_up_time) && spin_up_time >= 0.0, where, "spin_up_time", spin_up_time,
             "must be finite and >= 0 (0: full rate from t = 0)");
  ThrowIfNotRotation(where, R0, 0.0);
  const Vec3 n = axis.normalized();
  const Vec3 d0 = p0 - point;
  return ExitFrame([=](double t) {
    double th, w, al;
    SpinUp(omega, spin_up_time, t, &th, &w, &al);
    const Mat3 Q = Eigen::AngleAxisd(th, n).toRotationMatrix();
    FrameState s;
    const Vec3 d = Q * d0;
    s.p = point + d;
    s.R = Q * R0;
    s.omega = w * n;
    s.alpha = al * n;
    s.v = s.omega.cross(d);
    s.a = s.alpha.cross(d) + s.omega.cross(s.omega.cross(d));
    return s;
  });
}

ExitFrame ExitFrame::FromCallback(Motion motion) {
  if (!motion) throw InvalidArgument("ale::ExitFrame::FromCallback: the motion callback is empty");
  return ExitFrame(std::move(motion));
}

FrameState ExitFrame::At(double t) const {
  const char* where = "ale::ExitFrame::At";
  const FrameState s = motion_(t);
  ThrowIfNotRotation(where, s.R, t);
  ThrowIfNotFiniteVec(where, "p", s.p, t);
  ThrowIfNotFiniteVec(where, "v", s.v, t);
  ThrowIfNotFiniteVec(where, "omega", s.omega, t);
  ThrowIfNotFiniteVec(where, "a", s.a, t);
  ThrowIfNotFiniteVec(where, "alpha", s.alpha, t);
  return s;
}

double CheckExitFrameDerivatives(const ExitFrame& frame, double t, double dt) {
  ThrowIfNotPositive("ale::CheckExitFrameDerivatives", "dt", dt);
  const FrameState s = frame.At(t), sm = frame.At(t - dt), sp = frame.At(t + dt);
  const auto rel = [](const Vec3& x, const Vec3& fd) { return (x - fd).norm() / std::max(1.0, x.norm()); };
  const Vec3 v_fd = (sp.p - sm.p) / (2 * dt), a_fd = (sp.v - sm.v) / (2 * dt), al_fd = (sp.omega - sm.omega) / (2 * dt);
  const Vec3 w_fd = Vee((sp.R - sm.R) / (2 * dt) * s.R.transpose());  // Ṙ Rᵀ = [ω]×
  return std::max({rel(s.v, v_fd), rel(s.a, a_fd), rel(s.omega, w_fd), rel(s.alpha, al_fd)});
}

void HoldLayerInFrame(Model& model, int body, int layer, const ExitFrame& frame, double t_setup) {
  const char* where = "ale::HoldLayerInFrame";
  ThrowIfNot(body >= 0 && body < model.num_bodies(), where, "body", body,
             ("is out of range (the model has " + std::to_string(model.num_bodies()) + " bodies)").c_str());
  const BoxMesh& mesh = model.mesh(body);
  ThrowIfNot(layer >= 0 && layer < mesh.num_layers(), where, "layer", layer,
             ("is out of range (body " + std::to_string(body) + " has layers 0.." +
              std::to_string(mesh.num_layers() - 1) + ")")
                 .c_str());
  ThrowIfNotFinite(where, "t_setup", t_setup);
  const FrameState s0 = frame.At(t_setup);
  // One frame evaluation per time for all the layer's coordinates (ApplyPrescriptions calls
  // them in a row with the same t).
  struct Shared {
    ExitFrame frame;
    double t = std::numeric_limits<double>::quiet_NaN();
    FrameState state;
    const FrameState& At(double tt) {
      if (!(tt == t)) state = frame.At(tt), t = tt;
      return state;
    }
  };
  auto shared = std::make_shared<Shared>(Shared{frame, t_setup, s0});
  const int off = model.body_offset(body);
  for (int n : mesh.LayerNodes(layer)) {
    for (int block = 0; block < 3; ++block) {  // position, r,x, r,y
      const int c0 = off + mesh.node_coordinate(n, 3 * block);
      const Vec3 g = model.q().segment<3>(c0);
      const Vec3 local = block == 0 ? Vec3(s0.R.transpose() * (g - s0.p)) : Vec3(s0.R.transpose() * g);
      for (int i = 0; i < 3; ++i) {
        model.Prescribe(c0 + i, [shared, local, block, i](double t, double* q, double* v, double* a) {
          const FrameState& s = shared->At(t);
          if (block == 0) {
            *q = s.Point(local)[i];
            *v = s.PointVelocity(local)[i];
            *a = s.PointAcceleration(local)[i];
          } else {
            *q = s.Direction(local)[i];
            *v = s.DirectionRate(local)[i];
            *a = s.DirectionAcceleration(local)[i];
          }
        });
      }
    }
  }
}

}  // namespace ale
