// Frames of a run (issue 6): at the requested rate of simulated time the runner samples the
// scene's flexible bodies, renders them headless (OSMesa) to DIR/frames/frame_%05d.png and/or
// writes ParaView files DIR/vtk/SCENE_%05d.vtu with the series DIR/SCENE.pvd; at the end it
// encodes DIR/SCENE.mp4 with ffmpeg when ffmpeg is installed. Nothing here runs (no sampling,
// no GL context) unless --render or --vtk was given.
#pragma once

#include <memory>
#include <string>

#include "ale/render/camera.hpp"
#include "ale/render/vtk_output.hpp"
#include "scene.hpp"

namespace ale::render {
class Renderer;
}

namespace ale::scenes {

struct RenderOptions {
  bool render = false;            ///< --render: PNG frames (+ MP4)
  bool vtk = false;               ///< --vtk: .vtu + .pvd
  double fps = 25;                ///< frames per second of simulated time
  int width = 1280, height = 720;
  std::string field = "von_mises";  ///< von_mises | axial_strain | displacement
  int face_resolution = 10;       ///< grid per element face (the paper draws 10 × 10 × 10)
  int volume_resolution = 4;      ///< hexahedra per element edge in the .vtu files
  render::CameraSpec camera;
  bool video = true;              ///< encode DIR/SCENE.mp4 if ffmpeg is installed
  bool enabled() const { return render || vtk; }
  /// Throws ParameterError naming the bad option and value.
  void Validate() const;
};

struct FrameReport {
  long frames = 0;
  double seconds = 0;       ///< wall time spent on frames (sampling, rendering, files)
  std::string video;        ///< path of the MP4, empty if none
  std::string note;         ///< why there is no video, or the ffmpeg failure
};

class FrameOutput {
 public:
  /// No GL context yet: it is made on the first rendered frame.
  FrameOutput(std::string dir, std::string scene, RenderOptions options);
  ~FrameOutput();
  bool WantsFrame(double t) const;
  /// Samples, renders and writes one frame; throws std::runtime_error on I/O or GL failure.
  void Frame(double t, const FrameSource& source);
  /// Encodes the video (if rendering and ffmpeg is there) and returns what was written.
  FrameReport Finish();
  const std::string& frames_dir() const { return frames_dir_; }

 private:
  std::string dir_, scene_, frames_dir_;
  RenderOptions opt_;
  double next_ = 0;
  long frames_ = 0;
  double seconds_ = 0;
  double lo_ = 0, hi_ = 0;
  bool have_range_ = false;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<render::CameraRig> rig_;
  render::PvdSeries pvd_;
};

}  // namespace ale::scenes
