// helix_reference RUN_DIR [OUT.csv]: an independent reference for the `helix` run in RUN_DIR (seed
// example 4.1): the same cantilever as a geometrically exact Kirchhoff rod (inextensible,
// unshearable; Antman, Nonlinear Problems of Elasticity, ch. 8), the class of model the paper
// compares with (Zupan et al.'s geometrically exact beam; shear is negligible at a slenderness of
// 1000). Clamped at s = 0 along +X, end moment λM about +Z and end force λF along +Z, both fixed
// in space. Equilibrium: the force resultant is n(s) = λF e_z everywhere; the moment is
// m(s) = λM e_z + (r(L) − r(s)) × n; the directors d_i (d3 the tangent) turn with the Darboux
// vector ω = Σ κ_i d_i, κ_i = d_i·m / C_i, C = (EI, EI, GJ) (GJ: Saint-Venant torsion of a square,
// J = 0.1406 a⁴, G = E / 2(1 + ν)); r' = d3. The unknown tip position r(L) is found by shooting
// (RK4 over 2000 steps, Newton on r(L) with a finite-difference Jacobian), continued in λ from 0
// in steps of at most 0.01 (halved where Newton needs it). Nothing of the flexible model is used; the
// data (length, side, E, nu, moment, force) come from RUN_DIR/summary.json.
// Writes CSV "lambda,tip_x,tip_y,tip_z,tip_torsion" [-, m, m, m, rad] at the λ of the run's
// history.csv; tip_torsion is the swing–twist angle the scene reports (scene_common.hpp).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

int Fail(const std::string& msg) {
  std::fprintf(stderr, "helix_reference: %s\n", msg.c_str());
  return 2;
}

struct Rod {
  double L = 10, EI = 100, GJ = 84, M = 0, F = 0;
  int steps = 2000;
  // The tip (position and directors) of the rod whose moment assumes the tip at rL.
  void Integrate(const Vec3& rL, Vec3* r_end, Mat3* D_end) const {
    Vec3 r = Vec3::Zero();
    Mat3 D;  // columns d1, d2, d3: section Y, Z and the tangent X of the straight beam
    D.col(0) = Vec3::UnitY();
    D.col(1) = Vec3::UnitZ();
    D.col(2) = Vec3::UnitX();
    const Vec3 n(0, 0, F), m0(0, 0, M);
    const auto rhs = [&](const Vec3& rr, const Mat3& DD, Vec3* dr, Mat3* dD) {
      const Vec3 m = m0 + (rL - rr).cross(n);
      const Vec3 w = DD.col(0) * (DD.col(0).dot(m) / EI) + DD.col(1) * (DD.col(1).dot(m) / EI) + DD.col(2) * (DD.col(2).dot(m) / GJ);
      *dr = DD.col(2);
      for (int i = 0; i < 3; ++i) dD->col(i) = w.cross(DD.col(i));
    };
    const double h = L / steps;
    for (int k = 0; k < steps; ++k) {
      Vec3 r1, r2, r3, r4;
      Mat3 D1, D2, D3, D4;
      rhs(r, D, &r1, &D1);
      rhs(r + 0.5 * h * r1, D + 0.5 * h * D1, &r2, &D2);
      rhs(r + 0.5 * h * r2, D + 0.5 * h * D2, &r3, &D3);
      rhs(r + h * r3, D + h * D3, &r4, &D4);
      r += h / 6 * (r1 + 2 * r2 + 2 * r3 + r4);
      D += h / 6 * (D1 + 2 * D2 + 2 * D3 + D4);
      if (k % 50 == 49) {  // keep the directors orthonormal (RK4 drifts off the rotations slowly)
        const Eigen::JacobiSVD<Mat3> svd(D, Eigen::ComputeFullU | Eigen::ComputeFullV);
        D = svd.matrixU() * svd.matrixV().transpose();
      }
    }
    *r_end = r;
    *D_end = D;
  }
  // Newton on g(rL) = r(L; rL) − rL from the guess; false if it does not converge.
  bool Solve(Vec3* rL, Mat3* D_end, int* iterations) const {
    for (int it = 0; it < 30; ++it) {
      Vec3 r;
      Integrate(*rL, &r, D_end);
      const Vec3 g = r - *rL;
      *iterations = it;
      if (g.norm() < 1e-11 * L) return true;
      Mat3 J;
      const double e = 1e-7 * L;
      for (int j = 0; j < 3; ++j) {
        Vec3 q = *rL, rq;
        Mat3 Dq;
        q[j] += e;
        Integrate(q, &rq, &Dq);
        J.col(j) = (rq - q - g) / e;
      }
      *rL -= J.partialPivLu().solve(g);
      if (!rL->allFinite()) return false;
    }
    return false;
  }
};

// The scene's swing–twist angle (scene_common.cpp, SectionTwist): the minimal rotation taking the
// reference tangent a to t, then the twist about t from the swung d1_0 to the current d1.
double Twist(const Mat3& D, const Vec3& a, const Vec3& d1_0) {
  const Vec3 t = D.col(2).normalized();
  const Vec3 d1 = (D.col(0) - D.col(0).dot(t) * t).normalized();
  const Vec3 axis = a.cross(t);
  const double s = axis.norm(), c = a.dot(t);
  Vec3 sw = d1_0;
  if (s > 1e-14) {
    const Vec3 k = axis / s;
    sw = d1_0 * c + k.cross(d1_0) * s + k * k.dot(d1_0) * (1 - c);  // Rodrigues
  }
  return std::atan2(sw.cross(d1).dot(t), sw.dot(d1));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3 || std::string(argv[1]) == "--help") {
    std::fputs("usage: helix_reference RUN_DIR [OUT.csv]   (RUN_DIR: the --out of `ale_scene run helix`)\n",
               argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string dir = argv[1];
  std::ifstream sj(dir + "/summary.json");
  if (!sj) return Fail("cannot read '" + dir + "/summary.json'");
  const nlohmann::json s = nlohmann::json::parse(sj, nullptr, false);
  if (s.is_discarded() || s.value("scene", "") != "helix") return Fail("'" + dir + "/summary.json' is not of a helix run");
  const auto par = [&](const char* name) { return std::stod(s["parameters"][name].get<std::string>()); };
  const double a = par("side"), E = par("E"), nu = par("nu");
  Rod rod;
  rod.L = par("length");
  rod.EI = E * a * a * a * a / 12.0;
  rod.GJ = E / (2 * (1 + nu)) * 0.1406 * a * a * a * a;
  const double M = par("moment"), F = par("force");

  std::ifstream hc(dir + "/history.csv");
  if (!hc) return Fail("cannot read '" + dir + "/history.csv'");
  std::string line;
  std::getline(hc, line);
  if (line.rfind("lambda,", 0) != 0) return Fail("history.csv's first column is not lambda");
  std::vector<double> lambdas;
  while (std::getline(hc, line))
    if (!line.empty()) lambdas.push_back(std::stod(line.substr(0, line.find(','))));

  std::ostringstream out;
  out << "lambda,tip_x,tip_y,tip_z,tip_torsion\n";
  out.precision(17);
  Vec3 rL(rod.L, 0, 0);
  Mat3 D = Mat3::Identity();
  double lam = 0;
  for (double target : lambdas) {
    while (lam < target - 1e-12) {
      double step = std::min(1e-2, target - lam);
      for (;;) {  // halve the step until Newton converges from the last solution
        Rod r = rod;
        r.M = (lam + step) * M;
        r.F = (lam + step) * F;
        Vec3 guess = rL;
        Mat3 Dn;
        int its = 0;
        if (r.Solve(&guess, &Dn, &its)) {
          rL = guess;
          D = Dn;
          lam += step;
          break;
        }
        step *= 0.5;
        if (step < 1e-8) return Fail("no equilibrium found beyond lambda = " + std::to_string(lam));
      }
    }
    if (target == 0) {
      Vec3 r;
      rod.Integrate(rL, &r, &D);
    }
    out << target << ',' << rL.x() << ',' << rL.y() << ',' << rL.z() << ',' << Twist(D, Vec3::UnitX(), Vec3::UnitY()) << '\n';
  }
  if (argc == 3) {
    std::ofstream f(argv[2]);
    if (!(f << out.str())) return Fail(std::string("cannot write '") + argv[2] + "'");
  } else {
    std::cout << out.str();
  }
  return 0;
}
