// Running a scene in-process through RunScene (the path of `ale_scene run`) into a directory and
// reading back its summary.json and history.csv.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "run_output.hpp"
#include "scene.hpp"

namespace ale_test {

struct History {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::vector<double> column(const std::string& name) const {
    const auto it = std::find(columns.begin(), columns.end(), name);
    if (it == columns.end()) {
      ADD_FAILURE() << "no column " << name;
      return {};
    }
    const size_t c = static_cast<size_t>(it - columns.begin());
    std::vector<double> v;
    for (const auto& r : rows) v.push_back(r.at(c));
    return v;
  }
};

inline History ReadHistoryCsv(const std::filesystem::path& file) {
  History h;
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line)) return h;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) h.columns.push_back(c);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<double> r;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) r.push_back(std::strtod(c.c_str(), nullptr));
    h.rows.push_back(std::move(r));
  }
  return h;
}

struct SceneResult {
  ale::scenes::RunOutcome outcome;
  nlohmann::json summary;
  History history;
  double seconds = 0;
};

/// Runs scene `name` with parameter overrides `set` into `dir` (created).
inline SceneResult RunSceneInDir(const std::string& name, const std::map<std::string, std::string>& set,
                                 const std::filesystem::path& dir) {
  SceneResult r;
  auto scenes = ale::scenes::MakeAllScenes();
  ale::scenes::Scene* sc = nullptr;
  for (auto& s : scenes)
    if (s->name() == name) sc = s.get();
  if (!sc) {
    ADD_FAILURE() << "no scene " << name;
    return r;
  }
  const ale::scenes::ParamSet params(sc->params(), set);
  ale::scenes::RunOptions opt;
  opt.out_dir = dir.string();
  const auto t0 = std::chrono::steady_clock::now();
  r.outcome = ale::scenes::RunScene(*sc, params, opt);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::ifstream in(dir / "summary.json");
  std::stringstream ss;
  ss << in.rdbuf();
  r.summary = nlohmann::json::parse(ss.str());
  r.history = ReadHistoryCsv(dir / "history.csv");
  return r;
}

}  // namespace ale_test
