// ParaView output written directly (no VTK dependency): XML UnstructuredGrid (.vtu) with the
// data appended as raw binary (UInt64 headers, little endian), and a .pvd time-series collection.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace ale::render {

/// Linear hexahedra (VTK_HEXAHEDRON = 12, VTK node order) with point arrays.
struct HexGrid {
  std::vector<std::array<double, 3>> points;
  std::vector<std::array<long, 8>> hexahedra;
  struct Array {
    std::string name;
    int components = 1;
    std::vector<double> values;  ///< points × components
  };
  std::vector<Array> point_arrays;
};

/// Writes `grid` to `path` (.vtu). Throws std::runtime_error naming the path on failure, and
/// std::invalid_argument if an array's size does not match the point count.
void WriteVtu(const std::string& path, const HexGrid& grid);

/// Collects (time, file) pairs and writes the .pvd that ParaView opens as one time series.
class PvdSeries {
 public:
  void Add(double time, const std::string& relative_file) { entries_.push_back({time, relative_file}); }
  /// Writes the collection (atomically: path.tmp, then rename).
  void Write(const std::string& path) const;
  std::size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    double time;
    std::string file;
  };
  std::vector<Entry> entries_;
};

}  // namespace ale::render
