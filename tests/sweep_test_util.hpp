// Running `ale_scene sweep` as a user would (a child process, output to files) and comparing the
// tables it gathers (sweep.csv): shared by test_scene_sweep.cpp and slurm/test_slurm_sweep.cpp.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "sweep.hpp"

#ifndef ALE_SCENE_BIN
#error "ALE_SCENE_BIN must be defined (tests/CMakeLists.txt)"
#endif

namespace ale_test {

namespace fs = std::filesystem;

inline std::string ShQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

inline std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Cmd {
  int status = -1;
  std::string out, err;
};

/// Runs `shell_command` in `cwd` with stdout/stderr to files (not a terminal), stdin /dev/null.
inline Cmd Shell(const std::string& shell_command, const fs::path& cwd) {
  const fs::path o = cwd / "cmd_stdout.txt", e = cwd / "cmd_stderr.txt";
  const std::string cmd = "cd " + ShQuote(cwd.string()) + " && " + shell_command + " >" + ShQuote(o.string()) + " 2>" +
                          ShQuote(e.string()) + " </dev/null";
  const int raw = std::system(cmd.c_str());
  Cmd r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = Slurp(o);
  r.err = Slurp(e);
  return r;
}

/// `ale_scene ARGS...` in `cwd`.
inline Cmd AleScene(const std::vector<std::string>& args, const fs::path& cwd) {
  std::string cmd = ShQuote(ALE_SCENE_BIN);
  for (const auto& a : args) cmd += " " + ShQuote(a);
  return Shell(cmd, cwd);
}

struct Csv {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::string at(std::size_t row, const std::string& column) const {
    for (std::size_t c = 0; c < columns.size(); ++c)
      if (columns[c] == column) return rows.at(row).at(c);
    ADD_FAILURE() << "no column " << column;
    return {};
  }
};

/// RFC 4180: quoted fields may hold commas, doubled quotes and line breaks.
inline Csv ReadCsv(const fs::path& p) {
  const std::string text = Slurp(p);
  std::vector<std::vector<std::string>> lines(1);
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') field += '"', ++i;
      else if (c == '"') quoted = false;
      else field += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      lines.back().push_back(field), field.clear();
    } else if (c == '\n') {
      lines.back().push_back(field), field.clear();
      lines.emplace_back();
    } else {
      field += c;
    }
  }
  if (lines.back().empty()) lines.pop_back();
  Csv csv;
  if (lines.empty()) return csv;
  csv.columns = lines[0];
  csv.rows.assign(lines.begin() + 1, lines.end());
  return csv;
}

/// "" if the tables have the same columns and rows in every column but the timing ones
/// (ale::scenes::sweep::IsTimingColumn); else the first difference.
inline std::string DiffExceptTiming(const Csv& a, const Csv& b) {
  if (a.columns != b.columns) return "the columns differ";
  if (a.rows.size() != b.rows.size())
    return std::to_string(a.rows.size()) + " rows vs " + std::to_string(b.rows.size());
  int compared = 0;
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    if (a.rows[r].size() != a.columns.size() || b.rows[r].size() != b.columns.size())
      return "row " + std::to_string(r) + " has the wrong number of cells";
    for (std::size_t c = 0; c < a.columns.size(); ++c) {
      if (ale::scenes::sweep::IsTimingColumn(a.columns[c])) continue;
      ++compared;
      if (a.rows[r][c] != b.rows[r][c])
        return "row " + std::to_string(r) + ", " + a.columns[c] + ": '" + a.rows[r][c] + "' vs '" + b.rows[r][c] + "'";
    }
  }
  return compared > 0 ? "" : "nothing compared";
}

/// Data rows of a history.csv written so far (0 if it does not exist).
inline long HistoryRows(const fs::path& p) {
  std::ifstream in(p);
  long n = -1;
  for (std::string l; std::getline(in, l);) ++n;
  return n < 0 ? 0 : n;
}

/// A fresh directory for one test, removed at the end.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    path_ = fs::temp_directory_path() / ("ale_test_" + tag + "_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

}  // namespace ale_test
