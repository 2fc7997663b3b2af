// Gathering a sweep: every point's summary.json into one table (sweep.csv), and plots of a
// column against a swept parameter with gnuplot (pngcairo), one curve per value of the others.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "run_output.hpp"
#include "sweep_layout.hpp"

namespace ale::scenes::sweep {

namespace fs = std::filesystem;

namespace {

/// A summary value as a table cell: numbers in their shortest exact form (as parameters are
/// written), JSON null (a non-finite number in summary.json) as "nan".
std::string Cell(const OrderedJson& v) {
  if (v.is_null()) return "nan";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer()) return v.dump();
  if (v.is_number()) return FormatReal(v.get<double>());
  return v.dump();
}

void AddUnique(std::vector<std::string>* list, std::set<std::string>* seen, const std::string& name) {
  if (seen->insert(name).second) list->push_back(name);
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

bool ToNumber(const std::string& s, double* x) {
  if (s.empty()) return false;
  char* end = nullptr;
  *x = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

/// A gnuplot single-quoted string.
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

}  // namespace

Table GatherTable(const SweepInfo& info) {
  std::vector<PointState> states;
  std::vector<std::string> finals, results;
  std::set<std::string> seen_final, seen_result;
  for (long i = 0; i < info.points; ++i) {
    states.push_back(ReadPointState(info, i));
    const auto& s = states.back().summary;
    if (!states.back().has_summary) continue;
    // Ordered as in the file: final in the scene's column order, results as the scene set them.
    if (s.contains("final") && s["final"].is_object())
      for (auto it = s["final"].begin(); it != s["final"].end(); ++it) AddUnique(&finals, &seen_final, it.key());
    if (s.contains("results") && s["results"].is_object())
      for (auto it = s["results"].begin(); it != s["results"].end(); ++it) AddUnique(&results, &seen_result, it.key());
  }
  Table t;
  t.columns = {"point"};
  for (const auto& p : info.parameters) t.columns.push_back(p);
  for (const char* c : {"status", "steps", "newton_iterations", "wall_time_s", "cpu_time_s"}) t.columns.push_back(c);
  for (const auto& f : finals) t.columns.push_back("final." + f);
  for (const auto& r : results) t.columns.push_back("results." + r);
  t.columns.push_back("message");

  for (const PointState& st : states) {
    std::vector<std::string> row{std::to_string(st.index)};
    for (const auto& p : info.parameters) {
      std::string v;
      for (const auto& [k, x] : st.values)
        if (k == p) v = x;
      row.push_back(v);
    }
    const OrderedJson& s = st.summary;
    const auto get = [&](const char* key) { return st.has_summary && s.contains(key) ? Cell(s[key]) : std::string(); };
    row.push_back(st.status);
    for (const char* c : {"steps", "newton_iterations", "wall_time_s", "cpu_time_s"}) row.push_back(get(c));
    for (const auto& f : finals)
      row.push_back(st.has_summary && s.contains("final") && s["final"].contains(f) ? Cell(s["final"][f]) : "");
    for (const auto& r : results)
      row.push_back(st.has_summary && s.contains("results") && s["results"].contains(r) ? Cell(s["results"][r]) : "");
    row.push_back(st.has_summary ? get("message")
                                 : "no summary.json: not run yet, still running, or stopped before writing it (see the "
                                   "point's log)");
    t.rows.push_back(std::move(row));
  }
  return t;
}

void WriteCsv(const std::string& path, const Table& table) {
  std::string text;
  const auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t i = 0; i < cells.size(); ++i) text += (i ? "," : "") + CsvField(cells[i]);
    text += '\n';
  };
  line(table.columns);
  for (const auto& r : table.rows) line(r);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out.flush()) throw std::runtime_error("cannot write '" + tmp + "'");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename '" + tmp + "': " + ec.message());
}

std::vector<std::string> WritePlots(const SweepInfo& info, const Table& table, std::vector<std::string>* notes) {
  std::vector<std::string> written;
  if (info.plots.empty() || info.parameters.empty()) return written;
  const std::string gnuplot = FindInPath("gnuplot");
  if (gnuplot.empty()) {
    notes->push_back("no plots: gnuplot is not installed (Debian: gnuplot-nox); sweep.csv has the data");
    return written;
  }
  const auto col = [&](const std::string& name) {
    const auto it = std::find(table.columns.begin(), table.columns.end(), name);
    return it == table.columns.end() ? std::string::npos : static_cast<std::size_t>(it - table.columns.begin());
  };
  std::set<std::string> random;  // names of the random parameters (the others are grids)
  if (info.doc.contains("random") && info.doc["random"].is_object())
    for (auto it = info.doc["random"].begin(); it != info.doc["random"].end(); ++it) random.insert(it.key());
  const std::string plots_dir = info.dir + "/plots";
  fs::create_directories(plots_dir);
  for (const PlotSpec& ps : info.plots) {
    const std::string x = ps.x.empty() ? info.parameters[0] : ps.x;
    const std::size_t cy = col(ps.y), cx = col(x), cstatus = col("status");
    if (cy == std::string::npos || cx == std::string::npos) {
      notes->push_back("plot '" + ps.y + "': sweep.csv has no column '" + (cy == std::string::npos ? ps.y : x) + "'");
      continue;
    }
    // One curve per combination of the other grid parameters (`curves` named first); a random
    // parameter other than x colours the points instead (the first one, or `curves`).
    std::vector<std::string> grid_others;
    std::string colour;
    if (!ps.curves.empty() && !random.count(ps.curves)) grid_others.push_back(ps.curves);
    if (!ps.curves.empty() && random.count(ps.curves)) colour = ps.curves;
    for (const auto& p : info.parameters) {
      if (p == x || p == ps.curves) continue;
      if (!random.count(p)) grid_others.push_back(p);
      else if (colour.empty()) colour = p;
    }
    std::map<std::string, int> x_rank;  // categorical x: position of first appearance
    bool numeric_x = true;
    for (const auto& r : table.rows) {
      double v;
      numeric_x = numeric_x && ToNumber(r[cx], &v);
      x_rank.emplace(r[cx], static_cast<int>(x_rank.size()));
    }
    std::vector<std::string> keys;
    std::map<std::string, std::vector<std::pair<double, std::string>>> curves;  // key -> (x, data line)
    for (const auto& r : table.rows) {
      double y, xv = 0, c = 0;
      if (r[cstatus] != "ok" || !ToNumber(r[cy], &y)) continue;
      if (numeric_x) ToNumber(r[cx], &xv);
      else xv = x_rank[r[cx]];
      if (!colour.empty() && !ToNumber(r[col(colour)], &c)) c = 0;
      std::string key;
      for (const auto& o : grid_others) key += (key.empty() ? "" : ", ") + o + "=" + r[col(o)];
      if (!curves.count(key)) keys.push_back(key);
      curves[key].push_back({xv, FormatCsvNumber(xv) + " \"" + r[cx] + "\" " + FormatCsvNumber(y) + " " + FormatCsvNumber(c)});
    }
    if (keys.empty()) {
      notes->push_back("plot '" + ps.y + "': no finished point has a number there");
      continue;
    }
    const std::string stem = FileStem(ps.y + "_vs_" + x);
    std::string dat = "# x, x as swept, " + ps.y + ", " + (colour.empty() ? std::string("0") : colour) + "\n";
    for (const auto& k : keys) {
      auto& pts = curves[k];
      std::stable_sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      dat += "# " + (k.empty() ? std::string("all points") : k) + "\n";
      for (const auto& p : pts) dat += p.second + "\n";
      dat += "\n\n";
    }
    std::ofstream(plots_dir + "/" + stem + ".dat") << dat;
    const bool log_x = random.count(x) && info.doc["random"][x].is_string() &&
                       info.doc["random"][x].get<std::string>().rfind("loguniform", 0) == 0;
    std::string gp = "set terminal pngcairo size 960,640 noenhanced\n"
                     "set output " + GpQuote(stem + ".png") + "\n"
                     "set title " + GpQuote(info.scene + ": " + ps.y + " against " + x) + "\n"
                     "set xlabel " + GpQuote(x) + "\nset ylabel " + GpQuote(ps.y) + "\n"
                     "set grid\nset key outside right top\nset xtics rotate by -30\n";
    if (numeric_x) gp += "set format x '%.4g'\n";
    else gp += "set offsets 0.5, 0.5, 0, 0\n";
    if (log_x) gp += "set logscale x\n";
    if (!colour.empty()) gp += "set palette rgb 33,13,10\nset cblabel " + GpQuote(colour) + "\n";
    const bool lines = random.empty();  // samples have no order to draw lines along
    gp += "plot ";
    for (std::size_t i = 0; i < keys.size(); ++i) {
      gp += (i ? ", \\\n     " : "") + GpQuote(stem + ".dat") + " index " + std::to_string(i) + " using 1:3" +
            (colour.empty() ? "" : ":4") + (numeric_x ? "" : ":xtic(2)") + (lines ? " with linespoints pt 7" : " with points pt 7") +
            (colour.empty() ? "" : " lc palette") + (keys[i].empty() ? std::string(" notitle") : " title " + GpQuote(keys[i]));
    }
    gp += "\n";
    std::ofstream(plots_dir + "/" + stem + ".gp") << gp;
    const Captured c = RunCapture({gnuplot, stem + ".gp"}, plots_dir);
    if (c.exit_code != 0) {
      notes->push_back("plot '" + ps.y + "': gnuplot failed: " + c.err);
      continue;
    }
    written.push_back(plots_dir + "/" + stem + ".png");
  }
  return written;
}

}  // namespace ale::scenes::sweep
