// Rendering and ParaView output of a known configuration (issue 6): a statically deflected
// cantilever, rendered headless. References come from the model's own positions (Model::Position)
// projected with a pinhole camera written out here, and from beam theory (where the stress is
// largest) — never from the renderer's matrices. Also: the runner's --render/--vtk outputs and a
// run without them creating no GL context.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "ale/loads.hpp"
#include "ale/model.hpp"
#include "ale/render/colormap.hpp"
#include "ale/render/renderer.hpp"
#include "ale/static_solver.hpp"
#include "ale/surface_sampling.hpp"
#include "run_output.hpp"
#include "scene.hpp"
#include "snapshot_adapter.hpp"

#ifndef ALE_SCENE_BIN
#error "ALE_SCENE_BIN must be defined (tests/CMakeLists.txt)"
#endif

namespace {

namespace fs = std::filesystem;
using ale::Vec3;
using ale::render::Image;
using ale::render::ViewCamera;

// Cantilever along +X (local x -> Y, y -> Z, h -> X), clamped at x = 0, tip force -Z, solved statically.
struct Cantilever {
  double L = 2.0, W, H;
  ale::Model m;
  Cantilever(double width_y, double height_z, double force_z) : W(width_y), H(height_z) {
    ale::BoxMeshSpec ms;
    ms.length = L;
    ms.width = W;
    ms.height = H;
    ms.elements = 8;
    ms.placement.R.col(0) = Vec3::UnitY();
    ms.placement.R.col(1) = Vec3::UnitZ();
    ms.placement.R.col(2) = Vec3::UnitX();
    ale::BodyOptions bo;
    bo.material = ale::Material{2e11, 0.0, 7850};
    m.AddBody(ms, bo);
    m.ClampLayer(0, 0);
    m.AddLoad(std::make_unique<ale::PointForce>(m, 0, Vec3(0.5 * W, 0.5 * H, L), Vec3(0, 0, force_z)));
    m.Finalize();
    ale::StaticOptions so;
    so.load_steps = 2;
    const auto r = ale::SolveStatic(m, so);
    EXPECT_TRUE(r.converged) << r.message;
  }
  Vec3 Tip() const { return m.Position(0, Vec3(0.5 * W, 0.5 * H, L)); }
};

ale::render::Vec3f F3(const Vec3& v) { return {float(v.x()), float(v.y()), float(v.z())}; }

// The test's own pinhole model: pixel (x right, y down) of world point p.
Eigen::Vector2d Pinhole(const ViewCamera& c, int w, int h, const Vec3& p) {
  const Vec3 eye(c.eye[0], c.eye[1], c.eye[2]), target(c.target[0], c.target[1], c.target[2]), up(c.up[0], c.up[1], c.up[2]);
  const Vec3 fwd = (target - eye).normalized(), right = fwd.cross(up).normalized(), upv = right.cross(fwd);
  const double f = 0.5 * h / std::tan(0.5 * c.fov_y_deg * M_PI / 180.0);  // focal length in pixels
  const Vec3 d = p - eye;
  return {0.5 * w + f * d.dot(right) / d.dot(fwd), 0.5 * h - f * d.dot(upv) / d.dot(fwd)};
}

ale::render::Snapshot SnapshotOf(const ale::Model& m, ale::SampleField field, double* lo, double* hi) {
  ale::SamplingOptions so;
  so.face_resolution = 10;
  std::vector<ale::BodySampling> s{ale::SampleBody(m, 0, so)};
  EXPECT_TRUE(ale::scenes::FieldExtent(s, field, lo, hi));
  ale::render::Snapshot snap;
  snap.show_time = false;
  ale::scenes::AddToSnapshot(s[0], field, *lo, *hi, &snap);
  return snap;
}

bool IsBody(const Image& img, int x, int y) {
  const auto* p = img.pixel(x, y);
  return p[0] < 245 || p[1] < 245 || p[2] < 245;  // the background is white
}

class RenderedCantilever : public ::testing::Test {
 protected:
  static constexpr int kW = 640, kH = 360;
  // Thin along the view (Y) so the silhouette of the tip face is the tip face itself.
  Cantilever beam{0.01, 0.1, -6000.0};  // beam theory: tip deflection F L^3 / (3 E I) ~ 0.096 m
  ViewCamera cam;
  void SetUp() override {
    const Vec3 tip = beam.Tip();
    cam.eye = F3(tip + Vec3(-0.6, -3.0, 0.15));  // from -Y, the tip right of the image centre
    cam.target = F3(tip + Vec3(-0.6, 0.0, 0.15));
    cam.up = {0, 0, 1};
    cam.fov_y_deg = 35;
  }
};

TEST_F(RenderedCantilever, TipPixelIsTheProjectionOfTheComputedTip) {
  ASSERT_LT(beam.Tip().z(), -0.05);  // really deflected
  double lo, hi;
  ale::render::Renderer r(kW, kH);
  const Image& img = r.Render(SnapshotOf(beam.m, ale::SampleField::kVonMises, &lo, &hi), cam);
  const Eigen::Vector2d expect = Pinhole(cam, kW, kH, beam.Tip());
  ASSERT_GT(expect.x(), 0.6 * kW);
  // Rightmost column with body pixels = the tip face; its vertical centre a few columns in.
  int xr = -1;
  for (int x = kW - 1; x >= 0 && xr < 0; --x)
    for (int y = 0; y < kH; ++y)
      if (IsBody(img, x, y)) {
        xr = x;
        break;
      }
  ASSERT_GE(xr, 0) << "nothing rendered";
  const int xc = xr - 2;
  int top = kH, bottom = -1;
  for (int y = 0; y < kH; ++y)
    if (IsBody(img, xc, y)) top = std::min(top, y), bottom = std::max(bottom, y);
  const double measured_x = xr + 0.5, measured_y = 0.5 * (top + bottom + 1);
  std::printf("tip pixel measured (%.2f, %.2f), projected (%.2f, %.2f)\n", measured_x, measured_y, expect.x(), expect.y());
  EXPECT_NEAR(measured_x, expect.x(), 2.0);
  EXPECT_NEAR(measured_y, expect.y(), 2.0);
  RecordProperty("tip_pixel_error_x", std::to_string(measured_x - expect.x()));
}

TEST_F(RenderedCantilever, WarpDrawsTheDisplacementScaledAndTheTipWhereTheScaledTipProjects) {
  // --warp K (ParaView's "warp by vector"): every drawn point at r_ref + K (r - r_ref).
  constexpr double K = 3;
  ale::SamplingOptions so;
  so.face_resolution = 10;
  std::vector<ale::BodySampling> s{ale::SampleBody(beam.m, 0, so)};
  double lo, hi;
  ASSERT_TRUE(ale::scenes::FieldExtent(s, ale::SampleField::kVonMises, &lo, &hi));
  ale::render::Snapshot snap;
  snap.show_time = false;
  ale::scenes::AddToSnapshot(s[0], ale::SampleField::kVonMises, lo, hi, &snap, K);
  ASSERT_EQ(snap.meshes.size(), 1u);
  const auto& pos = snap.meshes[0].positions;
  ASSERT_EQ(pos.size(), s[0].surface.size());
  double worst = 0;
  for (std::size_t i = 0; i < pos.size(); ++i) {
    const Vec3 want = s[0].surface.reference[i] + K * (s[0].surface.position[i] - s[0].surface.reference[i]);
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(pos[i][k] - want[k]));
  }
  EXPECT_LT(worst, 1e-6);  // float rounding of metres
  // The tip face's centroid, undeformed and deformed (its sampled points): the warped tip lies K
  // times as far from the undeformed one.
  Vec3 ref_tip = Vec3::Zero(), cur_tip = Vec3::Zero();
  int n_tip = 0;
  for (std::size_t i = 0; i < s[0].surface.size(); ++i)
    if (s[0].surface.reference[i].x() > beam.L - 1e-9) ref_tip += s[0].surface.reference[i], cur_tip += s[0].surface.position[i], ++n_tip;
  ASSERT_GT(n_tip, 10);
  ref_tip /= n_tip;
  cur_tip /= n_tip;
  EXPECT_LT((cur_tip - beam.Tip()).norm(), 1e-3);  // the face's mean point is the model's tip
  const Vec3 warped_tip = ref_tip + K * (cur_tip - ref_tip);
  ASSERT_LT(warped_tip.z(), -0.2);
  ViewCamera c = cam;
  c.eye = F3(warped_tip + Vec3(-0.6, -3.0, 0.15));
  c.target = F3(warped_tip + Vec3(-0.6, 0.0, 0.15));
  ale::render::Renderer r(kW, kH, 1);
  const Image& img = r.Render(snap, c);
  int xr = -1;
  for (int x = kW - 1; x >= 0 && xr < 0; --x)
    for (int y = 0; y < kH; ++y)
      if (IsBody(img, x, y)) {
        xr = x;
        break;
      }
  ASSERT_GE(xr, 0) << "nothing rendered";
  // The warped tip face is tilted K times as much as the true one (0.2 rad): it spans ~4 px in x,
  // its upper corner rightmost. Its vertical centre is read 8 px in, where the column crosses the
  // whole side of the beam; the centre line there lies ~0.04 m x 0.2 = 1.7 px above the tip's.
  int top = kH, bottom = -1;
  for (int y = 0; y < kH; ++y)
    if (IsBody(img, xr - 8, y)) top = std::min(top, y), bottom = std::max(bottom, y);
  const Eigen::Vector2d expect = Pinhole(c, kW, kH, warped_tip);
  std::printf("warped tip pixel measured (%.2f, %.2f), projected (%.2f, %.2f)\n", xr + 0.5, 0.5 * (top + bottom + 1),
              expect.x(), expect.y());
  EXPECT_NEAR(xr + 0.5, expect.x(), 3.0);
  EXPECT_NEAR(0.5 * (top + bottom + 1), expect.y(), 3.0);
}

TEST_F(RenderedCantilever, BodyCoversTheProjectedSurface) {
  double lo, hi;
  ale::render::Renderer r(kW, kH);
  const Image& img = r.Render(SnapshotOf(beam.m, ale::SampleField::kVonMises, &lo, &hi), cam);
  // Expected coverage: the six faces of the box at the model's positions (20 x 40 grid per
  // face), projected and filled here with an edge-function test at pixel centres.
  std::vector<char> cover(kW * kH, 0);
  const auto fill = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
    const int x0 = std::max(0, int(std::floor(std::min({a.x(), b.x(), c.x()})))),
              x1 = std::min(kW - 1, int(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, int(std::floor(std::min({a.y(), b.y(), c.y()})))),
              y1 = std::min(kH - 1, int(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    const auto edge = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, double x, double y) {
      return (q.x() - p.x()) * (y - p.y()) - (q.y() - p.y()) * (x - p.x());
    };
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double e0 = edge(a, b, px, py), e1 = edge(b, c, px, py), e2 = edge(c, a, px, py);
        if ((e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0)) cover[y * kW + x] = 1;
      }
  };
  const double dims[3] = {beam.W, beam.H, beam.L};
  const int nu = 20, nv = 80;
  for (int k = 0; k < 3; ++k)
    for (int side = 0; side < 2; ++side) {
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      const auto P = [&](int a, int b) {
        Vec3 X;
        X[k] = side * dims[k];
        X[i] = dims[i] * a / nu;
        X[j] = dims[j] * b / nv;
        return Pinhole(cam, kW, kH, beam.m.Position(0, X));
      };
      for (int b = 0; b < nv; ++b)
        for (int a = 0; a < nu; ++a) {
          fill(P(a, b), P(a + 1, b), P(a + 1, b + 1));
          fill(P(a, b), P(a + 1, b + 1), P(a, b + 1));
        }
    }
  // Compare, excusing pixels next to the expected silhouette (rasterisation rules differ there).
  long expected = 0, rendered = 0, both = 0, bad = 0;
  for (int y = 1; y + 1 < kH; ++y)
    for (int x = 1; x + 1 < kW; ++x) {
      const bool e = cover[y * kW + x], g = IsBody(img, x, y);
      expected += e, rendered += g, both += e && g;
      if (e != g) {
        bool boundary = false;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) boundary |= cover[(y + dy) * kW + x + dx] != e;
        bad += !boundary;
      }
    }
  ASSERT_GT(expected, 2000);
  const double iou = double(both) / double(expected + rendered - both);
  EXPECT_EQ(bad, 0) << "pixels away from the silhouette that disagree";
  EXPECT_GT(iou, 0.9) << "expected " << expected << " rendered " << rendered;
}

TEST(RenderedStress, MostStressedRegionHasTheColourBarTopColour) {
  // Square section: beam theory puts the largest bending stress at the clamp's outer fibres,
  // σ = M(x) (H/2) / I with M(x) = F (L - x): the top face near x = 0. Seen from straight above,
  // lit head-on (headlight, cos = 1), that face shows its field colour unchanged.
  Cantilever beam(0.1, 0.1, -4e4);
  double lo, hi;
  auto snap = SnapshotOf(beam.m, ale::SampleField::kVonMises, &lo, &hi);
  snap.color_bar = {true, "von_mises", "Pa", lo, hi};
  ViewCamera cam;
  const Vec3 root_top(0.02, 0.0, 0.5 * beam.H);
  cam.eye = F3(root_top + Vec3(0, 0, 0.6));
  cam.target = F3(root_top);
  cam.up = {1, 0, 0};
  ale::render::Renderer r(320, 240);
  const Image& img = r.Render(snap, cam);
  const Eigen::Vector2d p = Pinhole(cam, 320, 240, beam.m.Position(0, Vec3(0.5 * beam.W, beam.H, 0.02)));
  const auto* px = img.pixel(int(p.x()), int(p.y()));
  const ale::render::Rgb top = ale::render::MapColor(1.0);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(px[c], 255.0 * top[c], 12.0) << "channel " << c << " at pixel (" << p.x() << ", " << p.y() << ")";
  // And the low end: the top face near the tip (M -> 0) is far from the top colour.
  const Eigen::Vector2d q = Pinhole(cam, 320, 240, beam.m.Position(0, Vec3(0.5 * beam.W, beam.H, 0.4)));
  if (q.x() >= 0 && q.x() < 320 && q.y() >= 0 && q.y() < 240) {
    const auto* pq = img.pixel(int(q.x()), int(q.y()));
    EXPECT_GT(std::abs(pq[0] - 255.0 * top[0]) + std::abs(pq[2] - 255.0 * top[2]), 40.0);
  }
}

// ------------------------------------------------------------------------------------------
// ParaView output read back by VTK's own reader (python3-vtk9, Debian's /usr/bin/python3).

int Sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

bool HaveVtkPython() { return Sh("/usr/bin/python3 -c 'import vtk' >/dev/null 2>&1") == 0; }

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(VtuOutput, ReadBackByVtkWithHexahedraOfPositiveVolume) {
  if (!HaveVtkPython()) GTEST_SKIP() << "python3-vtk9 is not importable by /usr/bin/python3 (apt-get install python3-vtk9)";
  Cantilever beam(0.1, 0.1, -4e4);
  ale::SamplingOptions so;
  so.face_resolution = 2;
  so.volume_resolution = 3;
  const std::vector<ale::BodySampling> s{ale::SampleBody(beam.m, 0, so)};
  const fs::path dir = fs::temp_directory_path() / ("ale_vtu_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path vtu = dir / "cantilever.vtu";
  ale::render::WriteVtu(vtu.string(), ale::scenes::MakeHexGrid(s));
  const fs::path script = dir / "read.py", out = dir / "out.txt";
  std::ofstream(script) << R"(import sys, vtk
r = vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(sys.argv[1]); r.Update()
g = r.GetOutput()
types = set(g.GetCellType(i) for i in range(g.GetNumberOfCells()))
q = vtk.vtkCellSizeFilter(); q.SetInputData(g); q.ComputeVolumeOn(); q.Update()
va = q.GetOutput().GetCellData().GetArray('Volume')
vol = [va.GetValue(i) for i in range(va.GetNumberOfTuples())]
d = g.GetPointData().GetArray('displacement')
dz = max(abs(d.GetComponent(i, 2)) for i in range(d.GetNumberOfTuples()))
names = sorted(g.GetPointData().GetArrayName(i) for i in range(g.GetPointData().GetNumberOfArrays()))
print(g.GetNumberOfPoints(), g.GetNumberOfCells(), ','.join(map(str, sorted(types))), min(vol), sum(vol), dz,
      ','.join(names))
)";
  ASSERT_EQ(Sh("/usr/bin/python3 " + script.string() + " " + vtu.string() + " > " + out.string()), 0) << Slurp(out);
  std::istringstream in(Slurp(out));
  long np = 0, nc = 0;
  std::string types, names;
  double vmin = 0, vsum = 0, dz = 0;
  in >> np >> nc >> types >> vmin >> vsum >> dz >> names;
  EXPECT_EQ(np, 8L * 4 * 4 * 4);  // 8 elements, (3 + 1)^3 points each
  EXPECT_EQ(nc, 8L * 27);
  EXPECT_EQ(types, "12");        // VTK_HEXAHEDRON only
  EXPECT_GT(vmin, 0.0);
  EXPECT_NEAR(vsum, beam.L * beam.W * beam.H, 1e-3 * beam.L * beam.W * beam.H);  // small strain: volume kept
  EXPECT_NEAR(dz, -beam.Tip().z(), 2e-3 * std::abs(beam.Tip().z()));          // largest |u_z| at the tip face
  EXPECT_EQ(names, "axial_strain,displacement,reference,von_mises");
  fs::remove_all(dir);
}

// ------------------------------------------------------------------------------------------
// The runner: frames at the requested rate of simulated time; nothing without --render.

ale::scenes::Scene* Find(std::vector<std::unique_ptr<ale::scenes::Scene>>& all, const std::string& name) {
  for (auto& s : all)
    if (s->name() == name) return s.get();
  return nullptr;
}

fs::path TempDir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("ale_render_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

ale::scenes::RunOutcome RunCantilever(const fs::path& out, const ale::scenes::RenderOptions& ro) {
  auto all = ale::scenes::MakeAllScenes();
  ale::scenes::Scene* sc = Find(all, "cantilever");
  EXPECT_NE(sc, nullptr);
  const ale::scenes::ParamSet p(sc->params(), {{"mode", "dynamic"}, {"t_end", "0.002"}, {"dt", "1e-4"}, {"elements", "2"}});
  ale::scenes::RunOptions opt;
  opt.out_dir = out.string();
  opt.render = ro;
  return ale::scenes::RunScene(*sc, p, opt);
}

TEST(SceneRender, RunWithoutRenderMakesNoGlContextAndNoFrames) {
  const long before = ale::render::Renderer::ContextsCreated();
  const fs::path out = TempDir("off");
  const auto r = RunCantilever(out, {});
  ASSERT_EQ(r.exit_code, 0) << r.message;
  EXPECT_EQ(ale::render::Renderer::ContextsCreated(), before);
  EXPECT_FALSE(fs::exists(out / "frames"));
  EXPECT_FALSE(fs::exists(out / "vtk"));
  fs::remove_all(out);
}

TEST(SceneRender, RenderedRunMakesOneContextAndFramesAtTheSimulatedRate) {
  const long before = ale::render::Renderer::ContextsCreated();
  const fs::path out = TempDir("on");
  ale::scenes::RenderOptions ro;
  ro.render = true;
  ro.vtk = true;
  ro.fps = 2500;  // every 4e-4 s of the 2e-3 s run (20 steps of 1e-4): t = 0, 4e-4, ..., 2e-3
  ro.width = 160;
  ro.height = 120;
  ro.video = false;
  const auto r = RunCantilever(out, ro);
  ASSERT_EQ(r.exit_code, 0) << r.message;
  EXPECT_EQ(ale::render::Renderer::ContextsCreated(), before + 1);
  long pngs = 0, vtus = 0;
  for (const auto& e : fs::directory_iterator(out / "frames")) pngs += e.path().extension() == ".png";
  for (const auto& e : fs::directory_iterator(out / "vtk")) vtus += e.path().extension() == ".vtu";
  EXPECT_EQ(pngs, 6);
  EXPECT_EQ(vtus, 6);
  const std::string pvd = Slurp(out / "cantilever.pvd");
  EXPECT_NE(pvd.find("timestep=\"0.002"), std::string::npos) << pvd;
  unsigned char sig[8] = {};
  std::ifstream(out / "frames" / "frame_00005.png", std::ios::binary).read(reinterpret_cast<char*>(sig), 8);
  EXPECT_EQ(sig[1], 'P');
  EXPECT_EQ(sig[2], 'N');
  const auto summary = nlohmann::json::parse(Slurp(out / "summary.json"));
  EXPECT_EQ(summary["results"]["frames"].get<double>(), 6.0);
  fs::remove_all(out);
}

TEST(SceneRenderCli, RenderOptionsAreCheckedAndVideoOrNoteIsReported) {
  const fs::path out = TempDir("cli");
  const std::string bin = ALE_SCENE_BIN;
  const std::string base = bin + " run cantilever --set mode=dynamic --set t_end=0.001 --set elements=2 --out " + out.string();
  EXPECT_EQ(Sh(base + " --render --size 10x10 2>/dev/null"), 2);
  EXPECT_EQ(Sh(base + " --render --field pressure 2>/dev/null"), 2);
  EXPECT_EQ(Sh(base + " --render --camera orbit 2>/dev/null"), 2);
  EXPECT_EQ(Sh(base + " --render --fps 0 2>/dev/null"), 2);
  EXPECT_EQ(Sh(base + " --render --warp big 2>/dev/null"), 2);
  EXPECT_EQ(Sh(base + " --render --warp 1e9 2>/dev/null"), 2);
  EXPECT_EQ(Sh(base + " --render --aa 0 2>/dev/null"), 2);
  EXPECT_EQ(Sh(base + " --render --aa 17 2>/dev/null"), 2);
  EXPECT_EQ(Sh(base + " --render --floor maybe 2>/dev/null"), 2);
  EXPECT_EQ(Sh(base + " --render --range 5,1 2>/dev/null"), 2);
  EXPECT_EQ(Sh(base + " --render --camera corotating --up 0,0,0 2>/dev/null"), 2);
  ASSERT_EQ(Sh(base + " --render --fps 1000 --size 64x48 --field displacement --camera follow --warp 25 --aa 2 --floor off "
                      "--range 0,1e-3 2>/dev/null"),
            0);
  EXPECT_TRUE(fs::exists(out / "frames" / "frame_00001.png"));
  const auto summary = nlohmann::json::parse(Slurp(out / "summary.json"));
  EXPECT_EQ(summary["results"]["frames_warp"].get<double>(), 25.0);
  EXPECT_EQ(summary["results"]["frames_field"].get<std::string>(), "displacement");
  const std::string video = summary["results"]["video"].get<std::string>();
  if (Sh("command -v ffmpeg >/dev/null 2>&1") == 0) {
    EXPECT_TRUE(fs::exists(out / "cantilever.mp4")) << video;
  } else {
    EXPECT_NE(video.find("ffmpeg is not installed"), std::string::npos) << video;
  }
  fs::remove_all(out);
}

}  // namespace
