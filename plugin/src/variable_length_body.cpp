// VariableLengthBody: see ale/variable_length_body.hpp. The conservative merge is in
// variable_length_merge.cpp.
#include "ale/variable_length_body.hpp"

#include <cmath>
#include <sstream>

#include <Eigen/Geometry>

#include "ale/errors.hpp"
#include "ale/generalized_alpha.hpp"
#include "ale/momentum.hpp"
#include "variable_length_merge.hpp"

namespace ale {

// ---------------------------------------------------------------------------------------------
// MaterialLaw

MaterialLaw MaterialLaw::ConstantSpeed(double speed) {
  ThrowIfNotFinite("ale::MaterialLaw::ConstantSpeed", "speed", speed);
  return MaterialLaw(Kind::kConstantSpeed, [speed](double t, double* h, double* hd, double* hdd) {
    *h = speed * t;
    *hd = speed;
    *hdd = 0.0;
  });
}

MaterialLaw MaterialLaw::Oscillating(double amplitude, double period) {
  ThrowIfNotFinite("ale::MaterialLaw::Oscillating", "amplitude", amplitude);
  ThrowIfNotPositive("ale::MaterialLaw::Oscillating", "period", period);
  const double w = 2.0 * M_PI / period;
  return MaterialLaw(Kind::kOscillating, [amplitude, w](double t, double* h, double* hd, double* hdd) {
    const double s = std::sin(w * t);
    *h = amplitude * s;
    *hd = amplitude * w * std::cos(w * t);
    *hdd = -amplitude * w * w * s;
  });
}

MaterialLaw MaterialLaw::FromFunction(Function f) {
  if (!f) throw InvalidArgument("ale::MaterialLaw::FromFunction: empty function");
  return MaterialLaw(Kind::kFunction, std::move(f));
}

MaterialLaw MaterialLaw::Free() { return MaterialLaw(Kind::kFree, nullptr); }

void MaterialLaw::Evaluate(double t, double* h, double* hd, double* hdd) const {
  if (kind_ == Kind::kFree) {
    *h = *hd = *hdd = 0.0;
    return;
  }
  f_(t, h, hd, hdd);
  if (!std::isfinite(*h) || !std::isfinite(*hd) || !std::isfinite(*hdd)) {
    std::ostringstream os;
    os << "ale::MaterialLaw: the law gives a non-finite value at t = " << t << " (dh = " << *h << ", dh/dt = " << *hd
       << ", d2h/dt2 = " << *hdd << ")";
    throw InvalidArgument(os.str());
  }
}

// ---------------------------------------------------------------------------------------------
// Policy and spec

void BoundaryPolicy::Validate() const {
  const char* where = "ale::BoundaryPolicy";
  ThrowIfNotPositive(where, "min_length", min_length);
  ThrowIfNotPositive(where, "nominal", nominal);
  ThrowIfNotPositive(where, "max_length", max_length);
  if (!(min_length < nominal && nominal < max_length && max_length - nominal >= min_length)) {
    std::ostringstream os;
    os << where << ": min_length, nominal, max_length = " << min_length << ", " << nominal << ", " << max_length
       << " must satisfy min_length < nominal < max_length and max_length - nominal >= min_length (else a split "
          "is undone by a merge at once) [m]";
    throw InvalidArgument(os.str());
  }
  ThrowIfNot(min_elements >= 2, where, "min_elements", min_elements, "must be at least 2");
}

void VariableLengthBodySpec::Validate() const {
  const char* where = "ale::VariableLengthBodySpec";
  ThrowIfNotPositive(where, "thickness", thickness);
  ThrowIfNotPositive(where, "width", width);
  ThrowIfNot(across_thickness >= 1 && across_thickness <= 64, where, "across_thickness", across_thickness,
             "must be in 1..64");
  ThrowIfNot(across_width >= 1 && across_width <= 64, where, "across_width", across_width, "must be in 1..64");
  ThrowIfNotPositive(where, "length", length);
  ThrowIfNot(elements >= 1 && elements <= 100000, where, "elements", elements, "must be in 1..100000");
  ThrowIfNot(!(total_length < length), where, "total_length", total_length, "must be at least `length`");
  for (int i = 0; i < 3; ++i) {
    ThrowIfNotFinite(where, "axis", axis[i]);
    ThrowIfNotFinite(where, "thickness_direction", thickness_direction[i]);
  }
  ThrowIfNot(axis.norm() > 0.0, where, "|axis|", axis.norm(), "must not be zero");
  ThrowIfNot(thickness_direction.norm() > 0.0, where, "|thickness_direction|", thickness_direction.norm(),
             "must not be zero");
  const double c = std::abs(axis.normalized().dot(thickness_direction.normalized()));
  if (c > 1e-9) {
    std::ostringstream os;
    os << where << ": axis (" << axis.transpose() << ") and thickness_direction (" << thickness_direction.transpose()
       << ") are not orthogonal (cos = " << c << "): the thickness must lie across the body";
    throw InvalidArgument(os.str());
  }
  options.Validate();
  policy.Validate();
}

std::string RemeshEvent::Describe() const {
  std::ostringstream os;
  os.precision(6);
  os << (kind == Kind::kSplit ? "boundary element " : "boundary element ") << boundary_length << " m "
     << (kind == Kind::kSplit ? "split" : "merged with its neighbour") << " (layer at h = " << h_layer << " m "
     << (kind == Kind::kSplit ? "inserted" : "removed") << "); energy jump " << energy_jump() << " J; momentum jump "
     << momentum_jump.norm() << " N s; angular momentum jump " << angular_momentum_jump.norm() << " N m s";
  return os.str();
}

// ---------------------------------------------------------------------------------------------
// The body

VariableLengthBody::VariableLengthBody(Model& model, const VariableLengthBodySpec& spec, const ExitFrame& exit,
                                       double t0, Hold hold)
    : model_(&model), spec_(spec), exit_(exit), hold_(hold) {
  spec_.Validate();
  std::vector<double> layers(spec.elements + 1);
  for (int l = 0; l <= spec.elements; ++l) layers[l] = spec.length * l / spec.elements;
  Build(layers, t0);
}

VariableLengthBody::VariableLengthBody(Model& model, const VariableLengthBodySpec& spec,
                                       const std::vector<double>& layers, const ExitFrame& exit, double t0, Hold hold)
    : model_(&model), spec_(spec), exit_(exit), hold_(hold) {
  spec_.Validate();
  ThrowIfNot(layers.size() >= 2, "ale::VariableLengthBody", "layers.size()", static_cast<double>(layers.size()),
             "must be at least 2");
  ThrowIfNot(layers.front() == 0.0, "ale::VariableLengthBody", "layers[0]", layers.front(),
             "must be 0 (the tip's material coordinate)");
  Build(layers, t0);
}

void VariableLengthBody::Build(const std::vector<double>& layers, double t0) {
  // Local directions in the exit frame: x = thickness, h = −axis (h grows toward the exit),
  // y = h × x (right-handed).
  const Vec3 a = spec_.axis.normalized(), x = spec_.thickness_direction.normalized();
  const Vec3 hdir = -a, y = hdir.cross(x);
  R_local_.col(0) = x;
  R_local_.col(1) = y;
  R_local_.col(2) = hdir;
  h_exit0_ = spec_.length;
  const FrameState f = exit_.At(t0);
  BoxMeshSpec ms;
  ms.width = spec_.thickness;
  ms.height = spec_.width;
  ms.across_x = spec_.across_thickness;
  ms.across_y = spec_.across_width;
  ms.elements = static_cast<int>(layers.size()) - 1;
  ms.h0 = 0.0;
  ms.length = layers.back();
  ms.layer_h = layers;
  ms.placement.R = f.R * R_local_;
  ms.placement.origin = f.p + layers.back() * (f.R * a);  // the exit layer at the frame origin
  body_ = model_->AddBody(ms, spec_.options);
  HoldExit(t0);
}

void VariableLengthBody::HoldExit(double t0) {
  Model& m = *model_;
  const BoxMesh& mesh = m.mesh(body_);
  const int off = m.body_offset(body_);
  if (hold_ == Hold::kExitFrame) HoldLayerInFrame(m, body_, exit_layer(), exit_, t0);
  const int hc = off + mesh.layer_coordinate(exit_layer());
  if (spec_.law.kind() == MaterialLaw::Kind::kFree) {
    m.SetKind(hc, CoordinateKind::kFree);
  } else {
    const MaterialLaw law = spec_.law;
    const double h0 = h_exit0_;
    m.Prescribe(hc, [law, h0](double t, double* q, double* qd, double* qdd) {
      law.Evaluate(t, q, qd, qdd);
      *q += h0;
    });
  }
}

int VariableLengthBody::exit_layer() const { return model_->mesh(body_).num_layers() - 1; }
int VariableLengthBody::num_elements() const { return model_->mesh(body_).num_layers() - 1; }
int VariableLengthBody::exit_coordinate() const {
  return model_->body_offset(body_) + model_->mesh(body_).layer_coordinate(exit_layer());
}
double VariableLengthBody::exit_h() const { return model_->q()[exit_coordinate()]; }
double VariableLengthBody::exit_rate() const { return model_->v()[exit_coordinate()]; }

std::vector<double> VariableLengthBody::layers() const {
  const BoxMesh& mesh = model_->mesh(body_);
  std::vector<double> h(mesh.num_layers());
  for (int l = 0; l < mesh.num_layers(); ++l) h[l] = model_->q()[model_->body_offset(body_) + mesh.layer_coordinate(l)];
  return h;
}

void VariableLengthBody::ExitLaw(double t, double* h, double* hd, double* hdd) const {
  spec_.law.Evaluate(t, h, hd, hdd);
  *h += h_exit0_;
}

Placement VariableLengthBody::UndeformedPlacement(double t) const {
  const FrameState f = exit_.At(t);
  Placement p;
  p.R = f.R * R_local_;
  double h = exit_h(), hd, hdd;
  if (spec_.law.kind() != MaterialLaw::Kind::kFree) ExitLaw(t, &h, &hd, &hdd);
  p.origin = f.p + h * (f.R * spec_.axis.normalized());
  return p;
}

Vec3 VariableLengthBody::TipPoint() const { return Vec3(0.5 * spec_.thickness, 0.5 * spec_.width, 0.0); }

void VariableLengthBody::SetFlowVelocities(double t) { SetFlowVelocities(t, exit_.At(t)); }

void VariableLengthBody::MoveRigidly(const FrameState& from, const FrameState& to) {
  Model& m = *model_;
  const BoxMesh& mesh = m.mesh(body_);
  const int off = m.body_offset(body_);
  const Mat3 R = to.R * from.R.transpose();
  for (int n = 0; n < mesh.num_nodes(); ++n) {
    const int c = off + mesh.node_coordinate(n, 0);
    m.upd_q().segment<3>(c) = to.p + R * (Vec3(m.q().segment<3>(c)) - from.p);
    for (int k = 1; k < 4; ++k) m.upd_q().segment<3>(c + 3 * k) = R * Vec3(m.q().segment<3>(c + 3 * k));
  }
}

void VariableLengthBody::SetFlowVelocities(double t, const FrameState& f) {
  Model& m = *model_;
  const BoxMesh& mesh = m.mesh(body_);
  const int off = m.body_offset(body_);
  double h, hd = exit_rate(), hdd;
  if (spec_.law.kind() != MaterialLaw::Kind::kFree) ExitLaw(t, &h, &hd, &hdd);
  for (int l = 0; l < mesh.num_layers(); ++l) {
    const bool exit = l == exit_layer();
    for (int n : mesh.LayerNodes(l)) {
      const int c = off + mesh.node_coordinate(n, 0);
      if (!exit) {
        const Vec3 rh = m.q().segment<3>(c + 9);
        m.upd_v().segment<3>(c) = -hd * rh.normalized() + f.v + f.omega.cross(Vec3(m.q().segment<3>(c)) - f.p);
        for (int k = 1; k < 3; ++k) m.upd_v().segment<3>(c + 3 * k) = f.omega.cross(Vec3(m.q().segment<3>(c + 3 * k)));
      }
      // the axial slopes (free at the exit too) turn with the frame
      m.upd_v().segment<3>(c + 9) = f.omega.cross(Vec3(m.q().segment<3>(c + 9)));
    }
  }
  if (spec_.law.kind() != MaterialLaw::Kind::kFree) m.upd_v()[exit_coordinate()] = hd;
}

std::optional<RemeshEvent> VariableLengthBody::Update(double t, TransferHistory* history, const FrameState* exit_now) {
  const std::vector<double> h = layers();
  const int n = static_cast<int>(h.size()) - 1;  // elements
  const double lb = h[n] - h[n - 1];
  if (h[n] > spec_.total_length * (1 + 1e-12)) {
    std::ostringstream os;
    os << "ale::VariableLengthBody: the exit's material coordinate " << h[n] << " m exceeds the material there is ("
       << spec_.total_length << " m) at t = " << t;
    throw ComputationError(os.str());
  }
  if (lb < 0.05 * spec_.policy.min_length && n <= spec_.policy.min_elements) {
    std::ostringstream os;
    os << "ale::VariableLengthBody: the exit element is " << lb << " m long at t = " << t << " (below 5 % of min_length "
       << spec_.policy.min_length << " m) and cannot be merged: the body is retracted to its last " << n
       << " elements (" << h[n] << " m of material outside)";
    throw ComputationError(os.str());
  }
  RemeshEvent e;
  const bool split = lb > spec_.policy.max_length;
  const bool merge = !split && lb < spec_.policy.min_length && n > spec_.policy.min_elements;
  if (!split && !merge) return std::nullopt;
  const Vec3 about = exit_now ? exit_now->p : exit_.At(t).p;
  e = split ? Split(t, history, about) : Merge(t, history, about);
  events_.push_back(e);
  return e;
}

void VariableLengthBody::Restore(const std::vector<double>& layers, std::vector<RemeshEvent> events) {
  const char* where = "ale::VariableLengthBody::Restore";
  ThrowIfNot(layers.size() >= 2, where, "layers.size()", static_cast<double>(layers.size()), "must be at least 2");
  ThrowIfNot(layers.front() == 0.0, where, "layers[0]", layers.front(), "must be 0 (the tip's material coordinate)");
  for (std::size_t l = 1; l < layers.size(); ++l)
    ThrowIfNot(layers[l] > layers[l - 1], where, "layer material coordinate", layers[l], "must increase along the body");
  Model& m = *model_;
  // The tip and the exit layer continue (the exit keeps its hold and its prescription); every
  // layer between is new. The exit's h is moved first so that the new layers lie inside.
  const int exit_h = exit_coordinate();
  const double saved = m.q()[exit_h];
  m.upd_q()[exit_h] = layers.back();
  std::vector<int> src(layers.size(), -1);
  src.front() = 0;
  src.back() = exit_layer();
  try {
    m.RemeshBody(body_, layers, src);
  } catch (...) {
    m.upd_q()[exit_h] = saved;
    throw;
  }
  events_ = std::move(events);
}

std::optional<RemeshEvent> VariableLengthBody::Update(GeneralizedAlpha& ga) {
  Model& m = *model_;
  TransferHistory th;
  th.qdd = m.a();
  th.a_pseudo = Eigen::VectorXd::Zero(m.num_coordinates());
  m.ScatterUnknowns(ga.pseudo_accelerations(), &th.a_pseudo);
  std::optional<RemeshEvent> e = Update(ga.time(), &th);
  if (!e) return e;
  // Kept history for merges too: a restart from consistent accelerations measured worse here
  // (the oscillating deployment, rho_inf = 0.9: 581 instead of 250 steps).
  ga.Reset(ga.time(), m.GatherUnknowns(th.qdd), m.GatherUnknowns(th.a_pseudo),
           Eigen::VectorXd::Zero(m.num_multipliers()));
  return e;
}

namespace {
struct Invariants {
  double energy;
  Vec3 p, L;
};
Invariants Measure(const Model& m, const Vec3& about) {
  return {m.CalcEnergies().total(), CalcLinearMomentum(m), CalcAngularMomentum(m, about)};
}
}  // namespace

RemeshEvent VariableLengthBody::Split(double t, TransferHistory* history, const Vec3& about) {
  Model& m = *model_;
  const std::vector<double> h = layers();
  const int n = static_cast<int>(h.size()) - 1;
  const Invariants before = Measure(m, about);
  // The new layer at h_prev + nominal: an interior element of the nominal length and a short
  // boundary element. Every old layer continues, the new one takes the current field (exact).
  std::vector<double> nh = h;
  nh.insert(nh.end() - 1, h[n - 1] + spec_.policy.nominal);
  std::vector<int> src;
  for (int l = 0; l < n; ++l) src.push_back(l);
  src.push_back(-1);
  src.push_back(n);
  m.RemeshBody(body_, nh, src, history ? &history->qdd : nullptr, history ? &history->a_pseudo : nullptr);
  const Invariants after = Measure(m, about);
  RemeshEvent e;
  e.kind = RemeshEvent::Kind::kSplit;
  e.t = t;
  e.elements = num_elements();
  e.boundary_length = h[n] - h[n - 1];
  e.h_layer = nh[n];
  e.energy_before = before.energy;
  e.energy_after = after.energy;
  e.momentum_jump = after.p - before.p;
  e.angular_momentum_jump = after.L - before.L;
  return e;
}

RemeshEvent VariableLengthBody::Merge(double t, TransferHistory* history, const Vec3& about) {
  Model& m = *model_;
  const std::vector<double> h = layers();
  const int n = static_cast<int>(h.size()) - 1;
  const Invariants before = Measure(m, about);
  // The old field over the patch (the exit element, its neighbour, and the one beyond), sampled
  // before the layer goes.
  detail::MergePatch patch(m, body_, n - 3);
  std::vector<double> nh = h;
  nh.erase(nh.end() - 2);
  std::vector<int> src;
  for (int l = 0; l < n - 1; ++l) src.push_back(l);
  src.push_back(n);
  m.RemeshBody(body_, nh, src, history ? &history->qdd : nullptr, history ? &history->a_pseudo : nullptr);
  patch.Remap(&m, about, before.energy);
  const Invariants after = Measure(m, about);
  RemeshEvent e;
  e.kind = RemeshEvent::Kind::kMerge;
  e.t = t;
  e.elements = num_elements();
  e.boundary_length = h[n] - h[n - 1];
  e.h_layer = h[n - 1];
  e.energy_before = before.energy;
  e.energy_after = after.energy;
  e.momentum_jump = after.p - before.p;
  e.angular_momentum_jump = after.L - before.L;
  return e;
}

}  // namespace ale
