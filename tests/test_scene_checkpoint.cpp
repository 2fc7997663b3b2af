// Checkpoints and `ale_scene resume` (issue 8, "nothing lost"): the checkpoint file's format
// guards (version, checksum, atomic write), and runs that are cut short — rows after the
// checkpoint garbled, or the process interrupted by SIGINT — and resumed, compared with an
// independent uninterrupted run of the same scene: history.csv must be identical byte for byte,
// and the summary's counters, events and results equal.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "checkpoint.hpp"
#include "run_output.hpp"
#include "scene.hpp"

#ifndef ALE_SCENE_BIN
#error "ALE_SCENE_BIN must be defined (tests/CMakeLists.txt)"
#endif

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ale::scenes::Checkpoint;
using ale::scenes::CheckpointError;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> Lines(const fs::path& p) {
  std::vector<std::string> v;
  std::ifstream in(p);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

class SceneCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ale_test_ckpt_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  /// ale_scene with args; returns the exit status, stderr in *err.
  int Cli(const std::vector<std::string>& args, std::string* err = nullptr) const {
    std::string cmd = Quote(ALE_SCENE_BIN);
    for (const auto& a : args) cmd += " " + Quote(a);
    cmd += " >/dev/null 2>" + Quote((dir_ / "stderr.txt").string()) + " </dev/null";
    const int raw = std::system(cmd.c_str());
    if (err) *err = Slurp(dir_ / "stderr.txt");
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  }

  /// `ale_scene run SCENE --set k=v ... --out DIR`; returns the exit status.
  int RunCli(const std::string& scene, const std::map<std::string, std::string>& set, const fs::path& out,
             std::string* err = nullptr) const {
    std::vector<std::string> args{"run", scene};
    for (const auto& [k, v] : set) args.insert(args.end(), {"--set", k + "=" + v});
    args.insert(args.end(), {"--out", out.string()});
    return Cli(args, err);
  }

  /// Replaces every history row after the first `keep` lines (header included) by a garbage
  /// row, as a crash after the checkpoint might leave it: resume must recompute them.
  static void Garble(const fs::path& hist, std::size_t keep) {
    auto lines = Lines(hist);
    ASSERT_GT(lines.size(), keep);
    lines.resize(keep);
    std::ofstream out(hist, std::ios::trunc);
    for (const auto& l : lines) out << l << '\n';
    out << "9,9,9";  // a torn row
  }

  /// The resumed run equals the uninterrupted one: history byte for byte; summary counters,
  /// final row, events and results equal.
  static void ExpectSameRun(const fs::path& ref, const fs::path& got) {
    EXPECT_EQ(Slurp(ref / "history.csv"), Slurp(got / "history.csv")) << "history.csv differs";
    const json a = json::parse(std::ifstream(ref / "summary.json")), b = json::parse(std::ifstream(got / "summary.json"));
    EXPECT_EQ(b["status"], "ok") << b["message"];
    for (const char* k : {"steps", "newton_iterations", "final", "events", "results", "history_rows", "columns"})
      EXPECT_EQ(a[k], b[k]) << k;
    EXPECT_TRUE(b.contains("resumed_from_t"));
  }

  fs::path dir_;
};

Checkpoint Sample() {
  Checkpoint c;
  c.scene = "pendulum";
  c.parameters = {{"dt", "0.001"}, {"t_end", "1"}};
  c.step = 42;
  c.t = 0.042;
  c.q = Eigen::VectorXd::LinSpaced(7, -1, 1);
  c.v = c.q * 2;
  c.a = c.q * 3;
  c.ga_time = c.t;
  c.ga_qdd = Eigen::VectorXd::Constant(5, 0.1);
  c.ga_pseudo = Eigen::VectorXd::Constant(5, -0.2);
  c.ga_lambda = Eigen::VectorXd::Constant(2, 1e-300);
  c.ga_tangent_uses = 3;
  c.ga_tangent_t = 0.041;
  c.ga_tangent_h = 1e-3;
  c.ga_tangent_q = Eigen::VectorXd::Constant(5, 0.3);
  c.ga_tangent_v = Eigen::VectorXd::Constant(5, -0.4);
  c.ga_tangent_qdd = Eigen::VectorXd::Constant(5, 0.5);
  c.ga_tangent_lambda = Eigen::VectorXd::Constant(2, -0.6);
  c.layers = {0, 0.6, 1.2};
  c.values = {{"max", std::nan("")}};
  c.columns = {"t", "x"};
  c.rows = 3;
  c.history_bytes = 123;
  c.last_row = {0.042, 1.5};
  c.steps = 42;
  c.newton_iterations = 84;
  c.events.push_back({0.01, "insert", 4, "detail, with \"quotes\""});
  c.results.push_back({"r", false, 2.5, ""});
  c.results.push_back({"s", true, 0.0, "text"});
  return c;
}

TEST_F(SceneCheckpoint, FileRoundTripsBitForBit) {
  const std::string path = (dir_ / "c.bin").string();
  const Checkpoint c = Sample();
  ale::scenes::WriteCheckpoint(path, c);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const Checkpoint r = ale::scenes::ReadCheckpoint(path);
  EXPECT_EQ(r.scene, c.scene);
  EXPECT_EQ(r.parameters, c.parameters);
  EXPECT_EQ(r.step, c.step);
  EXPECT_EQ(r.q, c.q);
  EXPECT_EQ(r.v, c.v);
  EXPECT_EQ(r.a, c.a);
  EXPECT_EQ(r.ga_qdd, c.ga_qdd);
  EXPECT_EQ(r.ga_pseudo, c.ga_pseudo);
  EXPECT_EQ(r.ga_lambda, c.ga_lambda);
  EXPECT_EQ(r.ga_tangent_uses, c.ga_tangent_uses);
  EXPECT_EQ(r.ga_tangent_t, c.ga_tangent_t);
  EXPECT_EQ(r.ga_tangent_h, c.ga_tangent_h);
  EXPECT_EQ(r.ga_tangent_q, c.ga_tangent_q);
  EXPECT_EQ(r.ga_tangent_v, c.ga_tangent_v);
  EXPECT_EQ(r.ga_tangent_qdd, c.ga_tangent_qdd);
  EXPECT_EQ(r.ga_tangent_lambda, c.ga_tangent_lambda);
  EXPECT_EQ(r.layers, c.layers);
  EXPECT_TRUE(std::isnan(r.value("max")));
  EXPECT_THROW(r.value("other"), CheckpointError);
  EXPECT_EQ(r.columns, c.columns);
  EXPECT_EQ(r.history_bytes, c.history_bytes);
  EXPECT_EQ(r.last_row, c.last_row);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].detail, c.events[0].detail);
  ASSERT_EQ(r.results.size(), 2u);
  EXPECT_EQ(r.results[1].text, "text");
}

TEST_F(SceneCheckpoint, CorruptTruncatedOrOtherVersionIsRefused) {
  const std::string path = (dir_ / "c.bin").string();
  ale::scenes::WriteCheckpoint(path, Sample());
  const std::string good = Slurp(path);
  const auto write = [&](const std::string& bytes) { std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes; };
  const auto message = [&] {
    try {
      ale::scenes::ReadCheckpoint(path);
    } catch (const CheckpointError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x01;  // one bit in the payload
  write(flipped);
  EXPECT_NE(message().find("checksum"), std::string::npos) << message();
  write(good.substr(0, good.size() - 5));
  EXPECT_NE(message().find("truncated"), std::string::npos) << message();
  std::string version = good;
  version[8] = 99;  // the u32 after the magic
  write(version);
  EXPECT_NE(message().find("version 99"), std::string::npos) << message();
  write("hello");
  EXPECT_NE(message().find("not an ale_scene checkpoint"), std::string::npos) << message();
  fs::remove(path);
  EXPECT_NE(message().find("no checkpoint"), std::string::npos) << message();
}

// A version-1 file (written before checkpoints carried modified Newton's kept tangent) is
// still read, as having no kept tangent. It is made here from a version-2 file by cutting the
// tangent block out of the payload and re-sealing it (size field, FNV-1a 64 checksum).
TEST_F(SceneCheckpoint, VersionOneFileIsReadWithoutAKeptTangent) {
  const std::string path = (dir_ / "c.bin").string();
  Checkpoint c = Sample();
  c.ga_tangent_uses = -1;
  c.ga_tangent_q = c.ga_tangent_v = c.ga_tangent_qdd = c.ga_tangent_lambda = Eigen::VectorXd();
  ale::scenes::WriteCheckpoint(path, c);
  std::string all = Slurp(path);
  constexpr std::size_t kHead = 8 + 4 + 4 + 8;
  // The block follows ga_lambda, whose last double is 1e-300: i64 −1, t, h, four empty vectors.
  const double tiny = 1e-300;
  const std::string marker(reinterpret_cast<const char*>(&tiny), sizeof tiny);
  const std::size_t found = all.find(marker + marker);
  ASSERT_NE(found, std::string::npos);
  const std::size_t at = found + 2 * sizeof tiny;
  std::int64_t uses;
  std::memcpy(&uses, all.data() + at, sizeof uses);
  ASSERT_EQ(uses, -1);
  constexpr std::size_t kBlock = 8 + 8 + 8 + 4 * 8;
  all.erase(at, kBlock);
  std::string payload = all.substr(kHead, all.size() - kHead - 8);
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : payload) h = (h ^ ch) * 1099511628211ull;
  const std::uint32_t one = 1;
  const std::uint64_t size = payload.size();
  std::memcpy(&all[8], &one, sizeof one);
  std::memcpy(&all[16], &size, sizeof size);
  std::memcpy(&all[all.size() - 8], &h, sizeof h);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << all;
  const Checkpoint r = ale::scenes::ReadCheckpoint(path);
  EXPECT_EQ(r.ga_tangent_uses, -1);
  EXPECT_EQ(r.ga_lambda, c.ga_lambda);
  EXPECT_EQ(r.layers, c.layers);
  EXPECT_EQ(r.results.size(), 2u);
}

// Pendulum (hinged, gravity; ρ∞ = 1): checkpoints every 0.1 s, the rows after the last one
// garbled, resumed: the same history as a run without checkpoints.
TEST_F(SceneCheckpoint, PendulumResumeEqualsUninterruptedRun) {
  const std::map<std::string, std::string> set{{"t_end", "0.35"}, {"elements", "2"}, {"reuse_tangent", "1"}};
  ASSERT_EQ(RunCli("pendulum", set, dir_ / "ref"), 0);
  auto with = set;
  with["checkpoint_every"] = "0.1";
  ASSERT_EQ(RunCli("pendulum", with, dir_ / "b"), 0);
  const Checkpoint ck = ale::scenes::ReadCheckpoint((dir_ / "b" / "checkpoint.bin").string());
  EXPECT_NEAR(ck.t, 0.3, 1e-12);  // the last multiple of 0.1 reached
  EXPECT_EQ(ck.rows, 301);
  Garble(dir_ / "b" / "history.csv", 1 + 301 + 10);
  std::string err;
  ASSERT_EQ(Cli({"resume", (dir_ / "b").string()}, &err), 0) << err;
  ExpectSameRun(dir_ / "ref", dir_ / "b");
}

// Modified Newton (reuse_tangent = 5) keeps its factorisation across steps; the checkpoint
// carries the iterate it was formed at and resume re-forms it, so the resumed run repeats the
// uninterrupted one (no checkpoints) byte for byte. Full Newton: the test above.
TEST_F(SceneCheckpoint, ModifiedNewtonResumeEqualsUninterruptedRun) {
  const std::map<std::string, std::string> set{{"t_end", "0.35"}, {"elements", "2"}, {"reuse_tangent", "5"}};
  ASSERT_EQ(RunCli("pendulum", set, dir_ / "ref"), 0);
  auto with = set;
  with["checkpoint_every"] = "0.1";
  ASSERT_EQ(RunCli("pendulum", with, dir_ / "b"), 0);
  const Checkpoint ck = ale::scenes::ReadCheckpoint((dir_ / "b" / "checkpoint.bin").string());
  EXPECT_GE(ck.ga_tangent_uses, 0);
  EXPECT_LT(ck.ga_tangent_uses, 5);
  EXPECT_EQ(ck.ga_tangent_q.size(), ck.ga_qdd.size());
  Garble(dir_ / "b" / "history.csv", 1 + ck.rows + 10);
  std::string err;
  ASSERT_EQ(Cli({"resume", (dir_ / "b").string()}, &err), 0) << err;
  ExpectSameRun(dir_ / "ref", dir_ / "b");
}

// Dynamic cantilever with mass damping (the damping work E_damp is a running integral the
// checkpoint must carry) and a tip moment (rigid end plate: multipliers λ in the history).
TEST_F(SceneCheckpoint, DampedCantileverResumeEqualsUninterruptedRun) {
  const std::map<std::string, std::string> set{{"mode", "dynamic"}, {"elements", "2"}, {"damping", "20"},
                                               {"tip_moment", "0,500,0"}, {"t_end", "0.004"}, {"output_every", "3"}};
  ASSERT_EQ(RunCli("cantilever", set, dir_ / "ref"), 0);
  auto with = set;
  with["checkpoint_every"] = "0.0025";
  ASSERT_EQ(RunCli("cantilever", with, dir_ / "b"), 0);
  const Checkpoint ck = ale::scenes::ReadCheckpoint((dir_ / "b" / "checkpoint.bin").string());
  EXPECT_EQ(ck.step, 25);
  EXPECT_GT(ck.value("damping_work"), 0.0);
  EXPECT_GT(ck.ga_lambda.size(), 0);
  Garble(dir_ / "b" / "history.csv", 1 + ck.rows);
  ASSERT_EQ(Cli({"resume", (dir_ / "b").string()}), 0);
  ExpectSameRun(dir_ / "ref", dir_ / "b");
}

// Deploy and retract: the checkpoint lies before a split (deploy) or a merge with its static
// relaxation (retract), so the resumed run must rebuild the mesh from the checkpoint's layers
// and then remesh itself; the oscillating law inserts and removes both after a checkpoint.
TEST_F(SceneCheckpoint, MovingBeamResumeAcrossInsertAndRemoveEqualsUninterruptedRun) {
  struct Case {
    std::string scene;
    std::map<std::string, std::string> set;
    double every;
  };
  const std::vector<Case> cases = {
      {"deploy", {{"speed", "0.5"}, {"t_end", "0.7"}, {"dt", "5e-3"}}, 0.5},  // split at t = 0.6
      {"retract", {{"speed", "0.5"}, {"t_end", "0.7"}, {"dt", "5e-3"}}, 0.5},  // merge at t = 0.6
      {"deploy", {{"law", "oscillating"}, {"law_amplitude", "0.6"}, {"law_period", "1"}, {"t_end", "1.3"}, {"dt", "1e-2"}}, 0.35},
  };
  for (const Case& c : cases) {
    const std::string tag = c.scene + (c.set.count("law") ? "_osc" : "");
    ASSERT_EQ(RunCli(c.scene, c.set, dir_ / (tag + "_ref")), 0) << tag;
    auto with = c.set;
    with["checkpoint_every"] = std::to_string(c.every);
    const fs::path b = dir_ / (tag + "_b");
    ASSERT_EQ(RunCli(c.scene, with, b), 0) << tag;
    const Checkpoint ck = ale::scenes::ReadCheckpoint((b / "checkpoint.bin").string());
    const json ref = json::parse(std::ifstream(dir_ / (tag + "_ref") / "summary.json"));
    std::size_t after = 0;
    for (const auto& e : ref["events"]) after += e["t"].get<double>() > ck.t;
    EXPECT_GE(after, 1u) << tag << ": no remesh after the checkpoint at t = " << ck.t;
    EXPECT_GE(ck.layers.size(), 3u);
    Garble(b / "history.csv", 1 + ck.rows + 3);
    std::string err;
    ASSERT_EQ(Cli({"resume", b.string()}, &err), 0) << tag << ": " << err;
    ExpectSameRun(dir_ / (tag + "_ref"), b);
  }
}

// SIGINT part-way: exit 130, a checkpoint at the stop; `resume` then finishes the run, equal to
// an uninterrupted one (pendulum: RunDynamics; deploy: the moving-beam loop, before its split).
TEST_F(SceneCheckpoint, InterruptWritesCheckpointAndResumeFinishesTheRun) {
  const std::vector<std::pair<std::string, std::map<std::string, std::string>>> cases = {
      {"pendulum", {{"t_end", "3"}, {"elements", "1"}}},
      {"deploy", {{"speed", "0.5"}, {"t_end", "0.7"}, {"dt", "5e-3"}, {"output_every", "1"}}},
  };
  for (const auto& [scene, set] : cases) {
    ASSERT_EQ(RunCli(scene, set, dir_ / (scene + "_ref")), 0) << scene;
    const fs::path out = dir_ / (scene + "_b");
    std::vector<std::string> args{ALE_SCENE_BIN, "run", scene};
    for (const auto& [k, v] : set) args.insert(args.end(), {"--set", k + "=" + v});
    args.insert(args.end(), {"--out", out.string()});
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const int devnull = ::open("/dev/null", O_RDWR);
      ::dup2(devnull, 0), ::dup2(devnull, 1), ::dup2(devnull, 2);
      ::execv(ALE_SCENE_BIN, argv.data());
      ::_exit(127);
    }
    for (int i = 0; i < 6000 && Lines(out / "history.csv").size() < 20; ++i) ::usleep(5000);
    ::kill(pid, SIGINT);
    int raw = 0;
    ASSERT_EQ(::waitpid(pid, &raw, 0), pid);
    ASSERT_TRUE(WIFEXITED(raw)) << scene;
    ASSERT_EQ(WEXITSTATUS(raw), 130) << scene;
    const json sum = json::parse(std::ifstream(out / "summary.json"));
    EXPECT_EQ(sum["status"], "interrupted");
    EXPECT_NE(sum["message"].get<std::string>().find("ale_scene resume"), std::string::npos) << sum["message"];
    ASSERT_TRUE(fs::exists(out / "checkpoint.bin")) << scene;
    const Checkpoint ck = ale::scenes::ReadCheckpoint((out / "checkpoint.bin").string());
    EXPECT_LT(ck.t, std::stod(set.at("t_end"))) << scene;
    EXPECT_EQ(ck.rows, sum["history_rows"].get<long>()) << scene;  // the checkpoint is at the stop
    std::string err;
    ASSERT_EQ(Cli({"resume", out.string()}, &err), 0) << scene << ": " << err;
    ExpectSameRun(dir_ / (scene + "_ref"), out);
  }
}

// Scenes without checkpoints refuse `resume` with status 2 and say why; so does a directory
// without a checkpoint, a corrupt checkpoint and checkpoint_every on a static run.
TEST_F(SceneCheckpoint, UnsupportedScenesAndBadCheckpointsAreRefused) {
  std::string err;
  ASSERT_EQ(RunCli("helix", {{"elements", "2"}, {"load_steps", "2"}}, dir_ / "helix"), 0);
  EXPECT_EQ(Cli({"resume", (dir_ / "helix").string()}, &err), 2);
  EXPECT_NE(err.find("scene 'helix' cannot be resumed"), std::string::npos) << err;

  EXPECT_EQ(Cli({"resume", (dir_ / "nothing").string()}, &err), 2);
  EXPECT_NE(err.find("no checkpoint"), std::string::npos) << err;

  EXPECT_EQ(RunCli("cantilever", {{"checkpoint_every", "0.1"}}, dir_ / "static", &err), 2);
  EXPECT_NE(err.find("'checkpoint_every'"), std::string::npos) << err;
  EXPECT_NE(err.find("mode=dynamic"), std::string::npos) << err;

  ASSERT_EQ(RunCli("pendulum", {{"t_end", "0.02"}, {"checkpoint_every", "0.01"}}, dir_ / "p"), 0);
  const fs::path ck = dir_ / "p" / "checkpoint.bin";
  std::string bytes = Slurp(ck);
  bytes[bytes.size() - 20] ^= 0x10;
  std::ofstream(ck, std::ios::binary | std::ios::trunc) << bytes;
  const std::string hist = Slurp(dir_ / "p" / "history.csv");
  EXPECT_EQ(Cli({"resume", (dir_ / "p").string()}, &err), 2);
  EXPECT_NE(err.find("checksum"), std::string::npos) << err;
  EXPECT_EQ(Slurp(dir_ / "p" / "history.csv"), hist);  // nothing touched

  // A fresh run removes the checkpoint of an earlier run in the same directory.
  ASSERT_EQ(RunCli("pendulum", {{"t_end", "0.002"}}, dir_ / "p"), 0);
  EXPECT_FALSE(fs::exists(ck));
}

}  // namespace
