// Checkpoint file (checkpoint.hpp): binary serialisation with a version header and a checksum,
// atomic write; capture and restore of a Model + GeneralizedAlpha state.
#include "checkpoint.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <type_traits>

#include "ale/generalized_alpha.hpp"
#include "ale/model.hpp"

namespace ale::scenes {

namespace {

constexpr char kMagic[8] = {'A', 'L', 'E', 'C', 'K', 'P', 'T', '\0'};
constexpr std::uint32_t kByteOrder = 0x01020304u;
constexpr std::uint64_t kMaxPayload = 1ull << 34;  // 16 GiB: anything larger is a corrupt size field

std::uint64_t Fnv1a64(const std::string& bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

class Writer {
 public:
  template <class T>
  void Pod(const T& v) {
    static_assert(std::is_trivially_copyable<T>::value, "POD only");
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void Str(const std::string& s) {
    Pod<std::uint64_t>(s.size());
    out_ += s;
  }
  void Reals(const double* p, std::size_t n) {
    Pod<std::uint64_t>(n);
    out_.append(reinterpret_cast<const char*>(p), n * sizeof(double));
  }
  void Vec(const Eigen::VectorXd& v) { Reals(v.data(), static_cast<std::size_t>(v.size())); }
  void Vec(const std::vector<double>& v) { Reals(v.data(), v.size()); }
  const std::string& bytes() const { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& bytes, std::string path) : b_(bytes), path_(std::move(path)) {}
  template <class T>
  T Pod() {
    T v;
    Need(sizeof v);
    std::memcpy(&v, b_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  std::string Str() {
    const std::uint64_t n = Pod<std::uint64_t>();
    Need(n);
    std::string s = b_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::vector<double> Reals() {
    const std::uint64_t n = Pod<std::uint64_t>();
    Need(n * sizeof(double));
    std::vector<double> v(n);
    if (n) std::memcpy(v.data(), b_.data() + pos_, n * sizeof(double));
    pos_ += n * sizeof(double);
    return v;
  }
  Eigen::VectorXd Vec() {
    const std::vector<double> r = Reals();
    return Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
  }
  std::size_t Count(std::size_t min_bytes_each) {
    const std::uint64_t n = Pod<std::uint64_t>();
    if (min_bytes_each && n > (b_.size() - pos_) / min_bytes_each) Bad("count " + std::to_string(n) + " exceeds the payload");
    return static_cast<std::size_t>(n);
  }
  bool done() const { return pos_ == b_.size(); }
  [[noreturn]] void Bad(const std::string& what) const {
    throw CheckpointError("checkpoint '" + path_ + "' is corrupt: " + what);
  }

 private:
  void Need(std::uint64_t n) const {
    if (n > b_.size() - pos_) Bad("truncated payload (needs " + std::to_string(n) + " more bytes at " + std::to_string(pos_) + ")");
  }
  const std::string& b_;
  std::string path_;
  std::size_t pos_ = 0;
};

std::string Errno() { return std::strerror(errno); }

// ---- version 3 blocks ----

void WriteTangent(Writer& w, const KeptTangent& k) {
  w.Pod<std::int64_t>(k.uses), w.Pod(k.t), w.Pod(k.h);
  w.Vec(k.q), w.Vec(k.v), w.Vec(k.qdd), w.Vec(k.lambda);
}

KeptTangent ReadTangent(Reader& r) {
  KeptTangent k;
  k.uses = static_cast<int>(r.Pod<std::int64_t>());
  k.t = r.Pod<double>(), k.h = r.Pod<double>();
  k.q = r.Vec(), k.v = r.Vec(), k.qdd = r.Vec(), k.lambda = r.Vec();
  return k;
}

void WriteEvent(Writer& w, const RemeshEvent& e) {
  w.Pod<std::uint8_t>(e.kind == RemeshEvent::Kind::kSplit ? 0 : 1);
  w.Pod(e.t), w.Pod<std::int32_t>(e.elements), w.Pod(e.boundary_length), w.Pod(e.h_layer);
  w.Pod(e.energy_before), w.Pod(e.energy_after);
  for (const Vec3* v : {&e.momentum_jump, &e.angular_momentum_jump})
    for (int k = 0; k < 3; ++k) w.Pod((*v)[k]);
}

RemeshEvent ReadEvent(Reader& r) {
  RemeshEvent e;
  e.kind = r.Pod<std::uint8_t>() == 0 ? RemeshEvent::Kind::kSplit : RemeshEvent::Kind::kMerge;
  e.t = r.Pod<double>(), e.elements = r.Pod<std::int32_t>(), e.boundary_length = r.Pod<double>(), e.h_layer = r.Pod<double>();
  e.energy_before = r.Pod<double>(), e.energy_after = r.Pod<double>();
  for (Vec3* v : {&e.momentum_jump, &e.angular_momentum_jump})
    for (int k = 0; k < 3; ++k) (*v)[k] = r.Pod<double>();
  return e;
}

void WriteStepper(Writer& w, const Checkpoint& c) {
  w.Pod<std::uint8_t>(c.has_stepper ? 1 : 0);
  if (!c.has_stepper) return;
  const bridge::StepperCheckpoint& s = c.stepper;
  w.Pod(s.t);
  w.Vec(s.q), w.Vec(s.u), w.Vec(s.z);
  w.Pod<std::uint64_t>(s.discrete.size());
  for (const auto& d : s.discrete) w.Pod<std::int32_t>(d.subsystem), w.Pod<std::int32_t>(d.index), w.Pod<std::int32_t>(static_cast<int>(d.type)), w.Pod(d.value);
  w.Vec(s.flex_q), w.Vec(s.flex_v), w.Vec(s.flex_a);
  w.Pod<std::uint64_t>(s.variable_length.size());
  for (const auto& b : s.variable_length) {
    w.Vec(b.layers);
    w.Pod<std::uint64_t>(b.events.size());
    for (const auto& e : b.events) WriteEvent(w, e);
  }
  w.Vec(s.rigid_x), w.Vec(s.rigid_u), w.Vec(s.rigid_a);
  w.Vec(s.coupling_geometry);
  w.Vec(s.qdd), w.Vec(s.a_pseudo), w.Vec(s.lambda);
  w.Pod(s.next_step);
  WriteTangent(w, s.tangent);
  w.Pod<std::int64_t>(s.steps), w.Pod<std::int64_t>(s.newton_iterations), w.Pod<std::int64_t>(s.remeshes);
}

void ReadStepper(Reader& r, Checkpoint* c) {
  c->has_stepper = r.Pod<std::uint8_t>() != 0;
  if (!c->has_stepper) return;
  bridge::StepperCheckpoint& s = c->stepper;
  s.t = r.Pod<double>();
  s.q = r.Vec(), s.u = r.Vec(), s.z = r.Vec();
  for (std::size_t i = 0, n = r.Count(20); i < n; ++i) {
    bridge::StepperCheckpoint::Discrete d;
    d.subsystem = r.Pod<std::int32_t>();
    d.index = r.Pod<std::int32_t>();
    const std::int32_t type = r.Pod<std::int32_t>();
    if (type < 0 || type > 2) r.Bad("discrete variable of unknown type " + std::to_string(type));
    d.type = static_cast<bridge::StepperCheckpoint::Discrete::Type>(type);
    d.value = r.Pod<double>();
    s.discrete.push_back(d);
  }
  s.flex_q = r.Vec(), s.flex_v = r.Vec(), s.flex_a = r.Vec();
  for (std::size_t i = 0, n = r.Count(16); i < n; ++i) {
    bridge::StepperCheckpoint::VariableLength b;
    b.layers = r.Reals();
    for (std::size_t j = 0, m = r.Count(81); j < m; ++j) b.events.push_back(ReadEvent(r));
    s.variable_length.push_back(std::move(b));
  }
  s.rigid_x = r.Vec(), s.rigid_u = r.Vec(), s.rigid_a = r.Vec();
  s.coupling_geometry = r.Reals();
  s.qdd = r.Vec(), s.a_pseudo = r.Vec(), s.lambda = r.Vec();
  s.next_step = r.Pod<double>();
  s.tangent = ReadTangent(r);
  s.steps = r.Pod<std::int64_t>(), s.newton_iterations = r.Pod<std::int64_t>(), s.remeshes = r.Pod<std::int64_t>();
}

void WriteStatics(Writer& w, const Checkpoint& c) {
  w.Pod<std::uint8_t>(c.has_statics ? 1 : 0);
  if (!c.has_statics) return;
  const StaticProgress& p = c.statics;
  w.Pod(p.lambda), w.Pod(p.increment), w.Pod(p.last_step);
  w.Pod<std::int64_t>(p.steps), w.Pod<std::int64_t>(p.newton_iterations), w.Pod<std::int64_t>(p.cuts);
  w.Vec(p.mu), w.Vec(p.q_prev), w.Vec(p.mu_prev);
  // version 4: the polynomial predictor's earlier states
  w.Vec(p.history_lambda);
  for (size_t i = 0; i < p.history_lambda.size(); ++i) w.Vec(p.history_q[i]), w.Vec(p.history_mu[i]);
  // version 5: modified Newton's kept matrix (where it was assembled)
  w.Pod<std::int64_t>(p.tangent_uses), w.Pod(p.tangent_lambda);
  w.Vec(p.tangent_q), w.Vec(p.tangent_mu);
}

void ReadStatics(Reader& r, Checkpoint* c, std::uint32_t version) {
  c->has_statics = r.Pod<std::uint8_t>() != 0;
  if (!c->has_statics) return;
  StaticProgress& p = c->statics;
  p.lambda = r.Pod<double>(), p.increment = r.Pod<double>(), p.last_step = r.Pod<double>();
  p.steps = static_cast<int>(r.Pod<std::int64_t>());
  p.newton_iterations = r.Pod<std::int64_t>();
  p.cuts = static_cast<int>(r.Pod<std::int64_t>());
  p.mu = r.Vec(), p.q_prev = r.Vec(), p.mu_prev = r.Vec();
  if (version >= 4) {
    p.history_lambda = r.Reals();
    for (size_t i = 0; i < p.history_lambda.size(); ++i) {
      p.history_q.push_back(r.Vec());
      p.history_mu.push_back(r.Vec());
    }
  }
  if (version >= 5) {
    p.tangent_uses = r.Pod<std::int64_t>(), p.tangent_lambda = r.Pod<double>();
    p.tangent_q = r.Vec(), p.tangent_mu = r.Vec();
  }
}

}  // namespace

double Checkpoint::value(const std::string& name) const {
  for (const auto& [k, v] : values)
    if (k == name) return v;
  throw CheckpointError("checkpoint of scene '" + scene + "' has no running value '" + name +
                        "' (written by another version of the scene?)");
}

void WriteCheckpoint(const std::string& path, const Checkpoint& c) {
  Writer w;
  w.Str(c.scene);
  w.Pod<std::uint64_t>(c.parameters.size());
  for (const auto& [k, v] : c.parameters) w.Str(k), w.Str(v);
  w.Pod<std::int64_t>(c.step);
  w.Pod(c.t);
  w.Vec(c.q), w.Vec(c.v), w.Vec(c.a);
  w.Pod(c.ga_time), w.Pod(c.ga_next_step);
  w.Vec(c.ga_qdd), w.Vec(c.ga_pseudo), w.Vec(c.ga_lambda);
  w.Pod<std::int64_t>(c.ga_tangent_uses), w.Pod(c.ga_tangent_t), w.Pod(c.ga_tangent_h);
  w.Vec(c.ga_tangent_q), w.Vec(c.ga_tangent_v), w.Vec(c.ga_tangent_qdd), w.Vec(c.ga_tangent_lambda);
  w.Vec(c.layers);
  w.Pod<std::uint64_t>(c.values.size());
  for (const auto& [k, v] : c.values) w.Str(k), w.Pod(v);
  WriteStepper(w, c);
  WriteStatics(w, c);
  // version 4: the kept matrices' back-off (plug-in integrator, bridge stepper)
  w.Pod<std::int32_t>(c.ga_backoff_steps), w.Pod<std::int32_t>(c.ga_backoff_length);
  w.Pod<std::int32_t>(c.stepper.tangent.backoff_steps), w.Pod<std::int32_t>(c.stepper.tangent.backoff_length);
  // version 5: the contraction rate last measured with a kept matrix (plug-in, bridge stepper)
  w.Pod(c.ga_theta), w.Pod(c.stepper.tangent.theta);
  w.Pod<std::uint64_t>(c.columns.size());
  for (const auto& s : c.columns) w.Str(s);
  w.Pod<std::int64_t>(c.rows), w.Pod<std::int64_t>(c.history_bytes);
  w.Vec(c.last_row);
  w.Pod<std::int64_t>(c.steps), w.Pod<std::int64_t>(c.newton_iterations);
  w.Pod(c.wall_time_s), w.Pod(c.next_checkpoint_t);
  w.Pod<std::uint64_t>(c.events.size());
  for (const auto& e : c.events) w.Pod(e.t), w.Str(e.kind), w.Pod<std::int32_t>(e.n_elements), w.Str(e.detail);
  w.Pod<std::uint64_t>(c.results.size());
  for (const auto& r : c.results) w.Str(r.key), w.Pod<std::uint8_t>(r.is_text ? 1 : 0), w.Pod(r.number), w.Str(r.text);

  const std::string& payload = w.bytes();
  Writer head;
  for (char ch : kMagic) head.Pod(ch);
  head.Pod(Checkpoint::kVersion);
  head.Pod(kByteOrder);
  head.Pod<std::uint64_t>(payload.size());
  Writer tail;
  tail.Pod(Fnv1a64(payload));

  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot open '" + tmp + "': " + Errno());
  bool ok = true;
  for (const std::string* s : {&head.bytes(), &payload, &tail.bytes()})
    ok = ok && std::fwrite(s->data(), 1, s->size(), f) == s->size();
  ok = ok && std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const std::string err = ok ? std::string() : Errno();
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write checkpoint '" + tmp + "': " + (err.empty() ? Errno() : err));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string e = Errno();
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "': " + e);
  }
}

Checkpoint ReadCheckpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError("no checkpoint '" + path + "' (run with --set checkpoint_every=T, or interrupt a run)");
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  constexpr std::size_t kHead = 8 + 4 + 4 + 8, kTail = 8;
  if (all.size() < kHead + kTail || std::memcmp(all.data(), kMagic, 8) != 0)
    throw CheckpointError("'" + path + "' is not an ale_scene checkpoint (bad magic or too short)");
  Reader h(all, path);
  for (int i = 0; i < 8; ++i) h.Pod<char>();
  const auto version = h.Pod<std::uint32_t>();
  const auto order = h.Pod<std::uint32_t>();
  const auto size = h.Pod<std::uint64_t>();
  if (order != kByteOrder) throw CheckpointError("checkpoint '" + path + "' was written on a machine of another byte order");
  if (version < 1 || version > Checkpoint::kVersion)
    throw CheckpointError("checkpoint '" + path + "' has format version " + std::to_string(version) + "; this ale_scene reads versions 1 to " +
                          std::to_string(Checkpoint::kVersion));
  if (size > kMaxPayload || all.size() != kHead + size + kTail)
    throw CheckpointError("checkpoint '" + path + "' is truncated or has trailing bytes (" + std::to_string(all.size()) + " bytes for a payload of " +
                          std::to_string(size) + ")");
  const std::string payload = all.substr(kHead, size);
  std::uint64_t sum;
  std::memcpy(&sum, all.data() + kHead + size, sizeof sum);
  if (sum != Fnv1a64(payload)) throw CheckpointError("checkpoint '" + path + "' fails its checksum (corrupt file)");

  Reader r(payload, path);
  Checkpoint c;
  c.scene = r.Str();
  for (std::size_t i = 0, n = r.Count(16); i < n; ++i) {
    std::string k = r.Str();
    c.parameters.emplace_back(std::move(k), r.Str());
  }
  c.step = r.Pod<std::int64_t>();
  c.t = r.Pod<double>();
  c.q = r.Vec(), c.v = r.Vec(), c.a = r.Vec();
  c.ga_time = r.Pod<double>(), c.ga_next_step = r.Pod<double>();
  c.ga_qdd = r.Vec(), c.ga_pseudo = r.Vec(), c.ga_lambda = r.Vec();
  if (version >= 2) {
    c.ga_tangent_uses = r.Pod<std::int64_t>();
    c.ga_tangent_t = r.Pod<double>(), c.ga_tangent_h = r.Pod<double>();
    c.ga_tangent_q = r.Vec(), c.ga_tangent_v = r.Vec(), c.ga_tangent_qdd = r.Vec(), c.ga_tangent_lambda = r.Vec();
  }
  c.layers = r.Reals();
  for (std::size_t i = 0, n = r.Count(16); i < n; ++i) {
    std::string k = r.Str();
    c.values.emplace_back(std::move(k), r.Pod<double>());
  }
  if (version >= 3) {
    ReadStepper(r, &c);
    ReadStatics(r, &c, version);
  }
  if (version >= 4) {
    c.ga_backoff_steps = r.Pod<std::int32_t>(), c.ga_backoff_length = r.Pod<std::int32_t>();
    c.stepper.tangent.backoff_steps = r.Pod<std::int32_t>(), c.stepper.tangent.backoff_length = r.Pod<std::int32_t>();
  }
  if (version >= 5) c.ga_theta = r.Pod<double>(), c.stepper.tangent.theta = r.Pod<double>();
  for (std::size_t i = 0, n = r.Count(8); i < n; ++i) c.columns.push_back(r.Str());
  c.rows = r.Pod<std::int64_t>(), c.history_bytes = r.Pod<std::int64_t>();
  c.last_row = r.Reals();
  c.steps = r.Pod<std::int64_t>(), c.newton_iterations = r.Pod<std::int64_t>();
  c.wall_time_s = r.Pod<double>(), c.next_checkpoint_t = r.Pod<double>();
  for (std::size_t i = 0, n = r.Count(28); i < n; ++i) {
    Event e;
    e.t = r.Pod<double>();
    e.kind = r.Str();
    e.n_elements = r.Pod<std::int32_t>();
    e.detail = r.Str();
    c.events.push_back(std::move(e));
  }
  for (std::size_t i = 0, n = r.Count(25); i < n; ++i) {
    Checkpoint::Result x;
    x.key = r.Str();
    x.is_text = r.Pod<std::uint8_t>() != 0;
    x.number = r.Pod<double>();
    x.text = r.Str();
    c.results.push_back(std::move(x));
  }
  if (!r.done()) r.Bad("unread bytes at the end of the payload");
  if (c.step < 0 || c.rows < 0 || c.history_bytes < 0) r.Bad("negative step or row count");
  return c;
}

void CaptureState(const Model& m, const GeneralizedAlpha& ga, long step, Checkpoint* c) {
  c->step = step;
  c->t = ga.time();
  c->q = m.q(), c->v = m.v(), c->a = m.a();
  c->ga_time = ga.time();
  c->ga_next_step = ga.next_step_size();
  c->ga_qdd = ga.accelerations();
  c->ga_pseudo = ga.pseudo_accelerations();
  c->ga_lambda = ga.lambda();
  const KeptTangent k = ga.kept_tangent();
  c->ga_tangent_uses = k.uses;
  c->ga_backoff_steps = k.backoff_steps, c->ga_backoff_length = k.backoff_length;
  c->ga_theta = k.theta;
  if (k.uses >= 0) {
    c->ga_tangent_t = k.t, c->ga_tangent_h = k.h;
    c->ga_tangent_q = k.q, c->ga_tangent_v = k.v, c->ga_tangent_qdd = k.qdd, c->ga_tangent_lambda = k.lambda;
  }
}

void RestoreState(const Checkpoint& c, Model* m, GeneralizedAlpha* ga) {
  const auto mismatch = [&](const std::string& what, long got, long want) {
    throw CheckpointError("checkpoint of scene '" + c.scene + "' does not fit the model rebuilt from its parameters: " + what +
                          " " + std::to_string(got) + " in the checkpoint, " + std::to_string(want) + " in the model");
  };
  if (c.q.size() != m->num_coordinates() || c.v.size() != c.q.size() || c.a.size() != c.q.size())
    mismatch("coordinates", static_cast<long>(c.q.size()), m->num_coordinates());
  if (c.ga_qdd.size() != m->num_unknowns() || c.ga_pseudo.size() != m->num_unknowns())
    mismatch("unknowns", static_cast<long>(c.ga_qdd.size()), m->num_unknowns());
  if (c.ga_lambda.size() != m->num_multipliers())
    mismatch("multipliers", static_cast<long>(c.ga_lambda.size()), m->num_multipliers());
  m->upd_q() = c.q;
  m->upd_v() = c.v;
  m->upd_a() = c.a;
  ga->Reset(c.ga_time, c.ga_qdd, c.ga_pseudo, c.ga_lambda);
  ga->set_next_step_size(c.ga_next_step);
  KeptTangent k;
  k.backoff_steps = c.ga_backoff_steps, k.backoff_length = c.ga_backoff_length;
  k.theta = c.ga_theta;
  if (c.ga_tangent_uses >= 0) {
    if (c.ga_tangent_q.size() != m->num_unknowns() || c.ga_tangent_v.size() != m->num_unknowns() ||
        c.ga_tangent_qdd.size() != m->num_unknowns())
      mismatch("unknowns of the kept tangent", static_cast<long>(c.ga_tangent_q.size()), m->num_unknowns());
    if (c.ga_tangent_lambda.size() != m->num_multipliers())
      mismatch("multipliers of the kept tangent", static_cast<long>(c.ga_tangent_lambda.size()), m->num_multipliers());
    k.uses = static_cast<int>(c.ga_tangent_uses);
    k.t = c.ga_tangent_t, k.h = c.ga_tangent_h;
    k.q = c.ga_tangent_q, k.v = c.ga_tangent_v, k.qdd = c.ga_tangent_qdd, k.lambda = c.ga_tangent_lambda;
  }
  // false: nothing kept (none saved, or singular there; the next step then factorises afresh);
  // the back-off is restored either way
  ga->RestoreTangent(k);
}

}  // namespace ale::scenes
