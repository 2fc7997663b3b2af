// Model: sparse assembly of the ALE–ANCF bodies, constraints and loads (seed Eq. 26).
#include <Eigen/Dense>

#include "ale/model.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <queue>

#include "ale/errors.hpp"
#include "ale/shape_functions.hpp"
#include "model_body.hpp"
#include "simd.hpp"

namespace ale {

void BodyOptions::Validate() const {
  material.Validate();
  element.Validate();
  ThrowIfNotFinite("ale::BodyOptions", "mass_damping", mass_damping);
  ThrowIfNot(mass_damping >= 0.0, "ale::BodyOptions", "mass_damping", mass_damping, "must be >= 0 [1/s]");
}

namespace {
// x M_c for x of 3 × 32 and the symmetric 32 × 32 compact mass matrix: row i of the result is
// Σ_A x(i, A) M_c(:, A)ᵀ, over contiguous columns of M_c, in two halves of 16 columns (3 × 16
// accumulators in registers). Eigen's general product packs both operands on every call (it was
// 6 % of a pendulum step).
Mat3x32 TimesCompactMass(const Mat3x32& x, const Mat32& Mc) {
  using V = simd::Vec<16>;
  alignas(64) double t[3][32];
  for (int h = 0; h < 32; h += 16) {
    V a0 = simd::Splat<16>(0.0), a1 = a0, a2 = a0;
    for (int A = 0; A < 32; ++A) {
      const V m = simd::LoadU<16>(Mc.data() + 32 * A + h);
      a0 += simd::Splat<16>(x(0, A)) * m;
      a1 += simd::Splat<16>(x(1, A)) * m;
      a2 += simd::Splat<16>(x(2, A)) * m;
    }
    simd::Store<16>(t[0] + h, a0);
    simd::Store<16>(t[1] + h, a1);
    simd::Store<16>(t[2] + h, a2);
  }
  Mat3x32 r;
  for (int B = 0; B < 32; ++B)
    for (int i = 0; i < 3; ++i) r(i, B) = t[i][B];
  return r;
}

void ThrowIfBadBody(const char* where, int body, int num_bodies) {
  if (body < 0 || body >= num_bodies)
    throw InvalidArgument(std::string(where) + ": body = " + std::to_string(body) + " is out of range (the model has " +
                          std::to_string(num_bodies) + " bodies)");
}
}  // namespace

Model::Model() = default;
Model::~Model() = default;

int Model::AddBody(const BoxMeshSpec& mesh, const BodyOptions& options) {
  options.Validate();
  auto body = std::make_unique<Body>(mesh, options);
  const int extra_start = bodies_.empty() ? 0 : bodies_.back()->offset + bodies_.back()->mesh.num_coordinates();
  const int n_extra = static_cast<int>(q_.size()) - extra_start;
  if (n_extra > 0) {
    throw InvalidArgument("ale::Model::AddBody: add every body before extra coordinates (" +
                          std::to_string(n_extra) + " extra coordinates exist)");
  }
  body->offset = extra_start;
  const int nb = body->mesh.num_coordinates();
  q_.conservativeResize(extra_start + nb);
  q_.tail(nb) = body->mesh.ReferenceCoordinates();
  v_.conservativeResize(extra_start + nb);
  v_.tail(nb).setZero();
  a_.conservativeResize(extra_start + nb);
  a_.tail(nb).setZero();
  for (int i = 0; i < nb; ++i) kind_.push_back(CoordinateKind::kFree);
  for (int l = 0; l < body->mesh.num_layers(); ++l) kind_[extra_start + body->mesh.layer_coordinate(l)] = CoordinateKind::kFixed;
  bodies_.push_back(std::move(body));
  finalized_ = false;
  return num_bodies() - 1;
}

int Model::AddExtraCoordinates(const Eigen::VectorXd& initial) {
  for (int i = 0; i < initial.size(); ++i) ThrowIfNotFinite("ale::Model::AddExtraCoordinates", "initial", initial[i]);
  const int first = static_cast<int>(q_.size());
  q_.conservativeResize(first + initial.size());
  v_.conservativeResize(first + initial.size());
  a_.conservativeResize(first + initial.size());
  q_.tail(initial.size()) = initial;
  v_.tail(initial.size()).setZero();
  a_.tail(initial.size()).setZero();
  for (int i = 0; i < initial.size(); ++i) kind_.push_back(CoordinateKind::kFree);
  finalized_ = false;
  return first;
}

void Model::SetKind(int coordinate, CoordinateKind kind) {
  ThrowIfNot(coordinate >= 0 && coordinate < num_coordinates(), "ale::Model::SetKind", "coordinate", coordinate,
             "is out of range");
  kind_[coordinate] = kind;
  finalized_ = false;
}

void Model::Prescribe(int coordinate, Prescription p) {
  if (!p) throw InvalidArgument("ale::Model::Prescribe: empty prescription for coordinate " + std::to_string(coordinate));
  SetKind(coordinate, CoordinateKind::kPrescribed);
  prescriptions_.emplace_back(coordinate, std::move(p));
}

void Model::AddConstraint(std::unique_ptr<Constraint> c) {
  if (!c) throw InvalidArgument("ale::Model::AddConstraint: null constraint");
  constraints_.push_back(std::move(c));
  finalized_ = false;
}
void Model::AddLoad(std::unique_ptr<Load> l) {
  if (!l) throw InvalidArgument("ale::Model::AddLoad: null load");
  loads_.push_back(std::move(l));
  finalized_ = false;
}

const BoxMesh& Model::mesh(int body) const {
  ThrowIfBadBody("ale::Model::mesh", body, num_bodies());
  return bodies_[body]->mesh;
}
const SolidElement& Model::element(int body) const {
  ThrowIfBadBody("ale::Model::element", body, num_bodies());
  return bodies_[body]->element;
}
int Model::body_offset(int body) const {
  ThrowIfBadBody("ale::Model::body_offset", body, num_bodies());
  return bodies_[body]->offset;
}

void Model::ClampLayer(int body, int layer) {
  // A clamped face of a solid has u = 0 on the face: positions and the in-face slopes r,x, r,y
  // are fixed; the slope r,h normal to the face is not (fixing it too forbids axial and shear
  // strain at the root and makes bending converge at first order only: measured 5.4 % too
  // stiff with 8 elements, against ~1e-5 with r,h free).
  ThrowIfBadBody("ale::Model::ClampLayer", body, num_bodies());
  const Body& b = *bodies_[body];
  ThrowIfNot(layer >= 0 && layer < b.mesh.num_layers(), "ale::Model::ClampLayer", "layer", layer,
             "is out of range (face index: 0 .. number of elements)");
  for (int n : b.mesh.LayerNodes(layer))
    for (int k = 0; k < 9; ++k) SetKind(b.offset + b.mesh.node_coordinate(n, k), CoordinateKind::kFixed);
}

void Model::PinNode(int body, int node) {
  ThrowIfBadBody("ale::Model::PinNode", body, num_bodies());
  const Body& b = *bodies_[body];
  ThrowIfNot(node >= 0 && node < b.mesh.num_nodes(), "ale::Model::PinNode", "node", node, "is out of range");
  for (int k = 0; k < 3; ++k) SetKind(b.offset + b.mesh.node_coordinate(node, k), CoordinateKind::kFixed);
}

void Model::Finalize() {
  mixed_tangent_ = false;  // the coordinates may change with the structure
  global_to_unknown_.assign(num_coordinates(), -1);
  unknown_to_global_.clear();
  for (int i = 0; i < num_coordinates(); ++i)
    if (kind_[i] == CoordinateKind::kFree) {
      global_to_unknown_[i] = static_cast<int>(unknown_to_global_.size());
      unknown_to_global_.push_back(i);
    }
  for (const auto& [i, p] : prescriptions_)
    if (kind_[i] != CoordinateKind::kPrescribed)
      throw InvalidArgument("ale::Model::Finalize: coordinate " + std::to_string(i) +
                            " has a prescription but is no longer prescribed");
  constraint_offset_.clear();
  num_multipliers_ = 0;
  for (const auto& c : constraints_) {
    constraint_offset_.push_back(num_multipliers_);
    num_multipliers_ += c->num_equations();
    // A constraint built on an earlier mesh (a node since removed) refers to coordinates that
    // no longer exist or to non-finite values: refuse it here, not in the assembly.
    if (c->max_coordinate() >= num_coordinates())
      throw InvalidArgument("ale::Model::Finalize: constraint '" + c->name() + "' uses coordinate " +
                            std::to_string(c->max_coordinate()) + ", the model has " +
                            std::to_string(num_coordinates()) + " coordinates: was it built on a removed node?");
    Eigen::VectorXd ph(c->num_equations());
    Triplets jac;
    c->Evaluate(q_, 0.0, ph, &jac);
    for (const auto& tr : jac)
      if (tr.col() < 0 || tr.col() >= num_coordinates() || tr.row() < 0 || tr.row() >= c->num_equations())
        throw InvalidArgument("ale::Model::Finalize: constraint '" + c->name() + "' refers to coordinate " +
                              std::to_string(tr.col()) + " (row " + std::to_string(tr.row()) + "), the model has " +
                              std::to_string(num_coordinates()) + " coordinates: was it built on a removed node?");
  }
  for (auto& b : bodies_) {
    b->element_table.assign(b->mesh.num_elements(), nullptr);
    for (int e = 0; e < b->mesh.num_elements(); ++e) {
      const auto layers = b->mesh.element_layers(e);
      const int c1 = b->offset + b->mesh.layer_coordinate(layers[0]);
      const int c2 = b->offset + b->mesh.layer_coordinate(layers[1]);
      if (kind_[c1] == CoordinateKind::kFixed && kind_[c2] == CoordinateKind::kFixed) {
        const double c = q_[c2] - q_[c1];
        ThrowIfNot(c > 0.0, "ale::Model::Finalize", "element length", c, "must be positive");
        b->element_table[e] = b->TableFor(c);
      }
    }
    b->mass96.clear();
    b->element_mass96.assign(b->mesh.num_elements(), nullptr);
    for (int e = 0; e < b->mesh.num_elements(); ++e) {
      const FixedLengthTables* t = b->element_table[e];
      if (!t) continue;
      auto it = std::find_if(b->mass96.begin(), b->mass96.end(), [t](const auto& m) { return m.first == t; });
      if (it == b->mass96.end()) {
        Eigen::MatrixXd M = Eigen::MatrixXd::Zero(96, 96);
        for (int j = 0; j < 96; ++j)
          for (int i = j % 3; i < 96; i += 3) M(i, j) = t->compact_mass()(i / 3, j / 3);
        b->mass96.emplace_back(t, std::move(M));
        it = b->mass96.end() - 1;
      }
    }
    for (int e = 0; e < b->mesh.num_elements(); ++e) {
      const FixedLengthTables* t = b->element_table[e];
      if (!t) continue;
      for (const auto& m : b->mass96)
        if (m.first == t) b->element_mass96[e] = m.second.data();
    }
  }
  symmetric_ = true;
  for (const auto& b : bodies_) {
    if (b->options.element.stiffness_damping != 0.0) symmetric_ = false;
    for (const FixedLengthTables* t : b->element_table)
      if (!t) symmetric_ = false;  // ALE element: F^a and the h rows are not symmetric
  }
  for (const auto& l : loads_)
    if (!l->symmetric_tangent()) symmetric_ = false;
  BuildPattern();
  finalized_ = true;
  ++pattern_version_;
}

Eigen::VectorXd Model::GatherUnknowns(const Eigen::VectorXd& global) const {
  Eigen::VectorXd u(num_unknowns());
  for (int i = 0; i < num_unknowns(); ++i) u[i] = global[unknown_to_global_[i]];
  return u;
}

void Model::ScatterUnknowns(const Eigen::VectorXd& u, Eigen::VectorXd* global) const {
  for (int i = 0; i < num_unknowns(); ++i) (*global)[unknown_to_global_[i]] = u[i];
}

void Model::GetState(Eigen::VectorXd* q, Eigen::VectorXd* v, Eigen::VectorXd* a) const {
  *q = GatherUnknowns(q_);
  *v = GatherUnknowns(v_);
  *a = GatherUnknowns(a_);
}

void Model::SetState(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& a) {
  ApplyPrescriptions(t);
  ScatterUnknowns(q, &q_);
  ScatterUnknowns(v, &v_);
  ScatterUnknowns(a, &a_);
}

void Model::ApplyPrescriptions(double t) {
  for (const auto& [i, p] : prescriptions_) p(t, &q_[i], &v_[i], &a_[i]);
}

namespace {
// Index of entry (row, col) in the compressed matrix, or −1.
int Slot(const SparseMatrix& A, int row, int col) {
  const int* begin = A.innerIndexPtr() + A.outerIndexPtr()[col];
  const int* end = A.innerIndexPtr() + A.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(begin, end, row);
  return (it != end && *it == row) ? static_cast<int>(it - A.innerIndexPtr()) : -1;
}
// The 98 element values of a global vector.
Vec98 GatherElement(const std::array<int, 98>& dofs, int offset, const Eigen::VectorXd& x) {
  Vec98 r;
  for (int i = 0; i < 98; ++i) r[i] = x[offset + dofs[i]];
  return r;
}
void AddAt(SparseMatrix* A, int row, int col, double value) {
  const int s = Slot(*A, row, col);
  if (s < 0) throw ComputationError("ale::Model: internal error: entry outside the sparsity pattern");
  A->valuePtr()[s] += value;
}
}  // namespace

void Model::BuildPattern() {
  const int n = num_unknowns(), m = num_multipliers_;
  Triplets t;
  for (const auto& b : bodies_)
    for (int e = 0; e < b->mesh.num_elements(); ++e) {
      const auto dofs = b->mesh.element_coordinates(e);
      for (int i = 0; i < 98; ++i) {
        const int ui = global_to_unknown_[b->offset + dofs[i]];
        if (ui < 0) continue;
        for (int j = 0; j < 98; ++j) {
          const int uj = global_to_unknown_[b->offset + dofs[j]];
          if (uj >= 0) t.emplace_back(ui, uj, 0.0);
        }
      }
    }
  for (int k = 0; k < static_cast<int>(constraints_.size()); ++k) {
    Eigen::VectorXd phi(constraints_[k]->num_equations());
    Triplets jac, hess;
    constraints_[k]->Evaluate(q_, 0.0, phi, &jac);
    for (const auto& j : jac) {
      const int u = global_to_unknown_[j.col()];
      if (u < 0) continue;
      t.emplace_back(n + constraint_offset_[k] + j.row(), u, 0.0);
      t.emplace_back(u, n + constraint_offset_[k] + j.row(), 0.0);
    }
    constraints_[k]->AddMultiplierHessian(q_, Eigen::VectorXd::Ones(constraints_[k]->num_equations()), 1.0, &hess);
    for (const auto& h : hess) {
      const int ui = global_to_unknown_[h.row()], uj = global_to_unknown_[h.col()];
      if (ui >= 0 && uj >= 0) t.emplace_back(ui, uj, 0.0);
    }
  }
  for (const auto& l : loads_) {
    Eigen::VectorXd Q = Eigen::VectorXd::Zero(num_coordinates());
    Triplets dq;
    l->Add(q_, 1.0, &Q, &dq);
    for (const auto& d : dq) {
      const int ui = global_to_unknown_[d.row()], uj = global_to_unknown_[d.col()];
      if (ui >= 0 && uj >= 0) t.emplace_back(ui, uj, 0.0);
    }
  }
  // Diagonal entries always (multiplier rows included: keeps the pattern square and valid).
  for (int i = 0; i < n + m; ++i) t.emplace_back(i, i, 0.0);
  pattern_.resize(n + m, n + m);
  pattern_.setFromTriplets(t.begin(), t.end());
  pattern_.makeCompressed();
  // Greedy colouring of the elements: an element takes the lowest colour that no earlier
  // element sharing one of its coordinates has (a beam one element across: even/odd layers).
  colors_.clear();
  std::vector<std::vector<int>> colors_at(num_coordinates());  // colours already touching a coordinate
  int slot_index = 0;
  for (int bi = 0; bi < num_bodies(); ++bi) {
    const Body& b = *bodies_[bi];
    for (int e = 0; e < b.mesh.num_elements(); ++e, ++slot_index) {
      const auto dofs = b.mesh.element_coordinates(e);
      std::vector<char> used(colors_.size() + 1, 0);
      for (int i = 0; i < 98; ++i)
        for (int c : colors_at[b.offset + dofs[i]]) used[c] = 1;
      const int c = static_cast<int>(std::find(used.begin(), used.end(), 0) - used.begin());
      if (c == static_cast<int>(colors_.size())) colors_.emplace_back();
      colors_[c].push_back({bi, e, slot_index});
      for (int i = 0; i < 98; ++i) colors_at[b.offset + dofs[i]].push_back(c);
    }
  }
  // One thread takes the elements in an order of its own, for locality: every element comes
  // after the elements of lower colour it shares a coordinate with, and otherwise as early as
  // its index allows (Kahn's algorithm, lowest index first) — on a beam 0, 2, 1, 4, 3, ..., so
  // that a layer's entries are written twice in a row instead of once per colour sweep over the
  // whole matrix. Each entry of r and A still receives its contributions in colour order, as in
  // the colour groups the threads take: the result is the same bit for bit.
  {
    std::vector<ElementRef> refs(slot_index);
    std::vector<int> colour(slot_index);
    for (int c = 0; c < static_cast<int>(colors_.size()); ++c)
      for (const ElementRef& ref : colors_[c]) refs[ref.slot_index] = ref, colour[ref.slot_index] = c;
    std::vector<std::vector<int>> at(num_coordinates());  // elements touching a coordinate
    for (const ElementRef& ref : refs) {
      const Body& b = *bodies_[ref.body];
      for (int i : b.mesh.element_coordinates(ref.element)) at[b.offset + i].push_back(ref.slot_index);
    }
    std::vector<std::vector<int>> later(slot_index);  // conflicting elements of higher colour
    std::vector<int> waiting(slot_index, 0);           // conflicting elements of lower colour not yet taken
    for (const ElementRef& ref : refs) {
      const Body& b = *bodies_[ref.body];
      std::vector<int> nb;
      for (int i : b.mesh.element_coordinates(ref.element))
        for (int t : at[b.offset + i])
          if (t != ref.slot_index) nb.push_back(t);
      std::sort(nb.begin(), nb.end());
      nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
      for (int t : nb) {
        if (colour[t] < colour[ref.slot_index]) ++waiting[ref.slot_index];
        else later[ref.slot_index].push_back(t);
      }
    }
    serial_order_.clear();
    std::priority_queue<int, std::vector<int>, std::greater<int>> ready;
    for (int e = 0; e < slot_index; ++e)
      if (waiting[e] == 0) ready.push(e);
    while (!ready.empty()) {
      const int e = ready.top();
      ready.pop();
      serial_order_.push_back(refs[e]);
      for (int t : later[e])
        if (--waiting[t] == 0) ready.push(t);
    }
    if (static_cast<int>(serial_order_.size()) != slot_index)
      throw ComputationError("ale::Model: internal error: no element order consistent with the colours");
  }
  // The scatter runs of every element, in the order Evaluate takes them (colour groups in
  // order; inside a group the elements share no entry), so that the first writer of each entry
  // is known.
  element_runs_.assign(slot_index, {});
  std::vector<char> touched(pattern_.nonZeros(), 0);
  std::vector<int> slots(98 * 98);
  for (const auto& group : colors_)
    for (const ElementRef& ref : group) {
      const Body& b = *bodies_[ref.body];
      const auto dofs = b.mesh.element_coordinates(ref.element);
      const int ne = b.element_table[ref.element] ? 96 : 98;  // fixed-length path: nodal coordinates only
      for (int j = 0; j < ne; ++j) {
        const int uj = global_to_unknown_[b.offset + dofs[j]];
        for (int i = 0; i < ne; ++i) {
          const int ui = global_to_unknown_[b.offset + dofs[i]];
          slots[ne * j + i] = ui >= 0 && uj >= 0 ? Slot(pattern_, ui, uj) : -1;
        }
      }
      std::vector<ScatterRun>& runs = element_runs_[ref.slot_index];
      for (int j = 0; j < ne; ++j)
        for (int i = 0; i < ne; ++i) {
          const int sl = slots[ne * j + i];
          if (sl < 0) continue;
          const bool first = !touched[sl];
          touched[sl] = 1;
          ScatterRun* last = runs.empty() ? nullptr : &runs.back();
          if (last && last->col == j && last->row + last->len == i && last->slot + last->len == sl && last->first == first)
            ++last->len;
          else
            runs.push_back({sl, static_cast<short>(j), static_cast<short>(i), 1, first});
        }
      runs.shrink_to_fit();
    }
  zero_ranges_.clear();
  for (int p = 0; p < static_cast<int>(touched.size()); ++p)
    if (!touched[p]) {
      if (!zero_ranges_.empty() && zero_ranges_.back().second == p) ++zero_ranges_.back().second;
      else zero_ranges_.emplace_back(p, p + 1);
    }
  element_scale2_.assign(slot_index, 0.0);
  element_strain_.assign(slot_index, std::numeric_limits<double>::quiet_NaN());
  strain_cached_ = false;
}

bool Model::SetTangentIncrement(const Eigen::VectorXd* dq) {
  if (!dq) {
    mixed_tangent_ = false;
    return true;
  }
  ThrowIfNot(dq->size() == num_unknowns(), "ale::Model::SetTangentIncrement", "dq.size()", dq->size(),
             "must equal num_unknowns()");
  tangent_increment_ = Eigen::VectorXd::Zero(num_coordinates());
  ScatterUnknowns(*dq, &tangent_increment_);
  mixed_tangent_ = true;
  return true;
}

void Model::SetThreads(int threads) {
  ThrowIfNot(threads >= 1 && threads <= 256, "ale::Model::SetThreads", "threads", threads, "must be in 1..256");
  threads_ = threads;
}

void Model::Evaluate(double t, const Eigen::VectorXd& qu, const Eigen::VectorXd& vu, const Eigen::VectorXd& au,
                     const Eigen::VectorXd& lambda, double cM, double cC, double cK, Eigen::VectorXd* r,
                     Eigen::VectorXd* phi, SparseMatrix* A, double* force_scale) {
  if (!finalized_) throw InvalidArgument("ale::Model::Evaluate: call Finalize() after changing the model");
  ApplyPrescriptions(t);
  ScatterUnknowns(qu, &q_);
  ScatterUnknowns(vu, &v_);
  ScatterUnknowns(au, &a_);
  const int N = num_coordinates(), n = num_unknowns();
  residual_.setZero(N);
  strain_cached_ = false;
  Eigen::VectorXd& R = residual_;
  double scale2 = 0.0;
  if (A) {
    if (A->rows() != pattern_.rows() || A->nonZeros() != pattern_.nonZeros()) *A = pattern_;
    // Entries no element writes are zeroed; the others are set by their first writer (runs).
    for (const auto& [p0, p1] : zero_ranges_) std::fill(A->valuePtr() + p0, A->valuePtr() + p1, 0.0);
  }
  // One element's residual rows and matrix entries, written straight into R and A (elements
  // of one colour group share no coordinate, so a group can run in parallel without races).
  double* const val = A ? A->valuePtr() : nullptr;
  // val[slots] (+)= K over the runs of an element matrix with leading dimension ld. (The caller
  // scales K first: a fused c·K + val would be contracted to an FMA, another rounding.)
  const auto scatter = [val](const std::vector<ScatterRun>& runs, const double* K, int ld) {
    for (const ScatterRun& r : runs) {
      const double* src = K + ld * r.col + r.row;
      double* dst = val + r.slot;
      const int len = r.len;
      if (r.first)
        for (int k = 0; k < len; ++k) dst[k] = 0.0 + src[k];
      else
        for (int k = 0; k < len; ++k) dst[k] += src[k];
    }
  };
  const auto evaluate_element = [&](const ElementRef& ref) {
    Body& b = *bodies_[ref.body];
    const int e = ref.element;
    const double alpha = b.options.mass_damping;
    const auto dofs = b.mesh.element_coordinates(e);
    const Vec98 q = GatherElement(dofs, b.offset, q_), v = GatherElement(dofs, b.offset, v_),
                acc = GatherElement(dofs, b.offset, a_);
    const std::vector<ScatterRun>& runs = element_runs_[ref.slot_index];
    if (const FixedLengthTables* tab = b.element_table[e]) {
      // Conventional ANCF: constant M = M_c ⊗ I3, no ALE terms (notes §4).
      const Mat3x32 ee = NodalVectors(q), ve = NodalVectors(v), ae = NodalVectors(acc);
      Vec96 f;
      Mat96 K, Rv;
      const bool damped = b.options.element.stiffness_damping > 0.0;
      if (A) {
        Mat3x32 de;
        if (mixed_tangent_) de = NodalVectors(GatherElement(dofs, b.offset, tangent_increment_));
        b.element.CalcElasticForceAndTangent(*tab, ee, &ve, &f, &K, damped ? &Rv : nullptr,
                                             mixed_tangent_ ? &de : nullptr);
      } else {
        // the energy with the force only without damping (with it the kernel would form the
        // elastic Gram matrix and stress apart, on every residual: CalcEnergies does that instead)
        double& U = element_strain_[ref.slot_index];
        U = std::numeric_limits<double>::quiet_NaN();
        b.element.CalcElasticForce(*tab, ee, &ve, &f, damped ? nullptr : &U);
      }
      const Mat32& Mc = tab->compact_mass();
      const Mat3x32 mv = ae + alpha * ve;
      Mat3x32 inertia;
      // Statics (a = v = +0): the product would be +0 in every entry (each has the term
      // +0·M_c(A,A) and M_c(A,A) > 0, and a sum holding a +0 is +0), so it is not formed.
      if (std::all_of(mv.data(), mv.data() + 96, [](double x) { return x == 0.0 && !std::signbit(x); }))
        inertia.setZero();
      else
        inertia = TimesCompactMass(mv, Mc);
      Mat3x32 grav = (load_factor_ * gravity_) * tab->mass_moment().transpose();
      const Eigen::Map<const Vec96> fin(inertia.data()), fg(grav.data());
      const Vec96 re = fin + f - fg;
      element_scale2_[ref.slot_index] = f.squaredNorm() + fg.squaredNorm() + fin.squaredNorm();
      for (int i = 0; i < 96; ++i) R[b.offset + dofs[i]] += re[i];
      if (A) {
        const double cm = cM + cC * alpha;
        // Every entry: (its value) + cK·K_ij (or the damped cK·K_ij + cC·R_ij), then + cm·M_ij
        // for the rows of column j's component (M_c ⊗ I3).
        if (damped) K = cK * K + cC * Rv;
        else K *= cK;
        if (cm == 0.0) {
          scatter(runs, K.data(), 96);  // + 0·M leaves every entry as it is
        } else {
          // The mass rows of column j are those of its component (M_c ⊗ I3, expanded once per
          // table); the other rows add cm·0, which leaves them as they are.
          const double* M96 = b.element_mass96[e];
          for (const ScatterRun& r : runs) {
            const double* src = K.data() + 96 * r.col + r.row;
            const double* mj = M96 + 96 * r.col + r.row;
            double* dst = val + r.slot;
            const int len = r.len;
            if (r.first) {
              for (int k = 0; k < len; ++k) {
                double x = 0.0 + src[k];
                x += cm * mj[k];
                dst[k] = x;
              }
            } else {
              for (int k = 0; k < len; ++k) {
                double x = dst[k] + src[k];
                x += cm * mj[k];
                dst[k] = x;
              }
            }
          }
        }
      }
      return false;
    }
    const InertiaTables it = b.element.CalcInertiaTables(q[kH2] - q[kH1]);
    Mat98 M, K, dMa, dMv, dFa, dFad, dQ;
    Vec98 fe, Fa, Q;
    b.element.CalcMassMatrix(it, q, &M);
    b.element.CalcAleElasticForce(q, &fe, A ? &K : nullptr);
    b.element.CalcInertialForce(it, q, v, &Fa, A ? &dFa : nullptr, A ? &dFad : nullptr);
    b.element.CalcGravityForce(it, q, load_factor_ * gravity_, &Q, A ? &dQ : nullptr);
    const Vec98 fin = M * (acc + alpha * v);
    const Vec98 re = fin + fe + Fa - Q;
    element_scale2_[ref.slot_index] = fe.squaredNorm() + Q.squaredNorm() + fin.squaredNorm() + Fa.squaredNorm();
    for (int i = 0; i < 98; ++i) R[b.offset + dofs[i]] += re[i];
    if (A) {
      b.element.CalcMassTimesVectorJacobian(it, q, acc, &dMa);
      if (alpha != 0.0) {
        b.element.CalcMassTimesVectorJacobian(it, q, v, &dMv);
      } else {
        dMv.setZero();
      }
      const Mat98 J = cM * M + cC * (dFad + alpha * M) + cK * (dMa + K + dFa + alpha * dMv - dQ);
      scatter(runs, J.data(), 98);
    }
    return true;
  };
  last_ale_elements_ = 0;
  if (threads_ <= 1) {
    for (const ElementRef& ref : serial_order_) last_ale_elements_ += evaluate_element(ref) ? 1 : 0;
  } else {
    for (const auto& group : colors_) {
      const int count = static_cast<int>(group.size());
      int ale = 0;
      if (threads_ > 1 && count > 1) {
        std::exception_ptr failure;
#pragma omp parallel for num_threads(threads_) schedule(dynamic) reduction(+ : ale)
        for (int k = 0; k < count; ++k) {
          try {
            ale += evaluate_element(group[k]) ? 1 : 0;
          } catch (...) {
#pragma omp critical(ale_model_evaluate_failure)
            if (!failure) failure = std::current_exception();
          }
        }
        if (failure) std::rethrow_exception(failure);
      } else {
        for (int k = 0; k < count; ++k) ale += evaluate_element(group[k]) ? 1 : 0;
      }
      last_ale_elements_ += ale;
    }
  }
  for (double s2 : element_scale2_) scale2 += s2;  // element order: independent of the threads
  // External loads.
  {
    load_.setZero(N);
    Eigen::VectorXd& Q = load_;
    Triplets dq;
    for (const auto& l : loads_) l->Add(q_, load_factor_, &Q, A ? &dq : nullptr);
    R -= Q;
    scale2 += Q.squaredNorm();
    if (A)
      for (const auto& d : dq) {
        const int ui = global_to_unknown_[d.row()], uj = global_to_unknown_[d.col()];
        if (ui >= 0 && uj >= 0) AddAt(A, ui, uj, -cK * d.value());
      }
  }
  // Constraints: Φ, Φ_qᵀ λ, and the blocks of the iteration matrix.
  if (phi) phi->resize(num_multipliers_);
  for (int k = 0; k < static_cast<int>(constraints_.size()); ++k) {
    const int ne = constraints_[k]->num_equations(), off = constraint_offset_[k];
    Eigen::VectorXd ph(ne);
    Triplets jac, hess;
    constraints_[k]->Evaluate(q_, t, ph, &jac);
    if (phi) phi->segment(off, ne) = ph;
    for (const auto& j : jac) {
      R[j.col()] += j.value() * lambda[off + j.row()];
      const int u = global_to_unknown_[j.col()];
      if (A && u >= 0) {
        AddAt(A, n + off + j.row(), u, j.value());
        AddAt(A, u, n + off + j.row(), j.value());
      }
    }
    if (A) {
      constraints_[k]->AddMultiplierHessian(q_, lambda.segment(off, ne), cK, &hess);
      for (const auto& h : hess) {
        const int ui = global_to_unknown_[h.row()], uj = global_to_unknown_[h.col()];
        if (ui >= 0 && uj >= 0) AddAt(A, ui, uj, h.value());
      }
    }
  }
  if (r) {
    r->resize(n);
    for (int i = 0; i < n; ++i) (*r)[i] = R[unknown_to_global_[i]];
  }
  if (!A) {  // every fixed-length element's energy came with its force (or is NaN)
    strain_q_ = q_;
    strain_cached_ = true;
  }
  if (force_scale) {
    // Floor at the round-off level of the elastic forces: residual noise of ~1e-12·E·A was
    // measured on unloaded beams, so with residual_tol = 1e-8 a floor of 1e-4·E·A keeps the
    // relative test meaningful for tiny loads (it then asks for strain-level accuracy 1e-12).
    double floor = 0.0;
    for (const auto& b : bodies_) floor += 1e-4 * b->options.material.E * b->mesh.spec().width * b->mesh.spec().height;
    *force_scale = std::sqrt(scale2 + floor * floor);
  }
}

Eigen::VectorXd Model::ConstraintErrors(double t) const {
  Eigen::VectorXd phi(num_multipliers_);
  for (int k = 0; k < static_cast<int>(constraints_.size()); ++k) {
    Eigen::VectorXd ph(constraints_[k]->num_equations());
    constraints_[k]->Evaluate(q_, t, ph, nullptr);
    phi.segment(constraint_offset_[k], ph.size()) = ph;
  }
  return phi;
}

int Model::FindElement(int body, double h, double* zeta) const {
  const Body& b = *bodies_.at(body);
  const int nl = b.mesh.num_layers();
  const auto H = [&](int l) { return q_[b.offset + b.mesh.layer_coordinate(l)]; };
  ThrowIfNot(h >= H(0) - 1e-12 && h <= H(nl - 1) + 1e-12, "ale::Model::Position", "h", h,
             "lies outside the body's current material domain");
  int iz = 0;
  while (iz < nl - 2 && h > H(iz + 1)) ++iz;
  *zeta = (2.0 * h - H(iz) - H(iz + 1)) / (H(iz + 1) - H(iz));
  return iz;
}

namespace {
struct PointEval {
  std::array<int, 98> dofs;
  MaterialPointShape shape;
};
}  // namespace

static PointEval EvalPoint(const BoxMesh& mesh, const Eigen::VectorXd& q, int offset, const Vec3& X, int iz) {
  int ix, iy;
  double xi, eta;
  mesh.LocateInSection(X[0], X[1], &ix, &iy, &xi, &eta);
  PointEval p;
  const int e = mesh.element(ix, iy, iz);
  p.dofs = mesh.element_coordinates(e);
  const double h1 = q[offset + p.dofs[96]], h2 = q[offset + p.dofs[97]];
  const double a = mesh.element_a(), b = mesh.element_b();
  p.shape = EvaluateShape(a, b, h1, h2, 0.5 * (xi + 1.0) * a, 0.5 * (eta + 1.0) * b, X[2]);
  return p;
}

Vec3 Model::Position(int body, const Vec3& X) const {
  Vec3 r;
  Interpolate(body, X, q_, false, &r, nullptr);
  return r;
}

Mat3 Model::Gradient(int body, const Vec3& X) const {
  Mat3 F;
  Interpolate(body, X, q_, false, nullptr, &F);
  return F;
}

Vec3 Model::Velocity(int body, const Vec3& X) const {
  Vec3 rd;
  Interpolate(body, X, v_, true, &rd, nullptr);
  return rd;
}

void Model::Interpolate(int body, const Vec3& X, const Eigen::VectorXd& field, bool material_rate, Vec3* value,
                        Mat3* gradient) const {
  double zeta;
  const int iz = FindElement(body, X[2], &zeta);
  const Body& b = *bodies_[body];
  const PointEval p = EvalPoint(b.mesh, q_, b.offset, X, iz);
  Vec3 r = Vec3::Zero();
  Mat3 G = Mat3::Zero();
  const double hd[2] = {material_rate ? v_[b.offset + p.dofs[96]] : 0.0, material_rate ? v_[b.offset + p.dofs[97]] : 0.0};
  for (int A = 0; A < 32; ++A) {
    const int i = b.offset + p.dofs[3 * A];
    const Vec3 fA(field[i], field[i + 1], field[i + 2]), eA(q_[i], q_[i + 1], q_[i + 2]);
    r += p.shape.S[A] * fA + (hd[0] * p.shape.S_h[0][A] + hd[1] * p.shape.S_h[1][A]) * eA;
    G += fA * p.shape.D.row(A) + eA * (hd[0] * p.shape.D_h[0].row(A) + hd[1] * p.shape.D_h[1].row(A));
  }
  if (value) *value = r;
  if (gradient) *gradient = G;
}

Energies Model::CalcEnergies() const {
  // The per-element tables (fast path or ALE) exist only after Finalize().
  if (!finalized_) throw InvalidArgument("ale::Model::CalcEnergies: call Finalize() after changing the model");
  Energies en;
  // The elements' strain energies of the last residual, if it was evaluated at these coordinates.
  const bool cached = strain_cached_ && strain_q_.size() == q_.size() && (strain_q_.array() == q_.array()).all();
  int slot = 0;
  for (const auto& bp : bodies_) {
    const Body& b = *bp;
    for (int e = 0; e < b.mesh.num_elements(); ++e, ++slot) {
      const auto dofs = b.mesh.element_coordinates(e);
      const Vec98 q = GatherElement(dofs, b.offset, q_), v = GatherElement(dofs, b.offset, v_);
      if (const FixedLengthTables* tab = b.element_table[e]) {
        const Mat3x32 ee = NodalVectors(q), ve = NodalVectors(v);
        en.kinetic += 0.5 * TimesCompactMass(ve, tab->compact_mass()).cwiseProduct(ve).sum();
        const double U = cached ? element_strain_[slot] : std::numeric_limits<double>::quiet_NaN();
        en.strain += std::isnan(U) ? b.element.CalcStrainEnergy(*tab, ee) : U;
        en.gravity -= gravity_.dot(ee * tab->mass_moment());
      } else {
        const InertiaTables it = b.element.CalcInertiaTables(q[kH2] - q[kH1]);
        en.kinetic += b.element.CalcKineticEnergy(it, q, v);
        en.strain += b.element.CalcAleStrainEnergy(q);
        en.gravity += b.element.CalcGravityPotential(it, q, gravity_);
      }
    }
  }
  for (const auto& l : loads_) en.loads += l->Potential(q_, load_factor_);
  return en;
}

double Model::CalcDampingPower() const {
  if (!finalized_) throw InvalidArgument("ale::Model::CalcDampingPower: call Finalize() after changing the model");
  double P = 0.0;
  for (const auto& bp : bodies_) {
    const Body& b = *bp;
    const double alpha = b.options.mass_damping, beta = b.options.element.stiffness_damping;
    if (alpha == 0.0 && beta == 0.0) continue;
    for (int e = 0; e < b.mesh.num_elements(); ++e) {
      const auto dofs = b.mesh.element_coordinates(e);
      const Vec98 q = GatherElement(dofs, b.offset, q_), v = GatherElement(dofs, b.offset, v_);
      if (const FixedLengthTables* tab = b.element_table[e]) {
        const Mat3x32 ee = NodalVectors(q), ve = NodalVectors(v);
        if (alpha != 0.0) P += alpha * TimesCompactMass(ve, tab->compact_mass()).cwiseProduct(ve).sum();
        if (beta != 0.0) {
          Vec96 fd, f0;
          b.element.CalcElasticForce(*tab, ee, &ve, &fd);
          b.element.CalcElasticForce(*tab, ee, nullptr, &f0);
          P += (fd - f0).dot(Eigen::Map<const Vec96>(ve.data()));
        }
      } else if (alpha != 0.0) {
        const InertiaTables it = b.element.CalcInertiaTables(q[kH2] - q[kH1]);
        P += 2.0 * alpha * b.element.CalcKineticEnergy(it, q, v);
      }
    }
  }
  return P;
}

double Model::BodyMass(int body) const {
  const Body& b = *bodies_.at(body);
  double m = 0.0;
  for (int e = 0; e < b.mesh.num_elements(); ++e) {
    const auto layers = b.mesh.element_layers(e);
    const double c = q_[b.offset + b.mesh.layer_coordinate(layers[1])] - q_[b.offset + b.mesh.layer_coordinate(layers[0])];
    m += b.options.material.rho * b.mesh.element_a() * b.mesh.element_b() * c;
  }
  return m;
}

}  // namespace ale
