// The `deploy` scene with a rotating hub (`hub_omega`), through the ale_scene binary: the
// parameter is listed with default 0, and a short run keeps the tip on the rotating exit's
// ray (angle ω t, no angular acceleration) at radius = length outside the hub, with the mass
// outside the hub ρ·A·length at every recorded row.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#ifndef ALE_SCENE_BIN
#error "ALE_SCENE_BIN must be defined (tests/CMakeLists.txt)"
#endif

namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(SceneDeployHub, RotatingHubKeepsTipOnTheExitRayAndMassOutside) {
  const fs::path dir = fs::temp_directory_path() / ("ale_deploy_hub_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string bin = ALE_SCENE_BIN;
  ASSERT_EQ(std::system(("'" + bin + "' describe deploy > '" + (dir / "describe.json").string() + "'").c_str()), 0);
  const auto desc = nlohmann::json::parse(Slurp(dir / "describe.json"));
  bool listed = false;
  for (const auto& p : desc.at("parameters"))
    if (p.at("name") == "hub_omega") {
      listed = true;
      EXPECT_EQ(p.at("default"), "0");
      EXPECT_EQ(p.at("unit"), "rad/s");
    }
  EXPECT_TRUE(listed);

  const double omega = 0.5;
  const std::string cmd = "'" + bin + "' run deploy --set hub_omega=0.5 --set t_end=1 --set output_every=10 --out '" +
                          (dir / "run").string() + "' > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(dir / "run" / "history.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(c);
  }
  const auto col = [&](const std::string& n) {
    for (size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == n) return static_cast<int>(i);
    ADD_FAILURE() << "no column " << n;
    return 0;
  };
  const int it = col("t"), ix = col("tip_x"), iy = col("tip_y"), il = col("length"), im = col("mass");
  const double rhoA = 2738.6 * 0.154 * 0.00952;  // scene defaults
  double max_angle = 0.0, max_radius = 0.0, max_mass = 0.0;
  int rows = 0;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) v.push_back(std::stod(c));
    const double t = v[it], L = v[il];
    max_angle = std::max(max_angle, std::abs(std::remainder(std::atan2(v[iy], v[ix]) - omega * t, 2 * M_PI)));
    max_radius = std::max(max_radius, std::abs(std::hypot(v[ix], v[iy]) - L));
    max_mass = std::max(max_mass, std::abs(v[im] - rhoA * L) / (rhoA * L));
    ++rows;
  }
  std::printf("deploy, hub_omega = 0.5 rad/s, %d rows: max tip angle off the exit ray %.2e rad, "
              "max |radius − length| %.2e m, max rel. mass error %.1e\n",
              rows, max_angle, max_radius, max_mass);
  EXPECT_GT(rows, 5);
  // Measured 3e-6 rad and 9e-6 m: in-plane bending from Coriolis (2 ω × flow) and the
  // centrifugal stretch; a hub that did not carry the beam would leave it 0.5 rad behind.
  EXPECT_LT(max_angle, 1e-4);
  EXPECT_LT(max_radius, 1e-4);
  EXPECT_LT(max_mass, 1e-13);
  fs::remove_all(dir);
}

}  // namespace
