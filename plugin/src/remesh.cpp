#include "ale/remesh.hpp"

#include <string>

#include <Eigen/LU>

#include "ale/errors.hpp"

namespace ale {

TransferHistory TransferBodyState(const Model& from, const TransferHistory& fh, int body,
                                  const std::vector<int>& layer_source, Model* to) {
  const char* where = "ale::TransferBodyState";
  ThrowIfNot(to != nullptr, where, "to", 0, "is null");
  ThrowIfNot(body >= 0 && body < from.num_bodies() && body < to->num_bodies(), where, "body", body,
             "is not a body of both models");
  const BoxMesh& om = from.mesh(body);
  const BoxMesh& nm = to->mesh(body);
  ThrowIfNot(om.nx() == nm.nx() && om.ny() == nm.ny(), where, "nx/ny", nm.nx(), "differ between the meshes");
  ThrowIfNot(std::abs(om.spec().width - nm.spec().width) <= 1e-12 * om.spec().width &&
                 std::abs(om.spec().height - nm.spec().height) <= 1e-12 * om.spec().height,
             where, "width", nm.spec().width, "or height differ between the meshes");
  ThrowIfNot(static_cast<int>(layer_source.size()) == nm.num_layers(), where, "layer_source.size()",
             static_cast<double>(layer_source.size()), "must equal the new mesh's number of layers");
  ThrowIfNot(fh.qdd.size() == from.num_coordinates() && fh.a_pseudo.size() == from.num_coordinates(), where,
             "history size", static_cast<double>(fh.qdd.size()), "must equal the old model's number of coordinates");
  const Eigen::VectorXd &q_old = from.q(), &v_old = from.v();
  Eigen::VectorXd q = to->q(), v = to->v();
  TransferHistory th;
  th.qdd = to->a();
  th.a_pseudo = Eigen::VectorXd::Zero(to->num_coordinates());
  const int oo = from.body_offset(body), no = to->body_offset(body);
  for (int l = 0; l < nm.num_layers(); ++l) {
    const int src = layer_source[l];
    ThrowIfNot(src >= -1 && src < om.num_layers(), where, "layer_source", src, "is not a layer of the old mesh");
    const int lc = no + nm.layer_coordinate(l);
    if (src >= 0) {
      const int oc = oo + om.layer_coordinate(src);
      q[lc] = q_old[oc];
      v[lc] = v_old[oc];
      th.qdd[lc] = fh.qdd[oc];
      th.a_pseudo[lc] = fh.a_pseudo[oc];
    } else {
      v[lc] = 0.0;
      th.qdd[lc] = 0.0;
    }
    const double h = q[lc];
    for (int iy = 0; iy <= nm.ny(); ++iy)
      for (int ix = 0; ix <= nm.nx(); ++ix) {
        const int n = nm.node(ix, iy, l);
        const int nc = no + nm.node_coordinate(n, 0);
        if (src >= 0) {
          const int oc = oo + om.node_coordinate(om.node(ix, iy, src), 0);
          q.segment<12>(nc) = q_old.segment<12>(oc);
          v.segment<12>(nc) = v_old.segment<12>(oc);
          th.qdd.segment<12>(nc) = fh.qdd.segment<12>(oc);
          th.a_pseudo.segment<12>(nc) = fh.a_pseudo.segment<12>(oc);
          continue;
        }
        const Vec3 X(ix * nm.element_a(), iy * nm.element_b(), h);
        Vec3 val;
        Mat3 grad;
        const auto put = [&](Eigen::VectorXd* dst) {
          dst->segment<3>(nc) = val;
          for (int c = 0; c < 3; ++c) dst->segment<3>(nc + 3 + 3 * c) = grad.col(c);
        };
        from.Interpolate(body, X, q_old, false, &val, &grad);
        put(&q);
        from.Interpolate(body, X, v_old, true, &val, &grad);  // material velocity: the node is at rest in h
        put(&v);
        from.Interpolate(body, X, fh.qdd, false, &val, &grad);
        put(&th.qdd);
        from.Interpolate(body, X, fh.a_pseudo, false, &val, &grad);
        put(&th.a_pseudo);
      }
  }
  for (int b = 0; b < to->num_bodies(); ++b) {
    if (b == body || b >= from.num_bodies()) continue;
    const int n = to->mesh(b).num_coordinates();
    if (from.mesh(b).num_coordinates() != n) continue;
    q.segment(to->body_offset(b), n) = q_old.segment(from.body_offset(b), n);
    v.segment(to->body_offset(b), n) = v_old.segment(from.body_offset(b), n);
    th.qdd.segment(to->body_offset(b), n) = fh.qdd.segment(from.body_offset(b), n);
    th.a_pseudo.segment(to->body_offset(b), n) = fh.a_pseudo.segment(from.body_offset(b), n);
  }
  to->upd_q() = q;
  to->upd_v() = v;
  to->upd_a() = th.qdd;
  return th;
}

int RelaxCoordinates(Model* model, double t, const std::vector<int>& coords, int max_iterations) {
  ThrowIfNot(model != nullptr, "ale::RelaxCoordinates", "model", 0, "is null");
  Model& m = *model;
  if (!m.finalized()) m.Finalize();
  std::vector<int> g2u(m.num_coordinates(), -1);
  for (int i = 0; i < m.num_unknowns(); ++i) g2u[m.unknown_to_global()[i]] = i;
  std::vector<int> sel;
  for (int c : coords) {
    ThrowIfNot(c >= 0 && c < m.num_coordinates() && g2u[c] >= 0, "ale::RelaxCoordinates", "coordinate", c,
               "is not a free coordinate of the model");
    sel.push_back(g2u[c]);
  }
  Eigen::VectorXd q, v, a;
  m.GetState(&q, &v, &a);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(q.size()), lam = Eigen::VectorXd::Zero(m.num_multipliers());
  const int ns = static_cast<int>(sel.size());
  int it = 0;
  for (; it < max_iterations && ns > 0; ++it) {
    Eigen::VectorXd r, phi;
    SparseMatrix A;
    m.Evaluate(t, q, zero, zero, lam, 0.0, 0.0, 1.0, &r, &phi, &A, nullptr);
    Eigen::MatrixXd K(ns, ns);
    Eigen::VectorXd b(ns);
    for (int i = 0; i < ns; ++i) {
      b[i] = -r[sel[i]];
      for (int j = 0; j < ns; ++j) K(i, j) = A.coeff(sel[i], sel[j]);
    }
    const Eigen::VectorXd d = K.lu().solve(b);
    if (!d.allFinite()) break;
    for (int i = 0; i < ns; ++i) q[sel[i]] += d[i];
    if (d.lpNorm<Eigen::Infinity>() < 1e-14) {
      ++it;
      break;
    }
  }
  m.SetState(t, q, v, a);
  return it;
}

}  // namespace ale
