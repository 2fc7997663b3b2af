// What `ale_scene run` writes: history.csv (streamed, flushed per row), summary.json (atomic),
// and a progress line on a terminal.  Also the text helpers shared by the CLI and the tests.
#pragma once

#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "checkpoint.hpp"
#include "frame_output.hpp"
#include "scene.hpp"

namespace ale::scenes {

/// Shortest text that reads back to the same double ("0.1", "1e-07", "-0"); "nan"/"inf"/"-inf".
std::string FormatReal(double v);
/// history.csv number: %.17g; "nan", "inf", "-inf" for non-finite values.
std::string FormatCsvNumber(double v);
/// "real", "int", "vec3", "choice", "bool".
const char* TypeName(ParamSpec::Type t);
/// The JSON printed by `ale_scene describe SCENE` (pretty, with a trailing newline).
std::string DescribeJson(const Scene& scene);
/// ISO 8601 UTC time with milliseconds, e.g. "2024-05-01T12:34:56.789Z".
std::string IsoTimeUtc(std::chrono::system_clock::time_point t);
/// Arguments joined with blanks, each quoted for a POSIX shell when needed.
std::string ShellJoin(const std::vector<std::string>& args);

/// Run-level data for summary.json (the rest comes from the recorder).
struct RunSummary {
  std::string scene;
  std::vector<std::pair<std::string, std::string>> parameters;  ///< ParamSet::resolved()
  std::string status = "ok";  ///< "ok", "failed", "interrupted"
  std::string message;
  double wall_time_s = 0.0;
  double cpu_time_s = 0.0;  ///< CPU time of all threads of this process during this run (not before a resume)
  std::string started_at;
  std::string command_line;
  double resumed_from_t = -1.0;  ///< ≥ 0: the run was resumed from a checkpoint at this time
};

/// Recorder writing DIR/history.csv and DIR/summary.json.
class FileRecorder : public Recorder {
 public:
  struct Options {
    bool progress = false;                 ///< show a carriage-return progress line on stderr
    std::function<bool()> stop_requested;  ///< polled by StopRequested(); empty: never
    double checkpoint_every = 0.0;         ///< [s] of simulated time between checkpoints; 0: none
    /// Resume: keep history.csv up to the checkpoint's rows (truncating what follows), continue
    /// counters, events and results from it. Null: a fresh run.
    const Checkpoint* resume = nullptr;
    std::string scene;                                             ///< written into checkpoints
    std::vector<std::pair<std::string, std::string>> parameters;  ///< ParamSet::resolved()
  };
  /// Creates DIR (and parents); removes a stale history.csv / summary.json of an earlier run.
  /// Throws std::runtime_error if DIR cannot be created.
  explicit FileRecorder(std::string dir);
  FileRecorder(std::string dir, Options opt);
  ~FileRecorder() override;
  FileRecorder(const FileRecorder&) = delete;
  FileRecorder& operator=(const FileRecorder&) = delete;

  void SetColumns(const std::vector<std::string>& names) override;
  void Row(const std::vector<double>& values) override;
  void AddEvent(const Event& e) override;
  void Progress(double fraction, const std::string& text) override;
  void AddSteps(long n) override { steps_ += n; }
  void AddNewtonIterations(long n) override { newton_ += n; }
  void SetResult(const std::string& key, double value) override;
  void SetResultText(const std::string& key, const std::string& value) override;
  bool StopRequested() const override { return opt_.stop_requested && opt_.stop_requested(); }
  bool WantsFrame(double t) const override { return frames_ && frames_->WantsFrame(t); }
  void Frame(double t, const FrameSource& source) override {
    if (frames_) frames_->Frame(t, source);
  }
  /// Frames (--render / --vtk) go to `frames`; without one, WantsFrame is always false.
  bool CheckpointDue(double t) const override;
  /// Writes DIR/checkpoint.bin (atomically) with the scene's state `c` and the recorder's part.
  void SaveCheckpoint(Checkpoint& c) override;
  const Checkpoint* resume_from() const override { return opt_.resume; }
  std::string checkpoint_path() const { return dir_ + "/" + CheckpointFileName(); }
  long checkpoints_written() const { return checkpoints_; }
  double last_checkpoint_t() const { return last_checkpoint_t_; }  ///< of this run; −1: none
  /// Wall time of the runs before a resume [s] (0 for a fresh run).
  double wall_time_before() const { return opt_.resume ? opt_.resume->wall_time_s : 0.0; }
  void AttachFrames(std::unique_ptr<FrameOutput> frames) { frames_ = std::move(frames); }
  FrameOutput* frames() { return frames_.get(); }

  /// Erases the progress line (if one is shown).
  void EndProgress();
  /// Closes history.csv (further rows are an error).
  void CloseHistory();
  /// Writes DIR/summary.json.tmp, then renames it to DIR/summary.json.  Throws on I/O error.
  void WriteSummary(const RunSummary& run) const;

  const std::string& dir() const { return dir_; }
  std::string history_path() const { return dir_ + "/history.csv"; }
  std::string summary_path() const { return dir_ + "/summary.json"; }
  long steps() const { return steps_; }
  long newton_iterations() const { return newton_; }
  long rows() const { return rows_; }
  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<double>& last_row() const { return last_row_; }
  const std::vector<Event>& events() const { return events_; }

 private:
  void OpenHistoryForResume(const std::vector<std::string>& names);
  struct ResultValue {
    bool is_text = false;
    double number = 0.0;
    std::string text;
  };
  std::string dir_;
  Options opt_;
  std::FILE* history_ = nullptr;
  bool history_closed_ = false;
  std::vector<std::string> columns_;
  std::vector<double> last_row_;
  long rows_ = 0;
  long steps_ = 0, newton_ = 0;
  std::vector<Event> events_;
  std::vector<std::pair<std::string, ResultValue>> results_;  ///< insertion order
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_progress_{};
  bool progress_shown_ = false;
  std::unique_ptr<FrameOutput> frames_;
  double next_checkpoint_t_ = 0.0;
  long checkpoints_ = 0;
  double last_checkpoint_t_ = -1.0;
};

struct RunOptions {
  std::string out_dir;                   ///< e.g. "out/cantilever"
  bool progress = false;                 ///< progress line on stderr
  std::function<bool()> stop_requested;  ///< interrupt flag (signal handler)
  std::string command_line;              ///< recorded in summary.json
  RenderOptions render;                  ///< --render / --vtk (off: no frame work at all)
  /// `ale_scene resume`: the checkpoint to continue from (its parameters are `params`); null: run.
  const Checkpoint* resume = nullptr;
};

struct RunOutcome {
  std::string status;   ///< "ok", "failed", "interrupted"
  std::string message;  ///< error text, empty if ok
  /// 0 ok, 1 failed (or output not writable), 2 ParameterError thrown by Run, 130 interrupted.
  int exit_code = 0;
  bool summary_written = false;
  double wall_time_s = 0.0;
  long steps = 0;
};

/// Why DIR/history.csv cannot be continued from checkpoint `c` (header, size, row boundary), or "".
std::string CheckHistoryForResume(const std::string& dir, const Checkpoint& c);

/// Runs `scene` with validated `params`, recording into opt.out_dir; never throws.
RunOutcome RunScene(Scene& scene, const ParamSet& params, const RunOptions& opt);

}  // namespace ale::scenes
