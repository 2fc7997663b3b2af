// Surface, edge and volume sampling of a model's body (see surface_sampling.hpp).
#include "ale/surface_sampling.hpp"

#include <cmath>
#include <string>

#include <Eigen/Dense>

#include "ale/errors.hpp"
#include "ale/model.hpp"

namespace ale {

const char* SampleFieldName(SampleField f) {
  switch (f) {
    case SampleField::kVonMises: return "von_mises";
    case SampleField::kAxialStrain: return "axial_strain";
    case SampleField::kDisplacement: return "displacement";
  }
  return "?";
}

const char* SampleFieldUnit(SampleField f) {
  switch (f) {
    case SampleField::kVonMises: return "Pa";
    case SampleField::kAxialStrain: return "-";
    case SampleField::kDisplacement: return "m";
  }
  return "?";
}

SampleField ParseSampleField(const std::string& name) {
  for (int k = 0; k < kNumSampleFields; ++k)
    if (name == SampleFieldName(static_cast<SampleField>(k))) return static_cast<SampleField>(k);
  throw InvalidArgument("ale::ParseSampleField: field '" + name +
                        "' is not one of von_mises, axial_strain, displacement");
}

void SamplingOptions::Validate() const {
  ThrowIfNot(face_resolution >= 1 && face_resolution <= 200, "ale::SamplingOptions", "face_resolution",
             face_resolution, "must lie in 1..200");
  ThrowIfNot(volume_resolution >= 0 && volume_resolution <= 50, "ale::SamplingOptions", "volume_resolution",
             volume_resolution, "must lie in 0..50");
}

std::array<double, kNumSampleFields> CalcSampleFields(const Mat3& G, const Vec3& u, double lambda, double mu) {
  ElasticLaw law;
  law.lambda = lambda;
  law.mu = mu;
  return CalcSampleFields(G, u, law);
}

std::array<double, kNumSampleFields> CalcSampleFields(const Mat3& G, const Vec3& u, const ElasticLaw& law) {
  // G = ∂r/∂(x,y,h); the reference placement is a rotation, so FᵀF = GᵀG in the material frame.
  const Mat3 E = 0.5 * (G.transpose() * G - Mat3::Identity());
  Mat3 S = 2.0 * law.mu * E;
  if (law.decoupled) {  // Locking::kDecoupled (material.hpp)
    const double trt = E(0, 0) + E(1, 1);
    S(0, 0) += law.lambda_t * trt;
    S(1, 1) += law.lambda_t * trt;
    S(2, 2) += law.kappa_h * E(2, 2);
  } else {
    S = law.lambda * E.trace() * Mat3::Identity() + 2.0 * law.mu * E;
  }
  const Mat3 sigma = G * S * G.transpose() / G.determinant();
  const double d01 = sigma(0, 0) - sigma(1, 1), d12 = sigma(1, 1) - sigma(2, 2), d20 = sigma(2, 2) - sigma(0, 0);
  const double vm = std::sqrt(0.5 * (d01 * d01 + d12 * d12 + d20 * d20) +
                              3.0 * (sigma(0, 1) * sigma(0, 1) + sigma(1, 2) * sigma(1, 2) + sigma(0, 2) * sigma(0, 2)));
  return {vm, E(2, 2), u.norm()};
}

namespace {

struct Sampler {
  const Model& m;
  int body;
  const BoxMesh& mesh;
  Placement ref;
  ElasticLaw law;

  // Element box in material coordinates, current layer h.
  void ElementBox(int ix, int iy, int iz, Vec3* lo, Vec3* hi) const {
    const double h1 = m.q()[m.body_offset(body) + mesh.layer_coordinate(iz)];
    const double h2 = m.q()[m.body_offset(body) + mesh.layer_coordinate(iz + 1)];
    *lo = Vec3(ix * mesh.element_a(), iy * mesh.element_b(), h1);
    *hi = Vec3((ix + 1) * mesh.element_a(), (iy + 1) * mesh.element_b(), h2);
  }
  // Material point at parametric s ∈ [0,1]³ of the box, inset by 1e-9 of its size so that the
  // point belongs to this element (fields jump across element boundaries).
  static Vec3 At(const Vec3& lo, const Vec3& hi, const Vec3& s) {
    Vec3 X;
    for (int k = 0; k < 3; ++k) {
      const double eps = 1e-9 * (hi[k] - lo[k]);
      X[k] = lo[k] + eps + s[k] * (hi[k] - lo[k] - 2 * eps);
    }
    return X;
  }
  void Add(const Vec3& X, SamplePoints* out, Mat3* G_out = nullptr) const {
    Vec3 r;
    Mat3 G;
    m.Interpolate(body, X, m.q(), false, &r, &G);
    const Vec3 c(0.5 * mesh.spec().width, 0.5 * mesh.spec().height, mesh.spec().h0);
    const Vec3 r0 = ref.origin + ref.R * (X - c);
    const auto f = CalcSampleFields(G, r - r0, law);
    out->position.push_back(r);
    out->reference.push_back(r0);
    for (int k = 0; k < kNumSampleFields; ++k) out->field[k].push_back(f[k]);
    if (G_out) *G_out = G;
  }
};

}  // namespace

BodySampling SampleBody(const Model& m, int body, const SamplingOptions& o) {
  o.Validate();
  const BoxMesh& mesh = m.mesh(body);
  const Material& mat = m.element(body).material();
  Sampler sp{m, body, mesh, o.reference ? *o.reference : mesh.spec().placement, ElasticLaw::Of(mat, m.element(body).options().locking)};
  BodySampling out;
  const int n = o.face_resolution;
  const int nz = mesh.num_layers() - 1;
  const int cells[3] = {mesh.nx(), mesh.ny(), nz};
  for (int iz = 0; iz < nz; ++iz)
    for (int iy = 0; iy < mesh.ny(); ++iy)
      for (int ix = 0; ix < mesh.nx(); ++ix) {
        const int idx[3] = {ix, iy, iz};
        Vec3 lo, hi;
        sp.ElementBox(ix, iy, iz, &lo, &hi);
        for (int k = 0; k < 3; ++k)
          for (int side = 0; side < 2; ++side) {
            if (idx[k] != (side ? cells[k] - 1 : 0)) continue;  // interior face
            const int i = (k + 1) % 3, j = (k + 2) % 3;
            const int base = static_cast<int>(out.surface.size());
            for (int b = 0; b <= n; ++b)
              for (int a = 0; a <= n; ++a) {
                Vec3 s;
                s[k] = side;
                s[i] = double(a) / n;
                s[j] = double(b) / n;
                Mat3 G;
                sp.Add(Sampler::At(lo, hi, s), &out.surface, &G);
                // Outward normal: cof(G) N = ±G_i × G_j for the cyclic (i, j, k).
                const Vec3 nrm = (side ? 1.0 : -1.0) * G.col(i).cross(G.col(j));
                out.surface.normal.push_back(nrm.normalized());
              }
            const auto P = [&](int a, int b) { return base + b * (n + 1) + a; };
            for (int b = 0; b < n; ++b)
              for (int a = 0; a < n; ++a) {
                out.triangles.push_back({P(a, b), P(a + 1, b), P(a + 1, b + 1)});
                out.triangles.push_back({P(a, b), P(a + 1, b + 1), P(a, b + 1)});
              }
            if (!o.edges) continue;
            // The face's four border lines are element edges on the boundary.
            for (int e = 0; e < 4; ++e) {
              std::vector<Vec3> line;
              for (int t = 0; t <= n; ++t) {
                const int a = e < 2 ? t : (e == 2 ? 0 : n), b = e < 2 ? (e == 0 ? 0 : n) : t;
                line.push_back(out.surface.position[P(a, b)]);
              }
              out.edges.push_back(std::move(line));
            }
          }
        if (o.volume_resolution > 0) {
          const int v = o.volume_resolution;
          const int base = static_cast<int>(out.volume.size());
          for (int c = 0; c <= v; ++c)
            for (int b = 0; b <= v; ++b)
              for (int a = 0; a <= v; ++a) sp.Add(Sampler::At(lo, hi, Vec3(double(a) / v, double(b) / v, double(c) / v)), &out.volume);
          const auto P = [&](int a, int b, int c) { return base + (c * (v + 1) + b) * (v + 1) + a; };
          for (int c = 0; c < v; ++c)
            for (int b = 0; b < v; ++b)
              for (int a = 0; a < v; ++a)
                out.hexahedra.push_back({P(a, b, c), P(a + 1, b, c), P(a + 1, b + 1, c), P(a, b + 1, c),
                                         P(a, b, c + 1), P(a + 1, b, c + 1), P(a + 1, b + 1, c + 1), P(a, b + 1, c + 1)});
        }
      }
  return out;
}

}  // namespace ale
