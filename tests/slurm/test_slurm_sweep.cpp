// `ale_scene sweep --executor slurm` against a real Slurm: the one-node cluster of cluster.sh
// (started by the ctest fixture Slurm.ClusterStart, stopped by Slurm.ClusterStop). Without it
// (not root, Slurm not installed) every test is skipped and says why.
//
// A small pendulum study (1 element): t_end = 0.1 or 3 s x damping = 0 or 0.5, so points 2 and 3
// run for seconds and point 3 can be cancelled part-way.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "sweep_test_util.hpp"

#ifndef ALE_SLURM_DIR
#error "ALE_SLURM_DIR must be defined (tests/slurm/CMakeLists.txt)"
#endif

namespace {

namespace fs = std::filesystem;
using ale_test::AleScene;
using ale_test::Csv;
using ale_test::ReadCsv;
using nlohmann::json;

bool Contains(const std::string& hay, const std::string& needle) { return hay.find(needle) != std::string::npos; }

const std::vector<std::string> kStudy = {"pendulum", "--set", "elements=1", "--set", "output_every=10",
                                         "--grid", "t_end=0.1,3", "--grid", "damping=0,0.5"};

std::vector<std::string> Sweep(const std::vector<std::string>& more) {
  std::vector<std::string> a{"sweep"};
  a.insert(a.end(), kStudy.begin(), kStudy.end());
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

class SlurmSweep : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path cluster = std::getenv("ALE_SLURM_DIR") ? std::getenv("ALE_SLURM_DIR") : ALE_SLURM_DIR;
    std::string status = ale_test::Slurp(cluster / "status");
    while (!status.empty() && status.back() == '\n') status.pop_back();
    if (status != "up") {
      GTEST_SKIP() << "no Slurm cluster (" << (status.empty() ? "not started: run through ctest, whose fixture "
                                                                "Slurm.ClusterStart runs tests/slurm/cluster.sh start"
                                                              : status)
                   << ")";
    }
    ::setenv("SLURM_CONF", (cluster / "etc" / "slurm.conf").c_str(), 1);
  }

  /// Every job id the controller knows (pending, running, and ended within MinJobAge).
  std::set<std::string> Jobs() const {
    const auto r = ale_test::Shell("squeue -h -a -r -t all -o %i", dir());
    EXPECT_EQ(r.status, 0) << r.err;
    std::set<std::string> ids;
    std::istringstream in(r.out);
    for (std::string l; std::getline(in, l);)
      if (!l.empty()) ids.insert(l);
    return ids;
  }

  /// Waits (up to 120 s) until squeue lists no task of `job`.
  void WaitForJob(const std::string& job) const {
    for (int i = 0; i < 1200; ++i) {
      const auto r = ale_test::Shell("squeue -h -j " + job + " -o %i", dir());
      if (r.status == 0 && r.out.empty()) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ADD_FAILURE() << "job " << job << " did not end within 120 s";
  }

  /// The study run uninterrupted by the local executor: the reference table.
  Csv LocalTable(const std::string& out) const {
    const auto r = AleScene(Sweep({"--out", out, "--jobs", "2"}), dir());
    EXPECT_EQ(r.status, 0) << r.err;
    return ReadCsv(dir() / out / "sweep.csv");
  }

  ale_test::TempDir tmp_{"slurm_sweep"};
  const fs::path& dir() const { return tmp_.path(); }
};

TEST_F(SlurmSweep, RunsToCompletionThroughSbatchWithTheTableOfTheLocalExecutor) {
  const auto r = AleScene(Sweep({"--executor", "slurm", "--out", "s", "--poll", "0.2", "--jobs", "2", "--time", "10",
                                 "--mem", "500", "--sbatch-option=--comment=ale_sweep_test"}),
                          dir());
  ASSERT_EQ(r.status, 0) << r.err;
  const fs::path s = dir() / "s";
  const json sweep = json::parse(std::ifstream(s / "sweep.json"));
  ASSERT_EQ(sweep["submissions"].size(), 1u);
  const json& sub = sweep["submissions"][0];
  EXPECT_EQ(sub["executor"], "slurm");
  EXPECT_EQ(sub["array"], "0-3%2");  // one array, one task per point, --jobs as the % throttle
  const std::string job = sub["job_id"];
  EXPECT_TRUE(Contains(sub["sbatch"].dump(), "--comment=ale_sweep_test")) << sub.dump();
  const std::string script = ale_test::Slurp(s / "sweep.sbatch");
  for (const char* w : {"#SBATCH --time=10", "#SBATCH --mem=500", "#SBATCH --cpus-per-task=1", "SLURM_ARRAY_TASK_ID"})
    EXPECT_TRUE(Contains(script, w)) << w << " missing:\n" << script;
  // Every point ran as a task of that array, logged in its own directory.
  for (int i = 0; i < 4; ++i) {
    const fs::path log = s / "points" / ("000" + std::to_string(i)) / ("slurm-" + job + "_" + std::to_string(i) + ".log");
    EXPECT_TRUE(fs::exists(log)) << log;
    const json sum = json::parse(std::ifstream(s / "points" / ("000" + std::to_string(i)) / "summary.json"));
    EXPECT_EQ(sum["status"], "ok") << i;
  }
  const Csv slurm = ReadCsv(s / "sweep.csv");
  ASSERT_EQ(slurm.rows.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(slurm.at(i, "status"), "ok");
  EXPECT_EQ(ale_test::DiffExceptTiming(slurm, LocalTable("local")), "");
}

TEST_F(SlurmSweep, CancelledTaskIsResumedFromItsCheckpoint) {
  const auto r = AleScene(Sweep({"--executor", "slurm", "--out", "k", "--detach"}), dir());
  ASSERT_EQ(r.status, 0) << r.err;
  std::string job = r.out;
  while (!job.empty() && job.back() == '\n') job.pop_back();
  ASSERT_FALSE(job.empty());
  const fs::path k = dir() / "k";
  // Cancel array element 3 once it has written rows (up to 120 s), as a user would: scancel JOB_3.
  const fs::path hist = k / "points" / "0003" / "history.csv";
  for (int i = 0; i < 12000 && ale_test::HistoryRows(hist) < 5; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GE(ale_test::HistoryRows(hist), 5);
  ASSERT_EQ(ale_test::Shell("scancel " + job + "_3", dir()).status, 0);
  WaitForJob(job);

  const auto c = AleScene({"sweep", "--collect", "k"}, dir());
  EXPECT_EQ(c.status, 1) << c.err;
  const Csv cut = ReadCsv(k / "sweep.csv");
  ASSERT_EQ(cut.rows.size(), 4u);
  ASSERT_EQ(cut.at(3, "status"), "interrupted") << "point 3 was not stopped part-way: " << cut.at(3, "message");
  EXPECT_LT(std::stod(cut.at(3, "final.t")), 3.0);
  EXPECT_TRUE(fs::exists(k / "points" / "0003" / "checkpoint.bin"));
  std::vector<std::string> done(3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(cut.at(i, "status"), "ok") << i;
    done[i] = ale_test::Slurp(k / "points" / ("000" + std::to_string(i)) / "summary.json");
  }

  const auto res = AleScene({"sweep", "--resume", "k", "--executor", "slurm", "--poll", "0.2"}, dir());
  ASSERT_EQ(res.status, 0) << res.err;
  const json sweep = json::parse(std::ifstream(k / "sweep.json"));
  ASSERT_EQ(sweep["submissions"].size(), 2u);
  EXPECT_EQ(sweep["submissions"][1]["array"], "3") << "only the cancelled point is rerun";
  const json sum = json::parse(std::ifstream(k / "points" / "0003" / "summary.json"));
  EXPECT_EQ(sum["status"], "ok");
  EXPECT_GT(sum.value("resumed_from_t", -1.0), 0.0) << "not continued from the checkpoint";
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(ale_test::Slurp(k / "points" / ("000" + std::to_string(i)) / "summary.json"), done[i]) << "point " << i << " recomputed";
  EXPECT_EQ(ale_test::DiffExceptTiming(ReadCsv(k / "sweep.csv"), LocalTable("ref")), "");
}

TEST_F(SlurmSweep, BadStudiesAreRefusedBeforeAnyJobIsSubmitted) {
  std::ofstream(dir() / "broken.json") << "{\"scene\": \"pendulum\", \"grid\": {\"damping\": [0, 1]}";
  std::ofstream(dir() / "unknown.json") << "{\"scene\": \"pendulum\", \"grid\": {\"dampnig\": [0, 1]}}";
  const std::set<std::string> before = Jobs();
  const std::vector<std::vector<std::string>> bad = {
      {"--study", "broken.json"},
      {"--study", "unknown.json"},
      {"pendulum", "--grid", "nosuch=1,2"},
      {"pendulum", "--grid", "damping=0,-1"},                      // point 1 out of range
      {"pendulum", "--set", "t_end=1e4", "--grid", "dt=1e-3,1e-12"},  // the scene's own check
      {"pendulum", "--random", "E=normal(1e6,0)", "--samples", "2"},
  };
  for (const auto& b : bad) {
    std::vector<std::string> args{"sweep"};
    args.insert(args.end(), b.begin(), b.end());
    args.insert(args.end(), {"--executor", "slurm", "--out", "o"});
    const auto r = AleScene(args, dir());
    EXPECT_EQ(r.status, 2) << b[0] << " " << b[1] << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir() / "o")) << b[1];
  }
  EXPECT_EQ(Jobs(), before) << "a job was submitted";
  // The check sees a submission: a valid study does submit one.
  const auto ok = AleScene({"sweep", "pendulum", "--set", "elements=1", "--set", "t_end=0.01", "--grid", "damping=0,1",
                            "--executor", "slurm", "--out", "ok", "--detach"},
                           dir());
  ASSERT_EQ(ok.status, 0) << ok.err;
  std::string job = ok.out;
  while (!job.empty() && job.back() == '\n') job.pop_back();
  const std::set<std::string> after = Jobs();
  EXPECT_TRUE(after.count(job + "_0") || after.count(job)) << "job " << job << " not listed by squeue";
  WaitForJob(job);
  EXPECT_EQ(AleScene({"sweep", "--collect", "ok"}, dir()).status, 0);
}

}  // namespace
