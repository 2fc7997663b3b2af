// `ale_scene plot DIR [COLUMN[+COLUMN...]]...`: sensor plots of any run. Reads DIR/history.csv
// (first column t, or lambda for statics) and DIR/summary.json (scene, parameters, events) and
// writes one PNG per plot with gnuplot (pngcairo) into DIR/plots/: the columns against the first
// one, the events (splits, merges, step cuts) as labelled vertical lines, units on the axes, the
// run's scene, status and non-default parameters in the caption. The .gp scripts stay beside the
// PNGs and read history.csv itself, so a plot can be restyled and redrawn with `gnuplot NAME.gp`.
#pragma once

#include <string>
#include <vector>

namespace ale::scenes {

struct HistoryPlotOptions {
  /// Each plot's columns (curves in one plot); empty: every column but the abscissa on its own,
  /// and the energy columns (E_*) together in "energies".
  std::vector<std::vector<std::string>> plots;
  std::string x;        ///< abscissa column; empty: the first column (t or lambda)
  std::string out_dir;  ///< empty: DIR/plots
  int width = 960, height = 600;
};

struct HistoryPlotResult {
  std::vector<std::string> pngs;   ///< written
  std::vector<std::string> notes;  ///< e.g. a column that holds no finite number
};

/// Writes the plots. Throws ParameterError (exit status 2 of `plot`) for a missing DIR or
/// history.csv, an unknown column (the message lists the columns there) or a bad option, and
/// std::runtime_error when gnuplot is missing or fails.
HistoryPlotResult PlotHistory(const std::string& dir, const HistoryPlotOptions& options);

/// SI unit of a sensor column of the scenes ("m", "J", "rad", ...; "" if unknown).
std::string SensorUnit(const std::string& column);

/// `ale_scene plot ...` (arguments after "plot"); returns the exit status (0, 1 failed, 2 usage).
int PlotMain(const std::vector<std::string>& args);

}  // namespace ale::scenes
