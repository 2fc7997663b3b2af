// The sweep directory (sweep.json, points/NNNN/point.json), the gathered table and plots, child
// processes, and the two executors of `ale_scene sweep` (sweep.hpp describes the layout).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "sweep.hpp"

namespace ale::scenes::sweep {

using OrderedJson = nlohmann::ordered_json;

/// DIR/sweep.json as read back (the parts --resume and --collect use) plus the whole document.
struct SweepInfo {
  std::string dir;
  std::string scene;
  std::vector<std::string> parameters;  ///< swept names, in column order
  long points = 0;
  int index_width = 4;
  std::string ale_scene;  ///< the binary that runs the points
  std::vector<PlotSpec> plots;
  OrderedJson doc;
};

/// DIR/points/0003 for point 3 (zero-padded to index_width digits).
std::string PointDir(const SweepInfo& info, long index);
/// Reads DIR/sweep.json; throws ParameterError if DIR holds no sweep.
SweepInfo ReadSweepInfo(const std::string& dir);
/// Writes DIR/sweep.json atomically (temporary file, rename). Throws std::runtime_error.
void WriteSweepJson(const SweepInfo& info);
/// Writes DIR/points/NNNN/{point.json, run.args} for every point. Throws std::runtime_error.
void WritePoints(const SweepInfo& info, const std::vector<Point>& points, const std::string& scene);

/// What a point's directory says about it.
struct PointState {
  long index = 0;
  std::vector<std::pair<std::string, std::string>> values;  ///< from point.json
  bool has_summary = false;
  std::string status = "missing";  ///< summary.json's, or "missing" (no readable summary)
  bool has_checkpoint = false;
  OrderedJson summary;
};
PointState ReadPointState(const SweepInfo& info, long index);
/// The arguments (after the binary) that run the point now, in its directory: `resume .` when it
/// has a checkpoint, else its `run ...` from run.args.
std::vector<std::string> PointCommand(const SweepInfo& info, const PointState& st);

/// The gathered table: sweep.csv's header and rows (text as written).
struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
};
/// One row per point from its point.json and summary.json: point, the swept parameters, status,
/// steps, newton_iterations, wall_time_s, cpu_time_s, final.* (the last history row), results.*,
/// message. Points without a summary have status "missing" and empty cells.
Table GatherTable(const SweepInfo& info);
/// RFC 4180 CSV (fields with a comma, quote or line break quoted).
void WriteCsv(const std::string& path, const Table& table);
/// DIR/plots/NAME.{dat,gp,png} for every plot of the study, with gnuplot; notes (missing columns,
/// no gnuplot) go to `notes`. Returns the PNG files written.
std::vector<std::string> WritePlots(const SweepInfo& info, const Table& table, std::vector<std::string>* notes);

// ---- processes -------------------------------------------------------------------------------

struct Captured {
  int exit_code = -1;  ///< -1: could not be started or killed by a signal
  std::string out, err;
};
/// Runs argv[0] (looked up in PATH) with argv, stdin from /dev/null; captures stdout and stderr.
Captured RunCapture(const std::vector<std::string>& argv, const std::string& cwd = "");
/// Full path of `name` in PATH, or "".
std::string FindInPath(const std::string& name);
/// The absolute path of this executable (/proc/self/exe).
std::string SelfExe();

// ---- executors -------------------------------------------------------------------------------

/// SIGINT/SIGTERM handlers of the sweep: they count signals (StopSignals: 1 after the first,
/// 2 after a second); the executors stop the points on the first and give up on the second.
void InstallSweepStopHandlers();
int StopSignals();

struct LocalOptions {
  int jobs = 1;
  bool progress = false;  ///< progress bar on stderr (a terminal)
};
/// Runs the points `todo` as child processes `ale_scene run` (or `resume`) in their directories,
/// `jobs` at a time; output to the point's run.log. On a stop signal the running points get one
/// SIGTERM (they checkpoint and stop) and nothing new starts. Returns false if interrupted.
bool RunLocal(const SweepInfo& info, const std::vector<long>& todo, const LocalOptions& opt);

struct SlurmOptions {
  int max_running = 0;  ///< the array's %K throttle; 0: none
  std::string partition, time, mem;
  int cpus_per_task = 1;
  std::string job_name;
  std::vector<std::string> extra;  ///< passed to sbatch as they are
  bool detach = false;
  double poll_s = 5.0;
  bool progress = false;
};
/// "0-3,5,7-9" for sorted indices.
std::string ArraySpec(const std::vector<long>& indices);
/// Writes DIR/sweep.sbatch (maps SLURM_ARRAY_TASK_ID to the point's directory and runs it there).
std::string WriteBatchScript(const SweepInfo& info, const SlurmOptions& opt);
struct SlurmOutcome {
  bool submitted = false;
  bool interrupted = false;
  std::string job_id;
  std::string error;  ///< sbatch or squeue failed
};
/// Submits one job array over `todo`, records it in sweep.json, then waits for it (polling
/// squeue) unless opt.detach. On a stop signal while waiting, cancels the array (scancel: the
/// running points checkpoint) and waits for it to end.
SlurmOutcome RunSlurm(SweepInfo* info, const std::vector<long>& todo, const SlurmOptions& opt);
/// True if the job (array) is still pending or running according to squeue.
bool SlurmJobActive(const std::string& job_id);

/// A progress bar line "[#####.....] 3/8 ok 2, failed 0, running 2   12 s" (terminal only).
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  ~ProgressBar() { End(); }
  void Show(long done, long total, long ok, long failed, long running, double elapsed_s);
  void End();

 private:
  bool enabled_;
  bool shown_ = false;
};

}  // namespace ale::scenes::sweep
