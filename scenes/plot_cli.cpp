// `ale_scene plot`: sensor plots of a run directory with gnuplot (plot_cli.hpp).
#include "plot_cli.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "run_output.hpp"
#include "scene.hpp"
#include "sweep_layout.hpp"

namespace ale::scenes {

namespace fs = std::filesystem;

namespace {

const char kPlotUsage[] =
    "usage: ale_scene plot DIR [COLUMN[+COLUMN...]]... [--out PLOTDIR] [--x COLUMN] [--size WxH]\n"
    "\n"
    "Plots the sensors of the run in DIR (DIR/history.csv; events and parameters from DIR/summary.json)\n"
    "with gnuplot into PLOTDIR (default DIR/plots): one PNG per argument, the columns joined by '+' as\n"
    "curves of one plot, against t (lambda for statics; --x another column). Without columns: every\n"
    "column on its own plot, and the energies E_* together in energies.png. Events (split, merge,\n"
    "step_cut, ...) are drawn as labelled vertical lines. NAME.gp beside NAME.png redraws it.\n"
    "  e.g. ale_scene plot out/deploy tip_transverse n_elements E_kin+E_strain+E_total\n"
    "exit status: 0 ok, 1 gnuplot missing or failed, 2 bad command line, no DIR/history.csv, unknown column\n";

std::string GpQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::string FileStem(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_') ? c : '_';
  return out;
}

bool ToNumber(const std::string& s, double* x) {
  if (s.empty()) return false;
  char* end = nullptr;
  *x = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

struct Csv {
  std::vector<std::string> columns;
  std::vector<long> finite;  ///< finite numbers per column
  long rows = 0;
};

Csv ReadHistory(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ParameterError("plot: cannot read '" + path + "'");
  Csv c;
  std::string line;
  if (!std::getline(in, line) || line.empty()) throw ParameterError("plot: '" + path + "' has no header row");
  std::stringstream hs(line);
  for (std::string name; std::getline(hs, name, ',');) c.columns.push_back(name);
  c.finite.assign(c.columns.size(), 0);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    ++c.rows;
    std::stringstream ls(line);
    std::size_t i = 0;
    for (std::string cell; std::getline(ls, cell, ',') && i < c.columns.size(); ++i) {
      double v;
      if (ToNumber(cell, &v) && std::isfinite(v)) ++c.finite[i];
    }
  }
  return c;
}

// A caption line: scene, status, the parameters that differ from the scene's defaults.
std::string Caption(const nlohmann::json& s) {
  if (!s.is_object() || !s.contains("scene")) return "";
  const std::string scene = s["scene"].get<std::string>();
  std::string text = scene;
  if (s.contains("status")) text += " | status " + s["status"].get<std::string>();
  std::map<std::string, std::string> defaults;
  for (const auto& sc : MakeAllScenes())
    if (sc->name() == scene)
      for (const auto& p : sc->params()) defaults[p.name] = p.default_value;
  std::string set;
  if (s.contains("parameters") && s["parameters"].is_object())
    for (auto it = s["parameters"].begin(); it != s["parameters"].end(); ++it) {
      if (!it.value().is_string()) continue;
      const std::string v = it.value().get<std::string>();
      const auto d = defaults.find(it.key());
      double a, b;
      const bool same = d != defaults.end() && (d->second == v || (ToNumber(d->second, &a) && ToNumber(v, &b) && a == b));
      if (!same) set += (set.empty() ? "" : ", ") + it.key() + "=" + v;
    }
  text += set.empty() ? " | default parameters" : " | " + set + " (others default)";
  return text;
}

// Breaks a caption into lines of at most `width` characters at ", " or blanks.
std::vector<std::string> Wrap(const std::string& text, std::size_t width) {
  std::vector<std::string> lines;
  std::string rest = text;
  while (rest.size() > width) {
    std::size_t cut = rest.rfind(", ", width);
    if (cut == std::string::npos || cut < width / 2) cut = rest.rfind(' ', width);
    if (cut == std::string::npos || cut == 0) cut = width;
    lines.push_back(rest.substr(0, cut + (rest.compare(cut, 2, ", ") == 0 ? 1 : 0)));
    rest = rest.substr(std::min(rest.size(), cut + (rest[cut] == ',' ? 2 : 1)));
  }
  if (!rest.empty()) lines.push_back(rest);
  return lines;
}

std::string AxisLabel(const std::string& name, const std::string& unit) {
  if (name == "lambda") return "load factor lambda [-]";
  if (name == "t") return "time t [s]";
  return unit.empty() ? name : name + " [" + unit + "]";
}

}  // namespace

std::string SensorUnit(const std::string& c) {
  static const std::map<std::string, std::string> kUnits = {
      {"t", "s"},           {"lambda", "-"},        {"tip_torsion", "rad"},  {"hub_angle", "rad"},
      {"boom_angle", "rad"}, {"swing", "rad"},      {"hub_rate", "rad/s"},   {"n_elements", "-"},
      {"mass", "kg"},       {"guide_force_y", "N"}, {"Lz", "kg m^2/s"},      {"speed", "m/s"},
      {"speed_ref", "m/s"}, {"length", "m"},        {"length_ref", "m"},     {"coupling_error", "m"},
      {"tip_transverse", "m"}, {"tip_chordwise", "m"}};
  const auto it = kUnits.find(c);
  if (it != kUnits.end()) return it->second;
  if (c.rfind("E_", 0) == 0) return "J";
  if (c.rfind("tip_", 0) == 0 || c.rfind("payload_", 0) == 0) return "m";
  return "";
}

HistoryPlotResult PlotHistory(const std::string& dir, const HistoryPlotOptions& o) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw ParameterError("plot: no run directory '" + dir + "'");
  const fs::path history = fs::absolute(fs::path(dir) / "history.csv");
  if (!fs::exists(history, ec))
    throw ParameterError("plot: '" + dir + "' holds no history.csv (is it the --out directory of `ale_scene run`?)");
  if (o.width < 160 || o.height < 120 || o.width > 8192 || o.height > 8192)
    throw ParameterError("plot: --size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                         ": each side must lie in 160..8192 (width) / 120..8192 (height) pixels");
  const Csv csv = ReadHistory(history.string());
  std::string all;
  for (const auto& c : csv.columns) all += (all.empty() ? "" : ", ") + c;
  const auto index = [&](const std::string& name) -> std::size_t {
    const auto it = std::find(csv.columns.begin(), csv.columns.end(), name);
    if (it == csv.columns.end())
      throw ParameterError("plot: '" + history.string() + "' has no column '" + name + "' (columns: " + all + ")");
    return static_cast<std::size_t>(it - csv.columns.begin());
  };
  const std::string x = o.x.empty() ? csv.columns[0] : o.x;
  const std::size_t cx = index(x);
  std::vector<std::vector<std::string>> plots = o.plots;
  for (const auto& p : plots)
    for (const auto& c : p) index(c);
  std::size_t energies_plot = static_cast<std::size_t>(-1);  // the default plot of all energies
  if (plots.empty()) {
    std::vector<std::string> energies;
    for (std::size_t i = 0; i < csv.columns.size(); ++i) {
      if (i == cx) continue;
      plots.push_back({csv.columns[i]});
      if (csv.columns[i].rfind("E_", 0) == 0) energies.push_back(csv.columns[i]);
    }
    if (energies.size() >= 2) {
      plots.push_back(energies);
      energies_plot = plots.size() - 1;
    }
  }

  nlohmann::json summary;
  {
    std::ifstream in(fs::path(dir) / "summary.json");
    if (in) summary = nlohmann::json::parse(in, nullptr, false);
    if (summary.is_discarded()) summary = nlohmann::json();
  }
  const std::string gnuplot = sweep::FindInPath("gnuplot");
  if (gnuplot.empty()) throw std::runtime_error("plot: gnuplot is not installed (Debian: gnuplot-nox)");
  const fs::path out = fs::absolute(o.out_dir.empty() ? fs::path(dir) / "plots" : fs::path(o.out_dir));
  fs::create_directories(out, ec);
  if (ec) throw std::runtime_error("plot: cannot create '" + out.string() + "': " + ec.message());
  const std::string data = fs::relative(history, out, ec).string();

  // Events: one dashed line per event, a colour and a legend entry per kind.
  struct Ev {
    double t;
    std::string kind;
    int n;
  };
  std::vector<Ev> events;
  std::vector<std::string> kinds;
  if (summary.is_object() && summary.contains("events") && summary["events"].is_array())
    for (const auto& e : summary["events"]) {
      if (!e.contains("t") || !e["t"].is_number()) continue;
      const std::string k = e.value("kind", std::string("event"));
      events.push_back({e["t"].get<double>(), k, e.value("n_elements", -1)});
      if (std::find(kinds.begin(), kinds.end(), k) == kinds.end()) kinds.push_back(k);
    }
  static const char* kEventColours[] = {"#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2"};
  const auto kind_colour = [&](const std::string& k) {
    const auto i = static_cast<std::size_t>(std::find(kinds.begin(), kinds.end(), k) - kinds.begin());
    return std::string(kEventColours[i % 5]);
  };
  const std::vector<std::string> caption = Wrap(Caption(summary), static_cast<std::size_t>(o.width / 7));
  const std::string scene = summary.is_object() && summary.contains("scene") ? summary["scene"].get<std::string>() : dir;

  HistoryPlotResult res;
  std::set<std::string> stems;
  std::vector<std::string> scripts;
  for (std::size_t pi = 0; pi < plots.size(); ++pi) {
    const auto& p = plots[pi];
    std::string name;
    for (const auto& c : p) name += (name.empty() ? "" : "+") + c;
    std::string stem = pi == energies_plot ? "energies" : FileStem(name);
    while (!stems.insert(stem).second) stem += "_";
    bool any = false;
    for (const auto& c : p) {
      if (csv.finite[index(c)] > 0) any = true;
      else res.notes.push_back("plot '" + name + "': column '" + c + "' holds no finite number");
    }
    if (!any) continue;
    std::string unit = SensorUnit(p[0]);
    for (const auto& c : p)
      if (SensorUnit(c) != unit) unit = "";
    const bool energies = std::all_of(p.begin(), p.end(), [](const std::string& c) { return c.rfind("E_", 0) == 0; });
    const std::string ylabel = p.size() == 1 ? AxisLabel(p[0], unit)
                                             : (energies ? "energy [J]" : (unit.empty() ? "value" : "[" + unit + "]"));
    std::string gp = "# " + scene + ": " + name + " against " + x + " (redraw: gnuplot " + stem + ".gp)\n"
                     "reset\n"  // the scripts run one after another in one gnuplot process
                     "set terminal pngcairo size " + std::to_string(o.width) + "," + std::to_string(o.height) +
                     " noenhanced font 'Sans,10'\n"
                     "set output " + GpQuote(stem + ".png") + "\n"
                     "set datafile separator ','\n"
                     "set title " + GpQuote(scene + ": " + name + " against " + x) + "\n"
                     "set xlabel " + GpQuote(AxisLabel(x, SensorUnit(x))) + "\n"
                     "set ylabel " + GpQuote(ylabel) + "\n"
                     "set grid\nset key outside right top\nset format y '%.4g'\n";
    gp += "set bmargin " + std::to_string(4 + static_cast<int>(caption.size()) * 1) + "\n";
    for (std::size_t i = 0; i < caption.size(); ++i)
      gp += "set label " + std::to_string(i + 1) + " " + GpQuote(caption[i]) + " at screen 0.01, screen " +
            std::to_string(0.012 + 0.03 * static_cast<double>(caption.size() - 1 - i)) + " font ',9' tc rgb '#444444'\n";
    int arrow = 1;
    const bool label_events = events.size() <= 24;
    for (const auto& e : events) {
      gp += "set arrow " + std::to_string(arrow) + " from " + FormatCsvNumber(e.t) + ", graph 0 to " + FormatCsvNumber(e.t) +
            ", graph 1 nohead dt 2 lw 1 lc rgb '" + kind_colour(e.kind) + "' back\n";
      if (label_events)
        gp += "set label " + std::to_string(100 + arrow) + " " + GpQuote(e.n >= 0 ? e.kind + " -> " + std::to_string(e.n) : e.kind) +
              " at " + FormatCsvNumber(e.t) + ", graph 0.98 rotate by 90 right offset -0.6,0 font ',8' tc rgb '" +
              kind_colour(e.kind) + "'\n";
      ++arrow;
    }
    gp += "plot ";
    bool first = true;
    for (const auto& c : p) {
      const std::size_t ci = index(c);
      gp += (first ? "" : ", \\\n     ") + GpQuote(data) + " using " + std::to_string(cx + 1) + ":" + std::to_string(ci + 1) +
            " every ::1 with lines lw 2 title " + GpQuote(c);
      first = false;
    }
    for (const auto& k : kinds) {
      long n = 0;
      for (const auto& e : events) n += e.kind == k;
      gp += ", \\\n     NaN with lines dt 2 lc rgb '" + kind_colour(k) + "' title " + GpQuote(k + " (" + std::to_string(n) + ")");
    }
    gp += "\n";
    const fs::path script = out / (stem + ".gp");
    std::ofstream(script) << gp;
    scripts.push_back(script.filename().string());
    res.pngs.push_back((out / (stem + ".png")).string());
  }
  // One gnuplot process for every script (its start-up is most of the cost of a plot).
  if (!scripts.empty()) {
    std::vector<std::string> cmd{gnuplot};
    cmd.insert(cmd.end(), scripts.begin(), scripts.end());
    const sweep::Captured cap = sweep::RunCapture(cmd, out.string());
    if (cap.exit_code != 0) throw std::runtime_error("plot: gnuplot failed in " + out.string() + ": " + cap.err);
  }
  return res;
}

int PlotMain(const std::vector<std::string>& args) {
  HistoryPlotOptions o;
  std::string dir;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kPlotUsage, stdout);
      return 0;
    }
    const auto value = [&](const std::string& opt, std::string* v) {
      if (a == opt) {
        if (i + 1 >= args.size()) return false;
        *v = args[++i];
        return true;
      }
      *v = a.substr(opt.size() + 1);
      return true;
    };
    std::string v;
    if (a == "--out" || a.rfind("--out=", 0) == 0) {
      if (!value("--out", &v) || v.empty()) return std::fprintf(stderr, "ale_scene: plot: --out: missing PLOTDIR\n"), 2;
      o.out_dir = v;
    } else if (a == "--x" || a.rfind("--x=", 0) == 0) {
      if (!value("--x", &v) || v.empty()) return std::fprintf(stderr, "ale_scene: plot: --x: missing COLUMN\n"), 2;
      o.x = v;
    } else if (a == "--size" || a.rfind("--size=", 0) == 0) {
      char tail = 0;
      if (!value("--size", &v) || std::sscanf(v.c_str(), "%dx%d%c", &o.width, &o.height, &tail) != 2)
        return std::fprintf(stderr, "ale_scene: plot: --size expects WxH (e.g. 960x600), got '%s'\n", v.c_str()), 2;
    } else if (a.size() > 1 && a[0] == '-') {
      std::fprintf(stderr, "ale_scene: plot: unknown option '%s'\n(see ale_scene plot --help)\n", a.c_str());
      return 2;
    } else if (dir.empty()) {
      dir = a;
    } else {
      std::vector<std::string> cols;
      std::stringstream ss(a);
      for (std::string c; std::getline(ss, c, '+');)
        if (!c.empty()) cols.push_back(c);
      if (cols.empty()) return std::fprintf(stderr, "ale_scene: plot: empty column list '%s'\n", a.c_str()), 2;
      o.plots.push_back(cols);
    }
  }
  if (dir.empty()) {
    std::fprintf(stderr, "ale_scene: plot: missing DIR\n(see ale_scene plot --help)\n");
    return 2;
  }
  try {
    const HistoryPlotResult r = PlotHistory(dir, o);
    for (const auto& n : r.notes) std::fprintf(stderr, "ale_scene: plot: %s\n", n.c_str());
    for (const auto& p : r.pngs) std::printf("%s\n", p.c_str());
    return 0;
  } catch (const ParameterError& e) {
    std::fprintf(stderr, "ale_scene: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ale_scene: %s\n", e.what());
    return 1;
  }
}

}  // namespace ale::scenes
