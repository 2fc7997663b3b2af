// `ale_scene plot DIR [COLUMN[+COLUMN...]]...`: PNG plots of a run's history.csv with gnuplot,
// events of summary.json marked. The plots are checked through what gnuplot was told (the .gp
// beside each PNG: the run's own history.csv, the right columns, an arrow at each event's time)
// and the PNG's header (size); bad input exits with status 2 and says what is there.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "run_output.hpp"
#include "scene_test_util.hpp"

namespace {

namespace fs = std::filesystem;

int Sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Width and height from a PNG's IHDR chunk (bytes 16..23, big-endian); 0, 0 if not a PNG.
std::pair<int, int> PngSize(const fs::path& p) {
  unsigned char b[24] = {};
  std::ifstream(p, std::ios::binary).read(reinterpret_cast<char*>(b), 24);
  if (b[1] != 'P' || b[2] != 'N' || b[3] != 'G') return {0, 0};
  const auto be = [&](int o) { return (b[o] << 24) | (b[o + 1] << 16) | (b[o + 2] << 8) | b[o + 3]; };
  return {be(16), be(20)};
}

bool HaveGnuplot() { return Sh("command -v gnuplot >/dev/null 2>&1") == 0; }

class PlotOfADeployRun : public ::testing::Test {
 protected:
  static fs::path dir;
  static ale_test::SceneResult run;
  static void SetUpTestSuite() {
    dir = fs::temp_directory_path() / ("ale_plot_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    // Fast enough to split within 0.4 s: the exit element grows from 0.6 m past L_max = 0.9 m at 0.3 s.
    run = ale_test::RunSceneInDir("deploy", {{"speed", "1"}, {"t_end", "0.4"}, {"dt", "5e-3"}, {"output_every", "2"}}, dir);
  }
  static void TearDownTestSuite() { fs::remove_all(dir); }
};
fs::path PlotOfADeployRun::dir;
ale_test::SceneResult PlotOfADeployRun::run;

TEST_F(PlotOfADeployRun, NamedColumnsArePlottedFromTheRunsHistoryWithItsEventsMarked) {
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot is not installed (Debian: gnuplot-nox)";
  ASSERT_EQ(run.outcome.exit_code, 0) << run.outcome.message;
  ASSERT_FALSE(run.summary["events"].empty()) << "the run should have split";
  const fs::path out = dir / "myplots";
  ASSERT_EQ(Sh(std::string(ALE_SCENE_BIN) + " plot " + dir.string() + " tip_transverse E_kin+E_strain --out " + out.string() +
               " >/dev/null"),
            0);
  for (const char* stem : {"tip_transverse", "E_kin_E_strain"}) {  // '+' is not kept in file names
    const auto [w, h] = PngSize(out / (std::string(stem) + ".png"));
    EXPECT_EQ(w, 960) << stem;
    EXPECT_EQ(h, 600) << stem;
    EXPECT_GT(fs::file_size(out / (std::string(stem) + ".png")), 5000u) << stem;
  }
  const auto& cols = run.history.columns;
  const auto col = [&](const std::string& c) { return std::to_string(std::find(cols.begin(), cols.end(), c) - cols.begin() + 1); };
  const std::string gp = Slurp(out / "tip_transverse.gp");
  EXPECT_NE(gp.find("'../history.csv' using 1:" + col("tip_transverse") + " "), std::string::npos) << gp;
  EXPECT_NE(gp.find("set ylabel 'tip_transverse [m]'"), std::string::npos) << gp;
  EXPECT_NE(gp.find("set xlabel 'time t [s]'"), std::string::npos) << gp;
  for (const auto& e : run.summary["events"])
    EXPECT_NE(gp.find("from " + ale::scenes::FormatCsvNumber(e["t"].get<double>()) + ", graph 0"), std::string::npos)
        << "no line at the event t = " << e["t"] << "\n" << gp;
  const std::string both = Slurp(out / "E_kin_E_strain.gp");
  EXPECT_NE(both.find("using 1:" + col("E_kin") + " "), std::string::npos);
  EXPECT_NE(both.find("using 1:" + col("E_strain") + " "), std::string::npos);
  EXPECT_NE(both.find("set ylabel 'energy [J]'"), std::string::npos);
}

TEST_F(PlotOfADeployRun, WithoutColumnsEveryColumnAndTheEnergiesTogether) {
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot is not installed (Debian: gnuplot-nox)";
  ASSERT_EQ(run.outcome.exit_code, 0) << run.outcome.message;
  ASSERT_EQ(Sh(std::string(ALE_SCENE_BIN) + " plot " + dir.string() + " >/dev/null"), 0);
  for (std::size_t i = 1; i < run.history.columns.size(); ++i)
    EXPECT_TRUE(fs::exists(dir / "plots" / (run.history.columns[i] + ".png"))) << run.history.columns[i];
  EXPECT_TRUE(fs::exists(dir / "plots" / "energies.png"));
  EXPECT_NE(Slurp(dir / "plots" / "energies.gp").find("title 'E_total'"), std::string::npos);
}

TEST_F(PlotOfADeployRun, BadInputExitsWithStatus2AndSaysWhatIsThere) {
  const std::string bin = ALE_SCENE_BIN, err = (dir / "err.txt").string();
  EXPECT_EQ(Sh(bin + " plot " + dir.string() + " no_such_column 2>" + err), 2);
  const std::string msg = Slurp(err);
  EXPECT_NE(msg.find("no column 'no_such_column'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("tip_transverse"), std::string::npos) << "the message lists the columns: " << msg;
  EXPECT_EQ(Sh(bin + " plot " + (dir / "nothing_here").string() + " 2>/dev/null"), 2);
  EXPECT_EQ(Sh(bin + " plot 2>/dev/null"), 2);
  EXPECT_EQ(Sh(bin + " plot " + dir.string() + " --size 10x10 2>/dev/null"), 2);
  EXPECT_EQ(Sh(bin + " plot " + dir.string() + " --bogus 2>/dev/null"), 2);
}

TEST(PlotOfAStaticRun, LoadFactorIsTheAbscissa) {
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot is not installed (Debian: gnuplot-nox)";
  const fs::path dir = fs::temp_directory_path() / ("ale_plot_static_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto r = ale_test::RunSceneInDir("helix", {{"elements", "4"}, {"load_steps", "4"}, {"output_every", "1"}}, dir);
  ASSERT_EQ(r.outcome.exit_code, 0) << r.outcome.message;
  ASSERT_EQ(Sh(std::string(ALE_SCENE_BIN) + " plot " + dir.string() + " tip_torsion >/dev/null"), 0);
  const std::string gp = Slurp(dir / "plots" / "tip_torsion.gp");
  EXPECT_NE(gp.find("set xlabel 'load factor lambda [-]'"), std::string::npos) << gp;
  EXPECT_NE(gp.find("set ylabel 'tip_torsion [rad]'"), std::string::npos) << gp;
  EXPECT_EQ(PngSize(dir / "plots" / "tip_torsion.png").first, 960);
  fs::remove_all(dir);
}

}  // namespace
