// Frames per second of the flagship scene (deploy) at 1280 x 720: sampling the beam (10 x 10 per
// element face), rendering (OSMesa llvmpipe) and writing the PNG (libpng level 1), per stage.
// Runs `deploy` in-process to t = 2 s (a deformed state, 4 elements), then renders that state
// repeatedly. Writes a Markdown table to argv[1] (default docs/benchmarks/render.md).
// Own main (not Google Benchmark): one fixed workload, stages timed separately.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "ale/model.hpp"
#include "ale/render/renderer.hpp"
#include "ale/surface_sampling.hpp"
#include "scene.hpp"
#include "frame_output.hpp"
#include "snapshot_adapter.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

struct Timing {
  int width, height, resolution, samples;
  long triangles;
  double sample_ms, render_ms, png_ms;
};

class BenchRecorder : public ale::scenes::Recorder {
 public:
  std::vector<Timing> rows;
  std::vector<std::pair<int, double>> whole;  ///< samples per pixel, ms per frame through FrameOutput
  ale::scenes::ViewDefaults view;
  bool done = false;
  void SetColumns(const std::vector<std::string>&) override {}
  void Row(const std::vector<double>&) override {}
  void AddEvent(const ale::scenes::Event&) override {}
  void Progress(double, const std::string&) override {}
  void AddSteps(long) override {}
  void AddNewtonIterations(long) override {}
  void SetResult(const std::string&, double) override {}
  void SetResultText(const std::string&, const std::string&) override {}
  bool StopRequested() const override { return done; }
  bool WantsFrame(double t) const override { return !done && t >= 2.0; }
  void Frame(double t, const ale::scenes::FrameSource& src) override {
    const std::string png = (std::filesystem::temp_directory_path() / "ale_bench_render.png").string();
    for (const auto& [w, h, res, aa] : {std::array<int, 4>{1280, 720, 10, 4}, {1280, 720, 10, 1}, {1280, 720, 5, 4},
                                        {640, 360, 10, 4}}) {
      ale::render::Renderer r(w, h, aa);
      ale::render::CameraRig rig(ale::render::CameraSpec{});
      constexpr int kReps = 30;
      Timing row{w, h, res, r.samples(), 0, 0, 0, 0};
      for (int rep = -2; rep < kReps; ++rep) {  // two warm-up frames
        const auto t0 = Clock::now();
        ale::SamplingOptions so;
        so.face_resolution = res;
        so.reference = src.flexible[0].reference;
        std::vector<ale::BodySampling> s{ale::SampleBody(*src.flexible[0].model, src.flexible[0].body, so)};
        double lo = 0, hi = 1;
        ale::scenes::FieldExtent(s, ale::SampleField::kVonMises, &lo, &hi);
        ale::render::Snapshot snap;
        snap.time = t;
        ale::scenes::AddToSnapshot(s[0], ale::SampleField::kVonMises, lo, hi, &snap);
        snap.rigid = src.rigid;
        snap.color_bar.visible = true;
        snap.color_bar.name = "von_mises";
        snap.color_bar.unit = "Pa";
        snap.color_bar.lo = lo;
        snap.color_bar.hi = hi;
        const auto t1 = Clock::now();
        const auto& img = r.Render(snap, rig.Resolve(snap, float(w) / h));
        const auto t2 = Clock::now();
        ale::render::WritePng(png, img, 1);
        const auto t3 = Clock::now();
        if (rep < 0) continue;
        row.triangles = static_cast<long>(s[0].triangles.size());
        row.sample_ms += Ms(t0, t1) / kReps;
        row.render_ms += Ms(t1, t2) / kReps;
        row.png_ms += Ms(t2, t3) / kReps;
      }
      rows.push_back(row);
    }
    std::filesystem::remove(png);
    // The whole frame as `ale_scene run deploy --render` makes it (FrameOutput: sampling, colour
    // range, floor grid and scale bar, displacement x 40, caption, render, PNG file), per frame.
    for (int aa : {4, 1}) {
      ale::scenes::RenderOptions ro;
      ro.render = true;
      ro.video = false;
      ro.samples = aa;
      ro.ApplySceneDefaults(view);
      const std::string dir = (std::filesystem::temp_directory_path() / "ale_bench_render_frames").string();
      std::filesystem::remove_all(dir);
      ale::scenes::FrameOutput fo(dir, "deploy", ro);
      constexpr int kReps = 30;
      double ms = 0;
      for (int rep = -2; rep < kReps; ++rep) {
        const auto t0 = Clock::now();
        fo.Frame(t, src);
        if (rep >= 0) ms += Ms(t0, Clock::now()) / kReps;
      }
      whole.push_back({aa, ms});
      std::filesystem::remove_all(dir);
    }
    done = true;
  }
};

}  // namespace

int main(int argc, char** argv) {
  const std::string out = argc > 1 ? argv[1] : "docs/benchmarks/render.md";
  auto scenes = ale::scenes::MakeAllScenes();
  ale::scenes::Scene* deploy = nullptr;
  for (auto& s : scenes)
    if (s->name() == "deploy") deploy = s.get();
  if (!deploy) {
    std::fprintf(stderr, "bench_render: no scene 'deploy'\n");
    return 1;
  }
  BenchRecorder rec;
  rec.view = deploy->default_view();
  deploy->Run(ale::scenes::ParamSet(deploy->params(), {}), rec);
  if (rec.rows.empty()) {
    std::fprintf(stderr, "bench_render: deploy offered no frame at t >= 2 s\n");
    return 1;
  }
  const char* threads = std::getenv("LP_NUM_THREADS");
  // The machine: CPU model and the load average when the benchmark ran (the cores may be shared).
  std::string cpu = "unknown CPU", load = "?";
  {
    std::ifstream ci("/proc/cpuinfo");
    for (std::string line; std::getline(ci, line);)
      if (line.rfind("model name", 0) == 0) {
        cpu = line.substr(line.find(':') + 2);
        break;
      }
    std::ifstream la("/proc/loadavg");
    la >> load;
  }
  std::string md =
      "# Rendering benchmark (bench/bench_render.cpp)\n\n"
      "Scene `deploy` (seed 4.3 case 1) at t = 2 s, field von Mises; one frame = sampling the beam's "
      "surface + OSMesa render (llvmpipe, LP_NUM_THREADS=" +
      std::string(threads ? threads : "default") + ", " + std::to_string(std::thread::hardware_concurrency()) +
      " hardware threads) + PNG (libpng level 1, SUB filter). Mean of 30 frames after 2 warm-up frames. CPU: " + cpu +
      ", load average " + load + " (1 min) at the end of the run.\n\n"
      "The frame rate asked of `--render`: at least 10 frames/s at 1280x720 with anti-aliasing "
      "(4 samples per pixel, the default). The cores are shared with other work: the load average says how "
      "busy the machine was; the figures scale roughly with it.\n\n"
      "| size | samples per pixel | grid per face | triangles | sample ms | render ms | PNG ms | total ms | frames/s |\n"
      "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rec.rows) {
    const double total = r.sample_ms + r.render_ms + r.png_ms;
    char line[256];
    std::snprintf(line, sizeof line, "| %dx%d | %d | %dx%d | %ld | %.1f | %.1f | %.1f | %.1f | %.1f |\n", r.width, r.height,
                  r.samples, r.resolution, r.resolution, r.triangles, r.sample_ms, r.render_ms, r.png_ms, total, 1000.0 / total);
    md += line;
  }
  md += "\nThe whole frame as `ale_scene run deploy --render --size 1280x720` makes it (scenes/frame_output.cpp: "
        "sampling, colour range, floor grid and scale bar, displacement x 40, caption, render, PNG file), mean of 30 "
        "frames:\n\n| size | samples per pixel | ms per frame | frames/s |\n|---|---|---|---|\n";
  for (const auto& [aa, ms] : rec.whole) {
    char line[128];
    std::snprintf(line, sizeof line, "| 1280x720 | %d | %.1f | %.1f |\n", aa, ms, 1000.0 / ms);
    md += line;
  }
  std::fputs(md.c_str(), stdout);
  std::ofstream(out) << md;
  return 0;
}
