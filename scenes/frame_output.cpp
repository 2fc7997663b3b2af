#include "frame_output.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "ale/model.hpp"
#include "ale/render/renderer.hpp"
#include "ale/surface_sampling.hpp"
#include "run_output.hpp"
#include "snapshot_adapter.hpp"

namespace ale::scenes {

namespace fs = std::filesystem;

FrameSource FrameSource::AllBodies(const Model& m) {
  FrameSource s;
  for (int b = 0; b < m.num_bodies(); ++b) s.flexible.push_back({&m, b, nullptr});
  return s;
}

void RenderOptions::Validate() const {
  if (!(fps > 0 && fps <= 1e4)) throw ParameterError("--fps " + FormatReal(fps) + ": must lie in (0, 10000] frames per simulated second");
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    throw ParameterError("--size " + std::to_string(width) + "x" + std::to_string(height) + ": each side must lie in 16..8192 pixels");
  try {
    ParseSampleField(field);
  } catch (const std::exception&) {
    throw ParameterError("--field '" + field + "': must be one of von_mises, axial_strain, displacement");
  }
  if (face_resolution < 1 || face_resolution > 200)
    throw ParameterError("--resolution " + std::to_string(face_resolution) + ": must lie in 1..200 (grid per element face)");
}

FrameOutput::FrameOutput(std::string dir, std::string scene, RenderOptions options)
    : dir_(std::move(dir)), scene_(std::move(scene)), opt_(std::move(options)) {
  opt_.Validate();
  frames_dir_ = (fs::path(dir_) / "frames").string();
  std::error_code ec;
  if (opt_.render) {
    fs::create_directories(frames_dir_, ec);
    if (ec) throw std::runtime_error("cannot create '" + frames_dir_ + "': " + ec.message());
    // Frames of an earlier run would be mistaken for this one's (and end up in its video).
    for (const auto& e : fs::directory_iterator(frames_dir_, ec))
      if (e.path().filename().string().rfind("frame_", 0) == 0 && e.path().extension() == ".png") fs::remove(e.path(), ec);
  }
  if (opt_.vtk) {
    fs::create_directories(fs::path(dir_) / "vtk", ec);
    if (ec) throw std::runtime_error("cannot create '" + dir_ + "/vtk': " + ec.message());
  }
  rig_ = std::make_unique<render::CameraRig>(opt_.camera);
}

FrameOutput::~FrameOutput() = default;

bool FrameOutput::WantsFrame(double t) const { return opt_.enabled() && t >= next_ - 1e-9 * (1.0 + std::abs(t)); }

void FrameOutput::Frame(double t, const FrameSource& src) {
  const auto t0 = std::chrono::steady_clock::now();
  next_ = (std::floor(t * opt_.fps + 1e-6) + 1.0) / opt_.fps;
  const SampleField field = ParseSampleField(opt_.field);
  std::vector<BodySampling> samples;
  for (const auto& f : src.flexible) {
    SamplingOptions so;
    so.face_resolution = opt_.face_resolution;
    so.volume_resolution = opt_.vtk ? opt_.volume_resolution : 0;
    so.edges = opt_.render;
    so.reference = f.reference;
    samples.push_back(SampleBody(*f.model, f.body, so));
  }
  char name[64];
  if (opt_.render) {
    double lo = 0, hi = 0;
    if (FieldExtent(samples, field, &lo, &hi)) {  // the range only grows: colours mean the same all run
      lo_ = have_range_ ? std::min(lo_, lo) : lo;
      hi_ = have_range_ ? std::max(hi_, hi) : hi;
      have_range_ = true;
    }
    render::Snapshot snap;
    snap.time = t;
    for (const auto& s : samples) AddToSnapshot(s, field, lo_, hi_, &snap);
    snap.rigid = src.rigid;
    snap.has_focus = src.has_focus;
    snap.focus = {static_cast<float>(src.focus.x()), static_cast<float>(src.focus.y()), static_cast<float>(src.focus.z())};
    snap.color_bar = {true, SampleFieldName(field), SampleFieldUnit(field), lo_, hi_};
    if (!renderer_) renderer_ = std::make_unique<render::Renderer>(opt_.width, opt_.height);
    const auto cam = rig_->Resolve(snap, static_cast<float>(opt_.width) / opt_.height);
    const render::Image& img = renderer_->Render(snap, cam);
    std::snprintf(name, sizeof name, "frame_%05ld.png", frames_);
    render::WritePng((fs::path(frames_dir_) / name).string(), img, 1);
  }
  if (opt_.vtk) {
    std::snprintf(name, sizeof name, "%05ld.vtu", frames_);
    const std::string rel = "vtk/" + scene_ + "_" + name;
    render::WriteVtu((fs::path(dir_) / rel).string(), MakeHexGrid(samples));
    pvd_.Add(t, rel);
    pvd_.Write((fs::path(dir_) / (scene_ + ".pvd")).string());  // every frame: an interrupted run keeps its series
  }
  ++frames_;
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

FrameReport FrameOutput::Finish() {
  FrameReport r;
  r.frames = frames_;
  r.seconds = seconds_;
  if (!opt_.render || !opt_.video) return r;
  if (frames_ == 0) {
    r.note = "no frames were rendered";
    return r;
  }
  if (std::system("command -v ffmpeg >/dev/null 2>&1") != 0) {
    r.note = "ffmpeg is not installed (Debian package 'ffmpeg'): frames only, in " + frames_dir_;
    return r;
  }
  const std::string out = (fs::path(dir_) / (scene_ + ".mp4")).string();
  // libx264 with yuv420p needs even sides; the frames are played at the rate they were taken,
  // so the video runs in simulated real time.
  const std::string cmd = ShellJoin({"ffmpeg", "-y", "-loglevel", "error", "-framerate", FormatReal(opt_.fps), "-i",
                                     (fs::path(frames_dir_) / "frame_%05d.png").string(), "-vf",
                                     "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf",
                                     "20", "-movflags", "+faststart", out}) +
                          " </dev/null";
  const auto t0 = std::chrono::steady_clock::now();
  if (std::system(cmd.c_str()) == 0 && fs::exists(out)) {
    r.video = out;
  } else {
    r.note = "ffmpeg failed: " + cmd;
  }
  r.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace ale::scenes
