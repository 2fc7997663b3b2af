#include "ale/bridge/flexible_body_subsystem.hpp"

#include "ale/errors.hpp"
#include "simbody/internal/ForceSubsystemGuts.h"

namespace ale::bridge {
namespace {
void Require(bool ok, const char* where, const char* name, double value, const std::string& requirement) {
  ThrowIfNot(ok, where, name, value, requirement.c_str());
}
}  // namespace

class FlexibleBodySubsystem::Impl : public SimTK::ForceSubsystem::Guts {
 public:
  Impl() : Guts("ALE-ANCF flexible bodies", "0.1") {}

  Impl* cloneImpl() const override { return new Impl(*this); }

  int realizeSubsystemTopologyImpl(SimTK::State& s) const override {
    // The number of flexible coordinates: a Model-stage variable, so a change re-sizes z
    // in realizeSubsystemModelImpl without a new State.
    const int n = model_->num_coordinates();
    count_ = allocateDiscreteVariable(s, SimTK::Stage::Model, new SimTK::Value<int>(n));
    return 0;
  }

  int realizeSubsystemModelImpl(SimTK::State& s) const override {
    const int n = SimTK::Value<int>::downcast(getDiscreteVariable(s, count_)).get();
    SimTK::Vector z(2 * n, 0.0);
    if (n == model_->num_coordinates()) {
      for (int i = 0; i < n; ++i) {
        z[i] = model_->q()[i];
        z[n + i] = model_->v()[i];
      }
    }
    allocateZ(s, z);
    return 0;
  }

  int realizeSubsystemAccelerationImpl(const SimTK::State& s) const override {
    // Passive for Simbody's own integrators: q moves with its rate, the rate is held.
    const SimTK::Vector& z = getZ(s);
    const int n = z.size() / 2;
    SimTK::Vector& zdot = updZDot(s);
    for (int i = 0; i < n; ++i) {
      zdot[i] = z[n + i];
      zdot[n + i] = 0.0;
    }
    return 0;
  }

  SimTK::Real calcPotentialEnergy(const SimTK::State& s) const override { return FlexPotential(s); }

  int calcDecorativeGeometryAndAppendImpl(const SimTK::State& s, SimTK::Stage stage,
                                          SimTK::Array_<SimTK::DecorativeGeometry>& geom) const override {
    // The element edges of every flexible body, each drawn as 4 straight segments along the
    // interpolated (curved) edge, at the State's coordinates.
    if (stage != SimTK::Stage::Position) return 0;
    const Eigen::VectorXd q = FlexQ(s);
    if (q.size() != model_->num_coordinates()) return 0;
    Eigen::VectorXd saved = model_->q();
    model_->upd_q() = q;
    for (int b = 0; b < model_->num_bodies(); ++b) {
      const BoxMesh& mesh = model_->mesh(b);
      const double W = mesh.spec().width, H = mesh.spec().height;
      for (int l = 0; l + 1 < mesh.num_layers(); ++l) {
        const double h1 = q[model_->body_offset(b) + mesh.layer_coordinate(l)];
        const double h2 = q[model_->body_offset(b) + mesh.layer_coordinate(l + 1)];
        for (int cx = 0; cx <= mesh.nx(); ++cx)
          for (int cy = 0; cy <= mesh.ny(); ++cy) {
            const double x = std::min(W * cx / mesh.nx(), W * (1 - 1e-12)), y = std::min(H * cy / mesh.ny(), H * (1 - 1e-12));
            Vec3 prev = model_->Position(b, Vec3(x, y, h1 + 1e-12 * (h2 - h1)));
            for (int k = 1; k <= 4; ++k) {
              const double h = h1 + (h2 - h1) * (k == 4 ? 1 - 1e-12 : k / 4.0);
              const Vec3 p = model_->Position(b, Vec3(x, y, h));
              geom.push_back(SimTK::DecorativeLine(SimTK::Vec3(prev.x(), prev.y(), prev.z()),
                                                   SimTK::Vec3(p.x(), p.y(), p.z()))
                                 .setColor(SimTK::Vec3(0.1, 0.3, 0.8)));
              prev = p;
            }
          }
      }
    }
    model_->upd_q() = saved;
    return 0;
  }

  Eigen::VectorXd FlexQ(const SimTK::State& s) const {
    const SimTK::Vector& z = getZ(s);
    const int n = z.size() / 2;
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) q[i] = z[i];
    return q;
  }
  Eigen::VectorXd FlexQDot(const SimTK::State& s) const {
    const SimTK::Vector& z = getZ(s);
    const int n = z.size() / 2;
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = z[n + i];
    return v;
  }
  void SetFlex(SimTK::State& s, const Eigen::VectorXd& x, bool rates) const {
    SimTK::Vector& z = updZ(s);
    const int n = z.size() / 2;
    Require(x.size() == n, "ale::bridge::FlexibleBodySubsystem::setFlex", "size", static_cast<int>(x.size()),
               "differs from the State's number of flexible coordinates (" + std::to_string(n) + ")");
    for (int i = 0; i < n; ++i) z[(rates ? n : 0) + i] = x[i];
  }
  double FlexPotential(const SimTK::State& s) const {
    const Eigen::VectorXd q = FlexQ(s);
    if (q.size() != model_->num_coordinates()) return 0.0;
    Eigen::VectorXd saved = model_->q();
    model_->upd_q() = q;
    const Energies e = model_->CalcEnergies();
    model_->upd_q() = saved;
    return e.strain + e.gravity;
  }

  struct VariableLength {
    std::shared_ptr<VariableLengthBody> body;  // on *model_
    SimTK::MobilizedBodyIndex guide;
    SimTK::Transform X_BF;
    std::shared_ptr<bool> placed = std::make_shared<bool>(false);  // shared by clones
  };

  std::shared_ptr<Model> model_ = std::make_shared<Model>();
  std::vector<Coupling> couplings_;
  std::vector<VariableLength> variable_;
  mutable SimTK::DiscreteVariableIndex count_;
};

FlexibleBodySubsystem::FlexibleBodySubsystem(SimTK::MultibodySystem& system) {
  adoptSubsystemGuts(new Impl());
  system.addForceSubsystem(*this);
}

const FlexibleBodySubsystem::Impl& FlexibleBodySubsystem::getImpl() const {
  return SimTK_DYNAMIC_CAST_DEBUG<const Impl&>(getSubsystemGuts());
}
FlexibleBodySubsystem::Impl& FlexibleBodySubsystem::updImpl() {
  return SimTK_DYNAMIC_CAST_DEBUG<Impl&>(updSubsystemGuts());
}

Model& FlexibleBodySubsystem::updModel() { return *updImpl().model_; }
const Model& FlexibleBodySubsystem::getModel() const { return *getImpl().model_; }

namespace {
void CheckBody(const Model& m, int body, const char* where) {
  Require(body >= 0 && body < m.num_bodies(), where, "body", body,
             "is not a flexible body of the model (" + std::to_string(m.num_bodies()) + " bodies)");
}
}  // namespace

int FlexibleBodySubsystem::addFaceClamp(int body, int layer, const SimTK::MobilizedBody& mobod) {
  const char* where = "ale::bridge::FlexibleBodySubsystem::addFaceClamp";
  CheckBody(getModel(), body, where);
  const int nl = getModel().mesh(body).num_layers();
  Require(layer == -1 || (layer >= 0 && layer < nl), where, "layer", layer,
             "is out of range (0.." + std::to_string(nl - 1) + ", or -1 for the last layer)");
  Coupling c;
  c.kind = Coupling::Kind::kFaceClamp;
  c.body = body;
  c.layer = layer;
  c.mobod = mobod.getMobilizedBodyIndex();
  c.name = "face clamp (body " + std::to_string(body) + ", layer " + std::to_string(layer) + ")";
  updImpl().couplings_.push_back(c);
  return getNumCouplings() - 1;
}

int FlexibleBodySubsystem::addExitGuide(int body, int layer, const SimTK::MobilizedBody& mobod) {
  const int i = addFaceClamp(body, layer, mobod);
  Coupling& c = updImpl().couplings_[i];
  c.kind = Coupling::Kind::kExitGuide;
  c.name = "exit guide (body " + std::to_string(body) + ", layer " + std::to_string(layer) + ")";
  return i;
}

int FlexibleBodySubsystem::addNodeBall(int body, int node, const SimTK::MobilizedBody& mobod,
                                       const SimTK::Vec3& station) {
  const char* where = "ale::bridge::FlexibleBodySubsystem::addNodeBall";
  CheckBody(getModel(), body, where);
  const int nn = getModel().mesh(body).num_nodes();
  Require(node >= 0 && node < nn, where, "node", node, "is out of range (0.." + std::to_string(nn - 1) + ")");
  Coupling c;
  c.kind = Coupling::Kind::kNodeBall;
  c.body = body;
  c.node = node;
  c.mobod = mobod.getMobilizedBodyIndex();
  c.station = station;
  c.name = "ball (body " + std::to_string(body) + ", node " + std::to_string(node) + ")";
  updImpl().couplings_.push_back(c);
  return getNumCouplings() - 1;
}

int FlexibleBodySubsystem::addVariableLengthBody(const VariableLengthBodySpec& spec, const SimTK::MobilizedBody& guide,
                                                 const SimTK::Transform& X_BF) {
  Impl& I = updImpl();
  // Built in F as if F were at the origin; placed at F's pose when the stepper starts.
  Impl::VariableLength v;
  v.body = std::make_shared<VariableLengthBody>(*I.model_, spec, ExitFrame::Constant(), 0.0,
                                                VariableLengthBody::Hold::kExternal);
  v.guide = guide.getMobilizedBodyIndex();
  v.X_BF = X_BF;
  const int body = v.body->body();
  I.variable_.push_back(v);
  // The exit guide: a face clamp on the last layer (whichever it is after a remesh) of a frame
  // fixed on the guide; its geometry is taken when the stepper starts, after the placement.
  const int c = addExitGuide(body, -1, guide);
  I.couplings_[c].name = "exit guide of variable-length body " + std::to_string(I.variable_.size() - 1);
  return static_cast<int>(I.variable_.size()) - 1;
}

int FlexibleBodySubsystem::getNumVariableLengthBodies() const { return static_cast<int>(getImpl().variable_.size()); }

const VariableLengthBody& FlexibleBodySubsystem::getVariableLengthBody(int i) const {
  Require(i >= 0 && i < getNumVariableLengthBodies(), "ale::bridge::FlexibleBodySubsystem::getVariableLengthBody",
          "index", i, "is out of range (" + std::to_string(getNumVariableLengthBodies()) + " variable-length bodies)");
  return *getImpl().variable_[i].body;
}
VariableLengthBody& FlexibleBodySubsystem::updVariableLengthBody(int i) {
  Require(i >= 0 && i < getNumVariableLengthBodies(), "ale::bridge::FlexibleBodySubsystem::updVariableLengthBody",
          "index", i, "is out of range (" + std::to_string(getNumVariableLengthBodies()) + " variable-length bodies)");
  return *updImpl().variable_[i].body;
}

int FlexibleBodySubsystem::addReel(int i, const SimTK::MobilizedBody& drum, double radius) {
  const char* where = "ale::bridge::FlexibleBodySubsystem::addReel";
  const VariableLengthBody& v = getVariableLengthBody(i);
  ThrowIfNotPositive(where, "radius", radius);
  Require(v.spec().law.kind() == MaterialLaw::Kind::kFree, where, "variable_length_body", i,
          "must have MaterialLaw::Free(): the reel decides its material coordinate");
  Coupling c;
  c.kind = Coupling::Kind::kReel;
  c.body = v.body();
  c.layer = -1;
  c.mobod = drum.getMobilizedBodyIndex();
  c.radius = radius;
  c.name = "reel of variable-length body " + std::to_string(i);
  updImpl().couplings_.push_back(c);
  return getNumCouplings() - 1;
}

ale::FrameState FlexibleBodySubsystem::getExitFrame(const SimTK::State& s, int i) const {
  const Impl::VariableLength& v = getImpl().variable_.at(i);
  const SimTK::MultibodySystem& mbs = SimTK::MultibodySystem::downcast(getSystem());
  const SimTK::MobilizedBody& mb = mbs.getMatterSubsystem().getMobilizedBody(v.guide);
  const SimTK::Transform X_GF = mb.getBodyTransform(s) * v.X_BF;
  const SimTK::Vec3 w = mb.getBodyAngularVelocity(s);
  const SimTK::Vec3 vF = mb.findStationVelocityInGround(s, v.X_BF.p());
  ale::FrameState f;
  for (int r = 0; r < 3; ++r) {
    f.p[r] = X_GF.p()[r];
    f.v[r] = vF[r];
    f.omega[r] = w[r];
    for (int c = 0; c < 3; ++c) f.R(r, c) = X_GF.R()[r][c];
  }
  return f;
}

void FlexibleBodySubsystem::placeVariableLengthBodies(SimTK::State& s) const {
  const Impl& I = getImpl();
  bool any = false;
  for (int i = 0; i < getNumVariableLengthBodies(); ++i) {
    const Impl::VariableLength& v = I.variable_[i];
    if (*v.placed) continue;
    getSystem().realize(s, SimTK::Stage::Velocity);
    const ale::FrameState f = getExitFrame(s, i);
    v.body->MoveRigidly(ale::FrameState(), f);
    v.body->SetFlowVelocities(s.getTime(), f);
    *v.placed = true;
    any = true;
  }
  if (any && getNumFlexCoordinates(s) == I.model_->num_coordinates() && I.FlexQ(s).size() == I.model_->num_coordinates()) {
    setFlexQ(s, I.model_->q());
    setFlexQDot(s, I.model_->v());
  }
}

void FlexibleBodySubsystem::restoreVariableLengthBody(int i, const std::vector<double>& layers,
                                                      const std::vector<RemeshEvent>& events) {
  updVariableLengthBody(i).Restore(layers, events);  // checks the index
  Impl::VariableLength& v = updImpl().variable_[i];
  *v.placed = true;
}

int FlexibleBodySubsystem::getNumCouplings() const { return static_cast<int>(getImpl().couplings_.size()); }
const Coupling& FlexibleBodySubsystem::getCoupling(int i) const {
  Require(i >= 0 && i < getNumCouplings(), "ale::bridge::FlexibleBodySubsystem::getCoupling", "index", i,
             "is out of range");
  return getImpl().couplings_[i];
}

Eigen::VectorXd FlexibleBodySubsystem::getFlexQ(const SimTK::State& s) const { return getImpl().FlexQ(s); }
Eigen::VectorXd FlexibleBodySubsystem::getFlexQDot(const SimTK::State& s) const { return getImpl().FlexQDot(s); }
void FlexibleBodySubsystem::setFlexQ(SimTK::State& s, const Eigen::VectorXd& q) const { getImpl().SetFlex(s, q, false); }
void FlexibleBodySubsystem::setFlexQDot(SimTK::State& s, const Eigen::VectorXd& v) const { getImpl().SetFlex(s, v, true); }

int FlexibleBodySubsystem::getNumFlexCoordinates(const SimTK::State& s) const {
  return SimTK::Value<int>::downcast(getImpl().getDiscreteVariable(s, getImpl().count_)).get();
}
void FlexibleBodySubsystem::setNumFlexCoordinates(SimTK::State& s, int n) const {
  Require(n >= 0, "ale::bridge::FlexibleBodySubsystem::setNumFlexCoordinates", "n", n, "is negative");
  SimTK::Value<int>::updDowncast(getImpl().updDiscreteVariable(s, getImpl().count_)).upd() = n;
}

void FlexibleBodySubsystem::replaceModel(std::shared_ptr<Model> model) {
  ThrowIfNot(model != nullptr, "ale::bridge::FlexibleBodySubsystem::replaceModel", "model", 0, "is null");
  ThrowIfNot(getImpl().variable_.empty(), "ale::bridge::FlexibleBodySubsystem::replaceModel", "variable-length bodies",
             getNumVariableLengthBodies(), "exist on the current model: they remesh it in place, it cannot be replaced");
  updImpl().model_ = std::move(model);
}

double FlexibleBodySubsystem::calcFlexPotentialEnergy(const SimTK::State& s) const { return getImpl().FlexPotential(s); }

}  // namespace ale::bridge
