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

/// How the camera is chosen for each frame.
///   kFit:    looks along `direction` at the centre of everything, at the distance that fits it
///            (never zooms in again once zoomed out, so a growing body does not make the view pulse);
///   kFixed:  `eye`, `target` as given;
///   kFollow: looks along `direction` at the snapshot's focus point, at the distance of the first
///            frame's fit.
struct CameraSpec {
  enum class Preset { kFit, kFixed, kFollow };
  Preset preset = Preset::kFit;
  Vec3f eye{0, -5, 0}, target{0, 0, 0};
  Vec3f direction{-0.3f, 0.7f, -0.65f};  ///< view direction (from the eye toward the scene)
  Vec3f up{0, 0, 1};
  float fov_y_deg = 35;
  float margin = 1.1f;  ///< fit: bounding-sphere radius × margin fills the view
};

/// Parses "fit", "fixed", "follow"; throws std::invalid_argument naming the value otherwise.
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
};

/// Column-major 4×4 view-projection matrix (OpenGL clip space) for the camera.
std::array<float, 16> ViewProjection(const ViewCamera& c, float aspect, float z_near, float z_far);

/// Pixel position (x right, y down, pixel centres at +0.5) of a world point; false if behind the eye.
bool ProjectToPixel(const ViewCamera& c, int width, int height, const Vec3f& p, float* px, float* py);

}  // namespace ale::render
