// Model::RemeshBody: a body's node layers changed in place (boundary-element insertion and
// removal, seed §3, Fig. 2), and every part of the model renumbered to follow.
//
// Global layout (model.hpp): body 0's coordinates, body 1's, ..., then the extra coordinates.
// Inside a body: 12 per node (layer by layer), then one material coordinate per layer. A
// changed body therefore moves every later coordinate by the change of its size, and its own
// surviving coordinates to their new node and layer numbers. The map old -> new is applied to
// the state, the kinds, the prescriptions, the constraints and the loads.
#include <algorithm>
#include <string>

#include "ale/errors.hpp"
#include "ale/model.hpp"
#include "model_body.hpp"

namespace ale {

bool Constraint::CanRemapCoordinates(const std::vector<int>& old_to_new) const {
  const int m = max_coordinate();
  bool same = m >= 0 && m < static_cast<int>(old_to_new.size());
  for (int i = 0; same && i <= m; ++i) same = old_to_new[i] == i;
  return same;
}

std::vector<int> Model::RemeshBody(int body, const std::vector<double>& layer_h, const std::vector<int>& layer_source,
                                   Eigen::VectorXd* qdd, Eigen::VectorXd* a_pseudo) {
  const char* where = "ale::Model::RemeshBody";
  ThrowIfNot(body >= 0 && body < num_bodies(), where, "body", body, "is not a body of the model");
  const Body& ob = *bodies_[body];
  const BoxMesh& om = ob.mesh;
  const int nl = static_cast<int>(layer_h.size());
  ThrowIfNot(nl >= 2, where, "layer_h.size()", nl, "must be at least 2 (one element)");
  ThrowIfNot(static_cast<int>(layer_source.size()) == nl, where, "layer_source.size()",
             static_cast<double>(layer_source.size()), "must equal layer_h.size()");
  const int N = num_coordinates();
  if (qdd) ThrowIfNot(qdd->size() == N, where, "qdd.size()", qdd->size(), "must equal num_coordinates()");
  if (a_pseudo) ThrowIfNot(a_pseudo->size() == N, where, "a_pseudo.size()", a_pseudo->size(), "must equal num_coordinates()");
  // The new layers' material coordinates: a continued layer keeps its current value.
  std::vector<double> h(nl);
  int last_src = -1;
  for (int l = 0; l < nl; ++l) {
    const int src = layer_source[l];
    ThrowIfNot(src >= -1 && src < om.num_layers(), where, "layer_source", src, "is not a layer of the body (or -1)");
    if (src >= 0) {
      ThrowIfNot(src > last_src, where, "layer_source", src, "must keep the surviving layers in their order");
      last_src = src;
      h[l] = q_[ob.offset + om.layer_coordinate(src)];
    } else {
      ThrowIfNotFinite(where, "layer_h", layer_h[l]);
      h[l] = layer_h[l];
    }
    if (l > 0) ThrowIfNot(h[l] > h[l - 1], where, "layer material coordinate", h[l], "must increase along the body");
  }
  BoxMeshSpec spec = om.spec();
  spec.layer_h = h;
  spec.h0 = h.front();
  spec.length = h.back() - h.front();
  spec.elements = nl - 1;
  auto nb = std::make_unique<Body>(spec, ob.options);
  const BoxMesh& nm = nb->mesh;

  // old -> new numbering
  const int o = ob.offset, n_old = om.num_coordinates(), n_new = nm.num_coordinates(), delta = n_new - n_old;
  std::vector<int> map(N, -1);
  for (int i = 0; i < o; ++i) map[i] = i;
  for (int i = o + n_old; i < N; ++i) map[i] = i + delta;
  for (int l = 0; l < nl; ++l) {
    const int src = layer_source[l];
    if (src < 0) continue;
    map[o + om.layer_coordinate(src)] = o + nm.layer_coordinate(l);
    for (int iy = 0; iy <= nm.ny(); ++iy)
      for (int ix = 0; ix <= nm.nx(); ++ix)
        for (int k = 0; k < 12; ++k)
          map[o + om.node_coordinate(om.node(ix, iy, src), k)] = o + nm.node_coordinate(nm.node(ix, iy, l), k);
  }
  for (const auto& [i, p] : prescriptions_)
    ThrowIfNot(map[i] >= 0, where, "prescribed coordinate", i, "would be removed: a prescribed layer must survive");
  for (const auto& c : constraints_)
    if (!c->CanRemapCoordinates(map))
      throw InvalidArgument(std::string(where) + ": constraint '" + c->name() +
                            "' uses coordinates that the remesh renumbers or removes and cannot follow (it does not "
                            "override RemapCoordinates, or holds a removed node)");
  for (const auto& l : loads_)
    ThrowIfNot(l->CanRemapCoordinates(map), where, "load", 0, "cannot follow the renumbering of the remesh");

  // The new state: mapped coordinates copied, new layers from the current field.
  const int M = N + delta;
  Eigen::VectorXd q(M), v(M), a(M), qdd_new, ap_new;
  if (qdd) qdd_new = Eigen::VectorXd::Zero(M);
  if (a_pseudo) ap_new = Eigen::VectorXd::Zero(M);
  std::vector<CoordinateKind> kind(M, CoordinateKind::kFree);
  for (int i = 0; i < N; ++i) {
    const int j = map[i];
    if (j < 0) continue;
    q[j] = q_[i];
    v[j] = v_[i];
    a[j] = a_[i];
    kind[j] = kind_[i];
    if (qdd) qdd_new[j] = (*qdd)[i];
    if (a_pseudo) ap_new[j] = (*a_pseudo)[i];
  }
  for (int l = 0; l < nl; ++l) {
    if (layer_source[l] >= 0) continue;
    const int lc = o + nm.layer_coordinate(l);
    q[lc] = h[l];
    v[lc] = a[lc] = 0.0;
    kind[lc] = CoordinateKind::kFixed;  // a material layer
    for (int iy = 0; iy <= nm.ny(); ++iy)
      for (int ix = 0; ix <= nm.nx(); ++ix) {
        const int nc = o + nm.node_coordinate(nm.node(ix, iy, l), 0);
        const Vec3 X(ix * nm.element_a(), iy * nm.element_b(), h[l]);
        Vec3 val;
        Mat3 grad;
        const auto put = [&](Eigen::VectorXd* dst) {
          dst->segment<3>(nc) = val;
          for (int c = 0; c < 3; ++c) dst->segment<3>(nc + 3 + 3 * c) = grad.col(c);
        };
        Interpolate(body, X, q_, false, &val, &grad);
        put(&q);
        Interpolate(body, X, v_, true, &val, &grad);  // the material velocity: the node is at rest in h
        put(&v);
        Interpolate(body, X, a_, false, &val, &grad);
        put(&a);
        if (qdd) {
          Interpolate(body, X, *qdd, false, &val, &grad);
          put(&qdd_new);
        }
        if (a_pseudo) {
          Interpolate(body, X, *a_pseudo, false, &val, &grad);
          put(&ap_new);
        }
      }
  }

  // Everything that holds global indices follows; then the body is replaced.
  for (auto& [i, p] : prescriptions_) i = map[i];
  for (auto& c : constraints_) c->RemapCoordinates(map);
  for (auto& l : loads_) l->RemapCoordinates(map);
  nb->offset = o;
  nb->tables = std::move(bodies_[body]->tables);  // per-length tables stay valid
  bodies_[body] = std::move(nb);
  for (int b = body + 1; b < num_bodies(); ++b) bodies_[b]->offset += delta;
  q_ = std::move(q);
  v_ = std::move(v);
  a_ = std::move(a);
  kind_ = std::move(kind);
  if (qdd) *qdd = std::move(qdd_new);
  if (a_pseudo) *a_pseudo = std::move(ap_new);
  if (tangent_increment_.size() == N) tangent_increment_ = Eigen::VectorXd::Zero(M);
  finalized_ = false;
  Finalize();
  return map;
}

}  // namespace ale
