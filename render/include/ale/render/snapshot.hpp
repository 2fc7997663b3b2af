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

/// A connected line strip (world frame), e.g. an element edge; `colors` (one per point), if
/// given, instead of `color`.
struct Polyline {
  std::vector<Vec3f> points;
  Rgb color{0, 0, 0};
  std::vector<Rgb> colors;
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

/// Legend of the field the flexible bodies are coloured by. Colours map [lo, hi]; the labels
/// show value × label_scale (e.g. 1e-6 with unit "MPa"). `ticks` empty: five even ticks.
/// `over`/`under`: some values lie beyond the range (drawn in the end colours): a triangle in
/// the end colour above/below the bar says so.
struct ColorBar {
  bool visible = false;
  std::string name, unit;
  double lo = 0, hi = 1;
  std::vector<double> ticks;
  double label_scale = 1;
  bool over = false, under = false;
};

/// A reference floor: a filled rectangle in the plane through `origin` spanned by the unit
/// vectors u, v (extents size_u, size_v), grid lines every `spacing`, and a scale bar of one
/// spacing, labelled "<spacing> <unit>", on the edge nearest the eye.
struct Floor {
  bool visible = false;
  Vec3f origin{0, 0, 0}, u{1, 0, 0}, v{0, 1, 0};
  float size_u = 1, size_v = 1, spacing = 0.1f;
  std::string unit = "m";
  Rgb fill{0.94f, 0.94f, 0.92f}, line{0.78f, 0.78f, 0.76f};
};

struct Snapshot {
  double time = 0;
  bool show_time = true;           ///< draws the time stamp at the top left
  std::string time_text;           ///< the stamp; empty: "t = <time> s"
  std::vector<std::string> caption;  ///< smaller lines under the time stamp
  std::vector<TriangleMesh> meshes;
  std::vector<Polyline> lines;
  std::vector<RigidPrimitive> rigid;
  std::vector<Label> labels;
  ColorBar color_bar;
  Floor floor;
  bool has_focus = false;          ///< a point the `follow` camera tracks (e.g. a beam tip)
  Vec3f focus{0, 0, 0};
  /// The rotation (row-major) of the bodies' rigid motion from their reference placement, for
  /// the `corotating` camera, which turns with it (e.g. with a spinning hub).
  bool has_body_rotation = false;
  std::array<float, 9> body_rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
  Rgb background{1, 1, 1};
};

/// Axis-aligned bounds of everything drawable (meshes, lines, rigid primitives, the floor);
/// false if empty.
bool CalcBounds(const Snapshot& s, Vec3f* lo, Vec3f* hi);
/// The same without the floor (what a floor is made to lie under).
bool CalcBodyBounds(const Snapshot& s, Vec3f* lo, Vec3f* hi);

/// A floor under the box [lo, hi] normal to `vertical` (pointing up, against gravity): a gap of
/// 5 % of the box's size below it, one grid spacing of margin around its footprint; the spacing
/// is the nice number (1, 2, 2.5, 5 × 10^k) nearest a tenth of the footprint's larger side, or
/// `spacing` if > 0. `extend` > 0 widens the margin by that fraction of the footprint's larger
/// side (a camera that turns with the bodies sees around them).
Floor MakeFloor(const Vec3f& lo, const Vec3f& hi, const Vec3f& vertical, float spacing = 0, float extend = 0);

/// Triangulates a rigid primitive into `out` (appends; lines and frames go to `lines`).
void TessellatePrimitive(const RigidPrimitive& p, TriangleMesh* out, std::vector<Polyline>* lines);

}  // namespace ale::render
