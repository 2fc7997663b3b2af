// Scenes of issue 3: cantilever, helix (seed §4.1) and flexible pendulum (seed §4.2).
#include <cmath>
#include <limits>
#include <memory>

#include "ale/constraints.hpp"
#include "ale/loads.hpp"
#include "run_output.hpp"
#include "scene_common.hpp"

namespace ale::scenes {
namespace {

// `tangent` defaults to mixed where the scene is a large-rotation statics (helix: same
// equilibrium, 2x fewer iterations at 1000 load steps, 12x at 100); the dynamic scenes' small
// increments gain nothing from it (pendulum, deploy: the same iteration counts).
// The pendulum defaults to modified Newton across steps (`reuse_tangent` 20: 0.45 against
// 0.60 ms per step with 5 at 8 elements, AVX2; the tip and the energy drift equal to 1e-9),
// with the library's Newton tolerances. Looser ones are the fastest setting at the tip's
// accuracy (`residual_tol=1e-6 increment_tol=3e-5`: one solve per step, 0.24 ms, the tip at
// t = 0.25 s within 4.5e-8 m against a time-discretisation error of 2e-5 m at dt = 1e-3) but
// let the energy rise above its initial value by up to 1.5e-6 of the peak kinetic energy at
// 8 elements (tight: never above it) and 3.4e-6 at 1 element with rho_inf = 0.8 (tight: 6.7e-7;
// docs/benchmarks.md), so they are not the default.
// The scenes with statics keep full Newton: reusing the tangent costs more iterations than it
// saves there.
// The helix's continuation defaults (200 load steps, a cubic predictor, tolerances 1e4 looser
// between history rows) reach the end state of the paper's 1000 steps to 1e-13 m in 27 s
// instead of 90 s (AVX2); 100 steps need more iterations per step and cut increments (32 s).
std::vector<ParamSpec> SolverParams(const char* tangent = "standard", int reuse = 1, const char* residual_tol = "1e-8",
                                    const char* increment_tol = "1e-9") {
  std::vector<ParamSpec> p = {QuadratureParam(), ElasticPathParam(), LinearSolverParam("blocklu"), ReuseTangentParam(reuse),
                              ThreadsParam(), TangentParam(tangent)};
  for (auto& s : NewtonTolParams(residual_tol, increment_tol)) p.push_back(std::move(s));
  return p;
}

void Append(std::vector<ParamSpec>* a, const std::vector<ParamSpec>& b) { a->insert(a->end(), b.begin(), b.end()); }

struct Beam {
  Model model;
  BeamSensors sensors;
  double length = 0;
};

// A straight beam along +X clamped at x = 0 (section centred on the X axis).
std::unique_ptr<Beam> MakeBeam(double L, double W, double H, int elements, const Material& mat,
                               const ElementOptions& eo, double mass_damping) {
  auto b = std::make_unique<Beam>();
  BoxMeshSpec ms;
  ms.length = L;
  ms.width = W;
  ms.height = H;
  ms.elements = elements;
  ms.placement = BeamAlongX();
  BodyOptions bo;
  bo.material = mat;
  bo.element = eo;
  bo.mass_damping = mass_damping;
  b->model.AddBody(ms, bo);
  b->sensors.width = W;
  b->sensors.height = H;
  b->length = L;
  return b;
}

template <class T>
std::vector<T> Concat(std::vector<T> a, const std::vector<T>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

class CantileverScene : public Scene {
 public:
  std::string name() const override { return "cantilever"; }
  std::string summary() const override {
    return "straight beam along +X clamped at x = 0; tip force and moment fixed in space, gravity; static or dynamic";
  }
  std::vector<ParamSpec> params() const override {
    std::vector<ParamSpec> p = {
        RealParam("length", "2", "m", "beam length (along X)", 0, 1e4, true),
        RealParam("width", "0.1", "m", "section side along Y", 0, 1e3, true),
        RealParam("height", "0.1", "m", "section side along Z", 0, 1e3, true),
        RealParam("E", "2e11", "Pa", "Young's modulus", 0, 1e15, true),
        RealParam("nu", "0", "-", "Poisson's ratio (0 avoids Poisson locking of the ANCF solid)", -0.999999, 0.499999),
        RealParam("rho", "7850", "kg/m^3", "density", 0, 1e6, true),
        Vec3Param("tip_force", "0,0,-1000", "N", "force at the centroid of the free-end face, fixed in space"),
        Vec3Param("tip_moment", "0,0,0", "N m",
                  "moment on the free end, fixed in space, applied through a rigid end plate tied to the face"),
        Vec3Param("gravity", "0,0,0", "m/s^2", "gravitational acceleration"),
        RealParam("damping", "0", "1/s", "mass-proportional damping coefficient alpha (Q = -alpha M qdot)", 0, 1e6),
        ElementsParam(8),
        LoadStepsParam(10),
        AdaptiveParam(),
        OutputEveryParam(1),
        DtParam("1e-4"),
        TEndParam("0.05"),
        RhoInfParam("0.9"),
    };
    ParamSpec mode;
    mode.name = "mode";
    mode.type = ParamSpec::Type::kChoice;
    mode.default_value = "static";
    mode.unit = "-";
    mode.meaning = "static: load stepping to equilibrium; dynamic: loads applied suddenly at t = 0, from rest";
    mode.choices = {"static", "dynamic"};
    p.push_back(mode);
    Append(&p, SolverParams());
    Append(&p, ContinuationParams(1, "1"));
    ParamSpec every = CheckpointEveryParam();
    every.meaning = "mode=dynamic: write DIR/checkpoint.bin every this much simulated time [s]; mode=static: after the "
                    "load increment that reaches each multiple of this load factor lambda [-] (0.25: at lambda = 0.25, "
                    "0.5, 0.75); ale_scene resume DIR continues from the last one; 0: only when interrupted";
    p.push_back(every);
    p.push_back(LockingParam("decoupled"));  // a slender beam: the remedy (identical at the default nu = 0)
    return p;
  }
  bool SupportsCheckpoints(const ParamSet&) const override { return true; }
  ViewDefaults default_view() const override { return ViewDefaults::SideOfBeamAlongX(); }
  void Run(const ParamSet& p, Recorder& rec) override {
    const double L = p.real("length"), W = p.real("width"), H = p.real("height");
    const Material mat{p.real("E"), p.real("nu"), p.real("rho")};
    auto b = MakeBeam(L, W, H, p.integer("elements"), mat, ElementOptionsFrom(p), p.real("damping"));
    Model& m = b->model;
    m.ClampLayer(0, 0);
    const Vec3 F = p.vec3("tip_force"), M = p.vec3("tip_moment");
    m.SetGravity(p.vec3("gravity"));
    const Vec3 tip(0.5 * W, 0.5 * H, L);
    if (F.norm() > 0) m.AddLoad(std::make_unique<PointForce>(m, 0, tip, F));
    if (M.norm() > 0) {
      auto plate = RigidPlate::Attach(&m, 0, m.mesh(0).num_layers() - 1);
      m.AddLoad(std::make_unique<PlateMoment>(plate->directors_index(), M));
      m.AddConstraint(std::move(plate));
    }
    m.Finalize();
    // Small-deflection beam theory (Timoshenko, κ = 5/6) for the reader of summary.json.
    const double A = W * H, Iz = H * W * W * W / 12.0, Iy = W * H * H * H / 12.0, G = mat.E / (2 * (1 + mat.nu));
    const double kGA = 5.0 / 6.0 * G * A;
    rec.SetResult("beam_theory_tip_ux", F.x() * L / (mat.E * A));
    rec.SetResult("beam_theory_tip_uy", F.y() * L * L * L / (3 * mat.E * Iz) + F.y() * L / kGA);
    rec.SetResult("beam_theory_tip_uz", F.z() * L * L * L / (3 * mat.E * Iy) + F.z() * L / kGA);
    EnergyLedger ledger;
    const auto sensors = [&] { return Concat(b->sensors.Tip(m, L), EnergyValues(m, &ledger)); };
    const auto names = Concat(BeamSensors::TipNames(), EnergyNames());
    if (p.choice("mode") == "static") {
      RunStatics(m, p, rec, sensors, names);
    } else {
      RunDynamics(m, p, rec, sensors, names, {}, &ledger);
    }
  }
};

class HelixScene : public Scene {
 public:
  std::string name() const override { return "helix"; }
  std::string summary() const override {
    return "seed example 4.1: cantilever wound into a helix by an end moment about +Z and an out-of-plane force along +Z";
  }
  std::vector<ParamSpec> params() const override {
    std::vector<ParamSpec> p = {
        RealParam("length", "10", "m", "beam length (along X)", 0, 1e4, true),
        RealParam("side", "0.01", "m", "side of the square section", 0, 1e3, true),
        RealParam("E", "1.2e11", "Pa", "Young's modulus (EI = 100 N m^2 with the defaults)", 0, 1e15, true),
        RealParam("nu", "0", "-", "Poisson's ratio", -0.999999, 0.499999),
        RealParam("rho", "7850", "kg/m^3", "density (statics: unused except for energies)", 0, 1e6, true),
        RealParam("moment", "628.3185307179586", "N m", "end moment about +Z at lambda = 1 (200 pi)", -1e12, 1e12),
        RealParam("force", "50", "N", "end force along +Z at lambda = 1 (out of the bending plane)", -1e12, 1e12),
        ElementsParam(100),
        LoadStepsParam(200),
        AdaptiveParam(),
        OutputEveryParam(2),
    };
    Append(&p, SolverParams("mixed"));
    Append(&p, ContinuationParams(3, "1e4"));
    p.push_back(CheckpointEveryLoadParam());
    p.push_back(LockingParam("decoupled"));  // a slender beam: the remedy (identical at the paper's nu = 0)
    return p;
  }
  bool SupportsCheckpoints(const ParamSet&) const override { return true; }
  ViewDefaults default_view() const override { return ViewDefaults::Refit(); }
  void Run(const ParamSet& p, Recorder& rec) override {
    const double L = p.real("length"), s = p.real("side");
    const Material mat{p.real("E"), p.real("nu"), p.real("rho")};
    auto b = MakeBeam(L, s, s, p.integer("elements"), mat, ElementOptionsFrom(p), 0.0);
    Model& m = b->model;
    m.ClampLayer(0, 0);
    m.AddLoad(std::make_unique<PointForce>(m, 0, Vec3(0.5 * s, 0.5 * s, L), Vec3(0, 0, p.real("force"))));
    auto plate = RigidPlate::Attach(&m, 0, m.mesh(0).num_layers() - 1);
    m.AddLoad(std::make_unique<PlateMoment>(plate->directors_index(), Vec3(0, 0, p.real("moment"))));
    m.AddConstraint(std::move(plate));
    m.Finalize();
    const auto sensors = [&] {
      const Energies e = m.CalcEnergies();
      return Concat(b->sensors.Tip(m, L), std::vector<double>{e.strain});
    };
    RunStatics(m, p, rec, sensors, Concat(BeamSensors::TipNames(), std::vector<std::string>{"E_strain"}));
    const double tw = b->sensors.Tip(m, L)[3];
    rec.SetResult("final_torsion_over_pi", tw / M_PI);
    rec.SetResult("paper_torsion_over_pi", 0.2556);
  }
};

class PendulumScene : public Scene {
 public:
  std::string name() const override { return "pendulum"; }
  std::string summary() const override {
    return "seed example 4.2: flexible pendulum, horizontal along +X, hinged about Y at the root's top edge, falling under gravity";
  }
  std::vector<ParamSpec> params() const override {
    std::vector<ParamSpec> p = {
        RealParam("length", "0.5", "m", "pendulum length (along X)", 0, 1e3, true),
        RealParam("side", "0.1", "m", "side of the square section", 0, 1e3, true),
        RealParam("E", "2e6", "Pa", "Young's modulus", 0, 1e15, true),
        RealParam("nu", "0.3", "-", "Poisson's ratio", -0.999999, 0.499999),
        RealParam("rho", "7800", "kg/m^3", "density", 0, 1e6, true),
        Vec3Param("gravity", "0,0,-9.81", "m/s^2", "gravitational acceleration"),
        RealParam("damping", "0", "1/s", "mass-proportional damping alpha (seed Eq. 27: Q = -alpha M qdot)", 0, 1e6),
        ElementsParam(1, 1, 64),
        DtParam("1e-3"),
        TEndParam("1"),
        RhoInfParam("1"),
        OutputEveryParam(1),
    };
    Append(&p, SolverParams("standard", 20));
    p.push_back(CheckpointEveryParam());
    p.push_back(LockingParam("none"));  // 0.5 m x 0.1 m x 0.1 m: a stocky body, not a thin one
    return p;
  }
  bool SupportsCheckpoints(const ParamSet&) const override { return true; }
  ViewDefaults default_view() const override { return ViewDefaults::Upright({0, 0, 1}, {0.15f, 1, -0.2f}); }
  void Run(const ParamSet& p, Recorder& rec) override {
    const double L = p.real("length"), s = p.real("side");
    const Material mat{p.real("E"), p.real("nu"), p.real("rho")};
    auto b = MakeBeam(L, s, s, p.integer("elements"), mat, ElementOptionsFrom(p), p.real("damping"));
    Model& m = b->model;
    const BoxMesh& mesh = m.mesh(0);
    // Hinge along Y through the two nodes of the root's top edge (local y = H ↔ global Z = +s/2).
    m.PinNode(0, mesh.node(0, mesh.ny(), 0));
    m.PinNode(0, mesh.node(mesh.nx(), mesh.ny(), 0));
    m.SetGravity(p.vec3("gravity"));
    m.Finalize();
    double e0 = std::numeric_limits<double>::quiet_NaN(), drift = 0.0, ekin_max = 0.0;
    EnergyLedger ledger;
    const auto sensors = [&] {
      auto v = Concat(b->sensors.Tip(m, L), EnergyValues(m, &ledger));
      const double balance = v[7] + v[8];  // E_total + E_damp: conserved by the exact solution
      if (std::isnan(e0)) e0 = balance;
      drift = std::max(drift, std::abs(balance - e0));
      ekin_max = std::max(ekin_max, v[4]);
      return v;
    };
    RunDynamics(m, p, rec, sensors, Concat(BeamSensors::TipNames(), EnergyNames()), {}, &ledger,
                {{"energy_balance_0", &e0}, {"energy_drift_max", &drift}, {"kinetic_energy_max", &ekin_max}});
    rec.SetResult("energy_drift_max", drift);
    rec.SetResult("kinetic_energy_max", ekin_max);
  }
};

}  // namespace

std::vector<std::unique_ptr<Scene>> MakeBeamScenes() {
  std::vector<std::unique_ptr<Scene>> v;
  v.push_back(std::make_unique<CantileverScene>());
  v.push_back(std::make_unique<HelixScene>());
  v.push_back(std::make_unique<PendulumScene>());
  return v;
}

}  // namespace ale::scenes
