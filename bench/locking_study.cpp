// Locking study of the 8-node ANCF solid (docs/locking.md): the element stiffness's zero
// eigenvalues and the static cantilever against beam theory, with and without the remedy
// (ElementOptions::locking).
//
//   locking_study eig                 zero eigenvalues of the element stiffness (reference state)
//   locking_study cantilever [SET]    tip load / gravity / axial pull against beam theory
//   locking_study one SECTION LOAD NU NE [ACROSS] [none|decoupled] [invariant|quadrature]
//
// Beam theory (linear range, loads chosen so that δ/L ≈ 1e-4): tip load δ = PL³/(3EI) +
// PL/(κGA), uniform load q = ρgA: δ = qL⁴/(8EI) + qL²/(2κGA), axial pull δ = PL/(EA), with
// Timoshenko's κ = 10(1+ν)/(12+11ν) for the rectangle. Loads on the end face are the consistent
// loads of a uniform traction (2/3 of an element face's share at its centroid, 1/12 at each corner).
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "ale/element.hpp"
#include "ale/loads.hpp"
#include "ale/model.hpp"
#include "ale/shape_functions.hpp"
#include "ale/static_solver.hpp"

namespace {

using ale::Vec3;

struct Section {
  const char* name;
  double L, W, H;  // length, local x (width, global Y), local y (height, global Z: bending direction)
  double E, rho;
};

// Princeton beam (Dowell & Traybar 1975): aluminium 7075 strip 0.508 m x 12.7 mm x 3.175 mm;
// the moving strip of seed example 4.3 (bending across its thin side); a deep square section.
const Section kSections[] = {
    {"princeton", 0.508, 0.0127, 0.003175, 7.17e10, 2800.0},
    {"strip", 1.8, 0.154, 0.00952, 6.8335e10, 2738.6},
    {"deep", 2.0, 0.1, 0.1, 2.0e11, 7850.0},
};

enum class Load { kTip, kGravity, kAxial };
const char* LoadName(Load l) { return l == Load::kTip ? "tip" : l == Load::kGravity ? "gravity" : "axial"; }

struct Result {
  double model, theory;
  bool ok;
};

// Root conditions: the face clamp of 3D elasticity (u = 0 on the face: positions and in-face slopes,
// ale::Model::ClampLayer), or the section clamp of beam theory (the face stays plane and normal to
// the axis, u_axial = 0, and its rigid in-plane motion is held, but it may stretch in its plane:
// the Poisson contraction of the root section is free).
enum class Root { kFace, kSection };

double g_grade = 0.0;  // > 0: graded layers from the root, first element of this length, growing x1.5
int g_across_y = 0;    // > 0: elements across local y (else = across)

Result Cantilever(const Section& s, double nu, int elements, ale::Locking locking, Load load, int across = 1,
                  ale::ElasticPath path = ale::ElasticPath::kInvariant, Root root = Root::kFace) {
  ale::Model m;
  ale::BoxMeshSpec ms;
  ms.length = s.L;
  ms.width = s.W;
  ms.height = s.H;
  ms.elements = elements;
  ms.across_x = across;
  ms.across_y = g_across_y > 0 ? g_across_y : across;
  if (g_grade > 0) {  // geometric grading up to the uniform size L/elements, then uniform
    ms.layer_h = {0.0};
    double hcur = 0.0, d = g_grade;
    const double du = s.L / elements;
    while (hcur + d < s.L - 1e-12) {
      hcur += d;
      ms.layer_h.push_back(hcur);
      d = std::min(1.5 * d, du);
    }
    ms.layer_h.back() = s.L;
    ms.elements = static_cast<int>(ms.layer_h.size()) - 1;
  }
  ms.placement.R.col(0) = Vec3::UnitY();
  ms.placement.R.col(1) = Vec3::UnitZ();
  ms.placement.R.col(2) = Vec3::UnitX();
  ale::BodyOptions bo;
  bo.material = ale::Material{s.E, nu, s.rho};
  bo.element.locking = locking;
  bo.element.elastic_path = path;
  m.AddBody(ms, bo);
  if (root == Root::kFace) {
    m.ClampLayer(0, 0);
  } else {
    const ale::BoxMesh& mesh = m.mesh(0);
    const auto fix = [&](int node, int k) {
      m.SetKind(m.body_offset(0) + mesh.node_coordinate(node, k), ale::CoordinateKind::kFixed);
    };
    for (int node : mesh.LayerNodes(0))
      for (int k : {0, 3, 6}) fix(node, k);  // global X (axial) of r, r_x, r_y
    fix(mesh.node(0, 0, 0), 1);
    fix(mesh.node(0, 0, 0), 2);
    fix(mesh.node(across, 0, 0), 2);  // rotation about the axis (node at x = W, y = 0)
  }
  const double A = s.W * s.H, I = s.W * s.H * s.H * s.H / 12.0, G = s.E / (2 * (1 + nu));
  const double kappa = 10 * (1 + nu) / (12 + 11 * nu);
  Result r{0, 0, false};
  const double g = 9.81;
  const double q = s.rho * g * A;
  // loads scaled to δ/L ≈ 1e-4 (linear range)
  const double P_tip = 1e-4 * 3 * s.E * I / (s.L * s.L), P_ax = 1e-4 * s.E * A;
  const double gscale = (1e-4 * s.L) / (q * std::pow(s.L, 4) / (8 * s.E * I));  // gravity multiplier
  Vec3 F = Vec3::Zero();
  if (load == Load::kTip) {
    F = Vec3(0, 0, -P_tip);
    r.theory = P_tip * std::pow(s.L, 3) / (3 * s.E * I) + P_tip * s.L / (kappa * G * A);
  } else if (load == Load::kAxial) {
    F = Vec3(P_ax, 0, 0);
    r.theory = P_ax * s.L / (s.E * A);
  } else {
    m.SetGravity(Vec3(0, 0, -g * gscale));
    const double qq = q * gscale;
    r.theory = qq * std::pow(s.L, 4) / (8 * s.E * I) + qq * s.L * s.L / (2 * kappa * G * A);
  }
  if (load != Load::kGravity) {
    const int ny = ms.across_y;
    const double wx = s.W / across, wy = s.H / ny;
    const Vec3 Fe = F / (across * ny);
    for (int ix = 0; ix < across; ++ix)
      for (int iy = 0; iy < ny; ++iy) {
        const double x0 = ix * wx, y0 = iy * wy;
        m.AddLoad(std::make_unique<ale::PointForce>(m, 0, Vec3(x0 + 0.5 * wx, y0 + 0.5 * wy, s.L), (2.0 / 3.0) * Fe));
        for (double x : {x0, x0 + wx})
          for (double y : {y0, y0 + wy}) m.AddLoad(std::make_unique<ale::PointForce>(m, 0, Vec3(x, y, s.L), Fe / 12.0));
      }
  }
  m.Finalize();
  ale::StaticOptions so;
  so.load_steps = 1;
  const ale::StaticResult sr = ale::SolveStatic(m, so);
  r.ok = sr.converged;
  const Vec3 tip = m.Position(0, Vec3(0.5 * s.W, 0.5 * s.H, s.L));
  r.model = load == Load::kAxial ? tip.x() - s.L : -tip.z();
  return r;
}

Root g_root = Root::kFace;

void CantileverTable(const std::vector<ale::Locking>& lockings, const std::vector<double>& nus,
                     const std::vector<int>& meshes) {
  std::printf("%-10s %-8s %5s %4s |", "section", "load", "nu", "ne");
  for (auto l : lockings) std::printf(" %12s", l == ale::Locking::kNone ? "none" : "decoupled");
  std::printf("   (model / beam theory - 1)\n");
  for (const Section& s : kSections)
    for (Load load : {Load::kTip, Load::kGravity, Load::kAxial})
      for (double nu : nus)
        for (int ne : meshes) {
          std::printf("%-10s %-8s %5.2f %4d |", s.name, LoadName(load), nu, ne);
          for (auto l : lockings) {
            const Result r = Cantilever(s, nu, ne, l, load, 1, ale::ElasticPath::kInvariant, g_root);
            std::printf(" %+12.3e%s", r.model / r.theory - 1, r.ok ? "" : "!");
          }
          std::printf("\n");
          std::fflush(stdout);
        }
}

// Zero eigenvalues of the element stiffness at the reference state.
int ZeroEigenvalues(double a, double b, double c, ale::Locking locking, ale::ElasticPath path, double* ratio,
                    double* smallest_nonzero) {
  ale::ElementOptions o;
  o.locking = locking;
  o.elastic_path = path;
  o.quadrature = path == ale::ElasticPath::kQuadrature ? 4 : 4;
  const ale::SolidElement el(a, b, ale::Material{1.0, 0.3, 1.0}, o);
  const auto t = el.MakeFixedLength(c);
  ale::Mat3x32 e = ale::Mat3x32::Zero();
  for (int n = 0; n < 8; ++n) {
    const auto xi = ale::NodeParametric(n);
    e.col(4 * n) = Vec3(0.5 * a * (1 + xi[0]), 0.5 * b * (1 + xi[1]), 0.5 * c * (1 + xi[2]));
    e(0, 4 * n + 1) = 1;
    e(1, 4 * n + 2) = 1;
    e(2, 4 * n + 3) = 1;
  }
  ale::Vec96 f;
  auto K = std::make_unique<ale::Mat96>();
  el.CalcElasticForceAndTangent(*t, e, nullptr, &f, K.get());
  // K φ = ω² M φ with the consistent mass M = M_c ⊗ I3: frequencies in consistent units, rigid
  // motions at round-off (~1e-16 of ω²_max), the softest deformation well above it.
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(96, 96);
  for (int A = 0; A < 32; ++A)
    for (int B = 0; B < 32; ++B)
      for (int i = 0; i < 3; ++i) M(3 * A + i, 3 * B + i) = t->compact_mass()(A, B);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (*K + K->transpose()), M);
  const Eigen::VectorXd ev = es.eigenvalues();
  const double mx = ev.cwiseAbs().maxCoeff();
  int zeros = 0;
  for (int i = 0; i < 96; ++i)
    if (std::abs(ev[i]) < 1e-12 * mx) ++zeros;
  *ratio = ev[zeros] / mx;
  *smallest_nonzero = zeros > 0 ? std::abs(ev[zeros - 1]) / mx : 0.0;  // largest "zero"
  return zeros;
}

void EigTable() {
  const double boxes[][3] = {{0.00952, 0.154, 0.6}, {0.00952, 0.154, 0.3}, {0.00952, 0.154, 0.9},
                             {0.1, 0.1, 0.5},       {1, 1, 1},            {0.2, 0.1, 0.05},
                             {0.0127, 0.003175, 0.127}, {0.01, 0.01, 0.1}};
  std::printf("zero eigenvalues of K phi = w^2 M phi at the reference state (|w^2| < 1e-12 max): count, largest\n"
              "zero / max, smallest non-zero / max\n");
  std::printf("%-28s | %-21s | %-21s | %-21s\n", "box a x b x c", "none", "decoupled invariant", "decoupled quadrature 4");
  for (const auto& bx : boxes) {
    double r0, r1, r2, s0, s1, s2;
    const int z0 = ZeroEigenvalues(bx[0], bx[1], bx[2], ale::Locking::kNone, ale::ElasticPath::kInvariant, &r0, &s0);
    const int z1 = ZeroEigenvalues(bx[0], bx[1], bx[2], ale::Locking::kDecoupled, ale::ElasticPath::kInvariant, &r1, &s1);
    const int z2 = ZeroEigenvalues(bx[0], bx[1], bx[2], ale::Locking::kDecoupled, ale::ElasticPath::kQuadrature, &r2, &s2);
    std::printf("%8.5g x %8.5g x %8.5g | %2d %8.1e %8.1e | %2d %8.1e %8.1e | %2d %8.1e %8.1e\n", bx[0], bx[1], bx[2],
                z0, s0, r0, z1, s1, r1, z2, s2, r2);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string cmd = argc > 1 ? argv[1] : "cantilever";
  if (const char* r = std::getenv("ROOT"); r && std::strcmp(r, "section") == 0) g_root = Root::kSection;
  if (const char* r = std::getenv("GRADE")) g_grade = std::atof(r);
  if (const char* r = std::getenv("ACROSS_Y")) g_across_y = std::atoi(r);
  if (cmd == "eig") {
    EigTable();
  } else if (cmd == "cantilever") {
    CantileverTable({ale::Locking::kNone, ale::Locking::kDecoupled}, {0.0, 0.3, 0.33}, {2, 4, 8, 16});
  } else if (cmd == "one") {
    // one [section] [load] [nu] [ne] [across] [locking] [path]
    const Section* s = &kSections[0];
    for (const Section& x : kSections)
      if (argc > 2 && std::strcmp(argv[2], x.name) == 0) s = &x;
    const Load load = argc > 3 ? (std::strcmp(argv[3], "tip") == 0 ? Load::kTip
                                  : std::strcmp(argv[3], "gravity") == 0 ? Load::kGravity
                                                                          : Load::kAxial)
                               : Load::kTip;
    const double nu = argc > 4 ? std::atof(argv[4]) : 0.3;
    const int ne = argc > 5 ? std::atoi(argv[5]) : 4, across = argc > 6 ? std::atoi(argv[6]) : 1;
    const ale::Locking lk =
        argc > 7 && std::strcmp(argv[7], "decoupled") == 0 ? ale::Locking::kDecoupled : ale::Locking::kNone;
    const ale::ElasticPath path =
        argc > 8 && std::strcmp(argv[8], "quadrature") == 0 ? ale::ElasticPath::kQuadrature : ale::ElasticPath::kInvariant;
    const Result r = Cantilever(*s, nu, ne, lk, load, across, path, g_root);
    std::printf("%s %s nu %.2f ne %d across %d grade %g %s: model %.9e theory %.9e ratio-1 %+.4e %s\n", s->name, LoadName(load),
                nu, ne, across, g_grade, lk == ale::Locking::kDecoupled ? "decoupled" : "none", r.model, r.theory, r.model / r.theory - 1,
                r.ok ? "" : "NOT CONVERGED");
  }
  return 0;
}
