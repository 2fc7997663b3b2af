// Camera presets and the pinhole projection the renderer uses.
#pragma once

#include <array>
#include <string>

#include "ale/render/snapshot.hpp"

namespace ale::render {

/// A perspective pinhole camera: eye, target, up, vertical field of view.
struct ViewCamera {
  Vec3f eye{0, -5, 0}, target{0, 0, 0}, up{0, 0, 1};
  float fov_y_deg = 35;
};

/// How the camera is chosen for each frame. The fits are tight: every drawn point (bodies, rigid
/// primitives, floor) projects inside the image with `margin` to spare.
///   kFit:        looks along `direction` at the centre of everything shown so far (the union of
///                the frames' bounding boxes), at the distance that fits that union: a growing
///                body stays in view, the view never zooms in or pans back, so a shrinking one is
///                seen shrinking;
///   kFixed:      `eye`, `target` as given;
///   kFollow:     looks along `direction` at the snapshot's focus point, at the distance of the first
///                frame's fit;
///   kRefit:      fits each frame on its own (zooms in and out; for sequences of different shapes,
///                e.g. load steps);
///   kCorotating: `direction` and `up` turned with the snapshot's body rotation (the bodies' rigid
///                motion, e.g. a spinning hub's), looking at the centre of the current frame; the
///                distance only grows. The bodies stand still in the image and show their deformation.
struct CameraSpec {
  enum class Preset { kFit, kFixed, kFollow, kRefit, kCorotating };
  Preset preset = Preset::kFit;
  Vec3f eye{0, -5, 0}, target{0, 0, 0};
  Vec3f direction{-0.3f, 0.7f, -0.65f};  ///< view direction (from the eye toward the scene)
  Vec3f up{0, 0, 1};
  float fov_y_deg = 35;
  float margin = 1.1f;  ///< fits: the content's extent × margin fills the view
  /// Fits: fractions of the image width (right) and height (top) kept free for legends (the
  /// colour bar, the time stamp); the content is centred in the rest.
  float reserve_right = 0, reserve_top = 0;
};

/// Parses "fit", "fixed", "follow", "refit", "corotating"; throws std::invalid_argument naming
/// the value otherwise.
CameraSpec::Preset ParseCameraPreset(const std::string& name);

/// Resolves a spec to a camera for one frame; `state` carries the fit distance between frames.
class CameraRig {
 public:
  explicit CameraRig(const CameraSpec& spec) : spec_(spec) {}
  ViewCamera Resolve(const Snapshot& s, float aspect);
  const CameraSpec& spec() const { return spec_; }

 private:
  CameraSpec spec_;
  float distance_ = 0;  ///< largest fit distance so far
  bool have_union_ = false;
  Vec3f union_lo_{0, 0, 0}, union_hi_{0, 0, 0};  ///< kFit: bounds of every frame so far
};

/// Column-major 4×4 view-projection matrix (OpenGL clip space) for the camera.
std::array<float, 16> ViewProjection(const ViewCamera& c, float aspect, float z_near, float z_far);

/// Pixel position (x right, y down, pixel centres at +0.5) of a world point; false if behind the eye.
bool ProjectToPixel(const ViewCamera& c, int width, int height, const Vec3f& p, float* px, float* py);

}  // namespace ale::render
