// The sweep directory: sweep.json, the points' point.json and run.args, reading a point's state
// back; child processes with captured output; the progress bar.
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "run_output.hpp"
#include "sweep_layout.hpp"

namespace ale::scenes::sweep {

namespace fs = std::filesystem;

namespace {

void WriteFileAtomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("cannot write '" + tmp + "': " + std::strerror(errno));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
}

bool ReadFile(const std::string& path, std::string* text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::stringstream ss;
  ss << in.rdbuf();
  *text = ss.str();
  return true;
}

}  // namespace

std::string PointDir(const SweepInfo& info, long index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%0*ld", info.index_width, index);
  return info.dir + "/points/" + buf;
}

SweepInfo ReadSweepInfo(const std::string& dir) {
  const std::string path = dir + "/sweep.json";
  std::string text;
  if (!ReadFile(path, &text)) {
    throw ParameterError("'" + dir + "' holds no sweep (no " + path +
                         "): give the directory a sweep wrote (its --out)");
  }
  SweepInfo info;
  info.dir = dir;
  try {
    info.doc = OrderedJson::parse(text);
    info.scene = info.doc.at("scene").get<std::string>();
    info.parameters = info.doc.at("parameters").get<std::vector<std::string>>();
    info.points = info.doc.at("points").get<long>();
    info.index_width = info.doc.at("index_width").get<int>();
    info.ale_scene = info.doc.at("ale_scene").get<std::string>();
    for (const auto& p : info.doc.value("plots", OrderedJson::array()))
      info.plots.push_back({p.at("y").get<std::string>(), p.value("x", ""), p.value("curves", "")});
  } catch (const std::exception& e) {
    throw ParameterError("'" + path + "' is not a sweep description this ale_scene can read: " + e.what());
  }
  return info;
}

void WriteSweepJson(const SweepInfo& info) { WriteFileAtomic(info.dir + "/sweep.json", info.doc.dump(2) + "\n"); }

void WritePoints(const SweepInfo& info, const std::vector<Point>& points, const std::string& scene) {
  for (const Point& p : points) {
    const std::string dir = PointDir(info, p.index);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw std::runtime_error("cannot create '" + dir + "': " + ec.message());
    std::vector<std::string> args{"run", scene};
    for (const auto& [k, v] : p.overrides) args.insert(args.end(), {"--set", k + "=" + v});
    args.insert(args.end(), {"--out", "."});
    OrderedJson j;
    j["index"] = p.index;
    OrderedJson values = OrderedJson::object();
    for (const auto& [k, v] : p.values) values[k] = v;
    j["parameters"] = values;
    OrderedJson resolved = OrderedJson::object();
    for (const auto& [k, v] : p.resolved) resolved[k] = v;
    j["resolved"] = resolved;
    std::vector<std::string> cmd{info.ale_scene};
    cmd.insert(cmd.end(), args.begin(), args.end());
    j["command"] = ShellJoin(cmd);
    j["directory"] = fs::path(dir).lexically_relative(info.dir).string();
    j["note"] = "the command runs in this directory; ale_scene sweep --resume reruns the point with `ale_scene resume .` "
                "when it has a checkpoint.bin";
    WriteFileAtomic(dir + "/point.json", j.dump(2) + "\n");
    std::string nul;
    for (const auto& a : args) nul += a + '\0';
    WriteFileAtomic(dir + "/run.args", nul);
  }
}

PointState ReadPointState(const SweepInfo& info, long index) {
  PointState st;
  st.index = index;
  const std::string dir = PointDir(info, index);
  std::string text;
  if (ReadFile(dir + "/point.json", &text)) {
    const OrderedJson j = OrderedJson::parse(text, nullptr, false);
    if (!j.is_discarded() && j.contains("parameters") && j["parameters"].is_object()) {
      for (auto it = j["parameters"].begin(); it != j["parameters"].end(); ++it)
        st.values.emplace_back(it.key(), it.value().is_string() ? it.value().get<std::string>() : it.value().dump());
    }
  }
  if (ReadFile(dir + "/summary.json", &text)) {
    OrderedJson j = OrderedJson::parse(text, nullptr, false);
    if (!j.is_discarded() && j.is_object() && j.contains("status") && j["status"].is_string()) {
      st.has_summary = true;
      st.status = j["status"].get<std::string>();
      st.summary = std::move(j);
    }
  }
  st.has_checkpoint = fs::exists(dir + "/" + CheckpointFileName());
  return st;
}

std::vector<std::string> PointCommand(const SweepInfo& info, const PointState& st) {
  if (st.has_checkpoint) return {"resume", "."};
  std::string text;
  const std::string path = PointDir(info, st.index) + "/run.args";
  if (!ReadFile(path, &text)) throw std::runtime_error("cannot read '" + path + "'");
  std::vector<std::string> args;
  std::size_t start = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\0') {
      args.push_back(text.substr(start, i - start));
      start = i + 1;
    }
  }
  if (args.empty()) throw std::runtime_error("'" + path + "' holds no command");
  return args;
}

// ---------------------------------------------------------------------------------------------
// Processes
// ---------------------------------------------------------------------------------------------

std::string FindInPath(const std::string& name) {
  if (name.find('/') != std::string::npos) return ::access(name.c_str(), X_OK) == 0 ? name : "";
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/bin:/bin");
  for (std::string d; std::getline(ss, d, ':');) {
    const std::string f = (d.empty() ? "." : d) + "/" + name;
    if (::access(f.c_str(), X_OK) == 0 && !fs::is_directory(f)) return f;
  }
  return "";
}

std::string SelfExe() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw std::runtime_error(std::string("cannot read /proc/self/exe: ") + std::strerror(errno));
  return std::string(buf, static_cast<std::size_t>(n));
}

Captured RunCapture(const std::vector<std::string>& argv, const std::string& cwd) {
  Captured c;
  const std::string exe = FindInPath(argv.at(0));
  if (exe.empty()) {
    c.err = "'" + argv[0] + "' not found in PATH";
    return c;
  }
  int out[2], err[2];
  if (::pipe2(out, O_CLOEXEC) != 0) return c;
  if (::pipe2(err, O_CLOEXEC) != 0) {
    ::close(out[0]), ::close(out[1]);
    return c;
  }
  std::vector<char*> cargv;
  for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_RDONLY);
    ::dup2(devnull, 0);
    ::dup2(out[1], 1);
    ::dup2(err[1], 2);
    if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) _exit(127);
    ::execv(exe.c_str(), cargv.data());
    _exit(127);
  }
  ::close(out[1]);
  ::close(err[1]);
  if (pid < 0) {
    ::close(out[0]), ::close(err[0]);
    c.err = std::string("fork: ") + std::strerror(errno);
    return c;
  }
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  std::string* sinks[2] = {&c.out, &c.err};
  int open_fds = 2;
  while (open_fds > 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[k].fd, buf, sizeof buf);
      if (n > 0) {
        sinks[k]->append(buf, static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[k].fd);
        fds[k].fd = -1;
        --open_fds;
      }
    }
  }
  for (auto& f : fds)
    if (f.fd >= 0) ::close(f.fd);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  c.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return c;
}

// ---------------------------------------------------------------------------------------------
// Progress bar
// ---------------------------------------------------------------------------------------------

void ProgressBar::Show(long done, long total, long ok, long failed, long running, double elapsed_s) {
  if (!enabled_) return;
  struct winsize ws {};
  const int width = ::ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 20 ? ws.ws_col : 80;
  char tail[160];
  std::snprintf(tail, sizeof tail, " %ld/%ld  ok %ld  failed %ld  running %ld  %.0f s", done, total, ok, failed, running,
                elapsed_s);
  const int bar = std::max(10, std::min(40, width - 3 - static_cast<int>(std::strlen(tail))));
  const int filled = total > 0 ? static_cast<int>(bar * done / total) : 0;
  std::string line = "\r[" + std::string(static_cast<std::size_t>(filled), '#') +
                     std::string(static_cast<std::size_t>(bar - filled), '.') + "]" + tail;
  if (static_cast<int>(line.size()) > width) line.resize(static_cast<std::size_t>(width));
  std::fprintf(stderr, "%s\033[K", line.c_str());
  std::fflush(stderr);
  shown_ = true;
}

void ProgressBar::End() {
  if (!shown_) return;
  std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
  shown_ = false;
}

}  // namespace ale::scenes::sweep
