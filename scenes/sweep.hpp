// `ale_scene sweep`: parameter studies over a scene's parameters — a grid (Cartesian product of
// value lists) and/or random samples drawn from a seeded std::mt19937_64 stream — run as one
// `ale_scene run` per point, on this machine or as one Slurm job array, and gathered from the
// points' summary.json files into one table (sweep.csv) and plots.
//
// Layout of a sweep directory DIR:
//   DIR/sweep.json              the study as resolved (scene, fixed and swept parameters, points,
//                               the ale_scene binary, submissions); --resume and --collect read it
//   DIR/points/0000/point.json  index, the point's parameters, the full resolved set, the command
//   DIR/points/0000/run.args    the command's arguments, NUL-separated (read by the batch script)
//   DIR/points/0000/...         what `ale_scene run` writes there (summary.json, history.csv, ...)
//                               and the log: run.log (local) or slurm-JOB_TASK.log (Slurm)
//   DIR/sweep.sbatch            the batch script of the Slurm executor
//   DIR/sweep.csv, DIR/plots/   the gathered table and the plots
//
// Every point is validated by ParamSet (the checks of `run`) and by a probe of Scene::Run that
// stops at the scene's first step (the cross-parameter checks a scene makes before stepping),
// before anything is written, run or submitted.
#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "scene.hpp"

namespace ale::scenes::sweep {

/// A random parameter's distribution, as typed: "uniform(a,b)", "normal(mu,sigma)",
/// "loguniform(a,b)", "choice(v1,v2,...)" (values separated by ';' for vec3 parameters).
struct Distribution {
  enum class Kind { kUniform, kNormal, kLogUniform, kChoice };
  Kind kind = Kind::kUniform;
  double a = 0.0, b = 0.0;           ///< bounds, or mean and standard deviation
  std::vector<std::string> choices;  ///< for kChoice
  bool integer = false;              ///< uniform over the integers a..b (int parameters)
  std::string text;                  ///< as typed
};

/// One swept parameter.
struct Axis {
  std::string name;
  std::vector<std::string> values;  ///< grid values as typed
  Distribution dist;                ///< random parameters
};

/// A plot of a sweep.csv column against a swept parameter, one curve per value of the others.
struct PlotSpec {
  std::string y;       ///< column of sweep.csv, e.g. "final.tip_z", "results.energy_drift_max"
  std::string x;       ///< swept parameter on the x axis; empty: the first swept parameter
  std::string curves;  ///< swept parameter named first in the curves' legends; empty: none
};

struct Study {
  std::string scene;
  std::map<std::string, std::string> fixed;  ///< parameters set for every point (--set, "set")
  std::vector<Axis> grid;                    ///< first axis varies slowest
  std::vector<Axis> random;
  long samples = 0;        ///< random samples (0: no random parameters)
  std::uint64_t seed = 0;  ///< of the std::mt19937_64 stream
  std::vector<PlotSpec> plots;
};

struct Point {
  long index = 0;
  std::vector<std::pair<std::string, std::string>> values;    ///< swept parameters, canonical text
  std::map<std::string, std::string> overrides;               ///< fixed + swept (the --set of the run)
  std::vector<std::pair<std::string, std::string>> resolved;  ///< every parameter (ParamSet::resolved)
};

/// Reads a study file (JSON) into `study`: keys scene, set, grid, random, samples, seed, plot,
/// description. Throws ParameterError naming the file, the key and the fix.
void ReadStudyJson(const std::string& text, const std::string& origin, Study* study);

/// "a,b,c" (or "a;b;c" for vec3 parameters) into values; empty entries are refused.
std::vector<std::string> SplitValues(const std::string& list, ParamSpec::Type type, const std::string& what);
/// Parses "kind(args)" for the parameter `spec`. Throws ParameterError.
Distribution ParseDistribution(const std::string& text, const ParamSpec& spec);
/// `n` samples of every random axis (sample-major: all axes of sample 0, then sample 1, ...), as
/// the canonical text the parameter gets. Uses only std::mt19937_64 (its output is fixed by the
/// C++ standard) and our own transforms, so a seed gives the same values with any library.
std::vector<std::vector<std::string>> DrawSamples(const std::vector<Axis>& random, long n, std::uint64_t seed);
/// The same stream's transforms, exposed for tests: u in [0, 1) with 53 random bits, a standard
/// normal (Marsaglia's polar method), an integer uniform in [0, n) (rejection, no modulo bias).
class Stream {
 public:
  explicit Stream(std::uint64_t seed) : engine_(seed) {}
  double Uniform01();
  double StandardNormal();
  std::uint64_t Below(std::uint64_t n);

 private:
  std::mt19937_64 engine_;
};

/// All points of the study (grid × samples; point index = grid index × samples + sample), each
/// validated by ParamSet against `scene`'s specs. Throws ParameterError naming the point.
std::vector<Point> ExpandPoints(const Study& study, const Scene& scene);
/// Runs Scene::Run of `point` until the scene's first step (a recorder that asks it to stop at
/// once and writes nothing), so the scene's own cross-parameter checks run. Throws its
/// ParameterError; returns the history columns the scene declared (empty if it declared none
/// before stopping). Other failures are left for the real run.
std::vector<std::string> ProbePoint(Scene& scene, const Point& point);

/// The `ale_scene sweep` command (args after "sweep"; argv: the whole command line).
int SweepMain(const std::vector<std::string>& args, const std::vector<std::string>& argv);

/// sweep.csv columns that differ between runs of the same computation by nature: wall and CPU
/// times (every column whose name ends in "_time_s"). A resumed sweep's table equals an
/// uninterrupted one's in every other column.
bool IsTimingColumn(const std::string& name);

}  // namespace ale::scenes::sweep
