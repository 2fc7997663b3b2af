// VTK XML UnstructuredGrid writer: ASCII header, data appended raw (after '_'), each block an
// 8-byte little-endian byte count followed by the values (header_type="UInt64").
#include "ale/render/vtk_output.hpp"

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace ale::render {
namespace {

struct Block {
  std::string name, type;
  int components;
  std::vector<unsigned char> bytes;
};

template <class T>
Block MakeBlock(const std::string& name, const char* type, int comps, const std::vector<T>& v) {
  Block b{name, type, comps, {}};
  b.bytes.resize(v.size() * sizeof(T));
  if (!v.empty()) std::memcpy(b.bytes.data(), v.data(), b.bytes.size());
  return b;
}

std::string Attr(const Block& b, std::uint64_t offset) {
  std::string s = "<DataArray type=\"" + b.type + "\"";
  if (!b.name.empty()) s += " Name=\"" + b.name + "\"";
  s += " NumberOfComponents=\"" + std::to_string(b.components) + "\" format=\"appended\" offset=\"" +
       std::to_string(offset) + "\"/>\n";
  return s;
}

}  // namespace

void WriteVtu(const std::string& path, const HexGrid& g) {
  const std::size_t np = g.points.size(), nc = g.hexahedra.size();
  std::vector<double> pts;
  pts.reserve(3 * np);
  for (const auto& p : g.points) pts.insert(pts.end(), p.begin(), p.end());
  std::vector<std::int64_t> conn, offs;
  std::vector<std::uint8_t> types(nc, 12);  // VTK_HEXAHEDRON
  conn.reserve(8 * nc);
  for (std::size_t c = 0; c < nc; ++c) {
    for (long i : g.hexahedra[c]) {
      if (i < 0 || static_cast<std::size_t>(i) >= np)
        throw std::invalid_argument("ale::render::WriteVtu: cell " + std::to_string(c) + " refers to point " +
                                    std::to_string(i) + " of " + std::to_string(np));
      conn.push_back(i);
    }
    offs.push_back(static_cast<std::int64_t>(8 * (c + 1)));
  }
  std::vector<Block> point_data;
  for (const auto& a : g.point_arrays) {
    if (a.components < 1 || a.values.size() != np * a.components)
      throw std::invalid_argument("ale::render::WriteVtu: point array '" + a.name + "' has " +
                                  std::to_string(a.values.size()) + " values for " + std::to_string(np) +
                                  " points x " + std::to_string(a.components) + " components");
    point_data.push_back(MakeBlock(a.name, "Float64", a.components, a.values));
  }
  std::vector<Block> blocks = point_data;
  blocks.push_back(MakeBlock("", "Float64", 3, pts));
  blocks.push_back(MakeBlock("connectivity", "Int64", 1, conn));
  blocks.push_back(MakeBlock("offsets", "Int64", 1, offs));
  blocks.push_back(MakeBlock("types", "UInt8", 1, types));
  std::vector<std::uint64_t> offset(blocks.size());
  std::uint64_t at = 0;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    offset[i] = at;
    at += 8 + blocks[i].bytes.size();
  }
  std::string head =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"" +
      std::to_string(np) + "\" NumberOfCells=\"" + std::to_string(nc) + "\">\n<PointData>\n";
  std::size_t k = 0;
  for (; k < point_data.size(); ++k) head += Attr(blocks[k], offset[k]);
  head += "</PointData>\n<Points>\n" + Attr(blocks[k], offset[k]) + "</Points>\n<Cells>\n";
  for (++k; k < blocks.size(); ++k) head += Attr(blocks[k], offset[k]);
  head += "</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_";
  const std::string tail = "\n</AppendedData>\n</VTKFile>\n";

  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("ale::render::WriteVtu: cannot open '" + path + "': " + std::strerror(errno));
  bool ok = std::fwrite(head.data(), 1, head.size(), f) == head.size();
  for (const auto& b : blocks) {
    const std::uint64_t n = b.bytes.size();  // little endian on every platform this builds on (x86-64)
    ok = ok && std::fwrite(&n, sizeof n, 1, f) == 1;
    ok = ok && (b.bytes.empty() || std::fwrite(b.bytes.data(), 1, b.bytes.size(), f) == b.bytes.size());
  }
  ok = ok && std::fwrite(tail.data(), 1, tail.size(), f) == tail.size();
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error("ale::render::WriteVtu: cannot write '" + path + "'");
}

void PvdSeries::Write(const std::string& path) const {
  std::string s =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "<Collection>\n";
  for (const auto& e : entries_) {
    char t[40];
    std::snprintf(t, sizeof t, "%.17g", e.time);
    s += "<DataSet timestep=\"" + std::string(t) + "\" group=\"\" part=\"0\" file=\"" + e.file + "\"/>\n";
  }
  s += "</Collection>\n</VTKFile>\n";
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error("ale::render::PvdSeries::Write: cannot open '" + tmp + "': " + std::strerror(errno));
  const bool ok = std::fwrite(s.data(), 1, s.size(), f) == s.size();
  if (std::fclose(f) != 0 || !ok || std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("ale::render::PvdSeries::Write: cannot write '" + path + "'");
}

}  // namespace ale::render
