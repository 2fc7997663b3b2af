// The executors of `ale_scene sweep`: child processes on this machine (`--executor local`) and
// one Slurm job array (`--executor slurm`), both running `ale_scene run` (or `resume`) in the
// point's directory, so a point computes exactly what `ale_scene run` computes.
#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "run_output.hpp"
#include "sweep_layout.hpp"

namespace ale::scenes::sweep {

namespace {

volatile std::sig_atomic_t g_signals = 0;

extern "C" void OnSweepSignal(int) {
  if (g_signals < 2) g_signals = g_signals + 1;
}

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Sleeps up to `s` seconds, waking early on a stop signal.
void Nap(double s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(s);
  const int seen = g_signals;
  while (std::chrono::steady_clock::now() < until && g_signals == seen)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

std::string Now() { return IsoTimeUtc(std::chrono::system_clock::now()); }

struct Counts {
  long ok = 0, failed = 0;
};

void Count(const SweepInfo& info, long index, Counts* c) {
  if (ReadPointState(info, index).status == "ok") ++c->ok;
  else ++c->failed;
}

}  // namespace

void InstallSweepStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnSweepSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

int StopSignals() { return g_signals; }

// ---------------------------------------------------------------------------------------------
// Local
// ---------------------------------------------------------------------------------------------

namespace {

/// Starts the point in its directory, output appended to its run.log. Returns the child's pid.
pid_t StartPoint(const SweepInfo& info, const std::string& exe, long index) {
  const PointState st = ReadPointState(info, index);
  std::vector<std::string> argv{exe};
  for (const auto& a : PointCommand(info, st)) argv.push_back(a);
  const std::string dir = PointDir(info, index);
  const std::string log = dir + "/run.log";
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open '" + log + "': " + std::strerror(errno));
  const std::string head = "== ale_scene sweep, " + Now() + ": " + ShellJoin(argv) + "\n";
  if (::write(fd, head.data(), head.size()) < 0) {
  }
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Its own process group: a Ctrl-C on the terminal reaches the sweep only, which passes one
    // SIGTERM on (a second signal would make `run` abort without its checkpoint). If the sweep
    // dies, the point is stopped as by an interrupt (and keeps its checkpoint).
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) _exit(130);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    const int devnull = ::open("/dev/null", O_RDONLY);
    ::dup2(devnull, 0);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    if (::chdir(dir.c_str()) != 0) {
      std::fprintf(stderr, "ale_scene sweep: cannot enter '%s': %s\n", dir.c_str(), std::strerror(errno));
      _exit(1);
    }
    ::execv(exe.c_str(), cargv.data());
    std::fprintf(stderr, "ale_scene sweep: cannot run '%s': %s\n", exe.c_str(), std::strerror(errno));
    _exit(1);
  }
  ::close(fd);
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  ::setpgid(pid, pid);
  return pid;
}

}  // namespace

bool RunLocal(const SweepInfo& info, const std::vector<long>& todo, const LocalOptions& opt) {
  const std::string exe = SelfExe();
  std::map<pid_t, long> running;
  std::size_t next = 0;
  Counts counts;
  int forwarded = 0;
  ProgressBar bar(opt.progress);
  const auto t0 = std::chrono::steady_clock::now();
  auto last_bar = t0 - std::chrono::seconds(1);
  for (;;) {
    while (StopSignals() == 0 && static_cast<int>(running.size()) < opt.jobs && next < todo.size()) {
      const long i = todo[next++];
      running[StartPoint(info, exe, i)] = i;
    }
    if (running.empty()) break;
    if (StopSignals() > forwarded) {
      // First signal: every running point stops at its next step and checkpoints. Second: abort.
      forwarded = StopSignals();
      for (const auto& [pid, i] : running) ::kill(-pid, forwarded >= 2 ? SIGKILL : SIGTERM);
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      Count(info, running[pid], &counts);
      running.erase(pid);
    } else if (pid <= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (opt.progress && (pid > 0 || std::chrono::steady_clock::now() - last_bar > std::chrono::milliseconds(250))) {
      last_bar = std::chrono::steady_clock::now();
      bar.Show(counts.ok + counts.failed, static_cast<long>(todo.size()), counts.ok, counts.failed,
               static_cast<long>(running.size()), Since(t0));
    }
  }
  bar.End();
  return StopSignals() == 0;
}

// ---------------------------------------------------------------------------------------------
// Slurm
// ---------------------------------------------------------------------------------------------

std::string ArraySpec(const std::vector<long>& indices) {
  std::string s;
  for (std::size_t i = 0; i < indices.size();) {
    std::size_t j = i;
    while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
    s += (s.empty() ? "" : ",") + std::to_string(indices[i]);
    if (j > i) s += "-" + std::to_string(indices[j]);
    i = j + 1;
  }
  return s;
}

namespace {

std::string ShQuote(const std::string& s) { return ShellJoin({s}); }

std::string AbsDir(const std::string& dir) {
  char buf[4096];
  if (!::realpath(dir.c_str(), buf)) throw std::runtime_error("cannot resolve '" + dir + "': " + std::strerror(errno));
  return buf;
}

}  // namespace

std::string WriteBatchScript(const SweepInfo& info, const SlurmOptions& opt) {
  const std::string abs = AbsDir(info.dir);
  const std::string w = std::to_string(info.index_width);
  std::ostringstream s;
  s << "#!/bin/bash\n"
       "# Written by `ale_scene sweep --executor slurm`: one task of a job array per point of this sweep.\n"
       "# Task i runs point i in points/<i, "
    << w
    << " digits>/: `ale_scene resume .` when the point has a checkpoint.bin,\n"
       "# else the `ale_scene run` of its point.json (arguments in run.args). A point whose summary.json says\n"
       "# \"ok\" is not run again. Log: slurm-JOB_TASK.log in the point's directory.\n"
       "# Submitted as: sbatch --array=INDICES[%K] [options] "
    << ShQuote(abs + "/sweep.sbatch") << "\n";
  s << "#SBATCH --job-name=" << opt.job_name << "\n";
  s << "#SBATCH --output=" << abs << "/points/%" << w << "a/slurm-%A_%a.log\n";
  s << "#SBATCH --cpus-per-task=" << opt.cpus_per_task << "\n";
  if (!opt.partition.empty()) s << "#SBATCH --partition=" << opt.partition << "\n";
  if (!opt.time.empty()) s << "#SBATCH --time=" << opt.time << "\n";
  if (!opt.mem.empty()) s << "#SBATCH --mem=" << opt.mem << "\n";
  s << "set -u\n"
       "SWEEP_DIR="
    << ShQuote(abs) << "\nALE_SCENE=" << ShQuote(info.ale_scene)
    << "\n"
       "task=${SLURM_ARRAY_TASK_ID:?not a Slurm array task: submit with sbatch --array=INDICES}\n"
       "printf -v point '%0"
    << w
    << "d' \"$task\"\n"
       "cd \"$SWEEP_DIR/points/$point\" || { echo \"ale_scene sweep: no point directory $SWEEP_DIR/points/$point\" >&2; exit 1; }\n"
       "if grep -qs '^  \"status\": \"ok\",$' summary.json; then\n"
       "  echo \"ale_scene sweep: point $point is done (summary.json: ok), not run again\"\n"
       "  exit 0\n"
       "fi\n"
       "if [ -f checkpoint.bin ]; then\n"
       "  exec \"$ALE_SCENE\" resume .\n"
       "fi\n"
       "mapfile -d '' -t args < run.args\n"
       "exec \"$ALE_SCENE\" \"${args[@]}\"\n";
  const std::string path = info.dir + "/sweep.sbatch";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
    const std::string text = s.str();
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    if (std::fclose(f) != 0 || !ok) throw std::runtime_error("cannot write '" + path + "'");
  }
  ::chmod(path.c_str(), 0755);
  return path;
}

bool SlurmJobActive(const std::string& job_id) {
  const Captured c = RunCapture({"squeue", "-h", "-j", job_id, "-o", "%i"});
  return c.exit_code == 0 && c.out.find_first_not_of(" \n") != std::string::npos;
}

SlurmOutcome RunSlurm(SweepInfo* info, const std::vector<long>& todo, const SlurmOptions& opt) {
  SlurmOutcome r;
  const std::string script = WriteBatchScript(*info, opt);
  std::string array = ArraySpec(todo);
  if (opt.max_running > 0) array += "%" + std::to_string(opt.max_running);
  std::vector<std::string> cmd{"sbatch", "--parsable", "--array=" + array};
  cmd.insert(cmd.end(), opt.extra.begin(), opt.extra.end());
  cmd.push_back(AbsDir(info->dir) + "/sweep.sbatch");
  const Captured sb = RunCapture(cmd, info->dir);
  if (sb.exit_code != 0) {
    r.error = "sbatch failed (" + ShellJoin(cmd) + "): " + (sb.err.empty() ? sb.out : sb.err);
    return r;
  }
  r.job_id = sb.out.substr(0, sb.out.find_first_of(";\n"));
  r.submitted = true;
  OrderedJson sub;
  sub["executor"] = "slurm";
  sub["job_id"] = r.job_id;
  sub["array"] = array;
  sub["points"] = todo;
  sub["sbatch"] = cmd;
  sub["submitted_at"] = Now();
  info->doc["submissions"].push_back(sub);
  WriteSweepJson(*info);
  if (opt.detach) return r;

  ProgressBar bar(opt.progress);
  const auto t0 = std::chrono::steady_clock::now();
  bool cancelled = false;
  int failures = 0;
  std::string last_err;
  for (;;) {
    if (StopSignals() >= 1 && !cancelled) {
      // Running tasks get SIGTERM (after KillWait, SIGKILL): `ale_scene run` checkpoints and stops.
      RunCapture({"scancel", r.job_id});
      cancelled = true;
      r.interrupted = true;
    }
    if (StopSignals() >= 2) break;  // second signal: do not wait for the cancelled tasks
    const Captured q = RunCapture({"squeue", "-h", "-r", "-j", r.job_id, "-o", "%T"});
    if (q.exit_code == 0) {
      failures = 0;
      long pending = 0, running = 0;
      std::istringstream in(q.out);
      for (std::string line; std::getline(in, line);) {
        if (line.empty()) continue;
        if (line == "PENDING") ++pending;
        else ++running;
      }
      if (pending + running == 0) break;
      if (opt.progress) {
        Counts c;
        const long active = pending + running;
        const long done = static_cast<long>(todo.size()) - active;
        for (long i : todo) {
          const std::string s = ReadPointState(*info, i).status;
          if (s == "ok") ++c.ok;
          else if (s == "failed" || s == "interrupted") ++c.failed;
        }
        bar.Show(done, static_cast<long>(todo.size()), c.ok, c.failed, running, Since(t0));
      }
    } else if (q.err.find("Invalid job id") != std::string::npos) {
      break;  // no longer known to the controller: done long ago
    } else if (++failures >= 10) {
      last_err = q.err.empty() ? "squeue exited with status " + std::to_string(q.exit_code) : q.err;
      bar.End();
      r.error = "lost track of job " + r.job_id + ": squeue failed 10 times: " + last_err +
                " (the job may still run; gather it later with ale_scene sweep --collect " + info->dir + ")";
      return r;
    }
    Nap(opt.poll_s);
  }
  bar.End();
  return r;
}

}  // namespace ale::scenes::sweep
