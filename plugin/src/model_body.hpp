// Model::Body (private to the plug-in): one body's mesh, element, options and per-length tables;
// shared by model.cpp and model_remesh.cpp.
#pragma once

#include <cmath>
#include <memory>
#include <vector>

#include "ale/model.hpp"

namespace ale {

struct Model::Body {
  BoxMesh mesh;
  SolidElement element;
  BodyOptions options;
  int offset = 0;
  // Fixed-length tables shared by elements of (numerically) the same length.
  std::vector<std::shared_ptr<const FixedLengthTables>> tables;
  std::vector<const FixedLengthTables*> element_table;  // null for ALE elements
  // The 96 × 96 mass M_c ⊗ I3 of each fixed-length element's table (Finalize), for the scatter.
  std::vector<std::pair<const FixedLengthTables*, Eigen::MatrixXd>> mass96;
  std::vector<const double*> element_mass96;  // null for ALE elements
  Body(const BoxMeshSpec& s, const BodyOptions& o)
      : mesh(s), element(mesh.element_a(), mesh.element_b(), o.material, o.element), options(o) {}
  const FixedLengthTables* TableFor(double c) {
    for (const auto& t : tables)
      if (std::abs(t->c() - c) <= 1e-12 * c) return t.get();
    tables.push_back(element.MakeFixedLength(c));
    return tables.back().get();
  }
};

}  // namespace ale
