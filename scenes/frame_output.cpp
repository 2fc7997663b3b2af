#include "frame_output.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "ale/model.hpp"
#include "ale/render/renderer.hpp"
#include "ale/render/scale.hpp"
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

void RenderOptions::ApplySceneDefaults(const ViewDefaults& v) {
  if (!field_set) field = v.field;
  if (!warp_set) warp = v.warp;
  if (!camera_set) camera.preset = v.camera;
  if (!view_set) camera.direction = v.direction;
  if (!up_set) camera.up = v.up;
  vertical = v.vertical;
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
  if (!(std::isfinite(warp) && std::abs(warp) <= 1e6))
    throw ParameterError("--warp " + FormatReal(warp) + ": must be a finite displacement scale, |K| <= 1e6 (1: true shape)");
  if (samples < 1 || samples > 16)
    throw ParameterError("--aa " + std::to_string(samples) + ": must lie in 1..16 samples per pixel (1: no anti-aliasing)");
  if (range_set && !(std::isfinite(range_lo) && std::isfinite(range_hi) && range_lo < range_hi))
    throw ParameterError("--range " + FormatReal(range_lo) + "," + FormatReal(range_hi) + ": needs finite LO < HI");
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
  render::CameraSpec cam = opt_.camera;
  cam.reserve_right = std::max(cam.reserve_right, 200.0f / 1280.0f);  // the colour bar and its labels
  cam.reserve_top = std::max(cam.reserve_top, 70.0f / 720.0f);       // time stamp and caption
  rig_ = std::make_unique<render::CameraRig>(cam);
}

FrameOutput::~FrameOutput() = default;

bool FrameOutput::WantsFrame(double t) const { return opt_.enabled() && t >= next_ - 1e-9 * (1.0 + std::abs(t)); }

namespace {

// The bar's title: the field by meaning (the unit follows in brackets).
std::string FieldTitle(SampleField f) {
  switch (f) {
    case SampleField::kVonMises: return "von Mises stress";
    case SampleField::kAxialStrain: return "axial strain E_hh";
    case SampleField::kDisplacement: return "|displacement|";
  }
  return SampleFieldName(f);
}

std::string Fixed(double v, const char* fmt) {
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

}  // namespace

void FrameOutput::Frame(double t, const FrameSource& src) {
  const auto t0 = std::chrono::steady_clock::now();
  next_ = (std::floor(t * opt_.fps + 1e-6) + 1.0) / opt_.fps;
  const SampleField field = ParseSampleField(opt_.field);
  std::vector<BodySampling> samples;
  int elements = 0;
  for (const auto& f : src.flexible) {
    SamplingOptions so;
    so.face_resolution = opt_.face_resolution;
    so.volume_resolution = opt_.vtk ? opt_.volume_resolution : 0;
    so.edges = opt_.render;
    so.reference = f.reference;
    samples.push_back(SampleBody(*f.model, f.body, so));
    elements += f.model->mesh(f.body).num_elements();
  }
  char name[64];
  if (opt_.render) {
    // Colour range: robust quantiles of this frame, zero-based for fields that are never
    // negative, grown over the run, with nice ends; or the user's fixed range.
    const bool zero_based = field == SampleField::kVonMises || field == SampleField::kDisplacement;
    double lo = 0, hi = 0, all_lo = 0, all_hi = 0;
    const bool have = FieldQuantiles(samples, field, opt_.robust, &lo, &hi) && FieldExtent(samples, field, &all_lo, &all_hi);
    if (have) {
      if (zero_based) lo = 0;
      lo_ = have_range_ ? std::min(lo_, lo) : lo;
      hi_ = have_range_ ? std::max(hi_, hi) : hi;
      have_range_ = true;
    }
    double bar_lo = lo_, bar_hi = hi_;
    std::vector<double> ticks;
    if (opt_.range_set) {
      bar_lo = opt_.range_lo;
      bar_hi = opt_.range_hi;
      for (double v : render::NiceTicks(bar_lo, bar_hi).values)
        if (v >= bar_lo - 1e-12 * (bar_hi - bar_lo) && v <= bar_hi + 1e-12 * (bar_hi - bar_lo)) ticks.push_back(v);
    } else {
      const render::Ticks nt = render::NiceTicks(lo_, hi_);
      bar_lo = nt.lo;
      bar_hi = nt.hi;
      ticks = nt.values;
    }
    const render::UnitScale us = render::ChooseUnitScale(std::max(std::abs(bar_lo), std::abs(bar_hi)), SampleFieldUnit(field));
    render::Snapshot snap;
    snap.time = t;
    snap.time_text = abscissa_ == "lambda" ? "lambda = " + Fixed(t, "%.3f") : "t = " + Fixed(t, "%.3f") + " s";
    std::string line = scene_ + " | " + std::to_string(elements) + (elements == 1 ? " element" : " elements");
    if (opt_.warp != 1.0) line += " | shape: displacement x " + FormatReal(opt_.warp);
    snap.caption.push_back(line);
    for (const auto& s : samples) AddToSnapshot(s, field, bar_lo, bar_hi, &snap, opt_.warp);
    snap.rigid = src.rigid;
    snap.has_focus = src.has_focus;
    snap.focus = {static_cast<float>(src.focus.x()), static_cast<float>(src.focus.y()), static_cast<float>(src.focus.z())};
    snap.color_bar = {true, FieldTitle(field), us.unit, bar_lo, bar_hi, ticks, us.factor,
                      have && all_hi > bar_hi + 1e-12 * (bar_hi - bar_lo), have && all_lo < bar_lo - 1e-12 * (bar_hi - bar_lo)};
    Mat3 R;
    if (opt_.camera.preset == render::CameraSpec::Preset::kCorotating && BestFitRotation(samples, &R)) {
      snap.has_body_rotation = true;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) snap.body_rotation[3 * i + j] = static_cast<float>(R(i, j));
    }
    if (opt_.floor) {
      // Under everything shown so far, its spacing kept unless the extent outgrows it (more than
      // 60 lines a side); with the refit camera under this frame, with a spacing of its own.
      render::Vec3f lo3{0, 0, 0}, hi3{0, 0, 0};
      if (render::CalcBodyBounds(snap, &lo3, &hi3)) {
        const bool refit = opt_.camera.preset == render::CameraSpec::Preset::kRefit;
        for (int k = 0; k < 3; ++k) {
          body_lo_[k] = have_bounds_ && !refit ? std::min(body_lo_[k], lo3[k]) : lo3[k];
          body_hi_[k] = have_bounds_ && !refit ? std::max(body_hi_[k], hi3[k]) : hi3[k];
        }
        have_bounds_ = true;
        const float extend = opt_.camera.preset == render::CameraSpec::Preset::kCorotating ? 0.5f : 0.0f;
        render::Floor fl = render::MakeFloor(body_lo_, body_hi_, opt_.vertical, floor_spacing_, extend);
        const float lines = std::max(fl.size_u, fl.size_v) / fl.spacing;
        if (floor_spacing_ == 0 || lines > 60 || refit) fl = render::MakeFloor(body_lo_, body_hi_, opt_.vertical, 0, extend);
        floor_spacing_ = fl.spacing;
        snap.floor = fl;
      }
    }
    if (!renderer_) renderer_ = std::make_unique<render::Renderer>(opt_.width, opt_.height, opt_.samples);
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
