// FileRecorder (history.csv, summary.json, progress line), describe JSON, RunScene.
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <system_error>

#include <nlohmann/json.hpp>

#include "run_output.hpp"
#include "scene.hpp"

namespace ale::scenes {

using Json = nlohmann::ordered_json;
namespace fs = std::filesystem;

namespace {

/// JSON number, or null when not finite (JSON has no nan/inf).
Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

std::string Errno() { return std::strerror(errno); }

int TerminalWidth() {
  struct winsize ws {};
  if (::ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 10) return ws.ws_col;
  return 80;
}

}  // namespace

std::string FormatCsvNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string IsoTimeUtc(std::chrono::system_clock::time_point t) {
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count();
  std::time_t secs = static_cast<std::time_t>(ms / 1000);
  long frac = static_cast<long>(ms % 1000);
  if (frac < 0) {
    frac += 1000;
    --secs;
  }
  std::tm tm{};
  ::gmtime_r(&secs, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[80];
  std::snprintf(out, sizeof out, "%s.%03ldZ", buf, frac);
  return out;
}

std::string ShellJoin(const std::vector<std::string>& args) {
  std::string s;
  for (const auto& a : args) {
    if (!s.empty()) s += ' ';
    const bool plain =
        !a.empty() && a.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                          "0123456789_-+=.,/:@%") == std::string::npos;
    if (plain) {
      s += a;
    } else {
      s += '\'';
      for (char c : a) {
        if (c == '\'') s += "'\\''";
        else s += c;
      }
      s += '\'';
    }
  }
  return s;
}

std::string DescribeJson(const Scene& scene) {
  Json j;
  j["scene"] = scene.name();
  j["summary"] = scene.summary();
  Json params = Json::array();
  for (const auto& p : scene.params()) {
    Json q;
    q["name"] = p.name;
    q["type"] = TypeName(p.type);
    q["default"] = p.default_value;
    q["unit"] = p.unit;
    q["meaning"] = p.meaning;
    const bool numeric = p.type == ParamSpec::Type::kReal || p.type == ParamSpec::Type::kInt ||
                         p.type == ParamSpec::Type::kVec3;
    // ±1e300 is the "unbounded" default of ParamSpec: shown as null.
    q["min"] = numeric && p.min > -1e300 ? Json(p.min) : Json(nullptr);
    q["max"] = numeric && p.max < 1e300 ? Json(p.max) : Json(nullptr);
    q["min_exclusive"] = numeric && p.min_exclusive;
    q["max_exclusive"] = numeric && p.max_exclusive;
    q["choices"] = p.type == ParamSpec::Type::kChoice ? Json(p.choices) : Json::array();
    params.push_back(std::move(q));
  }
  j["parameters"] = std::move(params);
  return j.dump(2) + "\n";
}

// ---------------------------------------------------------------------------------------------
// FileRecorder
// ---------------------------------------------------------------------------------------------

FileRecorder::FileRecorder(std::string dir) : FileRecorder(std::move(dir), Options{}) {}

FileRecorder::FileRecorder(std::string dir, Options opt)
    : dir_(std::move(dir)), opt_(std::move(opt)), start_(std::chrono::steady_clock::now()) {
  if (dir_.empty()) dir_ = ".";
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_)) {
    throw std::runtime_error("cannot create output directory '" + dir_ + "'" +
                             (ec ? ": " + ec.message() : std::string()));
  }
  if (const Checkpoint* c = opt_.resume) {
    // Resume: continue the counters, events and results of the checkpoint; history.csv is
    // truncated to the checkpoint's rows in SetColumns.
    for (const char* f : {"summary.json.tmp", "checkpoint.bin.tmp"}) fs::remove(fs::path(dir_) / f, ec);
    rows_ = c->rows;
    last_row_ = c->last_row;
    steps_ = c->steps;
    newton_ = c->newton_iterations;
    events_ = c->events;
    for (const auto& r : c->results) results_.emplace_back(r.key, ResultValue{r.is_text, r.number, r.text});
    next_checkpoint_t_ = c->next_checkpoint_t;
    return;
  }
  // Never leave the outputs (or the checkpoint) of an earlier run next to this one's.
  for (const char* f : {"history.csv", "summary.json", "summary.json.tmp", "checkpoint.bin", "checkpoint.bin.tmp"}) {
    fs::remove(fs::path(dir_) / f, ec);
  }
  next_checkpoint_t_ = opt_.checkpoint_every;
}

FileRecorder::~FileRecorder() {
  EndProgress();
  if (history_) std::fclose(history_);
}

void FileRecorder::SetColumns(const std::vector<std::string>& names) {
  if (!columns_.empty() || history_closed_) {
    throw std::logic_error("Recorder::SetColumns called twice");
  }
  if (names.empty() || (names[0] != "t" && names[0] != "lambda")) {
    throw std::logic_error("Recorder::SetColumns: the first column must be 't' or 'lambda'");
  }
  std::set<std::string> seen;
  for (const auto& n : names) {
    if (n.empty() || n.find_first_of(",\"\r\n") != std::string::npos) {
      throw std::logic_error("Recorder::SetColumns: invalid column name '" + n + "'");
    }
    if (!seen.insert(n).second) {
      throw std::logic_error("Recorder::SetColumns: duplicate column '" + n + "'");
    }
  }
  const std::string path = history_path();
  if (opt_.resume) {
    OpenHistoryForResume(names);
    return;
  }
  if (frames_) frames_->SetAbscissa(names[0]);
  history_ = std::fopen(path.c_str(), "w");
  if (!history_) throw std::runtime_error("cannot open '" + path + "': " + Errno());
  columns_ = names;
  std::string line;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) line += ',';
    line += names[i];
  }
  line += '\n';
  if (std::fputs(line.c_str(), history_) == EOF || std::fflush(history_) != 0) {
    throw std::runtime_error("cannot write '" + path + "': " + Errno());
  }
}

std::string CheckHistoryForResume(const std::string& dir, const Checkpoint& c) {
  const std::string path = dir + "/history.csv";
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return "cannot open '" + path + "': " + Errno();
  std::string header;
  for (int ch; (ch = std::fgetc(f)) != EOF && ch != '\n';) header += static_cast<char>(ch);
  std::string want;
  for (std::size_t i = 0; i < c.columns.size(); ++i) want += (i ? "," : "") + c.columns[i];
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  int last = EOF;
  if (size >= c.history_bytes && c.history_bytes > 0 && std::fseek(f, c.history_bytes - 1, SEEK_SET) == 0) last = std::fgetc(f);
  std::fclose(f);
  if (header != want || size < c.history_bytes || last != '\n') {
    return "'" + path + "' (" + std::to_string(size) + " bytes) is not the history the checkpoint was written with (" +
           std::to_string(c.rows) + " rows, " + std::to_string(c.history_bytes) + " bytes, columns " + want + ")";
  }
  return "";
}

void FileRecorder::OpenHistoryForResume(const std::vector<std::string>& names) {
  const Checkpoint& c = *opt_.resume;
  const std::string path = history_path();
  if (names != c.columns) {
    throw std::runtime_error("resume: the scene's history columns differ from the checkpoint's (" +
                             std::to_string(names.size()) + " vs " + std::to_string(c.columns.size()) +
                             "); the checkpoint was written by another version of the scene");
  }
  const std::string bad = CheckHistoryForResume(dir_, c);
  if (!bad.empty()) throw std::runtime_error("resume: " + bad);
  history_ = std::fopen(path.c_str(), "r+b");
  if (!history_) throw std::runtime_error("resume: cannot open '" + path + "': " + Errno());
  // Rows after the checkpoint are recomputed: drop them.
  if (std::fflush(history_) != 0 || ::ftruncate(::fileno(history_), c.history_bytes) != 0 ||
      std::fseek(history_, 0, SEEK_END) != 0) {
    throw std::runtime_error("resume: cannot truncate '" + path + "': " + Errno());
  }
  columns_ = names;
}

bool FileRecorder::CheckpointDue(double t) const {
  return opt_.checkpoint_every > 0.0 && t >= next_checkpoint_t_ * (1.0 - 1e-9);
}

void FileRecorder::SaveCheckpoint(Checkpoint& c) {
  c.scene = opt_.scene;
  c.parameters = opt_.parameters;
  c.columns = columns_;
  c.rows = rows_;
  c.history_bytes = 0;
  if (history_) {
    if (std::fflush(history_) != 0) throw std::runtime_error("cannot write '" + history_path() + "': " + Errno());
    c.history_bytes = std::ftell(history_);
  }
  c.last_row = last_row_;
  c.steps = steps_;
  c.newton_iterations = newton_;
  c.wall_time_s = wall_time_before() + std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (opt_.checkpoint_every > 0.0) {  // the next multiple of checkpoint_every after t
    next_checkpoint_t_ = (std::floor(c.t / opt_.checkpoint_every * (1.0 + 1e-9)) + 1.0) * opt_.checkpoint_every;
  }
  c.next_checkpoint_t = next_checkpoint_t_;
  c.events = events_;
  c.results.clear();
  for (const auto& [k, v] : results_) c.results.push_back({k, v.is_text, v.number, v.text});
  WriteCheckpoint(checkpoint_path(), c);
  ++checkpoints_;
  last_checkpoint_t_ = c.t;
}

void FileRecorder::Row(const std::vector<double>& values) {
  if (!history_) {
    throw std::logic_error(history_closed_ ? "Recorder::Row after the history was closed"
                                           : "Recorder::Row before SetColumns");
  }
  if (values.size() != columns_.size()) {
    throw std::logic_error("Recorder::Row: " + std::to_string(values.size()) + " values for " +
                           std::to_string(columns_.size()) + " columns");
  }
  std::string line;
  line.reserve(values.size() * 24);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) line += ',';
    line += FormatCsvNumber(values[i]);
  }
  line += '\n';
  if (std::fputs(line.c_str(), history_) == EOF || std::fflush(history_) != 0) {
    throw std::runtime_error("cannot write '" + history_path() + "': " + Errno());
  }
  last_row_ = values;
  ++rows_;
}

void FileRecorder::CloseHistory() {
  if (history_) {
    std::fclose(history_);
    history_ = nullptr;
  }
  history_closed_ = true;
}

void FileRecorder::AddEvent(const Event& e) { events_.push_back(e); }

void FileRecorder::SetResult(const std::string& key, double value) {
  for (auto& [k, v] : results_) {
    if (k == key) {
      v = ResultValue{false, value, {}};
      return;
    }
  }
  results_.emplace_back(key, ResultValue{false, value, {}});
}

void FileRecorder::SetResultText(const std::string& key, const std::string& value) {
  for (auto& [k, v] : results_) {
    if (k == key) {
      v = ResultValue{true, 0.0, value};
      return;
    }
  }
  results_.emplace_back(key, ResultValue{true, 0.0, value});
}

void FileRecorder::Progress(double fraction, const std::string& text) {
  if (!opt_.progress) return;
  const auto now = std::chrono::steady_clock::now();
  const bool done = fraction >= 1.0;
  if (progress_shown_ && !done && now - last_progress_ < std::chrono::milliseconds(100)) return;
  last_progress_ = now;
  if (!(fraction >= 0.0)) fraction = 0.0;  // also nan
  if (fraction > 1.0) fraction = 1.0;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  char head[64];
  std::snprintf(head, sizeof head, "[%5.1f%%] %8.1f s  ", 100.0 * fraction, elapsed);
  std::string line = head;
  for (char c : text) line += (c == '\n' || c == '\r') ? ' ' : c;
  const std::size_t width = static_cast<std::size_t>(TerminalWidth() - 1);
  if (line.size() > width) line.resize(width);
  std::fprintf(stderr, "\r%s\033[K", line.c_str());
  std::fflush(stderr);
  progress_shown_ = true;
}

void FileRecorder::EndProgress() {
  if (!progress_shown_) return;
  std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
  progress_shown_ = false;
}

void FileRecorder::WriteSummary(const RunSummary& run) const {
  Json j;
  j["scene"] = run.scene;
  Json params = Json::object();
  for (const auto& [k, v] : run.parameters) params[k] = v;
  j["parameters"] = std::move(params);
  j["status"] = run.status;
  j["message"] = run.message;
  j["wall_time_s"] = run.wall_time_s;
  j["cpu_time_s"] = run.cpu_time_s;
  j["steps"] = steps_;
  j["newton_iterations"] = newton_;
  Json fin = Json::object();
  if (!last_row_.empty()) {
    for (std::size_t i = 0; i < columns_.size() && i < last_row_.size(); ++i) {
      fin[columns_[i]] = Number(last_row_[i]);
    }
  }
  j["final"] = std::move(fin);
  Json ev = Json::array();
  for (const auto& e : events_) {
    ev.push_back(Json{{"t", Number(e.t)},
                      {"kind", e.kind},
                      {"n_elements", e.n_elements},
                      {"detail", e.detail}});
  }
  j["events"] = std::move(ev);
  Json res = Json::object();
  for (const auto& [k, v] : results_) res[k] = v.is_text ? Json(v.text) : Number(v.number);
  j["results"] = std::move(res);
  j["started_at"] = run.started_at;
  j["command_line"] = run.command_line;
  j["history_rows"] = rows_;
  j["columns"] = columns_;
  if (run.resumed_from_t >= 0.0) j["resumed_from_t"] = run.resumed_from_t;

  // Invalid UTF-8 in a message must not make the summary unwritable.
  const std::string text = j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
  const std::string tmp = summary_path() + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw std::runtime_error("cannot open '" + tmp + "': " + Errno());
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size() &&
                  std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const std::string err = ok ? std::string() : Errno();
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write '" + tmp + "': " + (err.empty() ? Errno() : err));
  }
  if (std::rename(tmp.c_str(), summary_path().c_str()) != 0) {
    const std::string e = Errno();
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename '" + tmp + "': " + e);
  }
}

// ---------------------------------------------------------------------------------------------
// RunScene
// ---------------------------------------------------------------------------------------------

namespace {
// CPU time (user + system, all threads) of this process so far.
double ProcessCpuSeconds() {
  timespec ts{};
  if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts) != 0) return 0.0;
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

RunOutcome RunScene(Scene& scene, const ParamSet& params, const RunOptions& opt) {
  RunOutcome out;
  const auto started = std::chrono::system_clock::now();
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = ProcessCpuSeconds();

  std::unique_ptr<FileRecorder> rec;
  try {
    FileRecorder::Options ro{opt.progress, opt.stop_requested};
    for (const auto& [k, v] : params.resolved())
      if (k == "checkpoint_every") ro.checkpoint_every = params.real(k);
    ro.resume = opt.resume;
    ro.scene = scene.name();
    ro.parameters = params.resolved();
    rec = std::make_unique<FileRecorder>(opt.out_dir, ro);
  } catch (const std::exception& e) {
    out.status = "failed";
    out.message = e.what();
    out.exit_code = 1;
    return out;
  }

  out.status = "ok";
  out.exit_code = 0;
  try {
    if (opt.render.enabled()) {
      RenderOptions ro = opt.render;
      ro.ApplySceneDefaults(scene.default_view());  // what the user did not choose, the scene does
      rec->AttachFrames(std::make_unique<FrameOutput>(opt.out_dir, scene.name(), ro));
      if (ro.render) {
        rec->SetResult("frames_warp", ro.warp);
        rec->SetResultText("frames_field", ro.field);
      }
    }
    scene.Run(params, *rec);
  } catch (const ParameterError& e) {
    out.status = "failed";
    out.message = e.what();
    out.exit_code = 2;
  } catch (const std::exception& e) {
    out.status = "failed";
    out.message = e.what();
    out.exit_code = 1;
  } catch (...) {
    out.status = "failed";
    out.message = "unknown exception";
    out.exit_code = 1;
  }
  if (rec->StopRequested()) {
    out.status = "interrupted";
    out.message = out.message.empty() ? "interrupted by signal"
                                      : "interrupted by signal: " + out.message;
    out.exit_code = 130;
    if (rec->last_checkpoint_t() >= 0.0) {
      out.message += "; checkpoint at t = " + FormatReal(rec->last_checkpoint_t()) +
                     " (continue with: ale_scene resume " + opt.out_dir + ")";
    }
  }
  out.wall_time_s = rec->wall_time_before() + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.steps = rec->steps();
  rec->EndProgress();
  rec->CloseHistory();
  if (FrameOutput* fo = rec->frames()) {
    const FrameReport fr = fo->Finish();
    rec->SetResult("frames", static_cast<double>(fr.frames));
    rec->SetResult("frames_wall_time_s", fr.seconds);
    if (opt.render.render) {
      rec->SetResultText("frames_dir", fo->frames_dir());
      rec->SetResultText("video", fr.video.empty() ? "none: " + fr.note : fr.video);
      if (!fr.note.empty()) std::fprintf(stderr, "ale_scene: no video: %s\n", fr.note.c_str());
    }
  }

  RunSummary s;
  s.scene = scene.name();
  s.parameters = params.resolved();
  s.status = out.status;
  s.message = out.message;
  s.wall_time_s = out.wall_time_s;
  s.cpu_time_s = ProcessCpuSeconds() - cpu0;
  s.started_at = IsoTimeUtc(started);
  s.command_line = opt.command_line;
  if (opt.resume) s.resumed_from_t = opt.resume->t;
  try {
    rec->WriteSummary(s);
    out.summary_written = true;
  } catch (const std::exception& e) {
    out.message += (out.message.empty() ? "" : "; ") + std::string(e.what());
    if (out.exit_code == 0) {
      out.exit_code = 1;
      out.status = "failed";
    }
  }
  return out;
}

}  // namespace ale::scenes
