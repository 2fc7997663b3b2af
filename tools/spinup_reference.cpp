// spinup_reference RUN_DIR [OUT.csv]: the chordwise tip deflection of the `spinup` run in RUN_DIR
// by the classical assumed-mode model with centrifugal stiffening (Kane, Ryan & Banerjee 1987;
// tests/assumed_mode_beam.hpp: 4 clamped-free Euler-Bernoulli modes, RK4), at the times of the
// run's history.csv. Nothing of the flexible model is used: the beam's data (length, width in
// the plane of rotation, height, E, rho, hub_radius) and the spin-up law (omega_s, T) come from
// RUN_DIR/summary.json. Writes CSV "t,tip_chordwise_ref" [s, m] to OUT.csv (default stdout).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "assumed_mode_beam.hpp"

namespace {

int Fail(const std::string& msg) {
  std::fprintf(stderr, "spinup_reference: %s\n", msg.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3 || std::string(argv[1]) == "--help") {
    std::fputs("usage: spinup_reference RUN_DIR [OUT.csv]   (RUN_DIR: the --out of `ale_scene run spinup`)\n",
               argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string dir = argv[1];
  std::ifstream sj(dir + "/summary.json");
  if (!sj) return Fail("cannot read '" + dir + "/summary.json'");
  const nlohmann::json s = nlohmann::json::parse(sj, nullptr, false);
  if (s.is_discarded() || s.value("scene", "") != "spinup") return Fail("'" + dir + "/summary.json' is not of a spinup run");
  const auto par = [&](const char* name) { return std::stod(s["parameters"][name].get<std::string>()); };
  const double L = par("length"), w = par("width"), h = par("height"), E = par("E"), rho = par("rho");
  const double omega = par("omega_s"), T = par("T");

  std::ifstream hc(dir + "/history.csv");
  if (!hc) return Fail("cannot read '" + dir + "/history.csv'");
  std::string line;
  std::getline(hc, line);
  if (line.rfind("t,", 0) != 0) return Fail("history.csv's first column is not t");
  std::vector<double> ts;
  while (std::getline(hc, line))
    if (!line.empty()) ts.push_back(std::stod(line.substr(0, line.find(','))));

  ale_test::AssumedModeBeam beam;
  beam.L = L;
  beam.EI = E * h * w * w * w / 12.0;  // bending in the plane of rotation: the width lies in it
  beam.rhoA = rho * w * h;
  beam.r = par("hub_radius");
  // The scene's law (bridge_common.hpp, SmoothSpinUpMotion): rate and acceleration.
  const auto rate = [omega, T](double t, double* wt, double* at) {
    if (T > 0 && t < T) {
      *wt = omega / T * (t - T / (2 * M_PI) * std::sin(2 * M_PI * t / T));
      *at = omega / T * (1 - std::cos(2 * M_PI * t / T));
    } else {
      *wt = omega;
      *at = 0;
    }
  };
  const std::vector<double> v = beam.TipDeflection(rate, ts);
  std::ostringstream out;
  out << "t,tip_chordwise_ref\n";
  out.precision(17);
  for (std::size_t i = 0; i < ts.size(); ++i) out << ts[i] << ',' << v[i] << '\n';
  if (argc == 3) {
    std::ofstream f(argv[2]);
    if (!(f << out.str())) return Fail(std::string("cannot write '") + argv[2] + "'");
  } else {
    std::cout << out.str();
  }
  return 0;
}
