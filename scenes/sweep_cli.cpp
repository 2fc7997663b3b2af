// `ale_scene sweep`: the command line, the validation of a study before anything is written, the
// sweep directory's layout, and the run, resume and collect of a sweep (sweep.hpp).
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "run_output.hpp"
#include "scene.hpp"
#include "sweep.hpp"
#include "sweep_layout.hpp"

namespace ale::scenes::sweep {

namespace {

namespace fs = std::filesystem;

constexpr int kExitOk = 0, kExitFailed = 1, kExitUsage = 2, kExitInterrupted = 130;

const char kSweepUsage[] =
    "usage: ale_scene sweep [SCENE] [--study FILE] [--grid NAME=V1,V2,...]... [--random NAME=DIST]...\n"
    "                       [--samples N] [--seed S] [--set NAME=VALUE]... [--out DIR]\n"
    "                       [--plot Y[:X[:CURVES]]]... [--dry-run] [EXECUTOR OPTIONS]\n"
    "       ale_scene sweep --resume DIR [EXECUTOR OPTIONS]\n"
    "       ale_scene sweep --collect DIR\n"
    "\n"
    "A parameter study: one `ale_scene run SCENE` per point, in DIR/points/NNNN/ (point.json: the point's\n"
    "parameters, every resolved parameter and the command), gathered into DIR/sweep.csv (a row per point:\n"
    "point, the swept parameters, status, steps, newton_iterations, wall_time_s, cpu_time_s, final.* = the\n"
    "last history row, results.*, message) and DIR/plots/*.png.\n"
    "\n"
    "study:\n"
    "  --study FILE           JSON: {\"scene\": S, \"set\": {NAME: V}, \"grid\": {NAME: [V1, ...]},\n"
    "                         \"random\": {NAME: \"DIST\"}, \"samples\": N, \"seed\": S, \"plot\": [\"final.tip_z\", ...]};\n"
    "                         the options below add to it (for a parameter in both, the command line wins)\n"
    "  --grid NAME=V1,V2,...  grid values (';' between vec3 values); the points are the Cartesian product\n"
    "                         of the grids, the first one varying slowest\n"
    "  --random NAME=DIST     uniform(a,b), normal(mu,sigma), loguniform(a,b) or choice(v1,v2,...); for int\n"
    "                         parameters uniform(a,b) draws from the integers a..b\n"
    "  --samples N            random samples (with grids: every grid point with the same N samples)\n"
    "  --seed S               seed of the std::mt19937_64 stream (default 0): the same values on any machine\n"
    "  --set NAME=VALUE       a parameter fixed for every point (repeatable)\n"
    "  --out DIR              the sweep directory (default out/sweep_SCENE); it must not hold a sweep yet\n"
    "  --plot Y[:X[:CURVES]]  plot column Y of sweep.csv (final.COLUMN, results.KEY, steps, ...) against the\n"
    "                         swept parameter X (default: the first), one curve per value of the other grid\n"
    "                         parameters (CURVES named first; random samples are points coloured by another\n"
    "                         random parameter): DIR/plots/Y_vs_X.png (gnuplot)\n"
    "  --dry-run              validate, write DIR (and DIR/sweep.sbatch for slurm), run nothing;\n"
    "                         `--resume DIR` runs it later\n"
    "  Every point is checked before anything is written or run: by the parameter checks of `run`, then\n"
    "  by the scene's own checks of combined parameters (each point is started and stopped before its\n"
    "  first step). A bad point: exit status 2, the message names it.\n"
    "\n"
    "executor options:\n"
    "  --executor local|slurm local (default): child processes `ale_scene run` on this machine, with a\n"
    "                         progress bar on a terminal; slurm: one job array, a task per point\n"
    "  --jobs N               at most N points at once (local: default CPUs / threads per point;\n"
    "                         slurm: the array's %N throttle, default none)\n"
    "  --partition P  --time T  --mem M  --cpus-per-task N (default: the points' threads)\n"
    "  --job-name NAME        (default ale_sweep_SCENE)          passed to sbatch\n"
    "  --sbatch-option OPT    any other sbatch option, as it is (repeatable): --sbatch-option=--account=A\n"
    "  --detach               submit and return (the job id on stdout); gather later with --collect DIR\n"
    "  --poll SECONDS         squeue polling interval while waiting for the array (default 5)\n"
    "\n"
    "  --resume DIR           run DIR's points that are not ok (failed, interrupted or not run): from their\n"
    "                         checkpoint (`ale_scene resume`) where they have one, else afresh; points that\n"
    "                         are ok are never recomputed; then gather\n"
    "  --collect DIR          gather DIR's points into sweep.csv and the plots (e.g. after --detach)\n"
    "\n"
    "SIGINT/SIGTERM: the running points get one SIGTERM (or the array is cancelled), checkpoint and stop;\n"
    "the sweep gathers what is done and exits with 130; a second signal kills the local points (SIGKILL,\n"
    "no checkpoint) or stops waiting for the cancelled array.\n"
    "exit status: 0 every point ok (--detach: submitted; --dry-run: valid), 1 some point failed, was\n"
    "interrupted or has not run, 2 bad study or command line (nothing run), 130 the sweep was interrupted\n";

int Usage(const std::string& msg) {
  std::fprintf(stderr, "ale_scene: sweep: %s\n", msg.c_str());
  return kExitUsage;
}

struct Options {
  std::string scene;
  std::string study_file;
  std::vector<std::pair<std::string, std::string>> grid, random;  // NAME, raw text
  std::map<std::string, std::string> set;
  long samples = -1;
  bool have_seed = false;
  std::uint64_t seed = 0;
  std::string out;
  std::vector<PlotSpec> plots;
  bool dry_run = false;
  std::string resume_dir, collect_dir;
  std::string executor = "local";
  int jobs = 0;
  SlurmOptions slurm;
  bool have_cpus = false;
  std::vector<std::string> study_options, slurm_options;  // as given, for conflict messages
};

bool ParseLong(const std::string& s, long lo, long* out) {
  if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 18) return false;
  *out = std::strtol(s.c_str(), nullptr, 10);
  return *out >= lo;
}

/// NAME=VALUE into its parts; false if there is no '=' or the name is empty.
bool SplitAssign(const std::string& kv, std::string* name, std::string* value) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0) return false;
  *name = kv.substr(0, eq);
  *value = kv.substr(eq + 1);
  return true;
}

PlotSpec ParsePlot(const std::string& s) {
  PlotSpec p;
  const auto a = s.find(':');
  p.y = s.substr(0, a);
  if (a != std::string::npos) {
    const auto b = s.find(':', a + 1);
    p.x = s.substr(a + 1, b == std::string::npos ? std::string::npos : b - a - 1);
    if (b != std::string::npos) p.curves = s.substr(b + 1);
  }
  return p;
}

/// Parses the command line into `o`; returns an error message or "".
std::string ParseOptions(const std::vector<std::string>& args, Options* o, bool* help) {
  static const std::set<std::string> kValued = {
      "--study", "--grid",     "--random",        "--samples", "--seed",          "--set",      "--out",
      "--plot",  "--resume",   "--collect",       "--executor", "--jobs",         "--partition", "--time",
      "--mem",   "--cpus-per-task", "--job-name", "--sbatch-option", "--poll"};
  static const std::set<std::string> kStudy = {"--study", "--grid", "--random", "--samples", "--seed",
                                               "--set",   "--out",  "--plot",   "--dry-run"};
  static const std::set<std::string> kSlurm = {"--partition", "--time",          "--mem",    "--cpus-per-task",
                                               "--job-name",  "--sbatch-option", "--detach", "--poll"};
  bool have_scene = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      *help = true;
      return "";
    }
    if (a.size() < 2 || a[0] != '-') {
      if (have_scene) return "unexpected argument '" + a + "' (one SCENE)";
      o->scene = a;
      have_scene = true;
      o->study_options.push_back("SCENE");
      continue;
    }
    std::string name = a, v;
    const auto eq = a.find('=');
    if (eq != std::string::npos) name = a.substr(0, eq);
    if (kValued.count(name)) {
      if (eq != std::string::npos) {
        v = a.substr(eq + 1);
      } else {
        if (i + 1 >= args.size()) return name + ": missing argument";
        v = args[++i];
      }
    } else if (eq != std::string::npos || (name != "--dry-run" && name != "--detach")) {
      return "unknown option '" + a + "' (see ale_scene sweep --help)";
    }
    if (kStudy.count(name)) o->study_options.push_back(name);
    if (kSlurm.count(name)) o->slurm_options.push_back(name);
    std::string k, x;
    long n = 0;
    if (name == "--study") {
      o->study_file = v;
    } else if (name == "--grid" || name == "--random" || name == "--set") {
      if (!SplitAssign(v, &k, &x)) return name + " expects NAME=" + (name == "--set" ? "VALUE" : name == "--grid" ? "V1,V2,..." : "DIST(...)") + ", got '" + v + "'";
      if (name == "--set") o->set[k] = x;
      else (name == "--grid" ? o->grid : o->random).emplace_back(k, x);
    } else if (name == "--samples") {
      if (!ParseLong(v, 1, &n)) return "--samples expects an integer >= 1, got '" + v + "'";
      o->samples = n;
    } else if (name == "--seed") {
      char* end = nullptr;
      errno = 0;
      const unsigned long long s = std::strtoull(v.c_str(), &end, 10);
      if (v.empty() || v[0] == '-' || *end || errno == ERANGE) return "--seed expects an integer in 0..2^64-1, got '" + v + "'";
      o->seed = s;
      o->have_seed = true;
    } else if (name == "--out") {
      if (v.empty()) return "--out: empty directory name";
      o->out = v;
    } else if (name == "--plot") {
      const PlotSpec p = ParsePlot(v);
      if (p.y.empty()) return "--plot expects Y[:X[:CURVES]] (e.g. final.tip_z:speed:nominal), got '" + v + "'";
      o->plots.push_back(p);
    } else if (name == "--dry-run") {
      o->dry_run = true;
    } else if (name == "--resume" || name == "--collect") {
      if (v.empty()) return name + ": empty directory name";
      (name == "--resume" ? o->resume_dir : o->collect_dir) = v;
    } else if (name == "--executor") {
      if (v != "local" && v != "slurm") return "--executor '" + v + "': must be local or slurm";
      o->executor = v;
    } else if (name == "--jobs") {
      if (!ParseLong(v, 1, &n) || n > 100000) return "--jobs expects an integer in 1..100000, got '" + v + "'";
      o->jobs = static_cast<int>(n);
    } else if (name == "--cpus-per-task") {
      if (!ParseLong(v, 1, &n) || n > 100000) return "--cpus-per-task expects an integer >= 1, got '" + v + "'";
      o->slurm.cpus_per_task = static_cast<int>(n);
      o->have_cpus = true;
    } else if (name == "--partition" || name == "--time" || name == "--mem" || name == "--job-name") {
      if (v.empty() || v.find_first_of(" \t\r\n'\"\\$`") != std::string::npos)
        return name + " '" + v + "': must be one word (no blanks, quotes, '$' or '\\')";
      (name == "--partition" ? o->slurm.partition : name == "--time" ? o->slurm.time : name == "--mem" ? o->slurm.mem : o->slurm.job_name) = v;
    } else if (name == "--sbatch-option") {
      if (v.empty() || v[0] != '-') return "--sbatch-option '" + v + "': expected an sbatch option such as --account=A";
      o->slurm.extra.push_back(v);
    } else if (name == "--detach") {
      o->slurm.detach = true;
    } else if (name == "--poll") {
      char* end = nullptr;
      const double s = std::strtod(v.c_str(), &end);
      if (v.empty() || *end || !(s >= 0.05 && s <= 3600)) return "--poll expects seconds in [0.05, 3600], got '" + v + "'";
      o->slurm.poll_s = s;
    }
  }
  if (!o->resume_dir.empty() && !o->collect_dir.empty()) return "--resume and --collect exclude each other";
  const std::string mode = !o->resume_dir.empty() ? "--resume" : !o->collect_dir.empty() ? "--collect" : "";
  if (!mode.empty() && !o->study_options.empty()) {
    return o->study_options[0] + " cannot be combined with " + mode + ": the study of a sweep is in its sweep.json";
  }
  if (mode == "--collect" && (o->jobs || o->executor != "local" || !o->slurm_options.empty()))
    return "--collect takes no executor options: it only gathers";
  if (o->executor != "slurm" && !o->slurm_options.empty())
    return o->slurm_options[0] + " is an option of --executor slurm";
  return "";
}

Scene* FindSceneByName(const std::vector<std::unique_ptr<Scene>>& scenes, const std::string& name) {
  for (const auto& s : scenes)
    if (s->name() == name) return s.get();
  return nullptr;
}

std::string SceneList(const std::vector<std::unique_ptr<Scene>>& scenes) {
  std::string s;
  for (const auto& sc : scenes) s += (s.empty() ? "" : ", ") + sc->name();
  return s;
}

int CpuCount() {
  const long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : 1;
}

std::string Now() { return IsoTimeUtc(std::chrono::system_clock::now()); }

/// Checks the plots against the swept parameters and the scene's history columns.
void CheckPlots(const std::vector<PlotSpec>& plots, const std::vector<std::string>& swept,
                const std::vector<std::string>& columns) {
  const auto is_swept = [&](const std::string& n) { return std::find(swept.begin(), swept.end(), n) != swept.end(); };
  std::string swept_list;
  for (const auto& s : swept) swept_list += (swept_list.empty() ? "" : ", ") + s;
  for (const PlotSpec& p : plots) {
    const std::string what = "plot '" + p.y + (p.x.empty() ? "" : ":" + p.x) + (p.curves.empty() ? "" : ":" + p.curves) + "'";
    if (!p.x.empty() && !is_swept(p.x)) throw ParameterError(what + ": x '" + p.x + "' is not a swept parameter (" + swept_list + ")");
    if (!p.curves.empty() && (!is_swept(p.curves) || p.curves == p.x))
      throw ParameterError(what + ": curves '" + p.curves + "' must be another swept parameter (" + swept_list + ")");
    const bool plain = p.y == "steps" || p.y == "newton_iterations" || p.y == "wall_time_s" || p.y == "cpu_time_s";
    const bool result = p.y.rfind("results.", 0) == 0 && p.y.size() > 8;
    bool final = false;
    std::string cols;
    for (const auto& c : columns) {
      final = final || p.y == "final." + c;
      cols += (cols.empty() ? "" : ", ") + c;
    }
    if (p.y.rfind("final.", 0) == 0 && columns.empty() && p.y.size() > 6) final = true;  // columns unknown
    if (!plain && !result && !final) {
      throw ParameterError(what + ": y must be final.COLUMN (" + (cols.empty() ? "the scene's history columns" : cols) +
                           "), results.KEY, steps, newton_iterations, wall_time_s or cpu_time_s");
    }
  }
}

struct Report {
  long ok = 0, failed = 0, interrupted = 0, missing = 0;
  std::vector<std::string> problems;
};

Report Summarize(const Table& t) {
  Report r;
  const auto col = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(t.columns.begin(), t.columns.end(), n) - t.columns.begin());
  };
  const std::size_t cs = col("status"), cm = col("message");
  for (const auto& row : t.rows) {
    const std::string& s = row[cs];
    if (s == "ok") {
      ++r.ok;
      continue;
    }
    (s == "interrupted" ? r.interrupted : s == "missing" ? r.missing : r.failed)++;
    if (r.problems.size() < 10) r.problems.push_back("point " + row[0] + " " + s + ": " + row[cm]);
  }
  return r;
}

/// Gathers DIR into sweep.csv and the plots and reports; returns the exit status.
int Gather(const SweepInfo& info, bool interrupted, const std::string& note) {
  const Table t = GatherTable(info);
  WriteCsv(info.dir + "/sweep.csv", t);
  std::vector<std::string> notes;
  const auto pngs = WritePlots(info, t, &notes);
  const Report r = Summarize(t);
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  for (const auto& n : notes) std::fprintf(stderr, "ale_scene: sweep: %s\n", n.c_str());
  const bool all_ok = r.ok == info.points;
  if (!all_ok || tty || interrupted) {
    std::fprintf(stderr, "ale_scene: sweep of %s: %ld points: %ld ok, %ld failed, %ld interrupted, %ld not run -> %s/sweep.csv%s\n",
                 info.scene.c_str(), info.points, r.ok, r.failed, r.interrupted, r.missing, info.dir.c_str(),
                 pngs.empty() ? "" : (" and " + std::to_string(pngs.size()) + " plot(s) in " + info.dir + "/plots").c_str());
    for (const auto& p : r.problems) std::fprintf(stderr, "  %s\n", p.c_str());
    if (r.failed + r.interrupted + r.missing > static_cast<long>(r.problems.size()))
      std::fprintf(stderr, "  ... (all in %s/sweep.csv)\n", info.dir.c_str());
    if (!note.empty()) std::fprintf(stderr, "ale_scene: sweep: %s\n", note.c_str());
    if (!all_ok && note.empty())
      std::fprintf(stderr, "ale_scene: sweep: rerun the points that are not ok with: ale_scene sweep --resume %s\n",
                   info.dir.c_str());
  }
  if (interrupted) return kExitInterrupted;
  return all_ok ? kExitOk : kExitFailed;
}

int MaxThreads(const SweepInfo& info) { return std::max(1, info.doc.value("max_threads", 1)); }

/// Runs the points `todo` of the sweep with the executor of `o`, then gathers.
int Execute(SweepInfo& info, const std::vector<long>& todo, const Options& o) {
  InstallSweepStopHandlers();
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  if (o.executor == "local") {
    LocalOptions lo;
    lo.jobs = o.jobs > 0 ? o.jobs : std::max(1, CpuCount() / MaxThreads(info));
    lo.progress = tty;
    OrderedJson sub;
    sub["executor"] = "local";
    sub["jobs"] = lo.jobs;
    sub["points"] = todo;
    sub["started_at"] = Now();
    info.doc["submissions"].push_back(sub);
    WriteSweepJson(info);
    const bool done = RunLocal(info, todo, lo);
    return Gather(info, !done, done ? "" : "interrupted: continue with ale_scene sweep --resume " + info.dir);
  }
  SlurmOptions so = o.slurm;
  so.max_running = o.jobs;
  if (so.job_name.empty()) so.job_name = "ale_sweep_" + info.scene;
  if (!o.have_cpus) so.cpus_per_task = MaxThreads(info);
  so.progress = tty;
  const SlurmOutcome r = RunSlurm(&info, todo, so);
  if (!r.submitted) {
    std::fprintf(stderr, "ale_scene: sweep: %s\nale_scene: sweep: nothing was submitted; fix the options and run "
                 "ale_scene sweep --resume %s --executor slurm ...\n", r.error.c_str(), info.dir.c_str());
    return kExitFailed;
  }
  if (so.detach) {
    std::printf("%s\n", r.job_id.c_str());
    std::fprintf(stderr, "ale_scene: sweep: submitted job array %s (%zu tasks) for %s; gather with: ale_scene sweep --collect %s\n",
                 r.job_id.c_str(), todo.size(), info.dir.c_str(), info.dir.c_str());
    return kExitOk;
  }
  if (!r.error.empty()) {
    Gather(info, false, r.error);
    return kExitFailed;
  }
  return Gather(info, r.interrupted,
                r.interrupted ? "interrupted: job array " + r.job_id + " cancelled; continue with ale_scene sweep --resume " + info.dir
                              : "");
}

bool ReadText(const std::string& path, std::string* text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::stringstream ss;
  ss << in.rdbuf();
  *text = ss.str();
  return true;
}

/// A new sweep: the study from the file and the options, validated point by point before DIR is
/// written; then run (or only laid out with --dry-run).
int Fresh(const Options& o, const std::vector<std::string>& argv) {
  Study st;
  if (!o.study_file.empty()) {
    std::string text;
    if (!ReadText(o.study_file, &text)) return Usage("cannot read study file '" + o.study_file + "': " + std::strerror(errno));
    ReadStudyJson(text, o.study_file, &st);
  }
  if (!o.scene.empty() && !st.scene.empty() && o.scene != st.scene)
    return Usage("SCENE '" + o.scene + "' differs from the study file's scene '" + st.scene + "'");
  if (!o.scene.empty()) st.scene = o.scene;
  const auto scenes = MakeAllScenes();
  if (st.scene.empty()) return Usage("missing SCENE (or a study file with \"scene\"); scenes: " + SceneList(scenes));
  Scene* sc = FindSceneByName(scenes, st.scene);
  if (!sc) return Usage("unknown scene '" + st.scene + "' (available: " + SceneList(scenes) + ")");
  const std::vector<ParamSpec> specs = sc->params();
  const auto type_of = [&](const std::string& n) {
    for (const auto& s : specs)
      if (s.name == n) return s.type;
    return ParamSpec::Type::kReal;  // unknown: refused by ExpandPoints with the list of names
  };
  for (const auto& [k, v] : o.set) st.fixed[k] = v;
  const auto drop = [&](const std::string& n) {
    for (auto* axes : {&st.grid, &st.random})
      axes->erase(std::remove_if(axes->begin(), axes->end(), [&](const Axis& a) { return a.name == n; }), axes->end());
  };
  for (const auto& [k, v] : o.grid) {
    drop(k);
    Axis ax;
    ax.name = k;
    ax.values = SplitValues(v, type_of(k), "--grid " + k);
    st.grid.push_back(ax);
  }
  for (const auto& [k, v] : o.random) {
    drop(k);
    Axis ax;
    ax.name = k;
    ax.dist.text = v;
    st.random.push_back(ax);
  }
  if (o.samples > 0) st.samples = o.samples;
  if (o.have_seed) st.seed = o.seed;
  st.plots.insert(st.plots.end(), o.plots.begin(), o.plots.end());

  const std::vector<Point> points = ExpandPoints(st, *sc);
  std::vector<std::string> swept;
  for (const auto& [k, v] : points.at(0).values) swept.push_back(k);
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  std::vector<std::string> columns;
  int max_threads = 1;
  for (const Point& p : points) {
    if (tty) std::fprintf(stderr, "\rale_scene: sweep: checking point %ld of %zu\033[K", p.index + 1, points.size());
    const auto cols = ProbePoint(*sc, p);
    if (columns.empty()) columns = cols;
    for (const auto& [k, v] : p.resolved)
      if (k == "threads") max_threads = std::max(max_threads, std::atoi(v.c_str()));
  }
  if (tty) std::fputs("\r\033[K", stderr);
  CheckPlots(st.plots, swept, columns);

  if (o.executor == "slurm") {
    for (const char* b : {"sbatch", "squeue", "scancel"})
      if (FindInPath(b).empty())
        return Usage(std::string("--executor slurm: '") + b + "' not found in PATH (Slurm's client commands); or use --executor local");
  }
  const std::string dir = o.out.empty() ? "out/sweep_" + st.scene : o.out;
  if (fs::exists(dir + "/sweep.json") || fs::exists(dir + "/points")) {
    return Usage("'" + dir + "' already holds a sweep: continue it with --resume " + dir + ", gather it with --collect " + dir +
                 ", or choose another --out");
  }

  SweepInfo info;
  info.dir = dir;
  info.scene = st.scene;
  info.parameters = swept;
  info.points = static_cast<long>(points.size());
  info.index_width = std::max<int>(4, static_cast<int>(std::to_string(points.size() - 1).size()));
  info.ale_scene = SelfExe();
  info.plots = st.plots;
  OrderedJson& d = info.doc;
  d["format"] = 1;
  d["scene"] = st.scene;
  d["study_file"] = o.study_file.empty() ? OrderedJson(nullptr) : OrderedJson(o.study_file);
  OrderedJson fixed = OrderedJson::object();
  for (const auto& [k, v] : st.fixed) fixed[k] = v;
  d["set"] = fixed;
  OrderedJson grid = OrderedJson::object();
  for (const auto& ax : st.grid) grid[ax.name] = ax.values;
  d["grid"] = grid;
  OrderedJson random = OrderedJson::object();
  for (const auto& ax : st.random) random[ax.name] = ax.dist.text;
  d["random"] = random;
  d["samples"] = st.samples;
  d["seed"] = st.seed;
  d["parameters"] = swept;
  d["points"] = info.points;
  d["index_width"] = info.index_width;
  d["max_threads"] = max_threads;
  OrderedJson plots = OrderedJson::array();
  for (const auto& p : st.plots) plots.push_back({{"y", p.y}, {"x", p.x}, {"curves", p.curves}});
  d["plots"] = plots;
  d["ale_scene"] = info.ale_scene;
  d["created_at"] = Now();
  d["command_line"] = ShellJoin(argv);
  d["submissions"] = OrderedJson::array();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Usage("cannot create '" + dir + "': " + ec.message());
  WriteSweepJson(info);
  WritePoints(info, points, st.scene);
  if (o.dry_run) {
    if (o.executor == "slurm") {
      SlurmOptions so = o.slurm;
      if (so.job_name.empty()) so.job_name = "ale_sweep_" + info.scene;
      if (!o.have_cpus) so.cpus_per_task = max_threads;
      WriteBatchScript(info, so);
    }
    std::fprintf(stderr, "ale_scene: sweep: %ld points of %s checked and laid out in %s; nothing run (run them with "
                 "ale_scene sweep --resume %s)\n", info.points, info.scene.c_str(), dir.c_str(), dir.c_str());
    return kExitOk;
  }
  std::vector<long> todo(static_cast<std::size_t>(info.points));
  for (long i = 0; i < info.points; ++i) todo[static_cast<std::size_t>(i)] = i;
  return Execute(info, todo, o);
}

int Resume(const Options& o) {
  SweepInfo info = ReadSweepInfo(o.resume_dir);
  if (o.executor == "slurm") {
    for (const char* b : {"sbatch", "squeue", "scancel"})
      if (FindInPath(b).empty()) return Usage(std::string("--executor slurm: '") + b + "' not found in PATH");
  }
  const auto subs = info.doc.value("submissions", OrderedJson::array());
  if (!subs.empty() && subs.back().value("executor", "") == "slurm" && SlurmJobActive(subs.back().value("job_id", ""))) {
    return Usage("job " + subs.back().value("job_id", "") + " of this sweep is still pending or running: wait for it "
                 "(or scancel it) before --resume " + info.dir);
  }
  std::vector<long> todo;
  for (long i = 0; i < info.points; ++i)
    if (ReadPointState(info, i).status != "ok") todo.push_back(i);
  info.ale_scene = SelfExe();
  info.doc["ale_scene"] = info.ale_scene;
  if (todo.empty()) return Gather(info, false, "");
  if (::isatty(STDERR_FILENO) == 1)
    std::fprintf(stderr, "ale_scene: sweep: resuming %zu of %ld points of %s\n", todo.size(), info.points, info.dir.c_str());
  return Execute(info, todo, o);
}

int Collect(const Options& o) {
  const SweepInfo info = ReadSweepInfo(o.collect_dir);
  std::string note;
  const auto subs = info.doc.value("submissions", OrderedJson::array());
  if (!subs.empty() && subs.back().value("executor", "") == "slurm") {
    const std::string job = subs.back().value("job_id", "");
    if (FindInPath("squeue").size() && SlurmJobActive(job))
      note = "job " + job + " is still pending or running: collect again when it has ended";
  }
  return Gather(info, false, note);
}

}  // namespace

int SweepMain(const std::vector<std::string>& args, const std::vector<std::string>& argv) {
  Options o;
  bool help = false;
  const std::string err = ParseOptions(args, &o, &help);
  if (help) {
    std::fputs(kSweepUsage, stdout);
    return kExitOk;
  }
  if (!err.empty()) return Usage(err + "\n(see ale_scene sweep --help)");
  try {
    if (!o.collect_dir.empty()) return Collect(o);
    if (!o.resume_dir.empty()) return Resume(o);
    return Fresh(o, argv);
  } catch (const ParameterError& e) {
    return Usage(e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ale_scene: sweep: %s\n", e.what());
    return kExitFailed;
  }
}

}  // namespace ale::scenes::sweep
