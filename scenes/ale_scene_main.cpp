// ale_scene: list, describe and run the scenes (public command-line contract, see --help).
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "run_output.hpp"
#include "scene.hpp"
#include "plot_cli.hpp"
#include "sweep.hpp"

namespace {

using namespace ale::scenes;

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

const char kUsage[] =
    "usage: ale_scene list\n"
    "       ale_scene describe SCENE\n"
    "       ale_scene run SCENE [--set NAME=VALUE]... [--out DIR]\n"
    "                 [--render] [--fps N] [--size WxH] [--field NAME] [--vtk] [--resolution N]\n"
    "                 [--camera fit|fixed|follow|refit|corotating] [--eye X,Y,Z] [--target X,Y,Z]\n"
    "                 [--view X,Y,Z] [--up X,Y,Z] [--warp K] [--aa N] [--floor on|off] [--range LO,HI]\n"
    "       ale_scene resume DIR\n"
    "       ale_scene plot DIR [COLUMN[+COLUMN...]]... [--out PLOTDIR] [--x COLUMN]\n"
    "       ale_scene sweep [SCENE] [--study FILE] [--grid NAME=V1,V2,...] [--random NAME=DIST] ...\n"
    "       ale_scene sweep --resume DIR | --collect DIR      (options: ale_scene sweep --help)\n"
    "       ale_scene --help\n"
    "\n"
    "commands:\n"
    "  list      print the scenes, one line each: NAME  SUMMARY\n"
    "  describe  print the parameters of SCENE (type, default, unit, meaning, range) as JSON\n"
    "  run       run SCENE; writes DIR/history.csv and DIR/summary.json (default DIR: out/SCENE)\n"
    "  resume    continue the run in DIR from its last checkpoint (DIR/checkpoint.bin, written every\n"
    "            checkpoint_every seconds of simulated time, or of load factor lambda in statics, and\n"
    "            when a run is interrupted): history.csv is cut back to the checkpoint and continued, the\n"
    "            summary's counters continue; the results equal those of an uninterrupted run (every scene)\n"
    "  sweep     parameter study: one `run` per point of a grid or of random samples, on this machine or as\n"
    "            a Slurm job array; gathers the points' summaries into DIR/sweep.csv and plots\n"
    "  plot      sensor plots of a run: DIR/history.csv against t (lambda for statics), the events of\n"
    "            DIR/summary.json marked, one PNG per COLUMN (COLUMN+COLUMN: curves in one plot; none:\n"
    "            every column, and the energies together) in DIR/plots/ (gnuplot; options: plot --help)\n"
    "\n"
    "options of run:\n"
    "  --set NAME=VALUE  override a parameter (repeatable; the last one of a name wins)\n"
    "  --out DIR         output directory\n"
    "  --render          render frames headless (OSMesa) to DIR/frames/frame_%05d.png at --fps per\n"
    "                    second of SIMULATED time (statics: per unit of load factor), then DIR/SCENE.mp4\n"
    "                    if ffmpeg is installed (a note says so when it is not)\n"
    "  --fps N           frames per simulated second (default 25)\n"
    "  --size WxH        image size in pixels (default 1280x720)\n"
    "  --field NAME      colour field: von_mises [Pa] (Cauchy stress), axial_strain [-] (Green E_hh),\n"
    "                    displacement [m] (default: the scene's, von_mises for every scene)\n"
    "  --warp K          draw the displacement from the reference placement times K (deploy/retract: from\n"
    "                    the undeformed beam at the current flow), like ParaView's warp by vector; the frame\n"
    "                    says \"displacement x K\" (default: the scene's: 40 deploy, 20 retract, else 1)\n"
    "  --aa N            anti-aliasing, N samples per pixel (multisampling; default 4, 1 = off)\n"
    "  --floor on|off    a floor grid under the bodies with a scale bar of one grid spacing (default on)\n"
    "  --range LO,HI     fixed colour range [SI unit of the field]; default: robust (0.2 % and 99.8 %\n"
    "                    quantiles; from 0 for von_mises and displacement), rounded to nice ends, growing\n"
    "  --resolution N    sampling grid per element face, N x N (default 10)\n"
    "  --vtk             ParaView output at the same rate: DIR/vtk/SCENE_%05d.vtu (linear hexahedra,\n"
    "                    4 x 4 x 4 per element; reference, displacement and the fields) and DIR/SCENE.pvd\n"
    "  --camera PRESET   fit (everything shown so far in view: follows a growing body, zooms out only),\n"
    "                    fixed (--eye, --target), follow (tracks the scene's focus point, e.g. the beam tip),\n"
    "                    refit (fits each frame anew: a sequence of load steps), corotating (turns with the\n"
    "                    bodies' rigid rotation, e.g. a spinning hub's). Default: the scene's view (fit; helix\n"
    "                    refit; the hub scenes corotating, down the spin axis)\n"
    "  --eye X,Y,Z, --target X,Y,Z   fixed camera [m];  --view X,Y,Z   view direction of the other presets;\n"
    "  --up X,Y,Z        the camera's up direction (default: the scene's)\n"
    "  Without --render and --vtk nothing is sampled or rendered (no GL context is made).\n"
    "\n"
    "SIGINT/SIGTERM stop the scene at its next step (status \"interrupted\"; resumable scenes also write\n"
    "DIR/checkpoint.bin there, so `ale_scene resume DIR` continues); a second one aborts.\n"
    "exit status: 0 ok, 1 scene failed, 2 bad command line or parameter, 130 interrupted\n";

volatile std::sig_atomic_t g_stop = 0;
volatile std::sig_atomic_t g_stderr_tty = 0;

extern "C" void OnStopSignal(int sig) {
  if (g_stop) {  // second signal: give up at once
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_stop = 1;
  if (g_stderr_tty) {
    static const char msg[] =
        "\nale_scene: stopping at the next step (signal again to abort)\n";
    ssize_t r = ::write(STDERR_FILENO, msg, sizeof msg - 1);
    (void)r;
  }
}

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// Prints the message (and a pointer to --help for command-line syntax errors); returns 2.
int UsageError(const std::string& msg, bool hint = true) {
  std::fprintf(stderr, "ale_scene: %s\n%s", msg.c_str(), hint ? "(see ale_scene --help)\n" : "");
  return kExitUsage;
}

bool IsHelp(const std::string& a) { return a == "--help" || a == "-h"; }

std::string SceneNames(const std::vector<std::unique_ptr<Scene>>& scenes) {
  std::string s;
  for (const auto& sc : scenes) s += (s.empty() ? "" : ", ") + sc->name();
  return s.empty() ? "none" : s;
}

Scene* FindScene(const std::vector<std::unique_ptr<Scene>>& scenes, const std::string& name) {
  for (const auto& sc : scenes) {
    if (sc->name() == name) return sc.get();
  }
  return nullptr;
}

bool IsRenderOption(const std::string& a) {
  const std::string name = a.substr(0, a.find('='));
  for (const char* o : {"--fps", "--size", "--field", "--resolution", "--camera", "--eye", "--target", "--view", "--up",
                        "--warp", "--aa", "--floor", "--range"})
    if (name == o) return true;
  return false;
}

bool ParseVec3f(const std::string& v, ale::render::Vec3f* out) {
  char tail = 0;
  return std::sscanf(v.c_str(), "%f,%f,%f%c", &(*out)[0], &(*out)[1], &(*out)[2], &tail) == 3;
}

/// Applies one frame option; returns an error message naming the option and value, or "".
std::string ApplyRenderOption(const std::string& name, const std::string& v, RenderOptions* o) {
  char tail = 0;
  if (name == "--fps") {
    if (std::sscanf(v.c_str(), "%lf%c", &o->fps, &tail) != 1) return "--fps expects a number, got '" + v + "'";
  } else if (name == "--size") {
    if (std::sscanf(v.c_str(), "%dx%d%c", &o->width, &o->height, &tail) != 2)
      return "--size expects WxH (e.g. 1280x720), got '" + v + "'";
  } else if (name == "--field") {
    o->field = v;
    o->field_set = true;
  } else if (name == "--warp") {
    if (std::sscanf(v.c_str(), "%lf%c", &o->warp, &tail) != 1) return "--warp expects a number K (displacement x K), got '" + v + "'";
    o->warp_set = true;
  } else if (name == "--aa") {
    if (std::sscanf(v.c_str(), "%d%c", &o->samples, &tail) != 1)
      return "--aa expects an integer (samples per pixel, 1 = off), got '" + v + "'";
  } else if (name == "--floor") {
    if (v != "on" && v != "off") return "--floor expects on or off, got '" + v + "'";
    o->floor = v == "on";
  } else if (name == "--range") {
    if (std::sscanf(v.c_str(), "%lf,%lf%c", &o->range_lo, &o->range_hi, &tail) != 2)
      return "--range expects LO,HI (colour range in the field's SI unit), got '" + v + "'";
    o->range_set = true;
  } else if (name == "--resolution") {
    if (std::sscanf(v.c_str(), "%d%c", &o->face_resolution, &tail) != 1)
      return "--resolution expects an integer, got '" + v + "'";
  } else if (name == "--camera") {
    try {
      o->camera.preset = ale::render::ParseCameraPreset(v);
      o->camera_set = true;
    } catch (const std::exception& e) {
      return std::string("--camera: ") + e.what();
    }
  } else {
    ale::render::Vec3f x;
    if (!ParseVec3f(v, &x)) return name + " expects X,Y,Z, got '" + v + "'";
    if (name == "--eye") o->camera.eye = x;
    if (name == "--target") o->camera.target = x;
    if (name == "--view") {
      if (x[0] == 0 && x[1] == 0 && x[2] == 0) return "--view 0,0,0: the view direction must not be zero";
      o->camera.direction = x;
      o->view_set = true;
    }
    if (name == "--up") {
      if (x[0] == 0 && x[1] == 0 && x[2] == 0) return "--up 0,0,0: the camera's up direction must not be zero";
      o->camera.up = x;
      o->up_set = true;
    }
  }
  return "";
}

int CmdList(const std::vector<std::string>& rest) {
  if (!rest.empty()) {
    if (IsHelp(rest[0])) {
      std::fputs(kUsage, stdout);
      return kExitOk;
    }
    return UsageError("list: unexpected argument '" + rest[0] + "'");
  }
  for (const auto& sc : MakeAllScenes()) {
    std::printf("%s  %s\n", sc->name().c_str(), sc->summary().c_str());
  }
  return kExitOk;
}

int CmdDescribe(const std::vector<std::string>& rest) {
  if (!rest.empty() && IsHelp(rest[0])) {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  if (rest.empty()) return UsageError("describe: missing SCENE");
  if (rest.size() > 1) return UsageError("describe: unexpected argument '" + rest[1] + "'");
  const auto scenes = MakeAllScenes();
  const Scene* sc = FindScene(scenes, rest[0]);
  if (!sc) {
    return UsageError("unknown scene '" + rest[0] + "' (available: " + SceneNames(scenes) + ")",
                      false);
  }
  std::fputs(DescribeJson(*sc).c_str(), stdout);
  return kExitOk;
}

int CmdRun(const std::vector<std::string>& rest, const std::vector<std::string>& argv) {
  std::string scene_name, out_dir;
  bool have_scene = false, have_out = false;
  std::map<std::string, std::string> overrides;
  RenderOptions opt_render;

  for (std::size_t i = 0; i < rest.size(); ++i) {
    const std::string& a = rest[i];
    if (IsHelp(a)) {
      std::fputs(kUsage, stdout);
      return kExitOk;
    }
    if (a == "--set" || a.rfind("--set=", 0) == 0) {
      std::string kv;
      if (a == "--set") {
        if (i + 1 >= rest.size()) return UsageError("--set: missing argument NAME=VALUE");
        kv = rest[++i];
      } else {
        kv = a.substr(6);
      }
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) {
        return UsageError("--set expects NAME=VALUE, got '" + kv + "'");
      }
      overrides[kv.substr(0, eq)] = kv.substr(eq + 1);
    } else if (a == "--out" || a.rfind("--out=", 0) == 0) {
      if (a == "--out") {
        if (i + 1 >= rest.size()) return UsageError("--out: missing argument DIR");
        out_dir = rest[++i];
      } else {
        out_dir = a.substr(6);
      }
      if (out_dir.empty()) return UsageError("--out: empty directory name");
      have_out = true;
    } else if (a == "--render") {
      opt_render.render = true;
    } else if (a == "--vtk") {
      opt_render.vtk = true;
    } else if (IsRenderOption(a)) {
      const std::string name = a.substr(0, a.find('='));
      std::string val;
      if (a.find('=') != std::string::npos) {
        val = a.substr(a.find('=') + 1);
      } else {
        if (i + 1 >= rest.size()) return UsageError(name + ": missing argument");
        val = rest[++i];
      }
      const std::string err = ApplyRenderOption(name, val, &opt_render);
      if (!err.empty()) return UsageError(err);
    } else if (a.size() > 1 && a[0] == '-') {
      return UsageError("run: unknown option '" + a + "'");
    } else if (!have_scene) {
      scene_name = a;
      have_scene = true;
    } else {
      return UsageError("run: unexpected argument '" + a + "'");
    }
  }
  if (!have_scene) return UsageError("run: missing SCENE");

  const auto scenes = MakeAllScenes();
  Scene* sc = FindScene(scenes, scene_name);
  if (!sc) {
    return UsageError(
        "unknown scene '" + scene_name + "' (available: " + SceneNames(scenes) + ")", false);
  }
  ParamSet params;
  try {
    params = ParamSet(sc->params(), overrides);
  } catch (const ParameterError& e) {
    return UsageError("scene '" + scene_name + "': " + e.what(), false);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ale_scene: internal error in scene '%s': %s\n", scene_name.c_str(),
                 e.what());
    return kExitFailed;
  }
  if (!have_out) out_dir = "out/" + scene_name;

  const bool tty = ::isatty(STDERR_FILENO) == 1;
  g_stderr_tty = tty ? 1 : 0;
  InstallStopHandlers();

  try {
    opt_render.Validate();
  } catch (const ParameterError& e) {
    return UsageError(e.what());
  }
  RunOptions opt;
  opt.render = opt_render;
  opt.out_dir = out_dir;
  opt.progress = tty;
  opt.stop_requested = [] { return g_stop != 0; };
  opt.command_line = ShellJoin(argv);
  const RunOutcome r = RunScene(*sc, params, opt);

  if (r.status == "ok" && r.exit_code == 0) {
    if (tty) {
      std::fprintf(stderr, "ale_scene: %s ok: %ld steps, %.3g s -> %s\n", scene_name.c_str(),
                   r.steps, r.wall_time_s, out_dir.c_str());
    }
  } else if (r.status == "interrupted") {
    std::fprintf(stderr, "ale_scene: %s interrupted after %ld steps%s%s\n", scene_name.c_str(),
                 r.steps, r.summary_written ? "; partial results in " : "",
                 r.summary_written ? out_dir.c_str() : "");
  } else {
    std::fprintf(stderr, "ale_scene: scene '%s' failed: %s\n", scene_name.c_str(),
                 r.message.c_str());
  }
  if (!r.summary_written && r.status != "failed") {
    std::fprintf(stderr, "ale_scene: %s\n", r.message.c_str());
  }
  return r.exit_code;
}

/// The scene named by DIR/summary.json, or "" (no readable summary).
std::string SummaryScene(const std::string& dir) {
  std::ifstream in(dir + "/summary.json");
  if (!in) return "";
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("scene") || !j["scene"].is_string()) return "";
  return j["scene"].get<std::string>();
}

std::string NotResumable(const std::string& scene) {
  return "scene '" + scene + "' cannot be resumed: it writes no checkpoints";
}

int CmdResume(const std::vector<std::string>& rest, const std::vector<std::string>& argv) {
  if (!rest.empty() && IsHelp(rest[0])) {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  if (rest.empty()) return UsageError("resume: missing DIR");
  if (rest.size() > 1) return UsageError("resume: unexpected argument '" + rest[1] + "'");
  const std::string dir = rest[0];
  const auto scenes = MakeAllScenes();
  const std::string path = dir + "/" + CheckpointFileName();
  if (::access(path.c_str(), F_OK) != 0) {
    const std::string name = SummaryScene(dir);
    if (const Scene* sc = name.empty() ? nullptr : FindScene(scenes, name)) {
      bool can = false;
      try {
        can = sc->SupportsCheckpoints(ParamSet(sc->params(), {}));
      } catch (const std::exception&) {
      }
      if (!can) return UsageError(NotResumable(name), false);
    }
    return UsageError("resume: no checkpoint '" + path + "' (a run writes one every checkpoint_every seconds of "
                      "simulated time, --set checkpoint_every=T, and when it is interrupted)", false);
  }
  Checkpoint ck;
  try {
    ck = ReadCheckpoint(path);
  } catch (const std::exception& e) {
    return UsageError(std::string("resume: ") + e.what(), false);
  }
  Scene* sc = FindScene(scenes, ck.scene);
  if (!sc) {
    return UsageError("resume: the checkpoint is of scene '" + ck.scene + "', which this ale_scene does not have (available: " +
                      SceneNames(scenes) + ")", false);
  }
  ParamSet params;
  try {
    std::map<std::string, std::string> values(ck.parameters.begin(), ck.parameters.end());
    // Checkpoints written before the `locking` parameter existed ran the plain element.
    for (const ParamSpec& s : sc->params())
      if (s.name == "locking") values.emplace("locking", "none");
    params = ParamSet(sc->params(), values);
  } catch (const ParameterError& e) {
    return UsageError("resume: the checkpoint's parameters do not fit scene '" + ck.scene + "' of this ale_scene: " + e.what(),
                      false);
  }
  if (!sc->SupportsCheckpoints(params)) return UsageError(NotResumable(ck.scene), false);
  const std::string bad_history = CheckHistoryForResume(dir, ck);
  if (!bad_history.empty()) return UsageError("resume: " + bad_history, false);

  const bool tty = ::isatty(STDERR_FILENO) == 1;
  g_stderr_tty = tty ? 1 : 0;
  InstallStopHandlers();
  RunOptions opt;
  opt.out_dir = dir;
  opt.progress = tty;
  opt.stop_requested = [] { return g_stop != 0; };
  opt.command_line = ShellJoin(argv);
  opt.resume = &ck;
  const RunOutcome r = RunScene(*sc, params, opt);
  if (r.status == "ok" && r.exit_code == 0) {
    if (tty) {
      std::fprintf(stderr, "ale_scene: %s resumed at t = %g, ok: %ld steps in all -> %s\n", ck.scene.c_str(), ck.t,
                   r.steps, dir.c_str());
    }
  } else if (r.status == "interrupted") {
    std::fprintf(stderr, "ale_scene: %s interrupted again after %ld steps in all: %s\n", ck.scene.c_str(), r.steps,
                 r.message.c_str());
  } else {
    std::fprintf(stderr, "ale_scene: scene '%s' failed after resuming at t = %g: %s\n", ck.scene.c_str(), ck.t,
                 r.message.c_str());
  }
  return r.exit_code;
}

int Main(int argc, char** argv) {
  const std::vector<std::string> args(argv, argv + argc);
  if (args.size() < 2) {
    std::fputs(kUsage, stderr);
    return kExitUsage;
  }
  const std::string& cmd = args[1];
  const std::vector<std::string> rest(args.begin() + 2, args.end());
  if (IsHelp(cmd) || cmd == "help") {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  if (cmd == "list") return CmdList(rest);
  if (cmd == "describe") return CmdDescribe(rest);
  if (cmd == "run") return CmdRun(rest, args);
  if (cmd == "resume") return CmdResume(rest, args);
  if (cmd == "sweep") return ale::scenes::sweep::SweepMain(rest, args);
  if (cmd == "plot") return ale::scenes::PlotMain(rest);
  return UsageError("unknown command '" + cmd + "'");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const int rc = Main(argc, argv);
    std::fflush(stdout);
    return rc;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ale_scene: internal error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "ale_scene: internal error\n");
  }
  return kExitFailed;
}
