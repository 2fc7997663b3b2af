// Checkpoints and `ale_scene resume` (issue 8, "nothing lost"): the checkpoint file's format
// guards (version, checksum, atomic write), and runs that are cut short — rows after the
// checkpoint garbled, or the process interrupted by SIGINT — and resumed, compared with an
// independent uninterrupted run of the same scene: history.csv must be identical byte for byte,
// and the summary's counters, events and results equal. The same for the Simbody-bridge scenes
// (the Simbody State, the flexible mesh and the coupled integrator's history round-trip, across a
// split or a merge too) and for statics (checkpoints after load increments).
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
 public:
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

// Cuts the two version-3 blocks (bridge, statics: one flag byte each when absent) out of a file
// written from Sample() with neither: they follow the running values {"max", NaN}.
// Where the version-3 blocks begin in a Sample() file (after its running value "max"): two
// flag bytes (no bridge block, no statics block), then the version-4 back-off block (4 × i32).
std::size_t VersionThreeBlocks(const std::string& all) {
  const std::string key = std::string("\x03\0\0\0\0\0\0\0", 8) + "max";
  const std::size_t at = all.find(key);
  EXPECT_NE(at, std::string::npos);
  return at == std::string::npos ? std::string::npos : at + key.size() + sizeof(double);
}
constexpr std::size_t kVersionFourBlock = 4 * 4;
constexpr std::size_t kVersionFiveRates = 2 * 8;  // after the back-off: the two contraction rates

/// Makes a Sample() file of version 3 from one of version 5: erases the version-4 back-off
/// block and the version-5 rates that follow it.
void EraseVersionFourBlock(std::string* all) {
  const std::size_t flags = VersionThreeBlocks(*all);
  ASSERT_NE(flags, std::string::npos);
  ASSERT_EQ(all->substr(flags, 2), std::string("\0\0", 2));
  all->erase(flags + 2, kVersionFourBlock + kVersionFiveRates);
}

void EraseVersionThreeBlocks(std::string* all) {
  EraseVersionFourBlock(all);
  const std::size_t flags = VersionThreeBlocks(*all);
  ASSERT_NE(flags, std::string::npos);
  all->erase(flags, 2);
}

/// Re-seals a payload edited in place: version, size field, FNV-1a 64 checksum.
void Reseal(std::string* all, std::uint32_t version) {
  constexpr std::size_t kHead = 8 + 4 + 4 + 8;
  const std::string payload = all->substr(kHead, all->size() - kHead - 8);
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : payload) h = (h ^ ch) * 1099511628211ull;
  const std::uint64_t size = payload.size();
  std::memcpy(&(*all)[8], &version, sizeof version);
  std::memcpy(&(*all)[16], &size, sizeof size);
  std::memcpy(&(*all)[all->size() - 8], &h, sizeof h);
}

// The Simbody-bridge block (StepperCheckpoint) and the statics block round-trip bit for bit.
TEST_F(SceneCheckpoint, BridgeAndStaticsBlocksRoundTripBitForBit) {
  const std::string path = (dir_ / "c.bin").string();
  Checkpoint c = Sample();
  c.has_stepper = true;
  ale::bridge::StepperCheckpoint& s = c.stepper;
  s.t = 0.25;
  s.q = Eigen::VectorXd::LinSpaced(3, 0.1, 0.3);
  s.u = -s.q;
  s.z = Eigen::VectorXd::LinSpaced(6, -1, 1);
  s.discrete.push_back({1, 0, ale::bridge::StepperCheckpoint::Discrete::Type::kInt, 216.0});
  s.discrete.push_back({0, 3, ale::bridge::StepperCheckpoint::Discrete::Type::kBool, 1.0});
  s.flex_q = Eigen::VectorXd::Constant(4, 1.5), s.flex_v = -s.flex_q, s.flex_a = 2 * s.flex_q;
  ale::RemeshEvent e;
  e.kind = ale::RemeshEvent::Kind::kMerge;
  e.t = 0.2, e.elements = 3, e.boundary_length = 0.29, e.h_layer = 1.2, e.energy_before = 5, e.energy_after = 5.001;
  e.momentum_jump = ale::Vec3(1e-17, -2e-17, 0), e.angular_momentum_jump = ale::Vec3(0, 0, 3e-16);
  s.variable_length.push_back({{0, 0.6, 1.2, 1.45}, {e}});
  s.rigid_x = Eigen::VectorXd::Constant(1, 0.7), s.rigid_u = Eigen::VectorXd::Constant(1, 2), s.rigid_a = Eigen::VectorXd::Constant(1, -3);
  s.coupling_geometry = {0.1, 0.2, 0.3, std::nan("")};
  s.qdd = Eigen::VectorXd::Constant(5, 0.5), s.a_pseudo = -s.qdd, s.lambda = Eigen::VectorXd::Constant(2, 9);
  s.next_step = 1e-3;
  s.tangent.uses = 2, s.tangent.t = 0.25, s.tangent.h = 1e-3;
  s.tangent.q = s.qdd, s.tangent.v = s.qdd, s.tangent.qdd = s.qdd, s.tangent.lambda = s.lambda;
  s.steps = 250, s.newton_iterations = 600, s.remeshes = 1;
  c.has_statics = true;
  c.statics.lambda = 0.5, c.statics.increment = 0.125, c.statics.last_step = 0.125, c.statics.steps = 4;
  c.statics.newton_iterations = 17, c.statics.cuts = 1;
  c.statics.mu = Eigen::VectorXd::Constant(2, 3), c.statics.q_prev = Eigen::VectorXd::Constant(5, 4), c.statics.mu_prev = -c.statics.mu;
  c.statics.history_lambda = {0.25, 0.375};
  c.statics.history_q = {Eigen::VectorXd::Constant(5, 2), c.statics.q_prev};
  c.statics.history_mu = {Eigen::VectorXd::Constant(2, 1), c.statics.mu_prev};
  c.statics.tangent_uses = 2, c.statics.tangent_lambda = 0.375;
  c.statics.tangent_q = Eigen::VectorXd::Constant(5, -7), c.statics.tangent_mu = Eigen::VectorXd::Constant(2, 1e-300);
  s.tangent.backoff_steps = 3, s.tangent.backoff_length = 8;
  s.tangent.theta = 0.3125;
  c.ga_theta = 0.0625;
  ale::scenes::WriteCheckpoint(path, c);
  const Checkpoint r = ale::scenes::ReadCheckpoint(path);
  ASSERT_TRUE(r.has_stepper);
  const ale::bridge::StepperCheckpoint& g = r.stepper;
  EXPECT_EQ(g.t, s.t);
  EXPECT_EQ(g.q, s.q);
  EXPECT_EQ(g.u, s.u);
  EXPECT_EQ(g.z, s.z);
  ASSERT_EQ(g.discrete.size(), 2u);
  EXPECT_EQ(g.discrete[0].value, 216.0);
  EXPECT_EQ(g.discrete[1].type, ale::bridge::StepperCheckpoint::Discrete::Type::kBool);
  EXPECT_EQ(g.discrete[1].index, 3);
  EXPECT_EQ(g.flex_a, s.flex_a);
  ASSERT_EQ(g.variable_length.size(), 1u);
  EXPECT_EQ(g.variable_length[0].layers, s.variable_length[0].layers);
  ASSERT_EQ(g.variable_length[0].events.size(), 1u);
  const ale::RemeshEvent& ge = g.variable_length[0].events[0];
  EXPECT_EQ(ge.kind, e.kind);
  EXPECT_EQ(ge.elements, 3);
  EXPECT_EQ(ge.energy_after, e.energy_after);
  EXPECT_EQ(ge.momentum_jump, e.momentum_jump);
  EXPECT_EQ(ge.angular_momentum_jump, e.angular_momentum_jump);
  EXPECT_EQ(g.rigid_a, s.rigid_a);
  ASSERT_EQ(g.coupling_geometry.size(), 4u);
  EXPECT_TRUE(std::isnan(g.coupling_geometry[3]));
  EXPECT_EQ(g.lambda, s.lambda);
  EXPECT_EQ(g.next_step, s.next_step);
  EXPECT_EQ(g.tangent.uses, 2);
  EXPECT_EQ(g.tangent.lambda, s.tangent.lambda);
  EXPECT_EQ(g.remeshes, 1);
  ASSERT_TRUE(r.has_statics);
  EXPECT_EQ(r.statics.increment, 0.125);
  EXPECT_EQ(r.statics.steps, 4);
  EXPECT_EQ(r.statics.cuts, 1);
  EXPECT_EQ(r.statics.q_prev, c.statics.q_prev);
  EXPECT_EQ(r.statics.mu_prev, c.statics.mu_prev);
  EXPECT_EQ(r.statics.history_lambda, c.statics.history_lambda);
  ASSERT_EQ(r.statics.history_q.size(), 2u);
  EXPECT_EQ(r.statics.history_q[0], c.statics.history_q[0]);
  EXPECT_EQ(r.statics.history_mu[1], c.statics.history_mu[1]);
  EXPECT_EQ(r.statics.tangent_uses, 2);
  EXPECT_EQ(r.statics.tangent_lambda, 0.375);
  EXPECT_EQ(r.statics.tangent_q, c.statics.tangent_q);
  EXPECT_EQ(r.statics.tangent_mu, c.statics.tangent_mu);
  EXPECT_EQ(g.tangent.backoff_steps, 3);
  EXPECT_EQ(g.tangent.backoff_length, 8);
  EXPECT_EQ(g.tangent.theta, 0.3125);
  EXPECT_EQ(r.ga_theta, 0.0625);
  EXPECT_EQ(r.results.size(), 2u);  // what follows the blocks is read in place
}

// A version-4 file (before statics carried modified Newton's kept matrix) is read as keeping
// none: its statics block ends after the predictor's states. Made from a version-5 file by
// cutting the 32 bytes of an empty kept-matrix record (uses −1, λ 0, two empty vectors) out of
// the payload, right before the back-off block.
TEST_F(SceneCheckpoint, VersionFourFileIsReadWithoutAStaticsKeptMatrix) {
  const std::string path = (dir_ / "c.bin").string();
  Checkpoint c = Sample();
  c.has_statics = true;
  c.statics.lambda = 0.5, c.statics.increment = 0.25, c.statics.steps = 2;
  c.statics.mu = Eigen::VectorXd::Constant(1, 3), c.statics.q_prev = Eigen::VectorXd::Constant(2, 4), c.statics.mu_prev = c.statics.mu;
  c.ga_backoff_steps = 0x5a5a5a5a, c.ga_backoff_length = 0x3c3c3c3c;
  c.ga_theta = 0.125;
  ale::scenes::WriteCheckpoint(path, c);
  std::string all = Slurp(path);
  std::string record(32, '\0');
  std::memset(&record[0], 0xff, 8);  // i64 −1
  std::string backoff(8, '\0');
  std::memcpy(&backoff[0], &c.ga_backoff_steps, 4), std::memcpy(&backoff[4], &c.ga_backoff_length, 4);
  const std::size_t at = all.find(record + backoff);
  ASSERT_NE(at, std::string::npos);
  all.erase(at + 32 + kVersionFourBlock, kVersionFiveRates);  // the version-5 rates after the back-off
  all.erase(at, 32);
  Reseal(&all, 4);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << all;
  const Checkpoint r = ale::scenes::ReadCheckpoint(path);
  ASSERT_TRUE(r.has_statics);
  EXPECT_EQ(r.statics.tangent_uses, -1);
  EXPECT_EQ(r.ga_theta, 0.0);  // version 4: no rate
  EXPECT_EQ(r.statics.mu_prev, c.statics.mu_prev);
  EXPECT_EQ(r.ga_backoff_length, c.ga_backoff_length);
  EXPECT_EQ(r.events.size(), 1u);
}

// A version-3 file (before the kept matrix's back-off and the statics predictor's states) is
// read as having neither: back-off 0 steps, length 1.
TEST_F(SceneCheckpoint, VersionThreeFileIsReadWithoutTheBackoff) {
  const std::string path = (dir_ / "c.bin").string();
  Checkpoint c = Sample();
  c.ga_backoff_steps = 7;
  c.ga_backoff_length = 16;
  ale::scenes::WriteCheckpoint(path, c);
  EXPECT_EQ(ale::scenes::ReadCheckpoint(path).ga_backoff_steps, 7);  // version 4 round trip
  EXPECT_EQ(ale::scenes::ReadCheckpoint(path).ga_backoff_length, 16);
  std::string all = Slurp(path);
  EraseVersionFourBlock(&all);
  Reseal(&all, 3);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << all;
  const Checkpoint r = ale::scenes::ReadCheckpoint(path);
  EXPECT_EQ(r.ga_backoff_steps, 0);
  EXPECT_EQ(r.ga_backoff_length, 1);
  EXPECT_EQ(r.ga_tangent_lambda, c.ga_tangent_lambda);
  EXPECT_EQ(r.events.size(), 1u);
}

// A version-2 file (before the bridge and statics blocks) is read as having neither.
TEST_F(SceneCheckpoint, VersionTwoFileIsReadWithoutBridgeOrStaticsBlocks) {
  const std::string path = (dir_ / "c.bin").string();
  const Checkpoint c = Sample();
  ale::scenes::WriteCheckpoint(path, c);
  std::string all = Slurp(path);
  EraseVersionThreeBlocks(&all);
  Reseal(&all, 2);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << all;
  const Checkpoint r = ale::scenes::ReadCheckpoint(path);
  EXPECT_FALSE(r.has_stepper);
  EXPECT_FALSE(r.has_statics);
  EXPECT_EQ(r.ga_tangent_uses, c.ga_tangent_uses);
  EXPECT_EQ(r.ga_tangent_lambda, c.ga_tangent_lambda);
  EXPECT_EQ(r.events.size(), 1u);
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
  EraseVersionThreeBlocks(&all);
  Reseal(&all, 1);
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
// an uninterrupted one (pendulum: RunDynamics; deploy: the moving-beam loop, before its split;
// free_spin: the Simbody-bridge loop).
TEST_F(SceneCheckpoint, InterruptWritesCheckpointAndResumeFinishesTheRun) {
  const std::vector<std::pair<std::string, std::map<std::string, std::string>>> cases = {
      {"pendulum", {{"t_end", "3"}, {"elements", "1"}}},
      {"deploy", {{"speed", "0.5"}, {"t_end", "0.7"}, {"dt", "5e-3"}, {"output_every", "1"}}},
      {"free_spin", {{"t_end", "0.3"}, {"elements", "2"}, {"output_every", "1"}}},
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

/// Runs `scene` with `set` without checkpoints (reference) and with checkpoint_every = `every`,
/// checks that the reference has an event after the last checkpoint when `event_after` names
/// one, garbles the rows after the checkpoint and resumes: the resumed run must equal the
/// reference. Returns the checkpoint.
Checkpoint ResumeAndCompare(const SceneCheckpoint& t, const fs::path& dir, const std::string& scene,
                            const std::map<std::string, std::string>& set, const std::string& every,
                            const std::string& event_after = "");

// Tolerances a kept matrix's first increment meets: the rate θ last measured decides whether a
// step ends after one solve, so the checkpoint must carry it (KeptTangent::theta).
TEST_F(SceneCheckpoint, ModifiedNewtonResumeCarriesTheContractionRate) {
  const Checkpoint c = ResumeAndCompare(*this, dir_ / "loose", "pendulum",
                                        {{"t_end", "0.35"}, {"elements", "2"}, {"reuse_tangent", "20"},
                                         {"residual_tol", "1e-6"}, {"increment_tol", "3e-5"}},
                                        "0.1");
  EXPECT_GT(c.ga_theta, 0.0);
}

// Bridge scenes without a variable-length body: a free hub with a bent beam (free_spin; full
// Newton, and modified Newton whose kept tangent the checkpoint carries) and a prescribed
// spin-up (spinup: the hub's Motion, the rigid unknowns all prescribed).
TEST_F(SceneCheckpoint, BridgeSpinResumeEqualsUninterruptedRun) {
  const Checkpoint a = ResumeAndCompare(*this, dir_ / "free", "free_spin",
                                        {{"t_end", "0.06"}, {"elements", "2"}, {"output_every", "3"}}, "0.025");
  EXPECT_TRUE(a.has_stepper);
  EXPECT_NEAR(a.t, 0.05, 1e-12);
  EXPECT_EQ(a.stepper.rigid_x.size(), 1);  // the hub's pin
  EXPECT_GT(a.value("Lz0"), 0.0);
  const Checkpoint b = ResumeAndCompare(*this, dir_ / "free_mn", "free_spin",
                                        {{"t_end", "0.06"}, {"elements", "2"}, {"reuse_tangent", "3"}}, "0.025");
  EXPECT_GE(b.stepper.tangent.uses, 0);
  ResumeAndCompare(*this, dir_ / "spin", "spinup", {{"t_end", "0.5"}, {"elements", "3"}, {"output_every", "2"}}, "0.2");
  // The spin-up with modified Newton to 7.3 s (hub at ~5 rad/s): the checkpoint at 7 s falls
  // inside a back-off of the kept matrix (GeneralizedAlpha), which it carries so that the
  // resumed run repeats it (measured: 14 steps of a 128-step back-off left, next length 256).
  const Checkpoint c = ResumeAndCompare(
      *this, dir_ / "spin_mn", "spinup",
      {{"t_end", "7.3"}, {"reuse_tangent", "5"}, {"output_every", "10"}}, "7");
  std::printf("spin-up, modified Newton, checkpoint at t = %g: back-off %d steps left, next length %d\n", c.t,
              c.stepper.tangent.backoff_steps, c.stepper.tangent.backoff_length);
  EXPECT_GT(c.stepper.tangent.backoff_length, 1);
}

// Variable-length bodies on the bridge, the checkpoint before a split (hub_deploy: the beam
// deploys at 1 m/s, its boundary element exceeds L_max = 0.9 m at t = 0.3 s) and before a merge
// (winch: a motor reels the strip in; the powers are integrated every step, the energy ledger
// W_motor, E_flux, ... comes with the checkpoint).
TEST_F(SceneCheckpoint, VariableLengthBridgeResumeAcrossSplitAndMergeEqualsUninterruptedRun) {
  const Checkpoint h = ResumeAndCompare(*this, dir_ / "hub", "hub_deploy",
                                        {{"speed", "1"}, {"t_end", "0.4"}, {"output_every", "3"}}, "0.25", "insert");
  ASSERT_EQ(h.stepper.variable_length.size(), 1u);
  EXPECT_EQ(h.stepper.variable_length[0].layers.size(), 4u);  // 3 elements before the split
  const Checkpoint w = ResumeAndCompare(*this, dir_ / "winch", "winch",
                                        {{"drive", "motor"}, {"motor_torque", "60"}, {"L_min", "0.45"}, {"L_max", "1.2"},
                                         {"nominal", "0.6"}, {"t_end", "0.36"}, {"dt", "4e-3"}},
                                        "0.25", "remove");
  EXPECT_NE(w.value("W_motor"), 0.0);
  EXPECT_EQ(w.stepper.rigid_x.size(), 7);  // drum pin + payload free mobilizer
}

// slide: the exit's material coordinate is a free unknown (the axial momentum balance moves it),
// and the scene's RK4 reference solution and its largest error so far are running values that
// come with the checkpoint.
TEST_F(SceneCheckpoint, SlideWithAFreeMaterialCoordinateResumesBitForBit) {
  const Checkpoint c = ResumeAndCompare(*this, dir_ / "slide", "slide", {{"t_end", "0.12"}, {"output_every", "3"}}, "0.05");
  EXPECT_NEAR(c.t, 0.1, 1e-12);
  EXPECT_EQ(c.layers.size(), 4u);  // 3 elements
  EXPECT_GT(c.value("length_ref"), 1.8);  // the strip has slid out
  EXPECT_GT(c.value("speed_ref"), 0.0);
}

// Statics: checkpoints after load increments, checkpoint_every in units of λ (helix with the
// mixed tangent and its secant predictor; the cantilever with adaptive increments).
TEST_F(SceneCheckpoint, StaticsResumeEqualsUninterruptedRun) {
  const Checkpoint h = ResumeAndCompare(*this, dir_ / "helix", "helix",
                                        {{"elements", "2"}, {"load_steps", "8"}, {"output_every", "1"}}, "0.25");
  EXPECT_TRUE(h.has_statics);
  EXPECT_NEAR(h.t, 0.75, 1e-12);
  EXPECT_EQ(h.rows, h.statics.steps + 1);  // a row per converged increment and the one at λ = 0
  EXPECT_GT(h.statics.cuts, 0);             // 2 elements: some increments are halved before λ = 0.75
  ResumeAndCompare(*this, dir_ / "cant", "cantilever",
                   {{"elements", "2"}, {"load_steps", "4"}, {"adaptive", "true"}, {"tip_force", "0,0,-2e6"}}, "0.3");
  // Modified Newton keeps its factorisation across increments: the checkpoint says where it was
  // assembled and `resume` forms it there again (a fresh matrix would change the iterates).
  const Checkpoint m = ResumeAndCompare(*this, dir_ / "cant_mn", "cantilever",
                                        {{"elements", "3"}, {"load_steps", "8"}, {"reuse_tangent", "10"},
                                         {"tip_force", "0,0,-1e6"}, {"output_every", "1"}},
                                        "0.5");
  std::printf("static cantilever, modified Newton: checkpoint at lambda = %g keeps a matrix of lambda = %g, %ld solves made\n",
              m.t, m.statics.tangent_lambda, m.statics.tangent_uses);
  EXPECT_GE(m.statics.tangent_uses, 1);
  EXPECT_LT(m.statics.tangent_lambda, m.t + 1e-12);
  EXPECT_EQ(m.statics.tangent_q.size(), m.statics.q_prev.size());  // the unknowns
}

// `resume` refuses with status 2 and says why: a directory without a checkpoint, a corrupt
// checkpoint; nothing is changed then.
TEST_F(SceneCheckpoint, UnsupportedScenesAndBadCheckpointsAreRefused) {
  std::string err;
  EXPECT_EQ(Cli({"resume", (dir_ / "nothing").string()}, &err), 2);
  EXPECT_NE(err.find("no checkpoint"), std::string::npos) << err;

  // A corrupt bridge checkpoint is refused before anything is touched.
  ASSERT_EQ(RunCli("free_spin", {{"t_end", "0.004"}, {"elements", "1"}, {"checkpoint_every", "0.002"}}, dir_ / "fs"), 0);
  {
    const fs::path ck = dir_ / "fs" / "checkpoint.bin";
    std::string bytes = Slurp(ck);
    bytes[bytes.size() / 3] ^= 0x04;
    std::ofstream(ck, std::ios::binary | std::ios::trunc) << bytes;
    const std::string hist = Slurp(dir_ / "fs" / "history.csv");
    EXPECT_EQ(Cli({"resume", (dir_ / "fs").string()}, &err), 2);
    EXPECT_NE(err.find("checksum"), std::string::npos) << err;
    EXPECT_EQ(Slurp(dir_ / "fs" / "history.csv"), hist);
  }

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

Checkpoint ResumeAndCompare(const SceneCheckpoint& t, const fs::path& dir, const std::string& scene,
                            const std::map<std::string, std::string>& set, const std::string& every,
                            const std::string& event_after) {
  const fs::path ref = dir / "ref", b = dir / "b";
  EXPECT_EQ(t.RunCli(scene, set, ref), 0) << scene;
  auto with = set;
  with["checkpoint_every"] = every;
  EXPECT_EQ(t.RunCli(scene, with, b), 0) << scene;
  Checkpoint ck;
  try {
    ck = ale::scenes::ReadCheckpoint((b / "checkpoint.bin").string());
  } catch (const std::exception& e) {
    ADD_FAILURE() << scene << ": " << e.what();
    return ck;
  }
  if (!event_after.empty()) {
    const json r = json::parse(std::ifstream(ref / "summary.json"));
    std::size_t after = 0;
    for (const auto& e : r["events"]) after += e["kind"] == event_after && e["t"].get<double>() > ck.t;
    EXPECT_GE(after, 1u) << scene << ": no '" << event_after << "' after the checkpoint at t = " << ck.t;
  }
  SceneCheckpoint::Garble(b / "history.csv", 1 + ck.rows);
  std::string err;
  EXPECT_EQ(t.Cli({"resume", b.string()}, &err), 0) << scene << ": " << err;
  SceneCheckpoint::ExpectSameRun(ref, b);
  return ck;
}

}  // namespace
