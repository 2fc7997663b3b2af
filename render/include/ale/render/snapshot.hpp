// A neutral scene snapshot: what one frame shows, independent of GL, of the physics and of the
// engine (MuJoCo's mjv_ scene / mjr_ renderer split). Flexible bodies arrive as triangle meshes
// with per-vertex colours and polylines (filled by an adapter beside the body); rigid bodies as
// generic primitives with a pose (the Simbody bridge fills them from DecorativeGeometry).
// Units are those of the world the snapshot comes from (metres for ale scenes).
#pragma once

#include <array>
#include <string>
#include <vector>

namespace ale::render {

using Vec3f = std::array<float, 3>;
using Rgb = std::array<float, 3>;  ///< linear 0..1

/// Rigid pose: world point p = origin + R · local (R row-major, orthonormal).
struct Pose {
  Vec3f origin{0, 0, 0};
  std::array<float, 9> R{1, 0, 0, 0, 1, 0, 0, 0, 1};
};

/// Triangles with per-vertex positions, normals and colours (world frame).
struct TriangleMesh {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;  ///< one per position; need not be normalised
  std::vector<Rgb> colors;     ///< one per position
  std::vector<std::array<unsigned, 3>> triangles;
  bool lit = true;
};

/// A connected line strip (world frame), e.g. an element edge.
struct Polyline {
  std::vector<Vec3f> points;
  Rgb color{0, 0, 0};
};

/// Generic rigid geometry, the shapes of Simbody's DecorativeGeometry. Sizes in the pose's frame:
///   kBox: half_extents; kCylinder: radius, half_length along local Y (Simbody's convention);
///   kSphere: radius; kLine: from p0 to p1 (local); kFrame: axes of length `length` (x red, y green, z blue).
struct RigidPrimitive {
  enum class Kind { kBox, kCylinder, kSphere, kLine, kFrame };
  Kind kind = Kind::kBox;
  Pose pose;
  Vec3f half_extents{0.5f, 0.5f, 0.5f};
  float radius = 0.5f, half_length = 0.5f, length = 1.0f;
  Vec3f p0{0, 0, 0}, p1{1, 0, 0};
  Rgb color{0.6f, 0.6f, 0.6f};
};

/// Text in pixels from the top-left corner (stb_easy_font glyphs, ~7 px high at scale 1).
struct Label {
  std::string text;
  float x = 0, y = 0, scale = 2;
  Rgb color{0, 0, 0};
};

/// Legend of the field the flexible bodies are coloured by.
struct ColorBar {
  bool visible = false;
  std::string name, unit;
  double lo = 0, hi = 1;
};

struct Snapshot {
  double time = 0;
  bool show_time = true;           ///< draws "t = ... s" at the top left
  std::vector<TriangleMesh> meshes;
  std::vector<Polyline> lines;
  std::vector<RigidPrimitive> rigid;
  std::vector<Label> labels;
  ColorBar color_bar;
  bool has_focus = false;          ///< a point the `follow` camera tracks (e.g. a beam tip)
  Vec3f focus{0, 0, 0};
  Rgb background{1, 1, 1};
};

/// Axis-aligned bounds of everything drawable (meshes, lines, rigid primitives); false if empty.
bool CalcBounds(const Snapshot& s, Vec3f* lo, Vec3f* hi);

/// Triangulates a rigid primitive into `out` (appends; lines and frames go to `lines`).
void TessellatePrimitive(const RigidPrimitive& p, TriangleMesh* out, std::vector<Polyline>* lines);

}  // namespace ale::render
