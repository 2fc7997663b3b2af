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
  /// --warp K: bodies drawn at r_ref + K (r − r_ref) (the .vtu files keep the true positions and
  /// carry the displacement for ParaView's own warp).
  double warp = 1;
  int samples = 4;                ///< --aa N: multisampling, N samples per pixel (1: off)
  bool floor = true;              ///< --floor on|off: the floor grid with its scale bar
  render::Vec3f vertical{0, 0, 1};  ///< floor normal (from the scene's ViewDefaults)
  /// --range LO,HI: fixed colour range; otherwise robust (quantiles `robust` and 1 − `robust`
  /// of each frame's surface values, zero-based for the non-negative fields), rounded to nice
  /// ends, growing only during a run.
  bool range_set = false;
  double range_lo = 0, range_hi = 1;
  double robust = 0.002;
  /// Which of the options the user gave: the scene's ViewDefaults fill in the others.
  bool field_set = false, warp_set = false, camera_set = false, view_set = false, up_set = false;
  bool enabled() const { return render || vtk; }
  /// Fills every option the user did not give from the scene's defaults.
  void ApplySceneDefaults(const ViewDefaults& v);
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
  /// Name of the abscissa of the run ("t" or "lambda", history.csv's first column): the time
  /// stamp of the frames reads "t = ... s" or "lambda = ...".
  void SetAbscissa(const std::string& name) { abscissa_ = name; }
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
  std::string abscissa_ = "t";
  render::Vec3f body_lo_{0, 0, 0}, body_hi_{0, 0, 0};  ///< bounds of the bodies in every frame so far
  bool have_bounds_ = false;
  float floor_spacing_ = 0;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<render::CameraRig> rig_;
  render::PvdSeries pvd_;
};

}  // namespace ale::scenes
